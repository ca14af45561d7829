"""A session's assessment, computed from the core's state at fixed ticks (issue 19).

The core calls :meth:`Assessor.sample` at every tick that is a multiple of :data:`SAMPLE_TICKS`
(RoomCore.step_physics keeps the tissue's state there, tissue.tick_states, or splits its advance
there), reading only that state, the simulation's contacts, the users' grabs, the room's force
limits and its task. What the core is at those ticks is a function of its
input log, so a replay of the log re-scores the session exactly (docs/decisions/assessment.md).
A sample is taken after the physics reached its tick and before that tick's inputs are applied.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

import wire

from .exercises import Exercise, task_named
from .grasps import Grasp, total_metrics
from .limits import default_limits

if TYPE_CHECKING:
    from tissue.model import State

    from .core import RoomCore
    from .users import User

#: Ticks between samples: 10 at the rooms' 1 kHz is 100 Hz, finer than a hand's tremor.
SAMPLE_TICKS = 10
#: Most points of a user's force series; past it, neighbouring points merge (their maximum).
MAX_SERIES_POINTS = 2000
#: Most breaches the result lists, and most waiting to be taken (each user's count stays exact).
MAX_BREACHES_LISTED = 10_000
#: The largest force a breach event carries (SPEC §7.11's bound).
MAX_BREACH_FORCE_N = float(wire.LIMITS["max_reaction_force_n"])
#: The roles assessed: a trainee always, anyone else while grasping.
ASSESSED_ROLES = ("trainee",)


class ForceSeries:
    """A user's force at every sample, at most MAX_SERIES_POINTS points, each the largest
    force of its span of samples (so a chart keeps every peak); fixed arrays, no growth."""

    def __init__(self) -> None:
        self.ticks = np.zeros(MAX_SERIES_POINTS, dtype=np.int64)
        self.force = np.zeros(MAX_SERIES_POINTS)
        self.count = 0
        self.stride = 1  # samples a point spans
        self._bucket = 0
        self._bucket_tick = 0
        self._bucket_max = 0.0

    def add(self, tick: int, force: float) -> None:
        if self._bucket == 0:
            self._bucket_tick, self._bucket_max = tick, force
        elif force > self._bucket_max:
            self._bucket_max = force
        self._bucket += 1
        if self._bucket < self.stride:
            return
        self._bucket = 0
        self.ticks[self.count] = self._bucket_tick
        self.force[self.count] = self._bucket_max
        self.count += 1
        if self.count == MAX_SERIES_POINTS:
            half = MAX_SERIES_POINTS // 2
            self.ticks[:half] = self.ticks[0::2]
            np.maximum(self.force[0::2], self.force[1::2], out=self.force[:half])
            self.count, self.stride = half, self.stride * 2

    def points(self) -> tuple[list[int], list[float]]:
        ticks, force = self.ticks[: self.count].tolist(), self.force[: self.count].tolist()
        if self._bucket:
            ticks.append(self._bucket_tick)
            force.append(self._bucket_max)
        return ticks, force


class UserRecord:
    """What the assessment keeps of one user."""

    def __init__(self, user: int, name: str, role: str, tick: int) -> None:
        self.user, self.name, self.role = user, name, role
        self.first_tick = tick
        self.grasps: list[Grasp] = []
        self.open: Grasp | None = None
        self.series = ForceSeries()
        self.attempts: list[dict] = []


class Assessor:
    """The assessment of one session of ``core``, from its current tick on."""

    def __init__(self, core: RoomCore) -> None:
        self.physics_hz = float(core.config.physics_hz)
        self.tick_s = core.tick_s
        self.sample_s = SAMPLE_TICKS * core.tick_s
        self.start_tick = self.end_tick = core.tick
        self.rest = core.source.model.node_rest_position
        self.records: dict[int, UserRecord] = {}
        self.default_limits = default_limits(core.source)
        limits = core.force_limits
        self.limit_history = [(core.tick, float(limits.warning_n), float(limits.damage_n))]
        self.breaches: list[wire.ForceBreach] = []
        self._pending: list[wire.ForceBreach] = []
        self.task_name = ""
        self.exercise: Exercise | None = None
        self._source = core.source
        self._users_key: tuple[int, int] = (-1, -1)
        self._users_seen: tuple[User, ...] = ()

    # --- sampling (the physics thread) ---------------------------------------------------------

    def sample(self, core: RoomCore, tick: int, state: State | None = None) -> None:
        """The sample at ``tick`` (a multiple of SAMPLE_TICKS the physics reached): of the
        tissue's ``state`` then, kept in the call that passed it (tissue.tick_states), or
        the live state (None)."""
        self.end_tick = tick
        limits = core.force_limits
        last = self.limit_history[-1]
        if (last[1], last[2]) != (limits.warning_n, limits.damage_n):
            self.limit_history.append((tick, float(limits.warning_n), float(limits.damage_n)))
        if core.task != self.task_name:
            self._change_task(core.task, tick)
        sim = core.sim
        state = sim.state if state is None else state
        holding: dict[int, Grasp] | None = {} if self.exercise is not None else None
        users, changed = self._users(core)
        for user in users:
            record = self.records.get(user.user)
            if record is None:
                if user.role not in ASSESSED_ROLES and user.grab is None:
                    continue
                record = self.records[user.user] = self._new_record(user, tick)
            grasp = record.open
            if grasp is not None and grasp.grab is not user.grab:
                record.open = grasp = None
            if user.grab is not None:
                if grasp is None:
                    grasp = Grasp(len(record.grasps) + 1, user.grab, sim, self.rest, tick)
                    record.grasps.append(grasp)
                    record.open = grasp
                for level, force in grasp.sample(sim, state, tick, self.sample_s, limits):
                    force_n = min(force, MAX_BREACH_FORCE_N)
                    self._breach(wire.ForceBreach(user=user.user, tick=tick, level=level,
                                                  force_n=force_n))  # fmt: skip
                if holding is not None and record.role in ASSESSED_ROLES:
                    holding[user.user] = grasp
            record.series.add(tick, grasp.force if grasp is not None else 0.0)
        if changed:  # a user left since the last sample: its grasp ended
            for user_id, record in self.records.items():
                if record.open is not None and user_id not in core.users:
                    record.open = None
        if self.exercise is not None and holding is not None:
            self._attempts(self.exercise.observe(tick, holding, state.node_position, limits))

    def _users(self, core: RoomCore) -> tuple[tuple[User, ...], bool]:
        """The core's users, copied when they change, and whether they did since the last
        sample: a join comes on the event loop while the physics thread samples
        (rooms.room.Room.join), and must not change the dict this loops over; no copy otherwise
        (a held grasp allocates nothing per sample). A join gives a user a new number and a
        leave shortens the dict, so the pair of them changes whenever the users do."""
        key = (core.next_user, len(core.users))
        if key == self._users_key:
            return self._users_seen, False
        self._users_key, self._users_seen = key, tuple(core.users.values())
        return self._users_seen, True

    def _new_record(self, user: User, tick: int) -> UserRecord:
        """The record of ``user``, first seen at the sample of ``tick``, from its first sample
        after its join. A join is applied at once, at the tick the running physics call started
        from (rooms.room.Room.join), so the samples that call took before it came missed a
        user its replay counts from there: a trainee's are its force 0 (no grab yet: requests
        wait for a boundary). An observer is recorded from its first grab, in both."""
        if user.role not in ASSESSED_ROLES:
            return UserRecord(user.user, user.name, user.role, tick)
        since = max(user.joined_tick, self.start_tick)
        first = min(tick, (since // SAMPLE_TICKS + 1) * SAMPLE_TICKS)
        record = UserRecord(user.user, user.name, user.role, first)
        for missed in range(first, tick, SAMPLE_TICKS):
            record.series.add(missed, 0.0)
        return record

    def _breach(self, breach: wire.ForceBreach) -> None:
        if len(self._pending) < MAX_BREACHES_LISTED:  # bounded when no one takes them (a re-score)
            self._pending.append(breach)
        if len(self.breaches) < MAX_BREACHES_LISTED:
            self.breaches.append(breach)

    def _change_task(self, name: str, tick: int) -> None:
        if self.exercise is not None:
            self._attempts(self.exercise.finish(tick))
        self.task_name = name
        self.exercise = (
            Exercise.make(task_named(name), self._source, self.tick_s, self.sample_s)
            if name
            else None
        )

    def _attempts(self, finished: list) -> None:
        for attempt in finished:
            record = self.records[attempt.user]
            record.attempts.append(self._attempt(len(record.attempts) + 1, attempt, False))

    def _attempt(self, number: int, attempt, still_open: bool) -> dict:
        return {
            "number": number, "task": attempt.task,
            "start_s": self._time(attempt.start_tick), "end_s": self._time(attempt.end_tick),
            "passed": all(c["passed"] for c in attempt.criteria), "open": still_open,
            "criteria": attempt.criteria, **attempt.extra,
        }  # fmt: skip

    # --- what the shell takes ------------------------------------------------------------------

    def take_breaches(self) -> list[wire.ForceBreach]:
        """The upward crossings since the last call, in order (the shell sends them to
        everyone, SPEC §7.11)."""
        pending, self._pending = self._pending, []
        return pending

    def _time(self, tick: int) -> float:
        return (tick - self.start_tick) * self.tick_s

    def result(self) -> dict:
        """The assessment so far (docs/assessment.md has its schema). An attempt still going
        is evaluated as if it ended now, marked ``"open": true``; the session may go on."""
        _, warning_n, damage_n = self.limit_history[-1]
        open_attempts = self.exercise.open_attempts(self.end_tick) if self.exercise else []
        trainees = [self._user_result(r, open_attempts) for r in self.records.values()]
        task = None
        if self.task_name:
            task = task_named(self.task_name).describe(self._source)
        return {
            "physics_hz": self.physics_hz,
            "sample_hz": 1.0 / self.sample_s,
            "start_tick": self.start_tick,
            "end_tick": self.end_tick,
            "duration_s": self._time(self.end_tick),
            "limits": self._limits(warning_n, damage_n),
            "limit_changes": [
                {"time_s": self._time(t), "warning_n": w, "damage_n": d}
                for t, w, d in self.limit_history
            ],
            "task": task,
            "trainees": trainees,
            "breaches": [
                {"user": b.user, "tick": b.tick, "time_s": self._time(b.tick), "level": b.level,
                 "force_n": b.force_n}
                for b in self.breaches
            ],
        }  # fmt: skip

    def _limits(self, warning_n: float, damage_n: float) -> dict:
        default = self.default_limits
        same = (warning_n, damage_n) == (default.warning_n, default.damage_n)
        source = default.source if same else "set for this room by its instructor"
        return {"warning_n": warning_n, "damage_n": damage_n, "source": source}

    def _user_result(self, record: UserRecord, open_attempts: list) -> dict:
        grasps = []
        for grasp in record.grasps:
            metrics = grasp.metrics(self.sample_s)
            grasps.append(
                {
                    "number": grasp.number,
                    "start_s": self._time(grasp.start_tick),
                    "end_s": self._time(grasp.end_tick),
                    "node": grasp.node,
                    **metrics,
                }
            )
        ticks, force = record.series.points()
        attempts = list(record.attempts)
        for attempt in open_attempts:
            if attempt.user == record.user:
                attempts.append(self._attempt(len(attempts) + 1, attempt, True))
        return {
            "user": record.user, "name": record.name, "role": record.role,
            "metrics": total_metrics(record.grasps, self.sample_s),
            "grasps": grasps,
            "attempts": attempts,
            "force_series": {"t_s": [self._time(t) for t in ticks], "force_n": force},
        }  # fmt: skip
