"""tissue.schedule: which ticks of an advance_ticks call run as one batch of the kernel."""

from tissue import box_lattice, top_centre_node
from tissue.depth import AdaptiveDepth
from tissue.schedule import DEPTH_UPDATE_TICKS
from tissue.simulation import Simulation

SHAPE = (12, 6, 12)
TICK_S = 1e-3


def _dragged(**options):
    model = box_lattice(SHAPE, neighbours=18)
    sim = Simulation(model, **options)
    top = top_centre_node(SHAPE)
    drag = sim.add_drag(top, model.node_rest_position[top] + [0.0, 0.003, 0.0])
    return sim, drag


def test_ticks_with_nothing_due_between_them_run_as_one_batch():
    sim, _ = _dragged(depth=3)
    sim.advance_ticks(1, TICK_S)
    for ticks in (4, 16):
        report = sim.advance_ticks(ticks, TICK_S)
        assert report.batches == 1 and report.steps >= ticks


def test_a_settle_check_splits_the_batch_at_its_tick():
    sim, drag = _dragged(depth=3)
    sim.advance_ticks(5, TICK_S)
    sim.remove_contact(drag)  # its region lingers: settle checks are due from now on
    sim.advance_ticks(1, TICK_S)  # the first check runs at once (its due time has passed)
    report = sim.advance_ticks(16, TICK_S)  # the next is due 10 ticks later
    assert report.batches == 2


def test_an_adaptive_policy_splits_the_batches_on_its_update_ticks():
    policy = AdaptiveDepth(forces=(0.005, 0.02, 0.05), depths=(2, 3, 5))
    sim, _ = _dragged(depth=policy, whole_body_fraction=None)  # no lingering nodes: no checks
    report = sim.advance_ticks(2 * DEPTH_UPDATE_TICKS, TICK_S)
    assert report.batches == 2  # split at tick 4, where the depths are re-chosen
    report = sim.advance_ticks(3, TICK_S)  # ticks 8..10: no update tick inside
    assert report.batches == 1


def test_the_time_is_the_tick_count_times_the_tick():
    sim, _ = _dragged(depth=3)
    for _ in range(7):
        sim.advance_ticks(3, TICK_S)
    assert sim.state.time == 21 * TICK_S  # exactly: not a sum of 21 floats, which differs
    assert sim.state.time != sum([TICK_S] * 21)
