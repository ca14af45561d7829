"""A loop that wakes only for its sends and inputs (RoomConfig.ticks_per_wake) against one woken
every cycle: the same inputs at the same ticks, the same frames (docs/decisions/room-wakes.md)."""

from collections import deque

import numpy as np
from driver import FakeClock, drain, join, make_room, messages, request, top_node

from rooms.config import RoomConfig
from rooms.schedule import Schedule
from wire import StateFrame, StateHeader, read_frame_header

#: (ms after the start, user index, request, fields): off the 4 ms grid, two in one cycle, one
#: in the tick before a send's share cycle (a send at 33.3 ms shares from 32 ms).
LIFT = np.array([0.0, 0.004, 0.0])


def _script(rest: np.ndarray) -> list:
    a, b = top_node(3, 3), top_node(6, 6)
    script = [(10.3, 0, "grab", {"node": a}), (11.9, 1, "grab", {"node": b})]
    for k in range(12):
        at = 15.2 + 33.3 * k + (k % 3) * 7.1
        script.append((at, 0, "drag", {"target_m": (rest[a] + LIFT * (1 + k % 4)).tolist()}))
        script.append((at + 1.7, 1, "drag", {"target_m": (rest[b] - LIFT * (k % 2)).tolist()}))
    script.append((31.6, 1, "drag", {"target_m": (rest[b] + LIFT).tolist()}))
    script.append((420.4, 0, "release", {}))
    return sorted(script, key=lambda entry: entry[0])


def _written(client) -> list:
    """The state frames (bytes) and reaction forces (text) its transport writes now."""
    out = []
    while (item := client.next_item()) is not None:
        client.written(item)
        frame = isinstance(item, bytes) and isinstance(read_frame_header(item), StateHeader)
        if frame or (isinstance(item, str) and item.startswith('{"type":"force')):
            out.append(item)
    return out


def _drive(ticks_per_wake: int, seconds: float = 0.6):
    clock = FakeClock()
    room = make_room(clock, ticks_per_wake=ticks_per_wake)
    users = [join(room, "ana"), join(room, "ben")]
    watcher = join(room, "cy", role="observer")
    rest = room.source.model.node_rest_position
    start, script = clock.now, deque(_script(rest))
    frames, wakes, seq, woken = [], 0, 10, []
    room.on_input = lambda: woken.append(clock.now)
    wake = clock.now
    while wake < start + seconds:
        if script and start + script[0][0] / 1e3 < wake:
            at, user, kind, fields = script.popleft()
            clock.now = start + at / 1e3
            seq += 1
            woken.clear()
            request(room, users[user], kind, seq=seq, **fields)
            if woken and room.wait_after(0.0)[1]:  # an input that wakes this loop
                wake = clock.now
            continue
        clock.now = wake
        wait, _ = room.wait_after(room.run_cycle())
        wakes += 1
        wake = clock.now + wait
        for client in (*users, watcher):
            frames.extend((client.user, item) for item in _written(client))
    log = [(e.tick, type(e).__name__, getattr(e, "message", None)) for e in room.core.log]
    # What each client got, in its order: which wake wrote which client's items first is no
    # client's to see (a breach may now go out in the send's own wake).
    return log, sorted(frames, key=lambda item: item[0]), wakes


def test_inputs_apply_at_the_ticks_and_frames_match_a_loop_woken_every_cycle():
    every_log, every_frames, every_wakes = _drive(ticks_per_wake=0)
    log, frames, wakes = _drive(ticks_per_wake=RoomConfig().ticks_per_wake)
    assert log == every_log
    assert len(frames) > 40 and frames == every_frames
    assert sum(isinstance(item, str) for _, item in frames) > 10  # the forces came too
    assert wakes < every_wakes / 2, (wakes, every_wakes)


def test_drags_wake_no_loop_and_apply_inside_the_next_call_at_the_same_ticks():
    # The script's 25 drags come between sends; each woke the loop for a catch-up call of its
    # own (docs/decisions/drags-in-the-call.md): now only the sends, stats and grabs do.
    every_log, every_frames, _ = _drive(ticks_per_wake=0)
    log, frames, wakes = _drive(ticks_per_wake=RoomConfig().ticks_per_wake)
    assert log == every_log and frames == every_frames
    drags = sum(entry[1] == "Requested" and entry[2].type == "drag" for entry in log)
    sends = round(0.6 * RoomConfig().send_hz)
    assert drags == 25 and wakes <= 2 * sends + 2 * (len(log) - drags), (wakes, sends)


def test_a_wake_before_the_share_cycle_catches_up_and_the_share_cycle_runs_the_rest():
    schedule = Schedule(RoomConfig(), now=0.0, wake_ticks=40)
    first = schedule.plan(0.0, frozen=False)
    schedule.finish(first, now=0.0)
    before = schedule.wake_in(0.0, frozen=False)  # the period's catch-up, two cycles before
    assert abs(before - (1 / 30 - 0.001 - 0.008)) < 1e-9
    catch_up = schedule.plan(before, frozen=False)
    assert (first.ticks + catch_up.ticks, catch_up.share) == (28, False)  # to the boundary
    schedule.finish(catch_up, now=before)
    wait = schedule.wake_in(before, frozen=False)
    assert abs(before + wait - (1 / 30 - 0.001)) < 1e-9  # the next send's share cycle starts
    plan = schedule.plan(before + wait, frozen=False)
    assert (plan.ticks, plan.share) == (33 - 28, True)  # the rest of the period, shared


