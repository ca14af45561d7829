"""tissue.simulation: region lifecycle, reaction forces, the guard, bad input."""

import math

import numpy as np
import pytest

from tissue import InvalidArgumentError, box_lattice, lattice_node, top_centre_node
from tissue.simulation import Simulation

SHAPE = (12, 6, 12)
FREE = lattice_node(SHAPE, 2, 5, 2)  # a free top-face node without a contact


@pytest.fixture(scope="module")
def box():
    return box_lattice(SHAPE, neighbours=18)


def lift(model, node, height=0.004):
    return model.node_rest_position[node] + [0.0, height, 0.0]


def assert_frozen_nodes_at_rest(sim):
    """The lifecycle invariant: every node outside the active set is exactly at rest."""
    outside = np.ones(sim.model.node_count, dtype=bool)
    outside[sim.active_nodes] = False
    np.testing.assert_array_equal(
        sim.state.node_position[outside], sim.model.node_rest_position[outside]
    )
    assert not np.any(sim.state.node_velocity[outside])


def settle(sim, ticks=400):
    for _ in range(ticks):
        sim.advance(1 / 30)
        assert_frozen_nodes_at_rest(sim)
        if sim.is_settled:
            return True
    return False


def test_a_drag_pulls_locally_and_nodes_past_the_depth_do_not_move(box):
    sim = Simulation(box, depth=3)
    top = top_centre_node(SHAPE)
    contact = sim.add_drag(top, lift(box, top))
    for _ in range(20):
        sim.advance(1 / 30)
    displacement = np.linalg.norm(sim.state.displacement(box), axis=1)
    assert displacement[top] > 0.002
    queued = np.zeros(box.node_count, dtype=bool)
    queued[sim.propagation.order] = True
    assert sim.active_node_count == queued.sum()
    assert np.all(displacement[~queued] == 0.0)
    assert sim.contact_depth(contact) == 3


def test_released_tissue_recovers_its_shape_and_the_region_ends(box):
    sim = Simulation(box, depth=4)
    top = top_centre_node(SHAPE)
    contact = sim.add_drag(top, lift(box, top))
    for _ in range(15):
        sim.advance(1 / 30)
    sim.remove_contact(contact)
    assert sim.active_node_count > 0  # the region lives on after its force ends
    assert settle(sim)
    assert np.all(sim.state.node_position == box.node_rest_position)


def test_a_moving_region_leaves_no_node_frozen_away_from_rest(box):
    sim = Simulation(box, depth=3)
    first = lattice_node(SHAPE, 3, 5, 3)
    second = lattice_node(SHAPE, 8, 5, 8)
    contact = sim.add_drag(first, lift(box, first))
    for _ in range(10):
        sim.advance(1 / 30)
        assert_frozen_nodes_at_rest(sim)
    sim.remove_contact(contact)
    sim.add_drag(second, lift(box, second))
    old_region_still_moving = False
    for _ in range(10):
        sim.advance(1 / 30)
        assert_frozen_nodes_at_rest(sim)
        old_region_still_moving |= bool(np.any(sim.state.displacement(box)[first] != 0.0))
    assert old_region_still_moving


def test_shrinking_depth_and_splitting_regions_keep_the_invariant(box):
    sim = Simulation(box, depth=5)
    a = lattice_node(SHAPE, 4, 5, 6)
    b = lattice_node(SHAPE, 8, 5, 6)
    drag_a = sim.add_drag(a, lift(box, a))
    sim.add_drag(b, lift(box, b))
    sim.advance(1 / 30)
    assert sim.propagation.region_count == 1  # overlapping regions merged
    for _ in range(5):
        sim.advance(1 / 30)
    sim.set_depth_policy(1)
    for _ in range(5):
        sim.advance(1 / 30)
        assert_frozen_nodes_at_rest(sim)
    assert sim.propagation.region_count == 2  # depth 1 around each: apart
    sim.remove_contact(drag_a)
    for _ in range(5):
        sim.advance(1 / 30)
        assert_frozen_nodes_at_rest(sim)


