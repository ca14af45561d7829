"""tissue.volume: the volume term in every kernel, (E, ν) materials, and its stable step."""

import numpy as np
import pytest
import scipy.linalg

from tissue import Material, box_lattice, top_centre_node
from tissue.band_kernels import banded_symplectic_step
from tissue.bands import BLOCK_NODES, spring_bands
from tissue.builder import apply_material, build_model
from tissue.errors import InvalidArgumentError
from tissue.forces import compute_forces, kernel_model, no_contacts
from tissue.integrators import incident_springs
from tissue.region import PackedRegion
from tissue.simulation import Simulation
from tissue.stability import stable_time_step, stiffness_bounds, symplectic_limit
from tissue.static import solve_static, tangent_stiffness
from tissue.volume import (
    lattice_tets,
    spring_cell_share,
    tet_volumes,
    unique_inverse,
    volume_change,
)

SHAPE = (9, 5, 7)
E = 5e3


def continuum(nu, shape=SHAPE, **kwargs):
    return box_lattice(shape, material=Material(young_modulus=E, poisson_ratio=nu), **kwargs)


def shaken(model, seed=0, scale=2e-4):
    position = model.node_rest_position.copy()
    free = model.free_nodes
    position[free] += np.random.default_rng(seed).normal(0.0, scale, (free.size, 3))
    return position


def forces(model, nodes, position):
    out = np.zeros_like(position)
    energy = compute_forces(
        nodes, position, np.zeros_like(position), np.zeros(model.spring_count),
        kernel_model(model), no_contacts(model.node_count), False, out,
    )  # fmt: skip
    return out, energy


def test_kuhn_tets_tile_the_box_with_positive_volumes():
    _, cell = lattice_tets(SHAPE)
    assert cell.size == 6 * 8 * 4 * 6
    model = continuum(0.3)
    volume = tet_volumes(model.node_rest_position, model.volume.tet_node)
    assert np.all(volume > 0)  # the elements' tets are oriented
    assert volume.sum() == pytest.approx(8 * 4 * 6 * 0.004**3, rel=1e-12)
    assert model.volume.rest_volume == pytest.approx(np.full(8 * 4 * 6, 0.004**3))


def test_volume_force_is_minus_the_gradient_of_its_energy():
    model = continuum(0.45)
    everything = np.arange(model.node_count, dtype=np.int32)
    position = shaken(model)
    force, _ = forces(model, everything, position)
    node, step = 200, 1e-8
    for axis in range(3):
        plus, minus = position.copy(), position.copy()
        plus[node, axis] += step
        minus[node, axis] -= step
        slope = (forces(model, everything, plus)[1] - forces(model, everything, minus)[1]) / (
            2 * step
        )
        assert force[node, axis] == pytest.approx(-slope, rel=1e-6)


def test_banded_packed_and_per_node_kernels_agree():
    model = continuum(0.49, shape=(12, 6, 9))
    free = model.free_nodes
    position = shaken(model, seed=1)
    velocity = np.zeros_like(position)
    dt = 1e-5
    force, _ = forces(model, free, position)
    expected = velocity.copy()
    expected[free] += dt * force[free] / model.node_mass[free, None]
    bands = spring_bands(model)
    for block in (BLOCK_NODES, 64):  # small blocks: elements cross block edges
        out_p, out_v = position.copy(), velocity.copy()
        banded_symplectic_step(
            position, velocity, out_p, out_v, kernel_model(model), no_contacts(model.node_count),
            *bands.kernel_arrays(), np.zeros(bands.scratch_shape), block, dt,
        )  # fmt: skip
        assert np.abs(out_v - expected).max() <= 1e-12 * np.abs(expected).max()
    for order in (free, free[::3].copy()):  # the whole body, and a region with a halo
        part_force, part_energy = forces(model, order, position)
        expected = velocity.copy()
        expected[order] += dt * part_force[order] / model.node_mass[order, None]
        region = PackedRegion(model, order, no_contacts(model.node_count))
        out_p, out_v, energies = position.copy(), velocity.copy(), np.zeros(1)
        region.run(out_p, out_v, no_contacts(model.node_count), dt, 1, np.inf, energies)
        assert np.abs(out_v - expected).max() <= 1e-12 * np.abs(expected).max()
        kinetic = 0.5 * np.sum(model.node_mass[order, None] * expected[order] ** 2)
        assert energies[0] == pytest.approx(part_energy + kinetic, rel=1e-12)


def test_without_the_term_the_kernels_see_no_elements():
    spring_only = box_lattice(SHAPE)
    quarter = continuum(0.25)
    for model in (spring_only, quarter):
        assert kernel_model(model).volume_rest.size == 0
    assert quarter.volume is None and continuum(0.3).volume.element_count == 8 * 4 * 6


