import meshio
import numpy as np
import pytest
import trimesh
from organ_meshes import cube_tetra, sphere_surface

from organs.errors import MeshFileError, NodeLimitError
from organs.load import load_organ
from organs.settings import MeshLimits
from tissue.errors import InvalidMeshError


@pytest.fixture
def cube_file(tmp_path):
    position, tetra = cube_tetra(2, h=1.0)  # in cm below
    path = tmp_path / "cube.msh"
    meshio.write(path, meshio.Mesh(position, [("tetra", tetra)]), file_format="gmsh22")
    return path


@pytest.fixture
def sphere_file(tmp_path):
    position, triangles = sphere_surface(2)
    path = tmp_path / "ball.stl"
    trimesh.Trimesh(position, triangles, process=False).export(path)
    return path


def test_each_build_of_a_volume_mesh(cube_file):
    solid = load_organ(cube_file, units="cm")
    assert solid.kind == "solid" and solid.model.node_count == 27 and solid.units == "cm"
    np.testing.assert_allclose(solid.bounds[1], 0.02)
    hollow = load_organ(cube_file, units="cm", build="hollow")
    assert hollow.kind == "hollow" and hollow.model.node_count == 26  # the centre is inside
    assert hollow.shell.closed
    refilled = load_organ(cube_file, units="cm", build="fill")
    assert refilled.kind == "solid" and refilled.surface.triangle_count == 48
    built = [o.construction for o in (solid, hollow, refilled)]
    assert built == ["tetrahedra", "boundary", "filled"]


def test_a_surface_hollow_or_solid(sphere_file):
    hollow = load_organ(sphere_file)
    solid = load_organ(sphere_file, build="solid")
    assert (hollow.kind, solid.kind) == ("hollow", "solid")
    assert (hollow.construction, solid.construction) == ("surface", "filled")
    assert solid.model.node_count >= hollow.model.node_count
    # Same organ, same drawn surface.
    assert solid.surface.triangle_count == hollow.surface.triangle_count


def test_fixed_nodes_carry_through_fill(sphere_file):
    solid = load_organ(sphere_file, build="solid", fixed=np.array([0, 3]))
    assert np.flatnonzero(solid.model.node_fixed).tolist() == [0, 3]


def test_attached_by_the_bottom_tenth_of_its_height_by_default(cube_file, sphere_file):
    for build in ("auto", "hollow", "fill"):
        organ = load_organ(cube_file, units="cm", build=build)
        y = organ.model.node_rest_position[:, 1]
        np.testing.assert_array_equal(organ.model.node_fixed, y <= 0.1 * y.max(), err_msg=build)
        assert organ.model.node_fixed.sum() >= 9  # the cube's bottom face
    ball = load_organ(sphere_file)
    y = ball.model.node_rest_position[:, 1]
    assert (
        ball.model.node_fixed.any() and (y[ball.model.node_fixed] < y.min() + 0.1 * np.ptp(y)).all()
    )
    assert not load_organ(cube_file, fixed="none").model.node_fixed.any()
    assert not load_organ(cube_file, fixed=None).model.node_fixed.any()


def test_a_flat_mesh_cannot_be_attached_by_its_bottom(tmp_path):
    flat = tmp_path / "sheet.obj"
    flat.write_text("v 0 0 0\nv 1 0 0\nv 0 0 1\nv 1 0 1\nf 1 2 3\nf 2 4 3\n")
    with pytest.raises(InvalidMeshError, match=r"sheet\.obj: fixed='bottom' would fix every node"):
        load_organ(flat)
    assert not load_organ(flat, fixed="none").model.node_fixed.any()
    with pytest.raises(MeshFileError, match="fixed: expected one of"):
        load_organ(flat, fixed="top")


def test_errors_name_the_file(cube_file, tmp_path):
    with pytest.raises(NodeLimitError, match=r"cube\.msh: 27 nodes"):
        load_organ(cube_file, node_limit=20)
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nf 1 2 3\nf 1 2 4\n")
    with pytest.raises(InvalidMeshError, match=r"bad\.obj: node 3 has a non-finite"):
        load_organ(bad)
    with pytest.raises(MeshFileError, match="build"):
        load_organ(cube_file, build="melt")


def _triangle_file(tmp_path, size: float, offset: float = 0.0):
    path = tmp_path / "tet.obj"
    corners = [(0, 0, 0), (size, 0, 0), (0, size, 0), (0, 0, size)]
    lines = [f"v {x + offset} {y} {z}" for x, y, z in corners]
    lines += ["f 1 3 2", "f 1 2 4", "f 1 4 3", "f 2 3 4"]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_mesh_no_organ_could_be_is_refused_with_its_size(tmp_path):
    huge = _triangle_file(tmp_path, 1e30)
    with pytest.raises(InvalidMeshError, match=r"tet\.obj: the mesh is 1e\+30 m across"):
        load_organ(huge, units="m")
    tiny = _triangle_file(tmp_path, 1e-5)
    with pytest.raises(InvalidMeshError, match=r"1e-05 m across.*0\.001\.\.2 m"):
        load_organ(tiny, units="m")
    limits = MeshLimits(min_extent_m=1e-6)
    assert load_organ(tiny, units="m", limits=limits).model.node_count == 4


def test_a_mesh_far_from_the_origin_or_with_too_many_triangles_is_refused(tmp_path):
    far = _triangle_file(tmp_path, 0.1, offset=50.0)
    with pytest.raises(InvalidMeshError, match=r"node 0 is at \[50.0, 0.0, 0.0\] m, over"):
        load_organ(far, units="m", limits=MeshLimits(max_coordinate_m=10.0))
    near = _triangle_file(tmp_path, 0.1)
    with pytest.raises(InvalidMeshError, match=r"4 triangles, over the protocol's limit of 3"):
        load_organ(near, units="m", limits=MeshLimits(triangle_limit=3))
    assert load_organ(near, units="m", limits=MeshLimits(triangle_limit=4)).model.node_count == 4
