"""The room's core is a pure state machine: its input log gives the same state hash at every
tick, whatever the grouping of ticks into calls, in this process and in a fresh one."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from driver import SHAPE, FakeClock, drain, join, make_room, messages, request, run, top_node
from session import CONFIG, run_session

import tissue
import wire
from rooms import RequestError, RoomConfig, lattice_source
from rooms.core import RoomCore
from rooms.inputs import Joined, Requested, dumps, loads
from rooms.replay import replay


@pytest.fixture(scope="module")
def session():
    return run_session()


def _replayed(log, end_tick, ticks_per_call):
    hashes = {}
    core = RoomCore(lattice_source(SHAPE), RoomConfig(**CONFIG))
    replay(core, log, end_tick, ticks_per_call=ticks_per_call,
           on_tick=lambda c: hashes.__setitem__(c.tick, c.state_hash()))  # fmt: skip
    return core, hashes


def test_the_session_exercises_what_it_claims(session):
    room, hashes = session
    kinds = [e.message.type for e in room.core.log if isinstance(e, Requested)]
    for kind in ("grab", "drag", "set_material", "freeze", "resume", "reset", "release_user"):
        assert kind in kinds
    assert room.stats.errors["node_locked"] == 1 and room.stats.errors["bad_value"] == 2
    assert room.stats.errors["forbidden"] == 1
    assert 9400 <= room.core.tick <= 9600 and len(hashes) > 2000  # 0.5 s frozen
    assert len(set(hashes.values())) > 1000  # the tissue moved


@pytest.mark.parametrize("ticks_per_call", [1, 4, 7])
def test_replaying_the_log_gives_the_same_hash_at_every_tick(session, ticks_per_call):
    room, live = session
    core, replayed = _replayed(room.core.log, room.core.tick, ticks_per_call)
    assert core.state_hash() == room.core.state_hash()
    visited = [t for t in live if t in replayed]
    assert len(visited) >= len(live) // ticks_per_call - 2
    mismatched = [t for t in visited if replayed[t] != live[t]]
    assert not mismatched, f"first mismatch at tick {mismatched[:1]}"


def test_the_log_written_and_read_back_replays_the_same_in_a_fresh_process(session, tmp_path):
    room, live = session
    (tmp_path / "log.jsonl").write_text(dumps(room.core.log))
    assert loads(dumps(room.core.log)) == room.core.log
    code = (
        "import json, sys\n"
        "from rooms import RoomConfig, lattice_source\n"
        "from rooms.core import RoomCore\n"
        "from rooms.inputs import loads\n"
        "from rooms.replay import replay\n"
        "log = loads(open(sys.argv[1]).read())\n"
        f"core = RoomCore(lattice_source({SHAPE!r}), RoomConfig(**{CONFIG!r}))\n"
        "hashes = {}\n"
        "replay(core, log, int(sys.argv[2]), ticks_per_call=3,\n"
        "       on_tick=lambda c: hashes.__setitem__(c.tick, c.state_hash()))\n"
        "print(json.dumps(hashes))\n"
    )
    env = dict(os.environ, PYTHONHASHSEED="12345")  # another dict order for str keys
    result = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path / "log.jsonl"), str(room.core.tick)],
        capture_output=True, text=True, check=True, env=env, cwd=Path(__file__).parent,
    )  # fmt: skip
    fresh = {int(t): h for t, h in json.loads(result.stdout).items()}
    common = [t for t in live if t in fresh]
    assert len(common) > 500
    assert all(fresh[t] == live[t] for t in common)


def test_refused_requests_change_nothing():
    def hashes(with_bad: bool):
        clock = FakeClock()
        room = make_room(clock, grab_burst=100)  # 41 grabs in 0.4 s: refused, not rate-limited
        ana = join(room, "ana")
        request(room, ana, "grab", node=top_node())
        seen = []
        for step in range(20):
            if with_bad:
                request(room, ana, "grab", node=0)  # a fixed node
                request(room, ana, "grab", node=100_000)  # no such node
                request(room, ana, "set_depth", policy="fixed", depth=3)  # forbidden
            request(room, ana, "drag", target_m=[0.02, 0.021 + step * 1e-4, 0.02])
            run(room, clock, 0.02)
            seen.append(room.core.state_hash())
        return seen, room

    clean, _ = hashes(False)
    dirty, room = hashes(True)
    assert room.stats.errors["bad_value"] == 40 and room.stats.errors["forbidden"] == 20
    assert dirty == clean


def _material(**changes) -> dict:
    base = {"stiffness_n_per_m": [50.0, 50.0, 50.0], "retardation_time_s": 0.0,
            "relaxation_ratio": 0.0, "relaxation_time_s": 0.1, "stiffening": 0.0}  # fmt: skip
    return {**base, **changes}


@pytest.mark.parametrize(
    "material",
    [
        _material(stiffness_n_per_m=[1e7, 1e7, 1e7]),
        _material(stiffening=1e6),
        _material(retardation_time_s=1e6),
    ],
)
def test_a_material_the_engine_cannot_step_at_the_rooms_rate_is_refused(material):
    clock = FakeClock()
    room = make_room(clock)
    teacher = join(room, "teacher", role="instructor")
    drain(teacher)
    before = room.core.material
    request(room, teacher, "set_material", material=material)
    run(room, clock, 0.05)
    (error,) = messages(drain(teacher), "error")
    assert error.code == "bad_value" and "engine steps per simulated second" in error.message
    assert room.core.material == before and room.stats.engine_failures == 0
    request(room, teacher, "set_material", seq=8, material=_material())  # a sane one still works
    run(room, clock, 0.05)
    assert messages(drain(teacher), "room_changed")


def test_a_refused_material_puts_the_old_model_back_as_it_was_not_made_again():
    # Undone by making the old material's model again, a refusal cost the event loop what the
    # change costs (seconds on a large body) and left the topology to be planned anew.
    clock = FakeClock()
    room = make_room(clock)
    teacher, ana = join(room, "teacher", role="instructor"), join(room, "ana")
    request(room, ana, "grab", node=top_node(2, 2))
    run(room, clock, 0.05)
    core = room.core
    model, kernel, before = core.sim.model, core.sim._kernel, core.state_hash()
    core.take_outputs()
    stiff = wire.object_from_dict("material", _material(stiffness_n_per_m=[1e7, 1e7, 1e7]))
    core.apply(Requested(core.tick, teacher.user, wire.SetMaterial(seq=9, material=stiff)))
    (error,) = [out.message for out in core.take_outputs()]
    assert error.code == "bad_value" and "engine steps per simulated second" in error.message
    assert core.sim.model is model and core.sim._kernel is kernel
    assert core.state_hash() == before


def test_a_room_on_a_material_it_cannot_step_is_not_made():
    stiff = tissue.Material(stiffness=(1e7, 1e7, 1e7))
    with pytest.raises(RequestError, match="the room's material needs a stable step"):
        RoomCore(lattice_source(SHAPE), RoomConfig(), material=stiff)


def test_an_entry_for_another_tick_is_refused():
    core = RoomCore(lattice_source(SHAPE))
    core.advance(4)
    with pytest.raises(ValueError, match="tick 0 applied at tick 4"):
        core.apply(Joined(0, 1, "ana", "trainee"))


def test_the_force_limits_are_set_by_an_instructor_and_refused_when_inverted():
    clock = FakeClock()
    room = make_room(clock)
    teacher = join(room, "teacher", role="instructor")
    ana = join(room, "ana")
    drain(teacher), drain(ana)
    request(room, ana, "set_assessment", force_limits={"warning_n": 1.0, "damage_n": 3.0},
            task="")  # fmt: skip
    request(room, teacher, "set_assessment", seq=8,
            force_limits={"warning_n": 4.0, "damage_n": 3.0}, task="")  # fmt: skip
    run(room, clock, 0.02)
    assert [e.code for e in messages(drain(ana), "error")] == ["forbidden"]
    (inverted,) = messages(drain(teacher), "error")
    assert inverted.code == "bad_value" and "warning_n <= damage_n" in inverted.message
    request(room, teacher, "set_assessment", seq=9,
            force_limits={"warning_n": 1.5, "damage_n": 3.0}, task="")  # fmt: skip
    run(room, clock, 0.02)
    (changed,) = messages(drain(ana), "room_changed")
    assert changed.change == "assessment" and changed.settings.force_limits.warning_n == 1.5
    assert room.core.settings().force_limits == changed.settings.force_limits


def test_a_live_room_answers_replay_requests_read_only():
    clock = FakeClock()
    room = make_room(clock)
    teacher = join(room, "teacher", role="instructor")
    drain(teacher)
    request(room, teacher, "replay_seek", tick=0)
    assert not room.inbox  # answered at once, never applied to the core
    (error,) = messages(drain(teacher), "error")
    assert error.code == "read_only"


def _grabbing_core() -> tuple[RoomCore, int]:
    core = RoomCore(lattice_source(SHAPE), RoomConfig(), log=[])
    core.apply(Joined(0, 1, "ana", "trainee"))
    node = top_node()
    core.apply(Requested(0, 1, wire.Grab(seq=1, node=node)))
    core.advance(4)
    return core, node


def test_a_drag_moved_inside_a_call_gives_the_state_of_one_applied_at_its_tick():
    target = wire.Drag(seq=2, target_m=(0.02, 0.026, 0.02))
    applied, _ = _grabbing_core()
    applied.advance(9)
    applied.apply(Requested(13, 1, target))
    applied.advance(11)
    moved, _ = _grabbing_core()
    move = moved.move_of(Requested(13, 1, target))
    assert move is not None
    moved.commit_ticks(20, moved.step_physics(20, [move]), [move])
    assert moved.tick == applied.tick == 24 and moved.log == applied.log
    assert moved.state_hash() == applied.state_hash()
    with pytest.raises(ValueError, match="within"):  # at the call's first tick: a boundary's
        moved.step_physics(10, [moved.move_of(Requested(24, 1, target))])


def test_only_a_drag_that_just_moves_a_held_drag_is_moved_inside_a_call():
    core, _ = _grabbing_core()
    core.apply(Joined(4, 2, "ben", "trainee"))
    drag = wire.Drag(seq=3, target_m=(0.02, 0.026, 0.02))
    assert core.move_of(Requested(4, 1, drag)) is not None
    assert core.move_of(Requested(4, 2, drag)) is None  # no grab: a refusal
    bad = wire.Drag(seq=4, target_m=(0.02, float("nan"), 0.02))
    assert core.move_of(Requested(4, 1, bad)) is None
    core.apply(Requested(4, 1, wire.Push(seq=5, force_n=(0.0, -0.1, 0.0))))
    assert core.move_of(Requested(4, 1, drag)) is None  # the grab changes mode


def _five_dragging() -> tuple[RoomCore, list[int]]:
    """Five trainees holding top nodes of the 12×6×12 box (the whole body, banded), assessed."""
    from rooms.assessment import Assessor

    shape = (12, 6, 12)
    core = RoomCore(lattice_source(shape), RoomConfig())
    core.assessor = Assessor(core)
    nodes = [x * shape[1] * shape[2] + (shape[1] - 1) * shape[2] + z
             for x, z in ((2, 2), (2, 9), (9, 2), (9, 9), (6, 6))]  # fmt: skip
    for user, node in enumerate(nodes, start=1):
        core.apply(Joined(0, user, f"u{user}", "trainee"))
        core.apply(Requested(0, user, wire.Grab(seq=1, node=node)))
    core.advance(40)
    return core, nodes


def test_drags_moved_in_one_compiled_call_give_the_split_calls_state_and_samples():
    one, nodes = _five_dragging()
    split, _ = _five_dragging()
    taken = []
    advance_moving = one.sim.advance_moving
    one.sim.advance_moving = lambda *a: taken.append(advance_moving(*a)) or taken[-1]
    split.sim.advance_moving = lambda *a: None  # every call split at its moves
    rest = one.sim.model.node_rest_position
    for call in range(8):
        ticks = 28 if call % 2 else 5
        moves = {}
        for core in (one, split):
            moves[core] = [
                core.move_of(Requested(core.tick + 1 + (6 * user + call) % (ticks - 1), user,
                    wire.Drag(seq=2, target_m=tuple((rest[node] + [0.0, 0.001 * (1 + user % 3
                    + call % 2), 0.0]).tolist()))))
                for user, node in enumerate(nodes, start=1)
            ]  # fmt: skip
            moves[core].sort(key=lambda m: m.entry.tick)
            report = core.step_physics(ticks, moves[core])
            core.commit_ticks(ticks, report, moves[core])
        assert one.state_hash() == split.state_hash()
        assert json.dumps(one.assessor.result()) == json.dumps(split.assessor.result())
    assert taken and all(report is not None for report in taken)
