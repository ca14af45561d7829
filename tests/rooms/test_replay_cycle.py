"""rooms.replay_cycle: a replay's cycle hooks driven step by step on a fake clock, as
web.room_loop drives them, over a short recorded session of one trainee grabbing and dragging."""

import numpy as np
import pytest
from driver import FakeClock, drain, join, make_room, messages, request, top_node

import wire
from rooms.recording import Recorder, Recording
from rooms.replay_cycle import ReplayCycle, ReplayPlan
from rooms.replay_room import ReplayRoom
from rooms.replayer import Replayer

LIFT = np.array([0.0, 0.004, 0.0])


@pytest.fixture(scope="module")
def recorded():
    """A live room's 0.6 s: ana grabs, then drags a few millimetres; its recording."""
    clock = FakeClock()
    room = make_room(clock)
    recorder = Recorder(room.core, keyframe_interval_s=0.2)
    chunks = [recorder.boundary()]
    ana = join(room, "ana")
    node = top_node()
    request(room, ana, "grab", seq=2, node=node)
    start, dragged = clock.now, False
    while clock.now - start < 0.6:
        if not dragged and clock.now - start > 0.1:
            target = room.source.model.node_rest_position[node] + LIFT
            request(room, ana, "drag", seq=3, target_m=target.tolist())
            dragged = True
        clock.now += room.run_cycle()
        chunks.append(recorder.boundary())
    chunks.append(recorder.finish())
    return room, Recording.from_chunks([c for c in chunks if c is not None])


def _watch(recorded):
    live, recording = recorded
    clock = FakeClock()
    room = ReplayRoom("replay-s-1", Replayer(live.source, recording, live.config), clock=clock)
    watcher = join(room, "teacher", role="instructor")
    drain(watcher)
    return room, clock, watcher


def _frames(items) -> list:
    return [i for i in items if isinstance(i, wire.StateFrame)]


def test_a_replay_room_runs_a_replay_cycle():
    assert ReplayRoom.cycle_kind is ReplayCycle


def test_a_seek_runs_the_replayer_in_the_physics_though_it_advances_no_tick(recorded):
    room, clock, watcher = _watch(recorded)
    assert type(room.cycle) is ReplayCycle
    request(room, watcher, "replay_seek", tick=300)
    plan = room.cycle.plan(clock())
    assert isinstance(plan, ReplayPlan)
    assert (plan.seek, plan.ticks, plan.send_now, plan.share) == (300, 0, False, True)
    physics = room.cycle.physics(plan)
    room.cycle.send_due(plan, clock())
    assert not physics.failed and physics.shared.tick == 300 and not _frames(drain(watcher))
    room.cycle.finish(plan, physics, clock())
    seen = drain(watcher)
    assert room.tick == 300 and [(f.kind, f.tick) for f in _frames(seen)] == [("snapshot", 300)]
    assert [e.tick for e in messages(seen, "replay")] == [300]
    assert {u.name for m in messages(seen, "roster") for u in m.joined} == {"ana"}


def test_playing_advances_the_replayer_and_tells_the_watchers_the_recorded_events(recorded):
    room, clock, watcher = _watch(recorded)
    request(room, watcher, "replay_play")
    seen, forces = [], []
    for _ in range(50):  # 0.2 s at speed 1
        plan = room.cycle.plan(clock())
        physics = room.cycle.physics(plan)
        room.cycle.send_due(plan, clock())
        room.cycle.finish(plan, physics, clock())
        forces.append(physics.forces)
        clock.now += 0.004
        seen.extend(drain(watcher))
    assert room.tick == 49 * 4 and room.playback.playing
    assert messages(seen, "replay")[0].playing  # the play, told at its boundary
    assert [m.user for m in messages(seen, "grab_granted")] == [1]
    assert any(1 in f for f in forces) and messages(seen, "forces")
    ticks = [f.tick for f in _frames(seen)]
    assert ticks == sorted(ticks) and len(ticks) >= 3
    assert room.core.state_hash() == room.replayer.core.state_hash()


def test_a_replayer_that_raises_pauses_the_playback_and_says_why(recorded, monkeypatch):
    room, clock, watcher = _watch(recorded)
    request(room, watcher, "replay_play")
    room.cycle.run()
    clock.now += 0.004
    drain(watcher)

    def broken(ticks):
        raise FloatingPointError("overflow")

    monkeypatch.setattr(room.replayer, "advance", broken)
    plan = room.cycle.plan(clock())
    physics = room.cycle.physics(plan)
    assert plan.ticks and physics.failed and isinstance(physics.error, FloatingPointError)
    room.cycle.finish(plan, physics, clock())
    [event] = messages(drain(watcher), "replay")
    assert not event.playing and room.playback.state == "paused"
    assert room.failure == "FloatingPointError: overflow" and room.stats.engine_failures == 1
