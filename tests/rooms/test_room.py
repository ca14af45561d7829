"""The room without a server: its shell driven with a fake clock, its clients' outboxes read
as a transport would (leases, refusals, room-wide changes, resume, slow clients, catch-up)."""

import numpy as np
import pytest
from driver import FakeClock, drain, join, joined, left, make_room, messages, request, run, top_node

import wire
from rooms import JoinError
from rooms.clients import Close
from rooms.inputs import LeaseExpired, Left, Requested
from wire import CLOSE_CODES, StateFrame, WelcomeFrame


def test_a_join_is_welcomed_with_a_snapshot_and_the_others_are_told():
    clock = FakeClock()
    room = make_room(clock)
    first = join(room, "ana")
    items = drain(first)
    assert isinstance(items[0], WelcomeFrame) and items[1].kind == "snapshot"
    second = join(room, "bo", role="observer")
    assert not joined(drain(first))  # told at the roster's interval (SPEC §7.5)
    run(room, clock, room.config.roster_interval_s + 0.01)
    [came] = joined(drain(first))
    assert (came.name, came.role, came.user) == ("bo", "observer", second.user)
    items = drain(second)
    assert items[0].welcome.role == "observer" and not joined(items)  # not told of itself


def test_a_grab_on_a_leased_node_is_refused_naming_the_holder():
    clock = FakeClock()
    room = make_room(clock, lock_radius_m=0.006)
    ana, bo = join(room, "ana"), join(room, "bo")
    request(room, ana, "grab", node=top_node())
    run(room, clock, 0.01)
    request(room, bo, "grab", seq=9, node=top_node() + 1)  # within ana's lease
    run(room, clock, 0.01)
    bo_items = drain(bo)
    [refused] = messages(bo_items, "grab_refused")
    assert refused.code == "node_locked" and refused.holder == ana.user
    [error] = messages(bo_items, "error")
    assert error.seq == 9 and "ana" in error.message
    assert room.core.users[ana.user].grab.node == top_node()


def test_a_room_wide_change_is_told_before_any_frame_of_its_tick():
    clock = FakeClock()
    room = make_room(clock)
    teacher, ana = join(room, "t", role="instructor"), join(room, "ana")
    request(room, ana, "grab", node=top_node())
    run(room, clock, 0.2)
    drain(ana)
    request(room, teacher, "freeze", seq=3)
    run(room, clock, 0.2)
    items = drain(ana)
    [changed] = messages(items, "room_changed")
    assert changed.change == "freeze" and changed.settings.frozen
    before = items[: items.index(changed)]
    after = items[items.index(changed) + 1 :]
    assert all(f.tick <= changed.tick for f in before if isinstance(f, StateFrame))
    assert all(f.tick == changed.tick for f in after if isinstance(f, StateFrame))
    assert room.core.tick == changed.tick  # frozen: the clock stopped there
    request(room, ana, "grab", seq=4, node=top_node(2, 2))
    run(room, clock, 0.01)
    [refused] = messages(drain(ana), "grab_refused")
    assert refused.code == "frozen"


def test_a_dropped_user_resumes_and_a_stranger_with_its_name_and_token_cannot():
    clock = FakeClock()
    room = make_room(clock, resume_grace_s=5.0)
    ana, bo = join(room, "ana"), join(room, "bo")
    token = drain(ana)[0].welcome.resume_token
    room.leave(ana, "dropped")
    run(room, clock, 1.0)
    assert room.users[ana.user].client is None and not left(drain(bo))
    stranger = join(room, "ana", resume_token=token, person="someone else")
    assert stranger.user != ana.user
    again = join(room, "ana", resume_token=token)
    assert again.user == ana.user and drain(again)[0].welcome.client_id == ana.user


def test_a_dropped_user_past_its_grace_leaves_and_the_log_says_so():
    clock = FakeClock()
    room = make_room(clock, resume_grace_s=0.5)
    ana, bo = join(room, "ana"), join(room, "bo")
    room.leave(ana, "dropped")
    run(room, clock, 1.0)
    [gone] = left(drain(bo))
    assert gone.user == ana.user and gone.reason == "timeout"
    reasons = [e.reason for e in room.core.log if isinstance(e, Left)]
    assert reasons == ["dropped", "timeout"] and ana.user not in room.core.users


def test_a_client_that_reads_nothing_is_closed_as_too_slow_and_the_others_go_on():
    clock = FakeClock()
    room = make_room(clock, too_slow_s=1.0)
    slow, fine = join(room, "slow"), join(room, "fine")
    drain(fine)

    def read_fine(room):
        drain(fine)

    run(room, clock, 1.5, each_cycle=read_fine)
    assert slow.closed == Close(CLOSE_CODES["too_slow"], slow.closed.reason)
    assert isinstance(slow.outbox[-1], Close)
    frames_before = fine.frames_sent
    run(room, clock, 0.2, each_cycle=read_fine)
    assert fine.frames_sent > frames_before and not fine.closed


