"""Drags and pings wait for the room's next physics call (rooms.deferred): no wake of their own,
applied inside the call at the tick they were stamped with, a ping answered before the frame
of that call's share (docs/decisions/drags-in-the-call.md)."""

import numpy as np
from driver import FakeClock, drain, join, make_room, messages, request, run, top_node

from rooms.inputs import Requested
from wire import StateFrame

LIFT = np.array([0.0, 0.004, 0.0])


def _dragging_room(**config):
    """A room woken only for its sends and inputs, a trainee holding a grab, its loop asleep
    between two sends (its physics at the last send's tick)."""
    clock = FakeClock()
    room = make_room(clock, **config)
    woken = []
    room.on_input = lambda: woken.append(clock.now)
    ana = join(room, "ana")
    node = top_node(3, 3)
    request(room, ana, "grab", seq=2, node=node)
    while True:  # cycles as the web runner wakes them, until a send went out
        plan = room.plan_cycle(clock())
        room.finish_cycle(plan, room.physics(plan), clock())
        if plan.share and room.core.tick > 40:
            break
        clock.now += room.wait_after(0.0)[0]
    drain(ana)
    woken.clear()
    return clock, room, ana, node, woken


def _wake(room, clock) -> None:
    """One wake of the loop, the physics in line."""
    plan = room.plan_cycle(clock())
    physics = room.physics(plan)
    room.send_due(plan, clock())
    room.finish_cycle(plan, physics, clock())


def test_a_drag_and_its_ping_wake_nothing_and_the_next_send_shows_the_drag():
    clock, room, ana, node, woken = _dragging_room()
    start = room.core.tick
    clock.now += 0.0103  # between two boundaries, before the next share cycle
    target = (room.source.model.node_rest_position[node] + LIFT).tolist()
    request(room, ana, "drag", seq=3, target_m=target)
    request(room, ana, "ping", seq=4, time_s=1.5)
    assert not woken and room.wait_after(0.0)[0] > 0.01  # asleep until the catch-up
    for _ in range(2):  # the period's catch-up, then its share cycle and send
        clock.now += room.wait_after(0.0)[0]
        _wake(room, clock)
    [drag] = [e for e in room.core.log if isinstance(e, Requested) and e.message.seq == 3]
    assert drag.tick == start + 12  # the first boundary after 10.3 ms, mid-call
    items = drain(ana)
    [pong] = messages(items, "pong")
    [frame] = [i for i in items if isinstance(i, StateFrame)]
    assert pong.server_time_s == drag.tick * room.core.tick_s and pong.time_s == 1.5
    assert items.index(pong) < items.index(frame) and frame.time_s > pong.server_time_s
    assert room.sim.contacts.get(room.core.users[ana.user].grab.contact).target.tolist() == target


def test_a_failed_call_applies_nothing_and_its_drag_waits_for_the_next(monkeypatch):
    clock, room, ana, node, _ = _dragging_room()
    clock.now += 0.0103
    target = (room.source.model.node_rest_position[node] + LIFT).tolist()
    request(room, ana, "drag", seq=3, target_m=target)
    clock.now += room.wait_after(0.0)[0]
    working = room.core.step_physics

    def broken(ticks, moves=()):
        raise FloatingPointError("overflow")

    monkeypatch.setattr(room.core, "step_physics", broken)
    _wake(room, clock)
    assert len(room.inbox) == 1 and not any(isinstance(e, Requested) for e in room.core.log[3:])
    monkeypatch.setattr(room.core, "step_physics", working)
    for _ in range(3):
        clock.now += room.wait_after(0.0)[0]
        _wake(room, clock)
    assert [e.message.seq for e in room.core.log if isinstance(e, Requested)] == [2, 3]
    assert not room.inbox


def test_a_drag_that_is_refused_waits_for_a_boundary_of_its_own_and_is_answered():
    clock, room, ana, node, _ = _dragging_room()
    ben = join(room, "ben")
    drain(ben)
    clock.now += 0.0103
    request(room, ben, "drag", seq=5, target_m=[0.02, 0.03, 0.02])  # ben holds no grab
    target = (room.source.model.node_rest_position[node] + LIFT).tolist()
    request(room, ana, "drag", seq=3, target_m=target)
    for _ in range(3):
        clock.now += room.wait_after(0.0)[0]
        _wake(room, clock)
    assert [m.code for m in messages(drain(ben), "error")] == ["no_grab"]
    assert [e.message.seq for e in room.core.log if isinstance(e, Requested)] == [2, 5, 3]


def test_a_dropped_users_grace_ends_while_the_others_drags_wake_nothing():
    # The deadlines on wall time were checked only at a wake that found the physics on time,
    # which drags no longer make: a loop woken only for its sends is always behind.
    clock, room, ana, node, _ = _dragging_room(resume_grace_s=0.05)
    ben = join(room, "ben")
    room.leave(ben, "dropped")
    target = (room.source.model.node_rest_position[node] + LIFT).tolist()
    for seq in range(3, 20):
        request(room, ana, "drag", seq=seq, target_m=target)
        for _ in range(2):
            clock.now += room.wait_after(0.0)[0]
            _wake(room, clock)
    assert [e.reason for e in room.core.log if getattr(e, "reason", None)] == ["dropped", "timeout"]


def test_a_drag_to_a_room_idle_for_an_hour_is_stamped_with_the_tick_its_wake_applies_it_at():
    clock = FakeClock()
    room = make_room(clock)
    woken = []
    room.on_input = lambda: woken.append(clock.now)
    ana = join(room, "ana")
    run(room, clock, room.config.roster_interval_s + 0.2, each_cycle=lambda _: drain(ana))
    assert room.idle
    tick = room.core.tick
    clock.now += 3600.0  # the room's clock paused meanwhile (rooms.schedule.Schedule.restart)
    target = (room.source.model.node_rest_position[top_node()] + LIFT).tolist()
    request(room, ana, "drag", seq=3, target_m=target)  # no grab: a refusal, at its boundary
    [(_, _, stamped)] = room.inbox
    assert woken and stamped.tick == tick
    room.schedule.restart(clock())  # as the runner does when an input ends its wait
    room.run_cycle()
    [drag] = [e for e in room.core.log if isinstance(e, Requested) and e.message.seq == 3]
    assert drag.tick == tick and not room.inbox
