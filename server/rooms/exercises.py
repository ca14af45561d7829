"""The tasks a room may carry, and their attempts scored from the assessment's samples.

Three tasks on any organ (docs/exercises.md describes each in a paragraph): ``retraction``,
``stretch_and_hold`` and ``bimanual_lift``. Each names its criteria; an attempt passes only if
every criterion does (non-compensatory, as FLS and MScore score). An attempt is one grasp (one
joint hold of the trainees for the lift); attempts are numbered per trainee by the assessor.
The "target" is a named surface point: the free surface node farthest from the organ's
attachment (the liver's lower front edge, the box's top corner), found the same way on any organ.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field

import numpy as np

from .grasps import Grasp
from .sources import RoomSource

#: The axis a lift raises along (the phantoms and lattices have y up).
UP_AXIS = 1


@dataclass(frozen=True)
class Task:
    """A task: ``name`` (as set_assessment names it), ``title``, a one-paragraph
    ``description`` and its ``criteria`` (the figures an attempt is held to)."""

    name: str
    title: str
    description: str
    criteria: dict

    def describe(self, source: RoomSource) -> dict:
        """The task as the assessment dict shows it, with the organ's target point."""
        node = target_node(source)
        position = source.model.node_rest_position[node].tolist()
        return {"name": self.name, "title": self.title, "description": self.description,
                "criteria": dict(self.criteria),
                "target": {"node": node, "position_m": position}}  # fmt: skip


TASKS = {
    "retraction": Task(
        "retraction", "Retract to expose the target",
        "Grasp the organ anywhere and retract it until its target point (the free end, farthest"
        " from the attachment) has moved at least 10 mm from rest, within 20 s of the grasp,"
        " without the reaction force passing the room's damage limit at any time during the"
        " grasp.",
        {"target_displacement_mm": 10.0, "time_limit_s": 20.0, "force_limit": "damage"},
    ),
    "stretch_and_hold": Task(
        "stretch_and_hold", "Stretch and hold",
        "Grasp the organ and pull the grasped point at least 15 mm from rest, then hold it"
        " there without letting it fall back for 3 s in a row; the hold must be complete"
        " within 20 s of the grasp, and the force must stay under the damage limit throughout.",
        {"stretch_mm": 15.0, "hold_s": 3.0, "time_limit_s": 20.0, "force_limit": "damage"},
    ),
    "bimanual_lift": Task(
        "bimanual_lift", "Two-trainee lift",
        "Two trainees grasp the organ together and lift it so that its target point rises at"
        " least 10 mm above rest, and hold it there for 2 s in a row, within 30 s of the second"
        " grasp; both trainees' forces must stay under the damage limit for the whole joint"
        " hold, and both pass or fail together.",
        {"lift_mm": 10.0, "hold_s": 2.0, "time_limit_s": 30.0, "trainees": 2,
         "force_limit": "damage"},
    ),
}  # fmt: skip


def task_names() -> list[str]:
    return list(TASKS)


def task_named(name: str) -> Task:
    """The task called ``name``; ValueError naming the tasks there are."""
    task = TASKS.get(name)
    if task is None:
        raise ValueError(f'task: expected one of {task_names()} or "", got {name!r}')
    return task


_targets: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def target_node(source: RoomSource) -> int:
    """The free surface node farthest (at rest) from every fixed node (cached per model)."""
    model = source.model
    cached = _targets.get(model)
    if cached is None:
        from scipy.spatial import cKDTree

        rest = model.node_rest_position
        surface = np.unique(np.asarray(source.triangles).ravel())
        free = surface[~model.node_fixed[surface]]
        fixed = rest[model.node_fixed]
        if not free.size:
            raise ValueError("the organ has no free surface node to target")
        if not fixed.size:
            distance = np.linalg.norm(rest[free] - rest.mean(axis=0), axis=1)
        else:
            distance, _ = cKDTree(fixed).query(rest[free])
        cached = _targets[model] = int(free[int(np.argmax(distance))])
    return cached


@dataclass
class Finished:
    """An attempt of ``user`` at ``task`` over [start_tick, end_tick], scored."""

    user: int
    task: str
    start_tick: int
    end_tick: int
    criteria: list[dict]
    extra: dict = field(default_factory=dict)


@dataclass
class _Attempt:
    users: tuple[int, ...]
    grasps: tuple[Grasp, ...]
    start_tick: int
    end_tick: int
    peak: float = 0.0
    best: float = 0.0  # mm: the measure's best within the time limit
    reached_tick: int | None = None
    run: int = 0  # samples in a row at the measure
    best_run: int = 0


def _criterion(name: str, value, limit: float, passed: bool) -> dict:
    return {"name": name, "value": value, "limit": limit, "passed": bool(passed)}


