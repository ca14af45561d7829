import numpy as np
import pytest
from organ_meshes import cube_tetra, step_model

from organs.elastic import ElasticMaterial, tetra_volumes
from organs.errors import NodeLimitError
from organs.solid import FACE_SPRING_WEIGHT, solid_organ
from organs.volume import enclosed_volume
from tissue.builder import apply_material
from tissue.errors import InvalidMeshError
from tissue.materials import Material


def test_cube_springs_masses_and_surface():
    position, tetra = cube_tetra(3, h=0.01)
    organ = solid_organ(position, tetra, material=ElasticMaterial(density=1200.0))
    model = organ.model
    edges = {
        tuple(sorted((int(t[a]), int(t[b]))))
        for t in tetra
        for a, b in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))
    }
    # Edge springs first, then one face spring per face two tetrahedra share (their apexes).
    face_pairs = set()
    for a, first in enumerate(tetra):
        for second in tetra[a + 1 :]:
            if len(set(first) & set(second)) == 3:
                apexes = set(first) ^ set(second)
                face_pairs.add(tuple(sorted(int(v) for v in apexes)))
    springs = [tuple(int(v) for v in pair) for pair in model.spring_node]
    assert set(springs[: len(edges)]) == edges
    assert set(springs[len(edges) :]) == face_pairs - edges
    assert organ.face_spring_count == len(face_pairs - edges) > 0
    assert organ.summary()["face_springs"] == organ.face_spring_count
    assert model.node_mass.sum() == pytest.approx(1200.0 * 0.03**3)
    # The surface is the cube's boundary, outward: 6 faces × 9 cells × 2 triangles, enclosing
    # the cube's volume.
    assert organ.surface.triangle_count == 6 * 9 * 2
    assert enclosed_volume(organ.surface_triangles, position) == pytest.approx(0.03**3)
    assert organ.surface.vertex_count == 4**3 - 2**3
    assert organ.kind == "solid" and organ.element_tetra.shape == tetra.shape


def test_stiffness_follows_van_gelder_and_scales_with_the_material():
    position, tetra = cube_tetra(2, h=0.01)
    soft = solid_organ(position, tetra, material=ElasticMaterial(young_modulus=1000.0))
    stiff = solid_organ(position, tetra, material=ElasticMaterial(young_modulus=3000.0))
    np.testing.assert_allclose(stiff.model.spring_stiffness, 3 * soft.model.spring_stiffness)
    # An instructor's "set material" keeps the mesh's per-spring distribution.
    k = float(np.median(soft.model.spring_stiffness))
    doubled = apply_material(soft.model, Material(stiffness=(2 * k, 2 * k, 2 * k)))
    np.testing.assert_allclose(doubled.spring_stiffness, 2 * soft.model.spring_stiffness)


def test_face_springs_follow_van_gelder_over_their_two_tetrahedra():
    position, tetra = cube_tetra(2, h=0.01)
    organ = solid_organ(position, tetra, material=ElasticMaterial(young_modulus=1000.0))
    model = organ.model
    volume = tetra_volumes(position, tetra)
    first_face = len(model.spring_node) - organ.face_spring_count
    for s in range(first_face, len(model.spring_node)):
        i, j = model.spring_node[s]
        # The tetrahedra across a face: one holds apex i, the other apex j, and the rest agree.
        holds = {v: [t for t, nodes in enumerate(tetra) if v in nodes] for v in (i, j)}
        measure = sum(
            abs(volume[t]) + abs(volume[u])
            for t in holds[i]
            for u in holds[j]
            if set(tetra[t]) - {i} == set(tetra[u]) - {j}
        )
        length = np.linalg.norm(position[j] - position[i])
        expected = FACE_SPRING_WEIGHT * 1000.0 * measure / length**2
        assert model.spring_stiffness[s] == pytest.approx(expected)


def test_face_springs_bring_an_inverted_tetrahedron_back():
    """A pull straight down into the cube inverts tetrahedra; released, edge springs alone hold
    them inverted (a second state at rest) and the face springs bring them back."""
    position, tetra = cube_tetra(3, h=0.01)
    fixed = position[:, 1] == 0.0
    top = [int(n) for n in np.flatnonzero(position[:, 1] == 0.03)][::2]

    def pull_and_release(organ, node):
        p, v = position.copy(), np.zeros_like(position)
        for s in range(1, 11):
            target = position[node] + np.array([0.0, -0.02 * s / 10, 0.0])
            step_model(organ.model, p, v, duration=0.05, pinned={node: target})
        step_model(organ.model, p, v, duration=8.0)
        return int(np.sum(tetra_volumes(p, tetra) < 0)), float(np.abs(p - position).max())

    edges_only = solid_organ(position, tetra, fixed=fixed, face_springs=False)
    with_faces = solid_organ(position, tetra, fixed=fixed)
    stuck = [pull_and_release(edges_only, n) for n in top]
    assert sum(inverted > 0 and moved > 5e-3 for inverted, moved in stuck) >= 3
    for node in top:
        inverted, moved = pull_and_release(with_faces, node)
        assert inverted == 0 and moved < 1e-4, (node, inverted, moved)


def test_raw_stiffness():
    position, tetra = cube_tetra(1)
    organ = solid_organ(position, tetra, material=ElasticMaterial(spring_stiffness=10.0))
    edges = len(organ.model.spring_node) - organ.face_spring_count
    np.testing.assert_allclose(organ.model.spring_stiffness[:edges], 10.0)
    # The face springs keep Van Gelder's ratio to the edge springs.
    rule = solid_organ(position, tetra)
    k = rule.model.spring_stiffness
    np.testing.assert_allclose(
        organ.model.spring_stiffness[edges:], 10.0 * k[edges:] / np.median(k[:edges])
    )


def test_fixed_nodes_and_node_limit():
    position, tetra = cube_tetra(2)
    organ = solid_organ(position, tetra, fixed=position[:, 1] == 0.0)
    assert organ.model.node_fixed.sum() == 9
    with pytest.raises(NodeLimitError):
        solid_organ(position, tetra, node_limit=26)


def test_isolated_node_refused_before_building():
    position, tetra = cube_tetra(1)
    with pytest.raises(InvalidMeshError, match="node 8 belongs to no element"):
        solid_organ(np.vstack([position, [[1.0, 1.0, 1.0]]]), tetra)
