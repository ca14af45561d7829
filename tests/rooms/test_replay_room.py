"""rooms.replay_room: the scripted session (tests/rooms/session.py) recorded live, then watched
as a replay with a fake clock: the welcome, playing at a speed, pause, seek, the end, the hash
status, read-only requests, and a replay no one watches."""

import dataclasses
import logging

import pytest
from driver import FakeClock, drain, join, joined, messages, request, top_node
from session import run_session

import wire
from rooms.recording import Recorder, Recording, StateMark
from rooms.replay_room import WATCHER_IDS, ReplayRoom
from rooms.replayer import Replayer

CYCLE_S = 0.004


@pytest.fixture(scope="module")
def session():
    chunks = []

    def on_start(room):
        room.recorder = Recorder(room.core, keyframe_interval_s=2.0)
        chunks.append(room.recorder.boundary())

    def at_boundary(room, _elapsed):
        chunk = room.recorder.boundary()
        if chunk is not None:
            chunks.append(chunk)

    room, live = run_session(on_start=on_start, at_boundary=at_boundary)
    chunks.append(room.recorder.finish())
    return room, live, Recording.from_chunks(chunks)


def watch(session, recording=None, role="instructor", **kw):
    live, _, recorded = session
    clock = FakeClock()
    replayer = Replayer(live.source, recording or recorded, live.config)
    room = ReplayRoom("replay-s-1", replayer, clock=clock, session_id="s-1", **kw)
    watcher = join(room, "teacher", role=role)
    return room, clock, watcher


def cycles(room, clock, watcher, seconds: float) -> list:
    """Run the room's cycles for ``seconds`` of the fake clock, the watcher reading as it goes."""
    seen = []
    end = clock.now + seconds
    while clock.now < end - 1e-12:
        room.run_cycle()
        clock.now += CYCLE_S
        seen.extend(drain(watcher))
    return seen


def boundary(live: dict, tick: int) -> int:
    """The first tick at or after ``tick`` that the live room had a boundary at (its hash)."""
    return min(t for t in live if t >= tick)


def replay_events(items) -> list:
    return messages(items, "replay")


def frames(items) -> list:
    return [i for i in items if isinstance(i, wire.StateFrame)]


def test_a_watcher_gets_the_welcome_a_snapshot_and_where_the_replay_is(session):
    room, _, watcher = watch(session)
    welcome, snapshot, *rest = drain(watcher)
    assert welcome.welcome.client_id == WATCHER_IDS and welcome.welcome.role == "instructor"
    assert welcome.welcome.users == []  # at tick 0 no one of the recording had joined yet
    assert snapshot.kind == "snapshot" and snapshot.tick == 0
    (event,) = replay_events(rest)
    end = session[2].end_tick
    assert (event.tick, event.start_tick, event.end_tick, event.playing, event.speed) == (
        0, 0, end, False, 1.0,
    )  # fmt: skip
    assert (event.checked_tick, event.mismatch_tick, event.truncated) == (0, None, False)
    assert WATCHER_IDS not in room.core.users  # a watcher is none of the replayed users


def test_playing_streams_the_recording_with_its_events_to_its_end_every_hash_matching(session):
    live, _, recording = session
    room, clock, watcher = watch(session)
    drain(watcher)
    request(room, watcher, "replay_speed", speed=8.0)
    request(room, watcher, "replay_play", seq=8)
    seen = cycles(room, clock, watcher, recording.end_tick / 1000 / 8 + 0.1)
    assert {m.name for m in joined(seen)} == {"ana", "bo", "cy", "teacher", "watcher"}
    assert {m.change for m in messages(seen, "room_changed")} >= {"material", "freeze", "resume"}
    assert len(messages(seen, "grab_granted")) >= 5 and messages(seen, "forces")
    ticks = [f.tick for f in frames(seen)]
    assert ticks == sorted(ticks) and len(ticks) > 30
    last = replay_events(seen)[-1]
    assert (last.tick, last.playing, last.mismatch_tick) == (recording.end_tick, False, None)
    assert last.checked_tick == recording.end_tick
    assert room.playback.state == "ended"
    assert room.core.state_hash() == live.core.state_hash()