def test_reaction_forces_at_equilibrium(box):
    sim = Simulation(box, depth=6)
    top = top_centre_node(SHAPE)
    drag = sim.add_drag(top, lift(box, top))
    side = lattice_node(SHAPE, 2, 5, 2)
    push = sim.add_push(side, [0.0, -0.02, 0.0])
    for _ in range(60):
        sim.advance(1 / 30)
    contact = sim.contacts.get(drag)
    x = sim.state.node_position[top]
    np.testing.assert_allclose(
        sim.reaction_force(drag), contact.stiffness * (x - contact.target), atol=1e-6
    )
    assert sim.reaction_force(drag)[1] < 0  # the tissue pulls the tool back down
    np.testing.assert_allclose(sim.reaction_force(push), [0.0, 0.02, 0.0], atol=1e-4)


def test_a_drags_reaction_force_is_numpys_formula_bit_for_bit(box):
    sim = Simulation(box, depth=6)
    top = top_centre_node(SHAPE)
    drag = sim.add_drag(top, lift(box, top))
    contact = sim.contacts.get(drag)
    for _ in range(10):
        sim.advance(1 / 300)  # moving: the damping term counts
        x, v = sim.state.node_position[top], sim.state.node_velocity[top]
        numpy_form = contact.stiffness * (x - contact.target) + contact.damping * v
        force = sim.reaction_force(drag)
        assert force.dtype == np.float64 and force.shape == (3,)
        assert force.tobytes() == numpy_form.tobytes()
        assert np.any(v != 0.0)


def test_full_method_simulates_every_free_node(box):
    sim = Simulation(box, method="full")
    top = top_centre_node(SHAPE)
    sim.add_drag(top, lift(box, top))
    sim.advance(1 / 30)
    assert sim.active_node_count == (~box.node_fixed).sum()


def test_guard_substeps_an_unstable_step_and_reports_it(box):
    sim = Simulation(box, depth=4)
    top = top_centre_node(SHAPE)
    sim.add_drag(top, lift(box, top))
    dt = 3.0 * sim.max_dt / 0.9 / 0.2  # well past the critical step
    # Past step()'s own splitting: the guard alone. A few steps: the first only carries the
    # node to its target (the implicit coupling), the springs' instability grows after.
    report = sim.run_steps(5, dt)
    assert report.rejected >= 1 and report.substep_factor > 1
    assert np.all(np.isfinite(sim.state.node_position))


def test_guard_relaxes_a_raised_substep_factor_after_accepted_ticks(box):
    from tissue.guard import RELAX_TICKS

    sim = Simulation(box, depth=4)
    top = top_centre_node(SHAPE)
    sim.add_drag(top, lift(box, top))
    stable = sim.max_dt
    sim.run_steps(5, 3.0 * stable / 0.9 / 0.2)
    raised = sim._substep_factor
    assert raised > 1
    for _ in range(RELAX_TICKS):
        sim.run_steps(1, stable)
    assert sim._substep_factor == raised // 2
    for _ in range(4 * RELAX_TICKS):
        sim.run_steps(1, stable)
    assert sim._substep_factor == 1


def test_guard_falls_back_to_implicit_euler_when_substeps_are_not_enough(box):
    sim = Simulation(box, depth=4)
    top = top_centre_node(SHAPE)
    sim.add_drag(top, lift(box, top))
    report = sim.run_steps(5, 200.0 * sim.max_dt)  # past step()'s own splitting: the guard alone
    assert report.fell_back
    assert np.all(np.isfinite(sim.state.node_position))
    displacement = np.abs(sim.state.displacement(box)).max()
    assert displacement < 0.01  # bounded: no blow-up got out


