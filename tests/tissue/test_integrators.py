"""tissue.integrators: the one signature, energy behaviour, critical steps, determinism."""

import hashlib

import numpy as np
import pytest
from spectra import exact_critical_step

from tissue import box_lattice, top_centre_node
from tissue.forces import mechanical_energy, no_contacts
from tissue.integrators import INTEGRATORS
from tissue.simulation import Simulation
from tissue.stability import stable_time_step


def run(model, method, state, dt, steps):
    """Step ``state`` with ``method``: (final state, energy before, peak energy, energy after)."""
    step = INTEGRATORS[method]
    contacts = no_contacts(model.node_count)
    a, b = state.copy(), state.copy()
    nodes = model.free_nodes
    start = mechanical_energy(model, a, contacts, nodes)
    peak = start
    for _ in range(steps):
        step(model, a, b, contacts, dt)
        a, b = b, a
        if not np.all(np.isfinite(a.node_position)):
            return a, start, np.inf, np.inf
        peak = max(peak, mechanical_energy(model, a, contacts, nodes)) if steps <= 2000 else peak
    return a, start, peak, mechanical_energy(model, a, contacts, nodes)


def test_every_integrator_has_one_signature_and_writes_only_its_nodes(undamped_box, perturb):
    state = perturb(undamped_box)
    nodes = undamped_box.free_nodes[:20]
    for name, step in INTEGRATORS.items():
        out = state.copy()
        out.node_position[...] = -1.0  # sentinel: untouched entries must stay
        energy = step(undamped_box, state, out, None, 1e-5, nodes)
        assert np.isfinite(energy), name
        others = np.setdiff1d(np.arange(undamped_box.node_count), nodes)
        assert np.all(out.node_position[others] == -1.0), name
        assert not np.any(out.node_position[nodes] == -1.0), name
        assert out.time == pytest.approx(state.time + 1e-5)


def test_undamped_symplectic_keeps_its_energy_over_ten_thousand_steps(undamped_box, perturb):
    # A fifth of the exact critical step (hω_max = 0.4): symplectic Euler's energy error
    # oscillates with hω, so the step is set by the physics, not by how tight the bound is.
    dt = 0.2 * exact_critical_step(undamped_box)
    state = perturb(undamped_box)
    _, start, _, end = run(undamped_box, "symplectic_euler", state, dt, 10_000)
    assert abs(end - start) < 0.05 * start


def test_velocity_verlet_keeps_its_energy(undamped_box, perturb):
    dt = 0.5 * stable_time_step(undamped_box, method="velocity_verlet")
    _, start, peak, end = run(undamped_box, "velocity_verlet", perturb(undamped_box), dt, 2000)
    assert abs(end - start) < 0.05 * start and peak < 1.1 * start


def test_explicit_euler_gains_energy_without_damping(undamped_box, perturb):
    dt = 0.2 * stable_time_step(undamped_box)
    _, start, _, end = run(undamped_box, "explicit_euler", perturb(undamped_box), dt, 2000)
    assert end > 2.0 * start


def test_computed_bound_sits_between_stable_and_divergent_symplectic_steps(undamped_box, perturb):
    bound = stable_time_step(undamped_box, safety=1.0)
    critical = exact_critical_step(undamped_box)
    stable_dt, divergent_dt = 0.99 * bound, 1.05 * critical
    assert stable_dt < bound < divergent_dt
    assert bound > 0.4 * critical  # Gershgorin is conservative, not useless
    _, start, _, end_stable = run(
        undamped_box, "symplectic_euler", perturb(undamped_box), stable_dt, 3000
    )
    _, _, _, end_divergent = run(
        undamped_box, "symplectic_euler", perturb(undamped_box), divergent_dt, 3000
    )
    assert end_stable < 2.0 * start
    assert not end_divergent < 1e3 * start


def test_implicit_euler_stays_bounded_at_ten_times_the_symplectic_step(undamped_box, perturb):
    dt = 10.0 * stable_time_step(undamped_box, safety=1.0)
    _, start, peak, end = run(undamped_box, "implicit_euler", perturb(undamped_box), dt, 200)
    assert np.isfinite(end) and peak <= 1.01 * start and end < start