def test_each_cycle_advances_its_share_of_the_speed(session):
    room, clock, watcher = watch(session)
    request(room, watcher, "replay_speed", speed=0.25)
    request(room, watcher, "replay_play", seq=8)
    cycles(room, clock, watcher, 0.4)  # 100 cycles at a quarter: 100 ticks
    assert room.tick == 100 - 1  # the controls came at the first cycle's boundary


def test_a_paused_replay_goes_idle_and_a_control_wakes_it(session):
    room, clock, watcher = watch(session)
    woken = []
    room.on_input = lambda: woken.append(True)
    cycles(room, clock, watcher, 0.2)
    assert room.idle
    request(room, watcher, "replay_play")
    assert woken and not room.idle


def test_pause_stops_the_replay_where_it_is(session):
    room, clock, watcher = watch(session)
    request(room, watcher, "replay_play")
    cycles(room, clock, watcher, 0.2)
    request(room, watcher, "replay_pause", seq=8)
    seen = cycles(room, clock, watcher, 0.2)
    paused_at = room.tick
    assert replay_events(seen)[0].playing is False
    cycles(room, clock, watcher, 0.5)
    assert room.tick == paused_at and room.playback.state == "paused"


def test_a_seek_sends_a_snapshot_and_the_users_and_grabs_at_that_tick(session):
    _, live, _ = session
    room, clock, watcher = watch(session)
    drain(watcher)
    tick = boundary(live, 3_600)  # after the material change, three grabs in force
    request(room, watcher, "replay_seek", tick=tick)
    seen = cycles(room, clock, watcher, CYCLE_S)
    assert room.tick == tick and room.core.state_hash() == live[tick]
    assert [f.kind for f in frames(seen)] == ["snapshot"] and frames(seen)[0].tick == tick
    assert {m.name for m in joined(seen)} == {
        "ana", "bo", "cy", "teacher", "watcher",
    }  # fmt: skip
    assert {m.user for m in messages(seen, "grab_granted")} == {1, 2, 3}
    assert [m.change for m in messages(seen, "room_changed")] == ["material"]
    assert replay_events(seen)[-1].tick == tick
    newcomer = join(room, "other", person="instructor:other", role="instructor")
    welcome = drain(newcomer)[0].welcome
    assert {u.name for u in welcome.users} == {"ana", "bo", "cy", "teacher", "watcher"}


def test_a_seek_back_then_on_gives_the_live_state_and_seeks_coalesce(session):
    _, live, _ = session
    room, clock, watcher = watch(session)
    drain(watcher)
    late, back = boundary(live, 3000), boundary(live, 1000)
    for tick in (8000, 6000, late):
        request(room, watcher, "replay_seek", tick=tick)
    seen = cycles(room, clock, watcher, CYCLE_S)
    assert len(frames(seen)) == 1 and room.tick == late and room.core.state_hash() == live[late]
    request(room, watcher, "replay_seek", tick=back)
    cycles(room, clock, watcher, CYCLE_S)
    assert room.core.state_hash() == live[back]


def test_a_seek_outside_the_recording_is_bad_value_and_changes_nothing(session):
    room, clock, watcher = watch(session)
    end = session[2].end_tick
    request(room, watcher, "replay_seek", seq=9, tick=end + 1)
    seen = cycles(room, clock, watcher, CYCLE_S)
    (error,) = messages(seen, "error")
    assert (error.seq, error.code) == (9, "bad_value") and f"ticks 0 to {end}" in error.message
    assert room.tick == 0


