import meshio
import numpy as np
import pytest
import trimesh
from organ_meshes import cube_tetra, sphere_surface

from organs.errors import MeshFileError
from organs.files import GUESSED, read_mesh


@pytest.mark.parametrize(
    ("suffix", "file_format"),
    [(".msh", "gmsh22"), (".vtk", "vtk"), (".vtu", "vtu"), (".mesh", "medit")],
)
def test_volume_formats_round_trip(tmp_path, suffix, file_format):
    position, tetra = cube_tetra(2)
    path = tmp_path / f"cube{suffix}"
    meshio.write(path, meshio.Mesh(position, [("tetra", tetra)]), file_format=file_format)
    mesh = read_mesh(path)
    np.testing.assert_allclose(mesh.node_position, position, atol=1e-12)
    np.testing.assert_array_equal(mesh.tetra, tetra)


@pytest.mark.parametrize("suffix", [".obj", ".stl", ".ply", ".off"])
def test_surface_formats_round_trip(tmp_path, suffix):
    position, triangles = sphere_surface(1)
    path = tmp_path / f"sphere{suffix}"
    trimesh.Trimesh(position, triangles, process=False).export(path)
    mesh = read_mesh(path)
    assert mesh.tetra is None
    # Same triangles, compared as sets of corner coordinates (STL renumbers by welding).
    got = np.sort(mesh.node_position[mesh.triangles].reshape(len(triangles), -1), axis=0)
    want = np.sort(position[triangles].reshape(len(triangles), -1), axis=0)
    np.testing.assert_allclose(got, want, atol=1e-5)
    assert len(mesh.node_position) == len(position)


def test_gmsh_format_1_round_trip(tmp_path):
    position, tetra = cube_tetra(1)
    lines = ["$NOD", str(len(position))]
    lines += [f"{i + 10} {x} {y} {z}" for i, (x, y, z) in enumerate(position)]
    lines += ["$ENDNOD", "$ELM", str(len(tetra))]
    lines += [f"{e + 1} 4 1 1 4 " + " ".join(str(v + 10) for v in t) for e, t in enumerate(tetra)]
    lines += ["$ENDELM"]
    path = tmp_path / "old.msh"
    path.write_text("\n".join(lines) + "\n")
    mesh = read_mesh(path)
    np.testing.assert_allclose(mesh.node_position, position)
    np.testing.assert_array_equal(mesh.tetra, tetra)


def _polydata(position, triangles, binary: bool) -> bytes:
    head = b"# vtk DataFile Version 3.0\nsurface\n" + (b"BINARY\n" if binary else b"ASCII\n")
    head += b"DATASET POLYDATA\n" + f"POINTS {len(position)} float\n".encode()
    cells = np.column_stack([np.full(len(triangles), 3), triangles])
    tail = f"\nPOLYGONS {len(triangles)} {cells.size}\n".encode()
    if binary:
        return head + position.astype(">f4").tobytes() + tail + cells.astype(">i4").tobytes()
    text = "\n".join(" ".join(map(str, row)) for row in position.astype(np.float32))
    return head + text.encode() + tail + "\n".join(" ".join(map(str, c)) for c in cells).encode()


@pytest.mark.parametrize("binary", [False, True])
def test_vtk_polydata_round_trip(tmp_path, binary):
    position, triangles = sphere_surface(1)
    path = tmp_path / "surface.vtk"
    path.write_bytes(_polydata(position, triangles, binary))
    mesh = read_mesh(path)
    np.testing.assert_allclose(mesh.node_position, position.astype(np.float32), rtol=1e-6)
    np.testing.assert_array_equal(mesh.triangles, triangles)


def test_corrupt_binary_vtk_is_refused_with_its_name(tmp_path):
    position, triangles = sphere_surface(1)
    data = _polydata(position, triangles, True).replace(b"POLYGONS", b"POLYGON")
    path = tmp_path / "broken.vtk"
    path.write_bytes(data)
    with pytest.raises(MeshFileError, match=r"broken\.vtk.*POLYGONS"):
        read_mesh(path)


def test_units_from_the_header_and_the_argument(tmp_path):
    path = tmp_path / "cm.obj"
    path.write_text(
        "# This file uses centimeters as units for coordinates.\n"
        "v 0 0 0\nv 100 0 0\nv 0 100 0\nf 1 2 3\n"
    )
    mesh = read_mesh(path)
    assert (mesh.units, mesh.units_source) == ("cm", "file header")
    assert mesh.node_position[:, 0].max() == pytest.approx(1.0)
    forced = read_mesh(path, units="mm")
    assert (forced.units, forced.units_source) == ("mm", "argument")
    assert forced.node_position[:, 0].max() == pytest.approx(0.1)
    plain = tmp_path / "plain.obj"
    plain.write_text("v 0 0 0\nv 2 0 0\nv 0 2 0\nf 1 2 3\n")
    assert read_mesh(plain).units_source == GUESSED


@pytest.mark.parametrize(
    ("size", "unit"), [(0.2, "m"), (1.0, "m"), (15.0, "cm"), (150.0, "mm"), (2500.0, "mm")]
)
def test_without_units_the_size_says_which(tmp_path, size, unit):
    # An organ is 5-30 cm across: the unit that puts the file's size nearest that is taken.
    path = tmp_path / "organ.obj"
    path.write_text(f"v 0 0 0\nv {size} 0 0\nv 0 {size} 0\nf 1 2 3\n")
    mesh = read_mesh(path)
    assert (mesh.units, mesh.units_source) == (unit, GUESSED)
    assert read_mesh(path, units="m").units == "m"  # a given unit is never second-guessed


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("mesh.xyz", "1 2 3", "unsupported mesh format '.xyz'"),
        ("empty.obj", "", "empty"),
        ("junk.msh", "not a mesh at all\n", "not a readable mesh file"),
        (
            "lines.vtk",
            "# vtk DataFile Version 3.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\n"
            "POINTS 2 float\n0 0 0 1 0 0\nCELLS 1 3\n2 0 1\nCELL_TYPES 1\n3\n",
            "no tetrahedra",
        ),
    ],
)
def test_unreadable_files_name_the_problem(tmp_path, name, content, message):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(MeshFileError, match=message):
        read_mesh(path)


def test_missing_file_and_bad_units(tmp_path):
    with pytest.raises(MeshFileError, match="cannot read"):
        read_mesh(tmp_path / "absent.stl")
    with pytest.raises(MeshFileError, match="units"):
        read_mesh(tmp_path / "absent.stl", units="inch")


def test_hexahedra_are_refused_not_dropped(tmp_path):
    position = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    path = tmp_path / "hex.vtu"
    meshio.write(
        path, meshio.Mesh(position, [("hexahedron", np.array([[0, 4, 6, 2, 1, 5, 7, 3]]))])
    )
    with pytest.raises(MeshFileError, match="hexahedron"):
        read_mesh(path)