def test_material_asks_for_both_moduli_and_a_reachable_poisson_ratio():
    with pytest.raises(InvalidArgumentError, match="both"):
        Material(young_modulus=E)
    with pytest.raises(InvalidArgumentError, match="1/4"):
        Material(young_modulus=E, poisson_ratio=0.2)
    with pytest.raises(InvalidArgumentError, match="poisson_ratio"):
        Material(young_modulus=E, poisson_ratio=0.5)
    with pytest.raises(InvalidArgumentError, match="stiffness"):
        Material(stiffness=(1.0, 2.0, 3.0), young_modulus=E, poisson_ratio=0.3)
    material = Material(young_modulus=E, poisson_ratio=0.45)
    lam = E * 0.45 / (1.45 * 0.1)
    assert material.shear_modulus == pytest.approx(E / 2.9)
    assert material.volume_modulus == pytest.approx(lam - E / 2.9)
    with pytest.raises(InvalidArgumentError, match="18-neighbour"):
        box_lattice(SHAPE, neighbours=6, material=material)
    mesh = build_model(np.eye(3), np.array([[0, 1], [1, 2]]), node_mass=1.0)
    with pytest.raises(InvalidArgumentError, match="18-neighbour"):
        apply_material(mesh, material)


def test_spring_share_is_the_cells_it_borders():
    model = box_lattice((3, 3, 3))
    share = spring_cell_share(model)
    a, b = model.spring_node[:, 0], model.spring_node[:, 1]
    middle = 13  # the centre node: its six axis springs are inside
    inside = ((a == middle) | (b == middle)) & (model.spring_rest_length < 0.0041)
    assert np.all(share[inside] == 1.0)
    corner_edge = (a == 0) & (b == 1)  # along z on the x = 0, y = 0 edge
    assert share[corner_edge] == pytest.approx(0.25)
    # Springs carry each cell's stiffness once: shares sum to 3 axis + 6 diagonal per cell.
    axis = model.spring_rest_length < 0.0041
    assert share[axis].sum() == pytest.approx(3 * 8 * 4 / 4)
    assert share[~axis].sum() == pytest.approx(6 * 8 * 2 / 2)


def test_a_material_change_brings_and_removes_the_term():
    model = apply_material(box_lattice(SHAPE), Material(young_modulus=E, poisson_ratio=0.45))
    assert model.volume is not None and model.volume.is_active
    assert apply_material(model, Material()).volume is None


def pulled(model, force=0.004):
    top = top_centre_node(model.metadata["lattice_shape"])
    sim = Simulation(model, method="full")
    sim.add_push(top, [0.0, force, 0.0])
    return sim, top


def test_the_volume_term_keeps_the_volume_under_a_pull():
    changes = {}
    for nu in (0.25, 0.49):
        model = continuum(nu)
        sim, _ = pulled(model)
        static = solve_static(model, sim.contacts.kernel())
        assert static.converged
        changes[nu] = abs(volume_change(model, static.state.node_position))
    assert changes[0.49] < 0.1 * changes[0.25]


@pytest.mark.parametrize("method", ["full", "propagation"])
def test_nearly_incompressible_steps_stably_for_thousands_of_steps(method):
    model = continuum(0.49)
    sim, top = pulled(model)
    if method == "propagation":
        sim = Simulation(model, depth=3, whole_body_fraction=None)
        sim.add_push(top, [0.0, 0.004, 0.0])
    report = sim.run_steps(4000, sim.max_dt)
    assert report.rejected == 0 and not report.fell_back
    u = sim.state.displacement(model)
    assert np.all(np.isfinite(u)) and 0.0 < u[top, 1] < 0.01
    assert np.abs(sim.state.node_velocity).max() < 1e-3


@pytest.mark.parametrize("nu", [0.3, 0.49])
def test_stable_step_bounds_the_exact_limit_and_is_not_far_below_it(nu):
    model = continuum(nu, shape=(6, 4, 6))
    nodes = model.free_nodes
    local = np.full(model.node_count, -1)
    local[nodes] = np.arange(nodes.size)
    K = tangent_stiffness(
        model, no_contacts(model.node_count), model.node_rest_position,
        incident_springs(model, nodes), nodes, local, exact=True,
    ).toarray()  # fmt: skip
    scale = np.sqrt(np.repeat(1.0 / model.node_mass[nodes], 3))
    omega2 = scipy.linalg.eigvalsh(K * scale[:, None] * scale[None, :]).max()
    bound, gamma, _ = stiffness_bounds(model)
    assert bound >= omega2
    exact_step = symplectic_limit(omega2, gamma)
    assert 0.4 * exact_step < stable_time_step(model) < exact_step


@pytest.mark.parametrize("size", [0, 1, 2, 7, 1000, 50_000])
def test_unique_inverse_is_numpys(size):
    # tissue.volume's own, whose steps release the interpreter lock (a material change is
    # prepared on a thread beside the event loop): the same arrays as np.unique's.
    key = np.random.default_rng(size).integers(0, max(size // 3, 1), size).astype(np.int64)
    unique, inverse = unique_inverse(key)
    expected, expected_inverse = np.unique(key, return_inverse=True)
    assert unique.dtype == expected.dtype and inverse.dtype == expected_inverse.dtype
    assert np.array_equal(unique, expected) and np.array_equal(inverse, expected_inverse)
