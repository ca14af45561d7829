"""The room's schedule: a pure planner over an injected clock (rooms.schedule)."""

import random

import numpy as np
import pytest
from driver import FakeClock, drain, join, make_room, run

from rooms.config import RoomConfig
from rooms.schedule import CATCH_UP_CYCLES, SAME_TIME_TICKS, Schedule
from wire import StateFrame


def test_sends_carry_ticks_33_or_34_apart_at_30_hz_on_a_1_khz_clock():
    # The cycle before each send is cut so that the send's own cycle ends on its due time.
    clock = FakeClock()
    room = make_room(clock)
    client = join(room, "ana")
    frames = []
    run(room, clock, 2.0, each_cycle=lambda _: frames.extend(
        f for f in drain(client) if isinstance(f, StateFrame)))  # fmt: skip
    gaps = np.diff([f.tick for f in frames[1:]])
    assert set(gaps.tolist()) <= {33, 34}, gaps.tolist()
    assert abs(gaps.mean() - 1000 / 30) < 0.1


def test_a_cycle_on_time_advances_its_ticks_and_waits_for_the_next_deadline():
    schedule = Schedule(RoomConfig(), now=0.0)
    plan = schedule.plan(0.0, frozen=False)
    assert (plan.span, plan.ticks, plan.send_now) == (4, 4, False)
    delay, dropped = schedule.finish(plan, now=0.001)
    assert delay == 0.003 and not dropped


def test_a_frozen_room_keeps_its_deadlines_but_simulates_nothing():
    schedule = Schedule(RoomConfig(), now=0.0)
    plan = schedule.plan(0.0, frozen=True)
    assert (plan.span, plan.ticks, plan.share) == (4, 0, False)


def test_a_late_loop_catches_up_at_most_catch_up_cycles_per_call():
    config = RoomConfig(send_hz=1.0)  # no send in the way
    schedule = Schedule(config, now=0.0)
    plan = schedule.plan(0.1, frozen=False)  # 25 cycles late
    assert plan.ticks == CATCH_UP_CYCLES * config.ticks_per_cycle
    delay, dropped = schedule.finish(plan, now=0.1)
    assert delay == 0.0 and not dropped
    delay, dropped = schedule.finish(schedule.plan(0.5, frozen=False), now=0.5)
    assert dropped and delay == 0.0 and schedule.next_cycle == 0.5


def test_the_send_after_a_late_one_is_not_bunched():
    schedule = Schedule(RoomConfig(), now=0.0)
    schedule.sent(now=0.060)  # due at 1/30 s, went out at 60 ms
    assert schedule.next_send == 0.060 + 0.5 / 30


def test_a_loop_called_once_a_cycle_but_one_cycle_behind_catches_up_and_stops_lagging():
    # After a dropped debt a loop woken only for its sends and inputs may be called a cycle
    # behind each time: that cycle, less a clock's rounding, is caught up, so its inputs apply.
    config = RoomConfig(send_hz=1.0)
    cycle_s = config.ticks_per_cycle / config.physics_hz
    schedule = Schedule(config, now=0.0, wake_ticks=40)
    now = 0.3
    schedule.next_cycle = now - cycle_s * (1 - 1e-9)  # a cycle behind, less a rounding
    assert schedule.lags(now)
    schedule.finish(schedule.plan(now, frozen=False), now)
    assert not schedule.lags(now + cycle_s)


def test_an_input_is_stamped_with_the_boundary_a_loop_woken_every_cycle_applies_it_at():
    # Boundaries of a loop woken every cycle from 0 s for 0.2 s (4 ms cycles, each send's
    # cycle cut to end one tick before it): an input between two applies at the later.
    every = Schedule(RoomConfig(), now=0.0)
    boundaries, now = [0], 0.0
    while now < 0.2:
        plan = every.plan(now, frozen=False)
        boundaries.append(boundaries[-1] + plan.ticks)
        if plan.send_now or plan.share:
            every.sent(now + plan.ticks * 1e-3)
        now += plan.ticks * 1e-3
        every.finish(plan, now)
    assert 32 in boundaries and 33 in boundaries  # a send's share cycle, 32 to 33 ms
    lazy = Schedule(RoomConfig(), now=0.0, wake_ticks=40)  # physics at 0, never advanced
    for arrival_ms in (0.0, 0.4, 3.9, 4.2, 31.1, 32.0, 32.5, 33.2, 35.0, 66.9, 150.3):
        due = next(b for b in boundaries if b >= arrival_ms - 1e-6)
        assert lazy.input_ticks(arrival_ms / 1e3, frozen=False) == due, arrival_ms
    assert lazy.input_ticks(0.0123, frozen=True) == 0  # a frozen room's tick does not move


def _input_ticks_per_cycle(schedule: Schedule, now: float) -> int:
    # input_ticks as session 31 wrote it: the send's tick rounded again at every cycle.
    ahead = (now - schedule.next_cycle) / schedule.tick_s - SAME_TIME_TICKS
    if ahead <= 0:
        return 0
    ticks, send = 0, schedule.next_send
    while ticks < ahead:
        to_send = round((send - schedule.next_cycle) / schedule.tick_s) - ticks
        if to_send <= 0:
            send += schedule.send_s
        elif to_send <= schedule.cycle_ticks + schedule.share_ticks:
            share = schedule.share_ticks
            ticks += to_send - share if to_send > share else to_send
        else:
            ticks += schedule.cycle_ticks
    return ticks


@pytest.mark.parametrize("rates", [{}, {"send_hz": 60.0}, {"cycle_hz": 1000.0},
                                   {"cycle_hz": 143.0, "send_hz": 13.0}])  # fmt: skip
def test_an_inputs_stamp_rounds_the_sends_tick_once_per_send_to_the_same_ticks(rates):
    rng = random.Random(32)
    schedule = Schedule(RoomConfig(**rates), 0.0, wake_ticks=40)
    for _ in range(3000):
        schedule.next_cycle = rng.uniform(0.0, 5.0)
        schedule.next_send = schedule.next_cycle + rng.uniform(-0.05, 0.1)
        now = schedule.next_cycle + rng.uniform(-0.01, 0.3)
        assert schedule.input_ticks(now, False) == _input_ticks_per_cycle(schedule, now)


@pytest.mark.parametrize("wake_ticks", [0, 40])
def test_a_wake_past_the_sends_due_time_still_shares_its_tick_and_sends_after_the_call(
    wake_ticks,
):
    # An event loop's timer fires up to a millisecond late, the share cycle's length: the send
    # found due must not carry the state the call before left (docs/decisions/late-share.md).
    schedule = Schedule(RoomConfig(), now=0.0, wake_ticks=wake_ticks)
    while schedule.next_cycle + 0.0015 < schedule.next_send - 0.001:  # to the share cycle
        plan = schedule.plan(schedule.next_cycle, frozen=False)
        assert not plan.share
        schedule.finish(plan, now=schedule.next_cycle)
    assert round((schedule.next_send - schedule.next_cycle) * 1000) == 1
    late = schedule.plan(schedule.next_send + 0.0002, frozen=False)
    assert (late.ticks, late.share, late.send_now) == (1, True, False)


def test_a_send_the_physics_cannot_reach_in_one_call_goes_out_at_once():
    config = RoomConfig()
    schedule = Schedule(config, now=0.0)
    plan = schedule.plan(0.1, frozen=False)  # 25 cycles late: the send's tick out of reach
    assert plan.send_now and not plan.share
    assert plan.ticks == CATCH_UP_CYCLES * config.ticks_per_cycle