def test_a_slow_watcher_gets_one_fresh_snapshot_before_it_is_closed_as_too_slow():
    clock = FakeClock()
    room = make_room(clock, stale_frame_s=0.5, too_slow_s=1.0)
    ana = join(room, "ana")
    late, gone = join(room, "late", "observer"), join(room, "gone", "observer")
    rest = drain(ana)[0].rest_position
    request(room, ana, "grab", node=top_node())
    request(room, ana, "drag", seq=8, target_m=(rest[top_node()] + [0, 0.005, 0]).tolist())
    run(room, clock, 0.7, each_cycle=lambda _: drain(ana))  # the watchers read nothing
    assert room.stats.refreshes == 2 and not late.closed and not gone.closed
    items = drain(late)
    frames = [i for i in items if isinstance(i, StateFrame)]
    assert isinstance(items[0], WelcomeFrame) and [f.kind for f in frames] == ["snapshot"]
    assert items[-1] is frames[0] and frames[0].tick > 0  # fresh, after the events waiting
    assert joined(items) and messages(items, "lock")
    run(room, clock, 0.7, each_cycle=lambda _: (drain(ana), drain(late)))
    assert not late.closed and not gone.closed  # the snapshot's own wait: 1 s from 0.5 s
    run(room, clock, 0.2, each_cycle=lambda _: (drain(ana), drain(late)))
    assert gone.closed and gone.closed.code == CLOSE_CODES["too_slow"]
    assert not late.closed and late.frames_sent > 2


def test_a_room_whose_engine_keeps_failing_freezes_itself_and_tells_everyone(monkeypatch):
    clock = FakeClock()
    room = make_room(clock, max_engine_failures=3)
    teacher, ana = join(room, "t", role="instructor"), join(room, "ana")
    request(room, ana, "grab", node=top_node())
    run(room, clock, 0.1)
    working = room.core.step_physics

    def broken(ticks, moves=()):
        raise FloatingPointError("overflow in /srv/softroom/springs")

    monkeypatch.setattr(room.core, "step_physics", broken)
    run(room, clock, 0.2)  # 50 cycles: the first 3 fail, then the room is frozen
    assert room.frozen and room.stats.engine_failures == 3
    for client in (teacher, ana):
        items = drain(client)
        [changed] = messages(items, "room_changed")
        assert (changed.change, changed.user, changed.seq) == ("freeze", 0, 0)
        assert changed.settings.frozen
        [error] = messages(items, "error")
        assert error.code == "internal"
        assert "3 cycles in a row (FloatingPointError)" in error.message
        assert "/srv" not in error.message
    assert room.figures()["engine_failed"] == error.message and room.figures()["frozen"]
    request(room, teacher, "resume", seq=5)
    run(room, clock, 0.1)  # still broken: frozen again at its next failure
    assert room.frozen and room.stats.engine_failures == 4
    monkeypatch.setattr(room.core, "step_physics", working)
    request(room, teacher, "resume", seq=6)
    run(room, clock, 0.1)
    assert not room.frozen and room.figures()["engine_failed"] is None
    assert room.stats.engine_failures == 4


def test_an_idle_lease_expires_on_the_room_clock_and_enters_the_log():
    clock = FakeClock()
    room = make_room(clock, lease_timeout_s=0.05)
    ana = join(room, "ana")
    request(room, ana, "grab", node=top_node())
    run(room, clock, 0.2)
    [ended] = messages(drain(ana), "grab_ended")
    assert ended.reason == "expired" and room.core.users[ana.user].grab is None
    assert [e.user for e in room.core.log if isinstance(e, LeaseExpired)] == [ana.user]


def test_requests_past_the_rate_limit_are_refused_until_the_bucket_refills():
    clock = FakeClock()
    room = make_room(clock, rate_limit_per_s=10, rate_burst=3)
    ana = join(room, "ana")
    for seq in range(1, 5):
        request(room, ana, "ping", seq=seq, time_s=0.0)
    room.run_cycle()  # a ping is answered at the boundary (Room.pong), a refusal at once
    codes = [m.code for m in messages(drain(ana), "error")]
    assert codes == ["rate_limited"] and room.stats.errors["rate_limited"] == 1
    clock.now += 0.15  # a token back
    request(room, ana, "ping", seq=5, time_s=0.0)
    room.run_cycle()  # the physics caught up to now (rooms.schedule), then the ping applied
    room.run_cycle()
    assert [m.seq for m in messages(drain(ana), "pong")] == [5]


