"""The tasks on the liver phantom: a careful attempt passes, and an attempt fails on any one
criterion however well it did on the others; attempts are numbered per trainee."""

import numpy as np
import pytest

import wire
from rooms import RoomConfig
from rooms.assessment import Assessor
from rooms.core import RoomCore
from rooms.exercises import TASKS, target_node, task_named
from rooms.inputs import Joined, Requested
from rooms.sources import phantom_source


@pytest.fixture(scope="module")
def liver():
    return phantom_source("liver")


def _core(source, task: str, trainees: int = 1) -> RoomCore:
    core = RoomCore(source, RoomConfig())
    core.assessor = Assessor(core)
    core.task = task
    for user in range(1, trainees + 1):
        core.apply(Joined(0, user, f"t{user}", "trainee"))
    return core


def _near_target(source, count: int) -> list[int]:
    """The target and the free surface nodes nearest it."""
    rest, target = source.model.node_rest_position, target_node(source)
    surface = np.unique(np.asarray(source.triangles).ravel())
    free = surface[~source.model.node_fixed[surface]]
    order = np.argsort(np.linalg.norm(rest[free] - rest[target], axis=1), kind="stable")
    return [int(n) for n in free[order[:count]]]


def _away(source, node: int) -> np.ndarray:
    rest = source.model.node_rest_position
    away = rest[node] - rest[source.model.node_fixed].mean(axis=0)
    return away / np.linalg.norm(away)


def _pull(core, pulls: dict[int, tuple[int, np.ndarray]], hold_s: float, seq: int = 1) -> None:
    """Each user grabs its node, moves its target by its offset over 1 s, holds, releases."""
    rest = core.source.model.node_rest_position
    for user, (node, _) in pulls.items():
        core.apply(Requested(core.tick, user, wire.Grab(seq=seq, node=node)))
    for step in range(1, 26):
        for user, (node, offset) in pulls.items():
            target = (rest[node] + offset * step / 25).tolist()
            core.apply(Requested(core.tick, user, wire.Drag(seq=seq + step, target_m=target)))
        core.advance(40)
    core.advance(round(hold_s * 1000))
    for user in pulls:
        core.apply(Requested(core.tick, user, wire.Release(seq=seq + 30)))
    core.advance(10)


def _attempts(core, user: int = 1) -> list[dict]:
    trainee = next(t for t in core.assessor.result()["trainees"] if t["user"] == user)
    return trainee["attempts"]


def _criteria(attempt: dict) -> dict[str, bool]:
    return {c["name"]: c["passed"] for c in attempt["criteria"]}


def test_a_careful_retraction_passes_and_a_rough_one_fails_on_force_alone(liver):
    core = _core(liver, "retraction")
    node = target_node(liver)
    _pull(core, {1: (node, 0.015 * _away(liver, node))}, hold_s=0.5)
    core.force_limits = wire.ForceLimits(warning_n=0.1, damage_n=0.3)
    _pull(core, {1: (node, 0.015 * _away(liver, node))}, hold_s=0.5, seq=100)
    first, second = _attempts(core)
    assert (first["number"], second["number"]) == (1, 2)
    assert first["passed"] and all(_criteria(first).values()), first
    assert not second["passed"]
    assert _criteria(second) == {"target_displacement_mm": True, "time_s": True,
                                 "peak_force_n": False}  # fmt: skip


def test_stretch_and_hold_needs_the_whole_hold(liver):
    core = _core(liver, "stretch_and_hold")
    node = _near_target(liver, 1)[0]
    _pull(core, {1: (node, 0.025 * _away(liver, node))}, hold_s=3.5)
    _pull(core, {1: (node, 0.025 * _away(liver, node))}, hold_s=1.0, seq=100)
    first, second = _attempts(core)
    assert first["passed"], first["criteria"]
    assert _criteria(second)["hold_s"] is False and _criteria(second)["stretch_mm"] is True


def test_a_bimanual_lift_is_scored_for_both_and_one_trainee_alone_makes_no_attempt(liver):
    core = _core(liver, "bimanual_lift", trainees=3)
    first, second = _near_target(liver, 6)[::5]
    up = np.array([0.0, 0.02, 0.0])
    _pull(core, {1: (first, up)}, hold_s=0.5)
    assert _attempts(core, 1) == []
    _pull(core, {1: (first, up), 2: (second, up)}, hold_s=2.5, seq=100)
    (one,), (two,) = _attempts(core, 1), _attempts(core, 2)
    assert one["passed"] and two["passed"], one["criteria"]
    assert one["partners"] == [2] and two["partners"] == [1]
    assert one["criteria"] == two["criteria"] and _attempts(core, 3) == []


def test_an_attempt_going_on_is_shown_open_and_a_task_change_ends_it(liver):
    core = _core(liver, "retraction")
    node = target_node(liver)
    core.apply(Requested(0, 1, wire.Grab(seq=1, node=node)))
    core.advance(100)
    (attempt,) = _attempts(core)
    assert attempt["open"] and not attempt["passed"]
    core.task = "stretch_and_hold"
    core.advance(100)
    first, second = _attempts(core)
    assert (first["task"], first["open"]) == ("retraction", False)
    assert (second["task"], second["open"]) == ("stretch_and_hold", True)
    assert core.assessor.result()["task"]["name"] == "stretch_and_hold"


def test_every_task_is_described_and_an_unknown_one_is_refused(liver):
    for name, task in TASKS.items():
        described = task.describe(liver)
        assert described["name"] == name and len(described["description"]) > 100
        assert described["target"]["node"] == target_node(liver)
    with pytest.raises(ValueError, match="retraction"):
        task_named("suturing")