class Exercise:
    """A task being scored over one room's samples (a subclass per task kind)."""

    def __init__(self, task: Task, source: RoomSource, tick_s: float, sample_s: float):
        self.task = task
        self.criteria = task.criteria
        self.target = target_node(source)
        self.rest = source.model.node_rest_position
        self.tick_s, self.sample_s = tick_s, sample_s
        self.damage_n = math.inf
        self.open: dict[tuple[int, ...], _Attempt] = {}

    @staticmethod
    def make(task: Task, source: RoomSource, tick_s: float, sample_s: float) -> Exercise:
        kind = _Lift if task.name == "bimanual_lift" else _Single
        return kind(task, source, tick_s, sample_s)

    def observe(
        self, tick: int, holding: dict[int, Grasp], positions: np.ndarray, limits
    ) -> list[Finished]:
        """The sample at ``tick``: ``holding`` each trainee's grasp, ``positions`` the tissue's
        (N, 3), m; the attempts it ended."""
        self.damage_n = float(limits.damage_n)
        finished = []
        for key, attempt in list(self.open.items()):
            if any(
                holding.get(u) is not g for u, g in zip(attempt.users, attempt.grasps, strict=True)
            ):
                del self.open[key]
                finished += self._score(attempt)
        self._open_new(tick, holding)
        for attempt in self.open.values():
            self._update(attempt, tick, positions)
        return finished

    def finish(self, tick: int) -> list[Finished]:
        """End every open attempt (the task changed)."""
        finished = [f for a in self.open.values() for f in self._score(a)]
        self.open.clear()
        return finished

    def open_attempts(self, tick: int) -> list[Finished]:
        return [f for a in self.open.values() for f in self._score(a)]

    def _update(self, attempt: _Attempt, tick: int, positions: np.ndarray) -> None:
        attempt.end_tick = tick
        attempt.peak = max(attempt.peak, *(g.force for g in attempt.grasps))
        value = self._measure(attempt, positions)
        within = (tick - attempt.start_tick) * self.tick_s <= self.criteria["time_limit_s"]
        goal = self._goal()
        if within:
            attempt.best = max(attempt.best, value)
        if "hold_s" not in self.criteria:
            if within and value >= goal and attempt.reached_tick is None:
                attempt.reached_tick = tick
            return
        attempt.run = attempt.run + 1 if value >= goal else 0
        attempt.best_run = max(attempt.best_run, attempt.run)
        held = attempt.run * self.sample_s >= self.criteria["hold_s"] - 1e-9
        if held and attempt.reached_tick is None:
            attempt.reached_tick = tick

    def _score(self, attempt: _Attempt) -> list[Finished]:
        c = self.criteria
        limit = c["time_limit_s"]
        took = None
        if attempt.reached_tick is not None:
            took = (attempt.reached_tick - attempt.start_tick) * self.tick_s
        criteria = [self._goal_criterion(attempt)]
        if "hold_s" in c:
            hold = attempt.best_run * self.sample_s
            criteria.append(_criterion("hold_s", hold, c["hold_s"], hold >= c["hold_s"] - 1e-9))
        criteria.append(_criterion("time_s", took, limit, took is not None and took <= limit))
        criteria.append(_criterion("peak_force_n", attempt.peak, self.damage_n,
                                   attempt.peak <= self.damage_n))  # fmt: skip
        name, start, end = self.task.name, attempt.start_tick, attempt.end_tick
        return [
            Finished(user, name, start, end, criteria, self._extra(attempt, user))
            for user in attempt.users
        ]

    def _goal(self) -> float:
        raise NotImplementedError

    def _goal_criterion(self, attempt: _Attempt) -> dict:
        raise NotImplementedError

    def _measure(self, attempt: _Attempt, positions: np.ndarray) -> float:
        raise NotImplementedError

    def _open_new(self, tick: int, holding: dict[int, Grasp]) -> None:
        raise NotImplementedError

    def _extra(self, attempt: _Attempt, user: int) -> dict:
        return {}


class _Single(Exercise):
    """retraction (the target's displacement) and stretch_and_hold (the grasped node's)."""

    def _goal_name(self) -> str:
        return "target_displacement_mm" if self.task.name == "retraction" else "stretch_mm"

    def _goal(self) -> float:
        return float(self.criteria[self._goal_name()])

    def _goal_criterion(self, attempt: _Attempt) -> dict:
        name = self._goal_name()
        return _criterion(name, attempt.best, self._goal(), attempt.best >= self._goal())

    def _measure(self, attempt: _Attempt, positions: np.ndarray) -> float:
        node = self.target if self.task.name == "retraction" else attempt.grasps[0].node
        return 1000.0 * math.dist(positions[node].tolist(), self.rest[node].tolist())

    def _open_new(self, tick: int, holding: dict[int, Grasp]) -> None:
        for user, grasp in holding.items():
            if (user,) not in self.open:
                self.open[(user,)] = _Attempt((user,), (grasp,), tick, tick)


class _Lift(Exercise):
    """bimanual_lift: a joint hold of at least ``trainees`` trainees, scored for each."""

    def _goal(self) -> float:
        return self.criteria["lift_mm"]

    def _goal_criterion(self, attempt: _Attempt) -> dict:
        return _criterion("lift_mm", attempt.best, self._goal(), attempt.best >= self._goal())

    def _measure(self, attempt: _Attempt, positions: np.ndarray) -> float:
        node = self.target
        return 1000.0 * (float(positions[node, UP_AXIS]) - float(self.rest[node, UP_AXIS]))

    def _open_new(self, tick: int, holding: dict[int, Grasp]) -> None:
        busy = {u for key in self.open for u in key}
        free = sorted(u for u in holding if u not in busy)
        if len(free) >= self.criteria["trainees"]:
            users = tuple(free)
            self.open[users] = _Attempt(users, tuple(holding[u] for u in users), tick, tick)

    def _extra(self, attempt: _Attempt, user: int) -> dict:
        return {"partners": [u for u in attempt.users if u != user]}