def test_a_removed_user_is_closed_and_the_others_are_told():
    clock = FakeClock()
    room = make_room(clock)
    teacher, ana = join(room, "t", role="instructor"), join(room, "ana")
    request(room, ana, "grab", node=top_node())
    run(room, clock, 0.01)
    request(room, teacher, "remove_user", user=ana.user, reason="be gentle")
    run(room, clock, room.config.roster_interval_s + 0.01)
    assert ana.closed.code == CLOSE_CODES["removed"] and ana.closed.reason == "be gentle"
    teacher_items = drain(teacher)
    assert [m.user for m in left(teacher_items)] == [ana.user]
    assert [m.reason for m in messages(teacher_items, "grab_ended")] == ["removed"]
    assert ana.user not in room.users and ana.user not in room.core.users
    assert len(room.sim.contacts) == 0


def test_a_reset_sends_everyone_a_snapshot_at_rest():
    clock = FakeClock()
    room = make_room(clock)
    teacher, ana = join(room, "t", role="instructor"), join(room, "ana")
    request(room, ana, "grab", node=top_node())
    run(room, clock, 0.05)
    request(room, ana, "drag", target_m=(room.source.model.node_rest_position[top_node()]
                                         + [0.0, 0.01, 0.0]).tolist())  # fmt: skip
    run(room, clock, 0.2)
    drain(ana)
    request(room, teacher, "reset")
    run(room, clock, 0.01)
    items = drain(ana)
    snapshot = next(i for i in items if isinstance(i, StateFrame) and i.kind == "snapshot")
    quantum = max(snapshot.box.step)
    assert snapshot.displacement and np.abs(snapshot.node_position).max() <= quantum  # at rest
    assert messages(items, "grab_ended")[0].reason == "reset"
    assert np.array_equal(room.sim.state.node_position, room.source.model.node_rest_position)


def test_a_room_at_rest_goes_idle_and_wakes_on_input():
    clock = FakeClock()
    room = make_room(clock)
    woken = []
    room.on_input = lambda: woken.append(clock.now)
    ana = join(room, "ana")
    run(room, clock, 0.2, each_cycle=lambda _: drain(ana))
    assert not room.idle  # its join is told at the roster's interval (SPEC §7.5)
    run(room, clock, room.config.roster_interval_s, each_cycle=lambda _: drain(ana))
    assert room.idle and room.core.at_rest
    steps = room.sim.total_steps
    woken.clear()
    request(room, ana, "grab", node=top_node())
    assert woken and not room.idle
    run(room, clock, 0.1, each_cycle=lambda _: drain(ana))
    request(room, ana, "drag", target_m=[0.02, 0.025, 0.02])
    run(room, clock, 0.3, each_cycle=lambda _: drain(ana))
    assert not room.idle and room.sim.total_steps > steps
    request(room, ana, "release")
    for _ in range(100):  # the released tissue settles, its last state goes out, then it idles
        run(room, clock, 0.1, each_cycle=lambda _: drain(ana))
        if room.idle:
            break
    assert room.idle and room.sim.active_node_count == 0


def test_an_idle_room_answers_a_ping_at_its_tick_without_a_wake_and_its_clock_stays_paused():
    clock = FakeClock()
    room = make_room(clock)
    woken = []
    room.on_input = lambda: woken.append(clock.now)
    ana, bo = join(room, "ana"), join(room, "bo")
    run(room, clock, room.config.roster_interval_s + 0.2,
        each_cycle=lambda _: drain(ana) + drain(bo))  # fmt: skip
    assert room.idle
    tick, cycles = room.core.tick, room.stats.cycles
    woken.clear()
    for seq in (1, 2, 3):  # a trainee's pings, a second apart
        clock.now += 1.0
        request(room, ana, "ping", seq=seq, time_s=0.5 * seq)
    pongs = messages(drain(ana), "pong")
    assert [(p.seq, p.time_s) for p in pongs] == [(1, 0.5), (2, 1.0), (3, 1.5)]
    assert all(p.server_time_s == tick * room.core.tick_s for p in pongs)
    assert not woken and room.idle and room.stats.cycles == cycles
    request(room, bo, "grab", node=top_node())  # the next request wakes it at the same tick
    assert woken
    room.schedule.restart(clock())  # as the runner does when an input ends its wait
    room.run_cycle()
    [grab] = [e for e in room.core.log if isinstance(e, Requested) and e.user == bo.user]
    assert grab.tick == tick and room.core.users[bo.user].grab is not None


def test_an_idle_room_still_lets_a_dropped_user_go_when_its_grace_ends():
    clock = FakeClock()
    room = make_room(clock, resume_grace_s=2.0)
    ana, bo = join(room, "ana"), join(room, "bo")
    room.leave(ana, "dropped")
    run(room, clock, 0.3, each_cycle=lambda _: drain(bo))
    assert room.idle and ana.user in room.users
    clock.now += 5.0
    room.tend(clock.now)  # what the runner calls while the room idles
    assert ana.user not in room.users and left(drain(bo))[0].reason == "timeout"


