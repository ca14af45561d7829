"""tissue.depth: Fig. 5, the profile stops changing beyond the calibrated depth."""

import numpy as np
import pytest

from tissue import InvalidArgumentError, box_lattice, top_centre_node
from tissue.depth import (
    AdaptiveDepth,
    FixedDepth,
    calibrate_depth,
    depth_errors,
    displacement_at_depth,
    field_rel_l2,
)
from tissue.simulation import Simulation

SHAPE = (15, 8, 15)
UP = [0.0, 1.0, 0.0]
DOWN = [0.0, -1.0, 0.0]
TOLERANCE = 5e-5  # m


@pytest.fixture(scope="module")
def box():
    return box_lattice(SHAPE, neighbours=18)


@pytest.fixture(scope="module")
def calibration(box):
    return calibrate_depth(
        box, top_centre_node(SHAPE), UP, [0.01, 0.05], tolerance=TOLERANCE, max_depth=7
    )


def test_fig5_profile_stops_changing_beyond_the_calibrated_depth(box, calibration):
    top = top_centre_node(SHAPE)
    force = np.array(UP) * 0.05
    depth = calibration.depths[-1]
    changes = calibration.curves[0.05]
    assert changes[depth] < TOLERANCE <= changes[depth - 1]
    at_depth = displacement_at_depth(box, top, force, depth)
    two_deeper = displacement_at_depth(box, top, force, depth + 2)
    shallower = displacement_at_depth(box, top, force, depth - 1)
    beyond = np.abs(two_deeper - at_depth).max()
    before = np.abs(at_depth - shallower).max()
    assert beyond < 2 * TOLERANCE and before >= TOLERANCE


def test_larger_force_needs_a_deeper_region(calibration):
    # From the raw profile changes, before calibrate_depth makes the table non-decreasing.
    raw = [
        next(d for d, change in enumerate(calibration.curves[force]) if change < TOLERANCE)
        for force in calibration.forces
    ]
    assert raw[0] < raw[1]
    assert list(calibration.depths) == raw


def test_adaptive_policy_chooses_depth_from_force(box):
    policy = AdaptiveDepth(forces=(0.01, 0.1, 1.0), depths=(2, 4, 8))
    assert [policy.depth_for(f) for f in (0.0, 0.01, 0.05, 0.5, 5.0)] == [2, 2, 4, 8, 8]
    sim = Simulation(box, depth=policy)
    top = top_centre_node(SHAPE)
    push = sim.add_push(top, [0.0, 0.005, 0.0])
    sim.advance(1 / 30)
    assert sim.contact_depth(push) == 2
    sim.set_force(push, [0.0, 0.5, 0.0])
    sim.advance(1 / 30)
    assert sim.contact_depth(push) == 8


def test_bad_policies():
    with pytest.raises(InvalidArgumentError):
        FixedDepth(-1)
    with pytest.raises(InvalidArgumentError):
        AdaptiveDepth(forces=(1.0, 0.5), depths=(1, 2))
    with pytest.raises(InvalidArgumentError):
        AdaptiveDepth(forces=(1.0,), depths=(1, 2))


@pytest.fixture(scope="module")
def field_errors():
    shape = (8, 5, 8)
    return depth_errors(box_lattice(shape), top_centre_node(shape), DOWN, [0.002, 0.01])


def test_the_field_error_falls_to_zero_where_the_region_is_the_whole_body(field_errors):
    box = box_lattice((8, 5, 8))
    assert field_errors.nodes[0] == 1 and field_errors.nodes[-1] == box.free_nodes.size
    assert np.all(field_errors.converged)
    assert np.all(field_errors.rel_l2[:, 0] > 0.3) and np.all(field_errors.rel_l2[:, -1] < 1e-6)
    assert np.all(np.diff(field_errors.rel_l2, axis=1) < 0)  # each layer helps


def test_a_budget_on_each_forces_own_field_gives_every_force_one_depth(field_errors):
    # The field scales with the force on a nearly linear body: a relative budget cannot tell
    # a small push from a large one (docs/decisions/adaptive-depth.md).
    np.testing.assert_allclose(field_errors.rel_l2[0], field_errors.rel_l2[1], atol=0.02)
    policy = field_errors.policy(0.05)
    depth = policy.depths[0]
    assert policy.depths == (depth, depth) and policy.budget == 0.05
    assert (
        np.all(field_errors.rel_l2[:, depth] <= 0.05) and field_errors.rel_l2[0, depth - 1] > 0.05
    )
    assert policy.as_dict()["field_budget"] == 0.05


def test_a_budget_over_the_largest_field_gives_a_small_push_a_shallower_region(field_errors):
    policy = field_errors.policy(0.05, over_largest=True)
    assert policy.depths[0] < policy.depths[1] == field_errors.policy(0.05).depths[1]


def test_field_rel_l2_and_bad_budgets(field_errors):
    box = box_lattice((8, 5, 8))
    field = np.ones((box.node_count, 3))
    assert field_rel_l2(box, field, field) == 0.0
    assert field_rel_l2(box, np.zeros_like(field), field) == pytest.approx(1.0)
    assert field_rel_l2(box, field, np.zeros_like(field)) == 0.0
    with pytest.raises(InvalidArgumentError):
        field_errors.policy(0.0)
    with pytest.raises(InvalidArgumentError):
        depth_errors(box, 0, DOWN, [0.02, 0.01])
