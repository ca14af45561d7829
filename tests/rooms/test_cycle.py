"""rooms.cycle: a live room's cycle driven step by step on a fake clock, as web.room_loop drives
it (plan, physics, the sends due, finish, the wait after it)."""

from driver import FakeClock, drain, join, make_room, request, run

from rooms.cycle import Cycle
from wire import StateFrame


def _to_a_share(room, clock):
    """Whole cycles, each taking no time, until one plans a share: its plan."""
    cycle = room.cycle
    while True:
        plan = cycle.plan(clock())
        if plan.share:
            return plan
        cycle.finish(plan, cycle.physics(plan), clock())
        clock.now = room.schedule.next_cycle


def test_a_room_runs_its_cycle_through_a_cycle_of_its_own():
    clock = FakeClock()
    room = make_room(clock)
    assert type(room.cycle) is Cycle and room.cycle.room is room


def test_the_physics_advances_the_engine_and_finish_commits_and_sends_its_share():
    clock = FakeClock()
    room = make_room(clock)
    ana = join(room, "ana")
    run(room, clock, 0.01)
    drain(ana)
    plan = _to_a_share(room, clock)
    tick = room.core.tick
    physics = room.cycle.physics(plan)
    assert not physics.failed and physics.shared.tick == tick + plan.ticks
    assert room.core.tick == tick  # not committed: the loop may send meanwhile
    assert not [f for f in drain(ana) if isinstance(f, StateFrame)]  # nothing sent yet
    room.cycle.finish(plan, physics, clock())
    assert room.core.tick == tick + plan.ticks and room.latest is physics.shared
    [frame] = [f for f in drain(ana) if isinstance(f, StateFrame)]
    assert frame.tick == tick + plan.ticks  # right after its physics


def test_a_frozen_rooms_cycle_runs_no_physics_but_keeps_its_clocks():
    clock = FakeClock()
    room = make_room(clock)
    teacher = join(room, "t", role="instructor")
    request(room, teacher, "freeze", seq=3)
    run(room, clock, 0.01)
    tick, next_cycle = room.core.tick, room.schedule.next_cycle
    clock.now = next_cycle
    plan = room.cycle.plan(clock())
    physics = room.cycle.physics(plan)
    assert plan.span > 0 and plan.ticks == 0
    assert (physics.failed, physics.compute_s, physics.shared) == (False, 0.0, None)
    room.cycle.finish(plan, physics, clock())
    assert room.core.tick == tick and room.schedule.next_cycle > next_cycle


def test_an_engine_that_raises_fails_the_physics_not_the_loop_and_commits_nothing(monkeypatch):
    clock = FakeClock()
    room = make_room(clock)
    join(room, "ana")
    run(room, clock, 0.01)
    error = FloatingPointError("overflow")

    def broken(ticks, moves=()):
        raise error

    monkeypatch.setattr(room.core, "step_physics", broken)
    clock.now = room.schedule.next_cycle
    tick, logged = room.core.tick, len(room.core.log)
    plan = room.cycle.plan(clock())
    physics = room.cycle.physics(plan)
    assert plan.ticks and physics.failed and physics.error is error
    delay = room.cycle.finish(plan, physics, clock())
    assert (room.core.tick, len(room.core.log)) == (tick, logged)
    assert room.stats.engine_failures == 1 and delay > 0


def test_what_comes_while_a_late_loop_catches_up_is_applied_by_the_next_call_behind_or_not():
    clock = FakeClock()
    room = make_room(clock, ticks_per_wake=40)
    teacher = join(room, "t", role="instructor")
    room.cycle.run()
    clock.now += 0.02  # five cycles behind
    plan = room.cycle.plan(clock())
    assert room.cycle.catching_up and plan.ticks == 20
    physics = room.cycle.physics(plan)
    request(room, teacher, "freeze", seq=4)  # during the catch-up's call
    clock.now += 0.006  # the call ends past the boundary it reached: behind again
    room.cycle.finish(plan, physics, clock())
    assert room.cycle.due == 1 and room.schedule.lags(clock())
    room.cycle.plan(clock())  # behind, but what was due is applied
    assert room.core.frozen and not room.inbox and room.cycle.due == 0


def test_a_loop_woken_every_cycle_sleeps_the_delay_and_a_lazy_one_waits_for_input():
    clock = FakeClock()
    every = make_room(clock, ticks_per_wake=0)
    assert every.cycle.wait_after(0.003) == (0.003, False)
    lazy = make_room(clock, ticks_per_wake=40)
    teacher = join(lazy, "t", role="instructor")
    lazy.cycle.run()
    wait, on_input = lazy.cycle.wait_after(0.003)
    assert on_input and wait > 0.003  # until the schedule's next due work
    request(lazy, teacher, "freeze", seq=4)  # a request of its own boundary
    assert lazy.cycle.wait_after(0.003) == (0.0, True)


def test_a_stalled_loop_catches_up_four_cycles_a_call_then_drops_the_debt():
    clock = FakeClock()
    room = make_room(clock, ticks_per_wake=0)  # woken every cycle (test_room_wakes: the other)
    run(room, clock, 0.1)
    tick = room.core.tick
    clock.now += 0.02  # a 20 ms stall: five cycles late
    plan = room.cycle.plan(clock.now)
    assert plan.ticks == 16  # CATCH_UP_CYCLES cycles of 4 ticks, in one physics call
    room.cycle.finish(plan, room.cycle.physics(plan), clock.now)
    assert room.core.tick == tick + 16
    clock.now += 1.0  # past max_catch_up_s: the debt is dropped, not run
    room.cycle.run()
    assert room.stats.dropped_debt == 1
    assert room.core.tick <= tick + 16 + 16