def _storm(**config) -> tuple:
    """A trainee grabs and releases every 4 ms cycle (500 requests a second) for 8 s while two
    observers and another trainee read one item a cycle (250 a second, a slow browser's); its
    strikes and holds never close it (SPEC §6.14 would in 0.4 s), so the watchers meet the
    whole storm."""
    clock = FakeClock()
    room = make_room(clock, **{"rate_strikes": 10**6, "rate_strike_window_s": 3600.0, **config})
    storm = join(room, "storm")
    watchers = [join(room, "obs1", "observer"), join(room, "obs2", "observer"), join(room, "bo")]
    seq = iter(range(10, 10**9))

    def each_cycle(room):
        request(room, storm, "grab", seq=next(seq), node=top_node())
        request(room, storm, "release", seq=next(seq))
        drain(storm)
        for watcher in watchers:
            if (item := watcher.next_item()) is not None:
                watcher.written(item)

    run(room, clock, 8.0, each_cycle=each_cycle)
    return room, storm, watchers


def test_one_trainees_grab_storm_does_not_close_the_watchers():
    room, storm, watchers = _storm()
    assert not any(w.closed for w in watchers)
    assert room.stats.errors["rate_limited"] > 0 and not storm.closed
    assert max(w.queue_depth for w in watchers) < 100  # bounded, far from max_queue_messages
    # The same storm without the per-kind limit closes them (issue 16: in 1.3-5 s).
    _, _, unguarded = _storm(grab_rate_per_s=1e9, grab_burst=1e9)
    assert all(w.closed and w.closed.code == CLOSE_CODES["too_slow"] for w in unguarded)


def test_a_resumed_user_counts_its_bytes_from_its_new_connection():
    # Its old connection's count made bytes_per_s negative and the stats cycle fail (issue 16).
    clock = FakeClock()
    room = make_room(clock, resume_grace_s=5.0, stats_hz=4.0)
    ana, teacher = join(room, "ana"), join(room, "teacher", "instructor")
    token = drain(ana)[0].welcome.resume_token
    run(room, clock, 0.6, each_cycle=lambda room: (drain(ana), drain(teacher)))
    room.leave(ana, "dropped")
    run(room, clock, 0.1)
    again = join(room, "ana", resume_token=token)
    stats = []

    def read(room):
        drain(again)
        stats.extend(messages(drain(teacher), "stats"))

    run(room, clock, 1.0, each_cycle=read)
    assert room.stats.engine_failures == 0 and len(stats) >= 3
    assert all(c.bytes_per_s >= 0 for s in stats for c in s.clients)


def test_a_room_is_full_only_past_the_protocols_max_users():
    clock = FakeClock()
    room = make_room(clock)
    for k in range(int(wire.LIMITS["max_users"])):  # 256: SPEC §3 (the room took 128)
        join(room, f"u{k}", "observer")
    with pytest.raises(JoinError) as refused:
        join(room, "one-too-many", "observer")
    assert (
        refused.value.code == "room_full" and refused.value.close_code == CLOSE_CODES["room_full"]
    )


def test_a_pong_is_stamped_where_the_drag_before_it_applies_so_only_later_frames_reflect_it():
    # The load tool's latency (loadtest): a drag reflected by the first frame later than the
    # pong after it. A drag that comes while a send's own cycle runs is not in that send.
    clock = FakeClock()
    room = make_room(clock)
    ana = join(room, "ana")
    node = top_node(3, 3)
    request(room, ana, "grab", seq=2, node=node)
    frames = drain(ana)
    while not (plan := room.plan_cycle(clock())).share:  # up to the send's share cycle
        clock.now += room.finish_cycle(plan, room.physics(plan), clock())
        frames.extend(drain(ana))
    physics = room.physics(plan)  # the share cycle runs; the drag and its ping come
    target = (room.source.model.node_rest_position[node] + [0.0, 0.004, 0.0]).tolist()
    request(room, ana, "drag", seq=3, target_m=target)
    request(room, ana, "ping", seq=4, time_s=0.0)
    clock.now += room.finish_cycle(plan, physics, clock())
    run(room, clock, 0.1, each_cycle=lambda _: frames.extend(drain(ana)))
    [pong] = messages(frames, "pong")
    states = [f for f in frames if isinstance(f, StateFrame)]
    [drag] = [e for e in room.core.log if getattr(e, "message", None) and e.message.seq == 3]
    assert pong.server_time_s == drag.tick * room.core.tick_s
    before = [f for f in states if f.time_s <= pong.server_time_s]
    assert before and before[-1].tick == drag.tick  # the send it missed, at its boundary
    assert all(f.tick > drag.tick for f in states if f.time_s > pong.server_time_s)
    assert frames.index(pong) < frames.index(next(f for f in states if f.tick > drag.tick))