def test_every_live_request_is_read_only_and_the_replay_stays_the_recording(session):
    room, clock, watcher = watch(session)
    before = room.core.state_hash()
    live_requests = [("grab", {"node": top_node()}), ("drag", {"target_m": [0, 0, 0]}),
                     ("release", {}), ("freeze", {}), ("reset", {}),
                     ("release_user", {"user": 1}), ("remove_user", {"user": 1}),
                     ("set_assessment", {"force_limits": {"warning_n": 1.0, "damage_n": 2.0},
                                         "task": ""})]  # fmt: skip
    for seq, (kind, fields) in enumerate(live_requests, start=10):
        request(room, watcher, kind, seq=seq, **fields)
    seen = cycles(room, clock, watcher, CYCLE_S)
    assert [(e.seq, e.code) for e in messages(seen, "error")] == [
        (seq, "read_only") for seq in range(10, 10 + len(live_requests))
    ]
    assert room.core.state_hash() == before


def test_an_observer_watches_but_does_not_control(session):
    room, clock, watcher = watch(session, role="observer")
    request(room, watcher, "replay_play", seq=5)
    seen = cycles(room, clock, watcher, CYCLE_S * 3)
    assert [(e.seq, e.code) for e in messages(seen, "error")] == [(5, "forbidden")]
    assert room.tick == 0


def test_a_tampered_hash_is_reported_in_the_replay_event_and_logged(session, caplog):
    recording = session[2]
    marks = list(recording.hashes)
    bad = marks[3]
    marks[3] = StateMark(bad.tick, bad.log_index, "0" * 32)
    room, clock, watcher = watch(session, dataclasses.replace(recording, hashes=marks))
    request(room, watcher, "replay_speed", speed=8.0)
    request(room, watcher, "replay_play", seq=8)
    with caplog.at_level(logging.WARNING, logger="softroom.rooms"):
        seen = cycles(room, clock, watcher, 1.0)
    flagged = [e for e in replay_events(seen) if e.mismatch_tick is not None]
    assert flagged and flagged[0].mismatch_tick == bad.tick
    assert f"tick {bad.tick} does not match" in caplog.text
    assert room.describe()["replay"]["mismatch_tick"] == bad.tick


def test_a_truncated_recording_says_so_from_the_welcome(session):
    recording = dataclasses.replace(session[2], complete=False)
    _, _, watcher = watch(session, recording)
    assert replay_events(drain(watcher))[0].truncated is True


def test_a_keyframe_that_does_not_restore_fails_the_seek_pauses_and_says_so(session):
    recording = session[2]
    keyframes = list(recording.keyframes)
    keyframes[2] = dataclasses.replace(keyframes[2], blob=keyframes[2].blob[:-9] + b"damaged!!")
    room, clock, watcher = watch(session, dataclasses.replace(recording, keyframes=keyframes))
    request(room, watcher, "replay_play")
    request(room, watcher, "replay_seek", seq=8, tick=keyframes[2].tick + 10)
    seen = cycles(room, clock, watcher, CYCLE_S * 2)
    assert room.playback.state == "paused" and room.failure.startswith("CheckpointError")
    assert replay_events(seen)[-1].playing is False
    assert room.stats.engine_failures == 1


def test_a_replay_no_one_watches_is_abandoned_once_after_it_lingered(session):
    room, clock, watcher = watch(session, linger_s=5.0)
    abandoned = []
    room.on_abandoned = abandoned.append
    room.leave(watcher, "left")
    cycles(room, clock, watcher, 1.0)
    assert not room.users and not abandoned
    clock.now += 4.5
    room.tend(clock.now)
    room.tend(clock.now + 10)
    assert abandoned == [room]


def test_a_playing_replay_answers_a_ping(session):
    # A ping waits in the inbox stamped (rooms.deferred) and is answered where the replay
    # applies its controls (docs/decisions/pong-at-the-boundary.md).
    room, clock, watcher = watch(session)
    request(room, watcher, "replay_play")
    cycles(room, clock, watcher, 0.1)
    assert not room.idle
    request(room, watcher, "ping", seq=50, time_s=0.0)
    seen = cycles(room, clock, watcher, 0.1)
    assert [m.seq for m in messages(seen, "pong")] == [50]