def test_an_input_between_boundaries_waits_for_the_boundary_the_physics_reached():
    schedule = Schedule(RoomConfig(), now=0.0, wake_ticks=40)
    schedule.finish(schedule.plan(0.0, frozen=False), now=0.0)  # physics at 4 ms
    assert schedule.plan(0.0021, frozen=False).ticks == 0  # applied at 4 ms, no physics
    assert not schedule.lags(0.004) and schedule.lags(0.0051)
    assert schedule.plan(0.0051, frozen=False).ticks == 4  # to 8 ms, then applied


def test_a_frozen_room_wakes_for_its_send_not_its_share_cycle():
    schedule = Schedule(RoomConfig(), now=0.0, wake_ticks=40)
    assert abs(schedule.wake_in(0.0, frozen=True) - 1 / 30) < 1e-9


def _cycle_taking(room, clock: FakeClock, seconds: float, meanwhile=lambda: None) -> None:
    """One cycle of the web runner's kind whose handoff and physics take ``seconds``, during
    which ``meanwhile()`` runs (what the socket queues then)."""
    plan = room.plan_cycle(clock())
    physics = room.physics(plan)
    room.send_due(plan, clock())
    clock.now += seconds
    meanwhile()
    room.finish_cycle(plan, physics, clock())


def test_a_loop_whose_calls_end_past_their_boundary_still_applies_a_drag_at_the_next():
    # Each call takes 5 ms, more than the 4 ms cycle: every call starts behind its physics, and
    # the inputs wait for one catch-up only, not for a call that ends on time (the tail).
    clock = FakeClock()
    room = make_room(clock)
    ana = join(room, "ana")
    node = top_node(3, 3)
    request(room, ana, "grab", seq=2, node=node)
    for _ in range(3):
        _cycle_taking(room, clock, 0.005)
    assert room.core.users[ana.user].grab is not None
    target = (room.source.model.node_rest_position[node] + LIFT).tolist()
    request(room, ana, "drag", seq=3, target_m=target)
    _cycle_taking(room, clock, 0.005)  # behind: the physics catches up to now first
    _cycle_taking(room, clock, 0.005)  # ... then applies it, though behind again
    assert [e.message.seq for e in room.core.log if hasattr(e, "message")] == [2, 3]


def test_a_drag_that_comes_while_a_late_loop_catches_up_applies_at_the_call_after_it():
    clock = FakeClock()
    room = make_room(clock)
    ana = join(room, "ana")
    node = top_node(3, 3)
    request(room, ana, "grab", seq=2, node=node)
    for _ in range(3):
        _cycle_taking(room, clock, 0.005)
    target = (room.source.model.node_rest_position[node] + LIFT).tolist()
    _cycle_taking(room, clock, 0.005, lambda: request(room, ana, "drag", seq=3, target_m=target))
    assert room.schedule.lags(clock())  # the call it came in left the loop behind
    _cycle_taking(room, clock, 0.005)  # a catch-up: what came during it is due where it ends
    _cycle_taking(room, clock, 0.005)
    assert [e.message.seq for e in room.core.log if hasattr(e, "message")] == [2, 3]


def test_a_drag_before_the_share_cycle_shows_in_the_send_of_a_wake_a_millisecond_late():
    # The latency's definition (loadtest): the first frame whose time is past the ping's pong.
    # An event loop's timer fires up to a millisecond late (docs/decisions/late-share.md).
    clock = FakeClock()
    room = make_room(clock, ticks_per_wake=RoomConfig().ticks_per_wake)
    ana = join(room, "ana")
    node = top_node(3, 3)
    request(room, ana, "grab", seq=2, node=node)
    target = (room.source.model.node_rest_position[node] + LIFT).tolist()
    wait, checked = room.wait_after(room.run_cycle())[0], 0
    for seq in range(10, 200, 2):
        share_start = room.schedule.next_send - 1 / room.config.physics_hz
        share_wake = abs(clock.now + wait - share_start) < 1e-9
        if share_wake:  # a drag and its ping before the share's tick, then a late wake
            clock.now += wait - 0.0005
            request(room, ana, "drag", seq=seq, target_m=target)
            request(room, ana, "ping", seq=seq + 1, time_s=0.0)
            wait = 0.0005 + 0.0012
        clock.now += wait
        wait = room.wait_after(room.run_cycle())[0]
        items = drain(ana)
        if share_wake:
            pong = messages(items, "pong")[-1]
            frame = [f for f in items if isinstance(f, StateFrame)][-1]
            assert frame.time_s > pong.server_time_s, (seq, pong, frame.tick)
            checked += 1
    assert checked >= 5
