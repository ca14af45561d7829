"""Where a room's physics call runs (web.physics_placement): driven with the times a loop would
measure, no loop and no thread."""

import math

import pytest

from web.physics_placement import (
    PROBE_MAX_S,
    PROBE_S,
    InlineBudget,
    Placement,
    PlacementLimits,
)

LIMITS = PlacementLimits(inline_s=1e-4, slow_handoff_s=4e-3, slow_call_s=3e-3, share=0.25)
TICKS = 20


def _placement(limits: PlacementLimits = LIMITS, budget: InlineBudget | None = None) -> Placement:
    return Placement(limits, budget or InlineBudget(limits.share))


def _slowed(placement: Placement, now: float = 0.0, waited_s: float = 0.030) -> float:
    """A hand-off of a 1 ms call that waited ``waited_s``; the time after it."""
    placement.ran_in_thread(TICKS, 1e-3, waited_s, now)
    return now


def test_an_unmeasured_room_hands_its_first_call_to_the_thread():
    assert not _placement().in_line(1, 0.0)


def test_a_call_cheaper_than_a_hand_off_runs_in_line_from_its_cpu_time():
    placement = _placement()
    placement.ran_in_thread(10, 0.5e-3, 0.0, 0.0)  # 50 µs a tick of CPU
    assert placement.in_line(1, 0.0) and not placement.in_line(2, 0.0)
    placement.ran_in_thread(10, 2.5e-3, 0.0, 0.0)  # the running cost moves a quarter of the way
    assert math.isclose(placement.per_tick_s, 50e-6 + 0.25 * 200e-6)


def test_fast_hand_offs_keep_a_room_in_its_thread():
    placement = _placement()
    for k in range(10):
        placement.ran_in_thread(TICKS, 1e-3, 0.3e-3, k * 0.033)
    assert not placement.slow and not placement.in_line(TICKS, 0.4)


def test_slow_hand_offs_bring_a_small_call_in_line_until_the_next_probe():
    placement = _placement()
    now = _slowed(placement)
    assert placement.slow
    assert placement.in_line(TICKS, now + 0.01)
    placement.ran_in_line(TICKS, 1e-3)
    assert placement.in_line(TICKS, now + PROBE_S - 0.01)
    placement.ran_in_line(TICKS, 1e-3)
    assert not placement.in_line(TICKS, now + PROBE_S)  # the probe: to the thread


def test_a_call_too_dear_for_the_loop_stays_in_the_thread_however_slow_the_hand_offs():
    placement = _placement()
    placement.ran_in_thread(TICKS, 4e-3, 0.030, 0.0)  # 4 ms of CPU: over slow_call_s
    placement.ran_in_thread(TICKS, 4e-3, 0.030, 0.0)
    assert placement.slow and not placement.in_line(TICKS, 0.01)


def test_a_slow_probe_doubles_the_interval_and_a_fast_one_resets_it():
    placement = _placement()
    now = _slowed(placement)
    intervals, at = [], now
    for _ in range(5):  # slow probes: each the first call not in line
        later = at + 0.001
        while placement.in_line(TICKS, later):
            placement.ran_in_line(TICKS, 1e-3)
            later += 0.033
        intervals.append(later - at)
        placement.ran_in_thread(TICKS, 1e-3, 0.030, later)
        at = later
    expected = [PROBE_S, 2 * PROBE_S, 4 * PROBE_S, PROBE_MAX_S, PROBE_MAX_S]
    assert all(e <= got < e + 0.034 for got, e in zip(intervals, expected, strict=True))
    placement.ran_in_thread(TICKS, 1e-3, 0.3e-3, at)  # fast
    assert placement.in_line(TICKS, at + PROBE_S - 0.01)
    assert not placement.in_line(TICKS, at + PROBE_S)


def test_fast_probes_take_a_room_back_to_its_thread():
    placement = _placement()
    now = _slowed(placement)
    for k in range(1, 20):
        placement.ran_in_thread(TICKS, 1e-3, 0.3e-3, now + k * PROBE_S)
        if not placement.slow:
            break
    assert not placement.slow and not placement.in_line(TICKS, now + k * PROBE_S + 0.01)


def test_the_rooms_of_a_loop_share_its_budget_for_calls_in_line():
    budget = InlineBudget(LIMITS.share)
    rooms = [_placement(budget=budget) for _ in range(20)]
    for room in rooms:
        _slowed(room)
    in_line_s, now = 0.0, 0.01
    while now < 1.01:  # 20 rooms, each wanting 1 ms every 10 ms: 2 s a second
        for room in rooms:
            if room.in_line(TICKS, now):
                room.ran_in_line(TICKS, 1e-3)
                in_line_s += 1e-3
            else:  # to the thread, still slow: no probe for a while
                room.ran_in_thread(TICKS, 1e-3, 0.030, now - PROBE_MAX_S)
        now += 0.01
    # What one second fills, and the second's worth it started with.
    assert 0.2 < in_line_s <= 2 * LIMITS.share + 1e-9


def test_a_call_dearer_than_expected_is_owed_to_the_budget():
    budget = InlineBudget(0.25)
    assert budget.take(0.1, 0.0)
    budget.refund(0.1, 0.2)  # it cost 0.1 s more
    assert not budget.take(0.1, 0.0) and budget.take(0.04, 0.0)


def test_no_share_keeps_every_call_above_the_inline_threshold_in_the_thread():
    placement = _placement(PlacementLimits(inline_s=0.0, share=0.0))
    placement.ran_in_thread(TICKS, 0.0, 0.030, 0.0)  # even a call measured at no cost
    placement.ran_in_thread(TICKS, 0.0, 0.030, 0.0)
    assert placement.slow and not placement.in_line(TICKS, 0.01)


@pytest.mark.parametrize(
    "field, value",
    [("inline_s", -1.0), ("slow_handoff_s", -1.0), ("slow_call_s", math.nan), ("share", 1.5)],
)
def test_bad_limits_are_refused_by_name(field, value):
    with pytest.raises(ValueError, match=field):
        PlacementLimits(**{field: value})
