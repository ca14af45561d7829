"""A scripted 20-second session of three trainees, run live (rooms.room.Room on a fake clock)
and recorded, is assessed as it runs; re-run from its input log (rooms.replay) and played again
from its recording (rooms.replayer) it gives exactly the same assessment. The breaches the live
room sent are the assessment's, and every client got them."""

import math

import numpy as np
import pytest
from driver import SHAPE, FakeClock, drain, join, make_room, messages, request, top_node

from rooms import Room, RoomConfig, lattice_source
from rooms.assessment import Assessor
from rooms.checkpoint import capture, decode, encode, restore
from rooms.core import RoomCore
from rooms.recording import Recorder, Recording
from rooms.replay import replay
from rooms.replayer import Replayer

CONFIG = {"lock_radius_m": 0.006, "resume_grace_s": 5.0}
SECONDS = 20.0
LIMITS = {"warning_n": 0.3, "damage_n": 0.6}  # a lattice's 1-2 cm pulls cross both


def _session():
    clock = FakeClock()
    room = make_room(clock, **CONFIG)
    recorder = Recorder(room.core)
    chunks = [recorder.boundary()]
    rest = room.source.model.node_rest_position
    people = {name: join(room, name) for name in ("ana", "bo", "cy")}
    people["teacher"] = join(room, "teacher", role="instructor")
    tokens = {name: drain(c)[0].welcome.resume_token for name, c in people.items()}
    nodes = {"ana": top_node(2, 2), "bo": top_node(7, 7), "cy": top_node(2, 7)}
    seen: dict[str, list] = {name: [] for name in people}
    start = clock.now
    done: set[str] = set()

    def once(key: str, at: float, elapsed: float) -> bool:
        if elapsed >= at and key not in done:
            done.add(key)
            return True
        return False

    while clock.now - start < SECONDS - 1e-9:
        elapsed = clock.now - start
        if once("limits", 0.05, elapsed):
            request(room, people["teacher"], "set_assessment", force_limits=LIMITS,
                    task="retraction")  # fmt: skip
        for name, at in (
            ("ana", 0.1),
            ("bo", 0.3),
            ("cy", 2.0),
            ("ana", 9.0),
            ("cy", 12.0),
            ("cy", 16.5),
        ):
            if once(f"grab {name} {at}", at, elapsed):
                request(room, people[name], "grab", seq=int(100 * at), node=nodes[name])
        for name, at in (("ana", 6.0), ("cy", 8.0), ("bo", 15.0)):
            if once(f"release {name}", at, elapsed):
                request(room, people[name], "release", seq=900)
        if once("task", 10.0, elapsed):
            request(room, people["teacher"], "set_assessment", seq=11, force_limits=LIMITS,
                    task="stretch_and_hold")  # fmt: skip
        if once("drop cy", 14.0, elapsed):
            room.leave(people["cy"], "dropped")
        if once("resume cy", 16.0, elapsed):
            people["cy"] = join(room, "cy", resume_token=tokens["cy"])
        if int(elapsed * 50) != int((elapsed - 0.004) * 50):  # a drag every 20 ms
            for i, name in enumerate(("ana", "bo", "cy")):
                user = room.core.users.get(people[name].user)
                if user is None or user.grab is None or people[name].closed:
                    continue
                depth = 0.006 + 0.012 * (0.5 + 0.5 * math.sin(0.7 * elapsed + i))
                offset = [0.003 * math.sin(2 * elapsed + i), depth, 0.002 * math.cos(elapsed)]
                request(room, people[name], "drag", seq=1000 + int(elapsed * 50),
                        target_m=(rest[nodes[name]] + np.array(offset)).tolist())  # fmt: skip
        clock.now += room.run_cycle()
        chunks.append(recorder.boundary())
        for name, client in people.items():
            seen[name] += messages(drain(client), "force_breach")
    chunks.append(recorder.finish())
    return room, seen, Recording.from_chunks([c for c in chunks if c is not None])


@pytest.fixture(scope="module")
def session():
    return _session()


def test_the_session_assesses_what_it_claims(session):
    room, *_ = session
    result = room.core.assessor.result()
    assert 19_900 <= result["end_tick"] <= 20_000 and result["sample_hz"] == 100.0
    assert result["limits"]["warning_n"] == 0.3 and result["task"]["name"] == "stretch_and_hold"
    trainees = {t["name"]: t for t in result["trainees"]}
    assert sorted(trainees) == ["ana", "bo", "cy"]  # the instructor never grasped
    assert [t["metrics"]["grasps"] for t in trainees.values()] == [2, 1, 3]  # cy's drop ends one
    levels = {b["level"] for b in result["breaches"]}
    assert levels == {"warning", "damage"}
    tasks = [a["task"] for t in trainees.values() for a in t["attempts"]]
    assert "retraction" in tasks and "stretch_and_hold" in tasks
    assert all(len(t["force_series"]["t_s"]) <= 2000 for t in trainees.values())


def test_every_client_got_the_breaches_the_assessment_counts(session):
    room, seen, _ = session
    listed = [(b["user"], b["tick"], b["level"]) for b in room.core.assessor.result()["breaches"]]
    for name, breaches in seen.items():
        assert [(b.user, b.tick, b.level) for b in breaches] == listed, name


@pytest.mark.parametrize("ticks_per_call", [1, 7])
def test_the_session_run_again_from_its_log_is_assessed_exactly_the_same(session, ticks_per_call):
    room, _, recording = session
    core = RoomCore(lattice_source(SHAPE), RoomConfig(**CONFIG))
    core.assessor = Assessor(core)
    replay(core, recording.inputs, room.core.tick, ticks_per_call=ticks_per_call)
    assert core.state_hash() == room.core.state_hash()
    assert core.assessor.result() == room.core.assessor.result()


def test_the_recorded_session_played_again_is_assessed_exactly_the_same(session):
    room, _, recording = session
    assessors = []

    def assess(core):
        core.assessor = Assessor(core)
        assessors.append(core.assessor)

    replayer = Replayer(room.source, recording, room.config, on_core=assess)
    while not replayer.at_end:
        replayer.advance(1234)
    assert replayer.mismatch_tick is None and replayer.tick == room.core.tick
    (assessor,) = assessors  # played from its start: one core
    assert assessor.result() == room.core.assessor.result()


def test_a_restored_room_keeps_its_limits_and_task_and_assesses_from_the_restore_on(session):
    room, *_ = session
    blob = encode(capture(room.core))
    core = restore(room.source, room.config, decode(blob))
    assert core.force_limits == room.core.force_limits and core.task == "stretch_and_hold"
    restored = Room("r1", room.source, clock=FakeClock(), core=core)
    result = restored.core.assessor.result()
    assert result["start_tick"] == room.core.tick and result["trainees"] == []
    assert result["limits"]["warning_n"] == LIMITS["warning_n"]


def test_an_unknown_task_is_refused_with_the_tasks_there_are():
    clock = FakeClock()
    room = make_room(clock)
    teacher = join(room, "teacher", role="instructor")
    drain(teacher)
    request(room, teacher, "set_assessment", force_limits=LIMITS, task="suturing")
    room.run_cycle()
    (error,) = messages(drain(teacher), "error")
    assert error.code == "bad_value" and "retraction" in error.message
    assert room.core.task == "" and room.core.force_limits.warning_n != LIMITS["warning_n"]
