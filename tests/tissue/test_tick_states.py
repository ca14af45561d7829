"""tissue.tick_states: the states an advance_ticks call keeps at chosen ticks are, bit for bit,
the live states a call split there reads, on every stepping path (inside the banded batch, and
at batch boundaries elsewhere), through the guard's rejections; keeping them changes nothing
of the run, and does not split the banded batch."""

import numpy as np
import pytest
from scripted import PATHS, TICK_S

from tissue.errors import InvalidArgumentError
from tissue.stability import EnergyBudget
from tissue.tick_states import MAX_KEPT_STATE_BYTES, TickStates, TickStatesCursor

TICKS = 24
OFFSETS = (1, 3, 4, 10, 17, 23)


def _dragged(path):
    sim, nodes = PATHS[path]()
    rest = sim.model.node_rest_position
    for node, lift in zip(nodes, (0.003, 0.002), strict=True):
        sim.add_drag(node, rest[node] + [0.0, lift, 0.0])
    return sim


def _live_states(sim, ticks, offsets):
    """The live state after each of ``offsets``, read from calls split there."""
    states, done = [], 0
    for offset in (*offsets, ticks):
        if offset > done:
            sim.advance_ticks(offset - done, TICK_S)
            done = offset
        if offset in offsets:
            states.append(sim.state.copy())
    return states


def _same(kept, live, relaxation):
    assert np.array_equal(kept.node_position, live.node_position)
    assert np.array_equal(kept.node_velocity, live.node_velocity)
    assert kept.time == live.time
    if relaxation:
        assert np.array_equal(kept.spring_relaxation_force, live.spring_relaxation_force)


@pytest.mark.parametrize("path", ["banded", "region", "sweep", "viscoelastic", "guard"])
def test_the_kept_states_are_the_live_states_of_a_split_call(path):
    live_sim = _dragged(path)
    live = _live_states(live_sim, TICKS, OFFSETS)
    sim = _dragged(path)
    keep = TickStates(sim.model, most=len(OFFSETS))
    keep.want(OFFSETS)
    sim.advance_ticks(TICKS, TICK_S, keep)
    for index, state in enumerate(live):
        _same(keep.states[index], state, sim.model.has_relaxation)
    assert sim.state_hash() == live_sim.state_hash()


def test_the_banded_batch_keeps_them_without_being_split():
    sim = _dragged("banded")
    sim.advance_ticks(1, TICK_S)
    keep = TickStates(sim.model)
    keep.want((2, 5, 9))
    report = sim.advance_ticks(12, TICK_S, keep)
    assert sim._banded and report.batches == 1


class RejectsFirst(EnergyBudget):
    """A budget whose first limit rejects any step: the guard redoes that tick substepped."""

    def __init__(self) -> None:
        super().__init__()
        self.calls = 0

    def limit(self) -> float:
        self.calls += 1
        return -np.inf if self.calls == 1 else super().limit()


@pytest.mark.parametrize("offsets", [(1, 3, 6), (2, 7)])
def test_a_rejected_batch_keeps_the_states_of_the_ticks_redone(offsets):
    live_sim, sim = _dragged("banded"), _dragged("banded")
    live_sim._budget, sim._budget = RejectsFirst(), RejectsFirst()
    live = _live_states(live_sim, 8, offsets)
    keep = TickStates(sim.model)
    keep.want(offsets)
    report = sim.advance_ticks(8, TICK_S, keep)
    assert report.rejected == 1 and report.substep_factor == 2
    for index, state in enumerate(live):
        _same(keep.states[index], state, False)
    assert sim.state_hash() == live_sim.state_hash()


def test_bad_offsets_are_refused_and_a_large_body_keeps_none():
    sim = _dragged("banded")
    keep = TickStates(sim.model)
    for offsets in ((0, 2), (3, 3), (4, 2)):
        with pytest.raises(InvalidArgumentError):
            keep.want(offsets)
    keep.want((5,))
    with pytest.raises(InvalidArgumentError):
        sim.advance_ticks(4, TICK_S, keep)
    assert TickStates(sim.model, most=3).capacity == 3
    assert 48 * sim.model.node_count <= MAX_KEPT_STATE_BYTES


def test_a_body_too_large_to_keep_a_state_has_no_capacity(monkeypatch):
    sim = _dragged("banded")
    monkeypatch.setattr("tissue.tick_states.MAX_KEPT_STATE_BYTES", 48 * sim.model.node_count - 1)
    keep = TickStates(sim.model)
    assert keep.capacity == 0 and not keep.states
    with pytest.raises(InvalidArgumentError):
        keep.want((1,))


def test_the_cursor_takes_the_marks_in_order_and_keeps_nothing_after_the_call():
    sim = _dragged("sweep")
    keep, cursor = TickStates(sim.model), TickStatesCursor()
    keep.want((2, 5))
    cursor.start(keep, sim.model.node_count, 10, 6)  # a call of 6 ticks from tick 10
    assert cursor.marks == [12, 15] and cursor.due() == 12
    assert cursor.within(10, 5) == [2]  # the one at the run's end is its caller's
    cursor.through(12, sim.state, lambda tick: tick * TICK_S)
    assert cursor.due() == 15 and cursor.within(12, 3) == []
    assert np.array_equal(keep.states[0].node_position, sim.state.node_position)
    assert keep.states[0].time == 12 * TICK_S  # its mark's, not the live state's
    cursor.stop()
    assert cursor.due() is None and cursor.tick_states is None
    keep.want(())
    cursor.start(keep, sim.model.node_count, 16, 4)  # nothing wanted: nothing kept
    assert cursor.due() is None