def test_a_step_above_the_stable_step_is_split_before_it_is_taken():
    shape = (10, 6, 10)
    model = box_lattice(shape, neighbours=18)
    sim = Simulation(model, depth=6)
    sim.add_push(top_centre_node(shape), [0.0, 0.05, 0.0])
    for multiple in (4, 40):
        for _ in range(20):
            report = sim.step(multiple * sim.max_dt)
            assert report.steps >= multiple and report.rejected == 0
    assert np.all(np.isfinite(sim.state.node_position))
    assert np.abs(sim.state.displacement(model)).max() < 0.02


def test_guard_accepts_ordinary_steps(box):
    sim = Simulation(box, depth=6)
    top = top_centre_node(SHAPE)
    drag = sim.add_drag(top, lift(box, top))
    for k in range(30):
        sim.move_drag(drag, lift(box, top, 0.004 * math.sin(k / 5)))
        report = sim.advance(1 / 30)
        assert report.rejected == 0 and not report.fell_back


def test_body_force_moves_the_active_nodes(box):
    sim = Simulation(box, depth=3)
    top = top_centre_node(SHAPE)
    sim.add_push(top, [0.0, 1e-6, 0.0])
    sim.set_body_force(lambda x: np.tile([0.0, 1e-4, 0.0], (x.shape[0], 1)))
    for _ in range(10):
        sim.advance(1 / 30)
    assert sim.state.displacement(box)[sim.active_nodes, 1].mean() > 0
    sim.set_body_force(lambda x: np.full(x.shape, np.nan))
    with pytest.raises(InvalidArgumentError, match="body_force"):
        sim.advance(1 / 30)


@pytest.mark.parametrize(
    ("call", "argument"),
    [
        (lambda sim, m: sim.add_drag(0, [0, 0, 0]), "node"),  # node 0 is on the fixed bottom
        (lambda sim, m: sim.add_drag(10**9, [0, 0, 0]), "node"),
        (lambda sim, m: sim.add_drag(FREE, [0, np.nan, 0]), "target"),
        (lambda sim, m: sim.add_push(FREE, [0, 1e9, 0]), "force"),
        (lambda sim, m: sim.add_push(FREE, [0, 1], depth=1), "force"),
        (lambda sim, m: sim.add_push(FREE, [0, 1, 0], depth=-2), "depth"),
        (lambda sim, m: sim.add_drag(FREE, [0, 0, 0], stiffness=0.0), "stiffness"),
        (lambda sim, m: sim.advance(0.0), "duration"),
        (lambda sim, m: sim.step(-1e-3), "dt"),
        (lambda sim, m: sim.move_drag(999, [0, 0, 0]), "contact_id"),
        (lambda sim, m: sim.set_depth_policy(-1), "depth"),
    ],
)
def test_bad_input_raises_and_changes_nothing(box, call, argument):
    sim = Simulation(box, depth=3)
    top = top_centre_node(SHAPE)
    sim.add_drag(top, lift(box, top))
    sim.advance(1 / 30)
    before = sim.state.node_position.copy()
    contacts_before = len(sim.contacts)
    with pytest.raises(InvalidArgumentError) as error:
        call(sim, box)
    assert error.value.argument == argument
    assert len(sim.contacts) == contacts_before
    np.testing.assert_array_equal(sim.state.node_position, before)
    sim.advance(1 / 30)  # and the simulation goes on
    assert np.all(np.isfinite(sim.state.node_position))


def test_one_node_takes_one_contact(box):
    sim = Simulation(box, depth=3)
    top = top_centre_node(SHAPE)
    first = sim.add_drag(top, lift(box, top))
    with pytest.raises(InvalidArgumentError, match=f"contact {first} holds it"):
        sim.add_push(top, [0, 0.01, 0])


def test_reset_returns_to_rest_without_contacts(box):
    sim = Simulation(box, depth=3)
    top = top_centre_node(SHAPE)
    sim.add_drag(top, lift(box, top))
    sim.advance(0.1)
    sim.reset()
    assert len(sim.contacts) == 0 and sim.is_settled
    assert np.all(sim.state.node_position == box.node_rest_position)