def test_symplectic_at_ten_times_its_step_blows_up(undamped_box, perturb):
    dt = 10.0 * stable_time_step(undamped_box, safety=1.0)
    _, start, _, end = run(undamped_box, "symplectic_euler", perturb(undamped_box), dt, 200)
    assert not end < 1e3 * start


def test_parallel_and_serial_kernels_agree(undamped_box, perturb):
    state = perturb(undamped_box)
    results = []
    for parallel in (False, True):
        out = state.copy()
        INTEGRATORS["symplectic_euler"](undamped_box, state, out, None, 1e-5, parallel=parallel)
        results.append(out.node_position)
    np.testing.assert_allclose(results[0], results[1], rtol=0, atol=1e-15)


#: sha256 of the positions (rounded to 1 nm) after the fixed scene below. Changing the physics
#: changes it: update it deliberately, saying why in the commit. (The scene is a propagation
#: region of 325 of 2,048 nodes, under Simulation's WHOLE_BODY_FRACTION.)
GOLDEN = "186d3d074ad603d4adc7b191fd7eff92833fbe40df51e24cfd4461b8d8403843"


def test_determinism_golden_hash():
    shape = (16, 8, 16)
    model = box_lattice(shape, neighbours=18)
    sim = Simulation(model, depth=4)
    top = top_centre_node(shape)
    sim.add_drag(top, model.node_rest_position[top] + [0.002, 0.006, 0.0])
    for _ in range(10):
        sim.advance(1 / 30)
    rounded = np.round(sim.state.node_position / 1e-9).astype(np.int64)
    digest = hashlib.sha256(rounded.tobytes()).hexdigest()
    again = Simulation(model, depth=4)
    again.add_drag(top, model.node_rest_position[top] + [0.002, 0.006, 0.0])
    for _ in range(10):
        again.advance(1 / 30)
    assert np.array_equal(again.state.node_position, sim.state.node_position)
    assert digest == GOLDEN


def test_the_papers_ordered_sweep_lets_deeper_nodes_see_the_new_positions():
    shape = (9, 5, 9)
    model = box_lattice(shape, neighbours=6)
    top = top_centre_node(shape)
    moved = {}
    for ordered in (False, True):
        sim = Simulation(model, depth=3, ordered=ordered)
        sim.add_push(top, [0.0, 0.05, 0.0])
        sim.step(1e-5)
        layer_one = sim.propagation.order[1:6]
        moved[ordered] = np.abs(sim.state.displacement(model)[layer_one]).max()
    assert moved[False] == 0.0  # forces from the step's start: neighbours at rest feel nothing
    assert moved[True] > 0.0  # queue order: the contact moved first, its neighbours followed


def test_the_ordered_sweep_is_stable_at_its_own_bound():
    shape = (12, 6, 12)
    model = box_lattice(shape, neighbours=18)
    top = top_centre_node(shape)
    sim = Simulation(model, depth=6, ordered=True)
    sim.add_drag(top, model.node_rest_position[top] + [0.0, 0.004, 0.0])
    for _ in range(20):
        report = sim.advance(1 / 30)
        assert report.rejected == 0
    assert np.abs(sim.state.node_velocity).max() < 0.1


def test_whole_body_spring_kernel_equals_the_per_node_gather(undamped_box, perturb):
    from tissue.forces import kernel_model
    from tissue.jacobi import JACOBI_KERNELS

    state = perturb(undamped_box)
    fast, gathered = state.copy(), state.copy()
    energy_fast = INTEGRATORS["symplectic_euler"](undamped_box, state, fast, None, 1e-5)
    energy_gathered = JACOBI_KERNELS["symplectic_euler", False, False](
        undamped_box.free_nodes, state.node_position, state.node_velocity,
        state.spring_relaxation_force, gathered.node_position, gathered.node_velocity,
        kernel_model(undamped_box), no_contacts(undamped_box.node_count), 1e-5,
    )  # fmt: skip
    np.testing.assert_allclose(fast.node_position, gathered.node_position, rtol=0, atol=1e-15)
    assert energy_fast == pytest.approx(energy_gathered, rel=1e-12)