def test_a_region_over_most_of_the_body_becomes_the_whole_body(box):
    """Past WHOLE_BODY_FRACTION of the free nodes the banded whole-body step is cheaper than
    the region's: the active set grows to the whole body, and the motion is the full method's."""
    from tissue.simulation import WHOLE_BODY_FRACTION

    top = top_centre_node(SHAPE)
    wide = Simulation(box, depth=10)
    wide.add_drag(top, lift(box, top))
    full = Simulation(box, method="full")
    full.add_drag(top, lift(box, top))
    for _ in range(5):
        wide.advance(1 / 30)
        full.advance(1 / 30)
    assert wide.propagation.order.size >= WHOLE_BODY_FRACTION * box.free_nodes.size
    assert wide.active_node_count == box.free_nodes.size
    np.testing.assert_array_equal(wide.state.node_position, full.state.node_position)


def test_the_whole_body_stays_whole_while_its_region_is_over_the_fraction(box):
    """A depth-5 drag's queue holds 73 % of the free nodes, not all: the nodes past it join as
    lingering nodes at rest, and settle checks must not let them go while the queue alone is
    over the fraction (they did: the body fell back to a region at the first check)."""
    sim = Simulation(box, depth=5)
    top = top_centre_node(SHAPE)
    sim.add_drag(top, lift(box, top))
    assert sim.propagation is not None
    for _ in range(30):  # 4 ms cycles, as a room runs: the nodes past the queue barely move
        sim.advance(0.004)
        assert sim.active_node_count == box.free_nodes.size
        assert_frozen_nodes_at_rest(sim)
    assert sim.propagation.order.size < box.free_nodes.size
    assert sim._banded


def test_the_whole_body_settles_back_to_regions(box):
    sim = Simulation(box, depth=10)
    top = top_centre_node(SHAPE)
    contact = sim.add_drag(top, lift(box, top))
    for _ in range(10):
        sim.advance(1 / 30)
    assert sim.active_node_count == box.free_nodes.size
    sim.remove_contact(contact)
    assert settle(sim)  # the invariant holds at every tick on the way
    assert sim.active_node_count == 0
    small = sim.add_drag(top, lift(box, top), depth=2)
    sim.advance(1 / 30)
    assert sim.active_node_count == sim.propagation.order.size  # a region again
    assert sim.contact_depth(small) == 2


def test_guard_substeps_the_whole_body_too(box):
    sim = Simulation(box, method="full")
    top = top_centre_node(SHAPE)
    sim.add_drag(top, lift(box, top))
    report = sim.run_steps(5, 3.0 * sim.max_dt / 0.9 / 0.2)
    assert report.rejected >= 1 and report.substep_factor > 1
    assert np.all(np.isfinite(sim.state.node_position))


def test_a_coupling_far_stiffer_than_the_springs_neither_shortens_the_step_nor_blows_up(box):
    # Taken implicitly (forces.implicit_coupling): explicitly, a coupling 1,000× the default
    # would need a step about 30× smaller than the springs' (its ω grows as √k_c).
    sim = Simulation(box, depth=4)
    before = sim.max_dt
    top = top_centre_node(SHAPE)
    default = sim.add_drag(top, lift(box, top))
    stiff_k = 1000.0 * sim.contacts.get(default).stiffness
    sim.remove_contact(default)
    drag = sim.add_drag(top, lift(box, top), stiffness=stiff_k)
    assert sim.max_dt == before
    report = sim.advance(0.2)
    assert report.rejected == 0 and report.substep_factor == 1 and not report.fell_back
    assert np.all(np.isfinite(sim.state.node_position))
    # So stiff, the node sits on the tool: the tissue's pull stretches the coupling by little.
    gap = np.linalg.norm(sim.state.node_position[top] - lift(box, top))
    assert gap < 1e-4
    np.testing.assert_allclose(
        sim.reaction_force(drag), stiff_k * (sim.state.node_position[top] - lift(box, top)),
        rtol=1e-3, atol=1e-6,
    )  # fmt: skip
