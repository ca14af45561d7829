"""A room's settings: its rates, physics and the limits it enforces on its clients.

Every limit is a named field with a default; :class:`web.settings.Settings` fills them from the
environment for a whole server, and ``POST /api/rooms`` sets the per-room ones (rates, depth,
material).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

import wire
from tissue.depth import AdaptiveDepth
from tissue.materials import Material

from .exercises import task_named

DEPTH_POLICIES = ("fixed", "adaptive")

#: The adaptive depth policy's default table, as fractions of the room's largest depth against
#: the contact force (N). Calibrating (tissue.depth) takes static solves, seconds to minutes on a
#: large organ, so a room does not do it when it is created; this table follows the shape of the
#: paper's calibration curve (depth grows with force, then saturates). What it does: small
#: forces get shallower regions, so fewer nodes at a larger field error than the fixed depth
#: with the same nodes; it meets no field budget, and no budget-driven policy earns nodes over a
#: fixed depth, so "fixed" stays the default (docs/decisions/adaptive-depth.md).
ADAPTIVE_FORCES_N = (0.005, 0.02, 0.1, 0.5)
ADAPTIVE_DEPTH_FRACTIONS = (0.3, 0.5, 0.75, 1.0)


@dataclass(frozen=True)
class RoomConfig:
    """Everything a room is told when it is created.

    Rates and physics:
        physics_hz: nominal physics rate, Hz: simulated time advances 1/physics_hz per tick
            (the wire's ``tick``); the engine substeps inside at its stable step.
        cycle_hz: how often the loop applies requests and advances, Hz (each cycle advances
            physics_hz/cycle_hz ticks, fewer around a send: rooms.schedule). Requests are applied
            at cycle boundaries.
        send_hz: state frames to each client, Hz.
        stats_hz: ``stats`` messages to observers and instructors, Hz.
        depth_policy / depth: "fixed" n, or "adaptive" (the default table above, at most depth).
            A region past tissue.lifecycle.WHOLE_BODY_FRACTION of the free nodes is the whole
            body: one contact at fixed 5 on top near the middle is the whole body on the 12×6×12
            box and the liver, a 586-node region on the paper box (errors and the choice of
            the default: docs/decisions/adaptive-depth.md).
        material: the springs' material.
        force_warning_n / force_damage_n: the force limits a trainee's reaction force is
            assessed against, N (SPEC §6.15; the assessment, issue 19); None (both): the
            organ's defaults (rooms.limits). task: the exercise the room carries ("" for none,
            else one of rooms.exercises.TASKS).
        max_catch_up_s: how far behind (s) the loop may fall and still catch up (cycles back to
            back); past that it drops the debt (the achieved physics rate shows it).
        ticks_per_wake: the most ticks one physics call advances when the loop wakes only for
            its sends and its inputs (rooms.schedule; docs/decisions/room-wakes.md); 0: the
            loop wakes every cycle.
        max_steps_per_s: engine steps per simulated second the material's stable step may need
            (RoomCore.check_step_rate); a material past it is refused (docs/decisions/
            hardening.md: the stomach phantom needs 3000).

    Locks: lock_radius_m (nodes within this rest distance of a contact are leased with it),
        lease_timeout_s (a grab with no drag, push or grab for this long expires).
    Deltas: delta_threshold_m (a node is sent when it moved more than this per axis from what
        the client holds; None: half a quantum), observer_threshold_m (the same for observers,
        at least delta_threshold_m: what they can see, rooms.watch; 0: every change),
        box_margin_m (quantisation box of displacements, ± this), quantised (send the quantised
        form).
    Clients: max_users, max_queue_messages (control messages waiting for a client's socket),
        stale_frame_s (a client whose state frame has waited this long gets one fresh snapshot
        in place of its waiting frames, rooms.clients; at or above too_slow_s: never),
        too_slow_s (a client whose state frame, that snapshot included, has waited this long is
        closed with 4007), roster_interval_s (the changes of membership are told to each
        client in one ``roster`` at most this often, and before any event to everyone: SPEC
        §7.5, rooms.roster; 0: at every send),
        resume_grace_s (a dropped client may rejoin as itself this long), rate_limit_per_s and
        rate_burst (token bucket of requests), rate_strikes and rate_strike_window_s (more
        requests refused for rate than rate_strikes within rate_strike_window_s close the
        connection with 4000: SPEC §6.14, rooms.refusals), bad_frame_strikes (undecodable
        frames before close 4000).
        Per kind, on top (SPEC §6.14; one client's grab storm reached every watcher's queue,
        issue 16): grab_rate_per_s / grab_burst (grab and release), drag_rate_per_s /
        drag_burst (drag and push), ping_rate_per_s / ping_burst.
    Failures: max_engine_failures (cycles in a row whose engine fails before the room freezes
        itself and tells everyone why, rooms.failures).
    Materials: material_thread_min_nodes (a set_material on a body this large or larger has
        its model made on a thread before it enters the inbox: rooms.material_changes).
    Idle: idle_poll_s (an idle room, rooms.room.Room.idle, wakes on its next input, and at
        least this often for its wall-time deadlines: a dropped user's grace, the stats).
    """

    physics_hz: float = 1000.0
    # 4 ms cycles: real time matters more than 5 ms of latency (docs/decisions/room-cycle.md)
    cycle_hz: float = 250.0
    send_hz: float = 30.0
    stats_hz: float = 1.0
    depth_policy: str = "fixed"
    depth: int = 5
    material: Material = field(default_factory=Material)
    force_warning_n: float | None = None
    force_damage_n: float | None = None
    task: str = ""
    max_catch_up_s: float = 0.25
    # A send period at 30 Hz and 1 kHz is 33-34 ticks: one call covers it (room-wakes.md).
    ticks_per_wake: int = 40
    max_steps_per_s: float = 50_000.0
    lock_radius_m: float = 0.0
    lease_timeout_s: float = 30.0
    delta_threshold_m: float | None = None
    observer_threshold_m: float = 50e-6
    box_margin_m: float = 0.05
    quantised: bool = True
    # SPEC §3: a room takes up to the protocol's max_users (a server may set fewer).
    max_users: int = int(wire.LIMITS["max_users"])
    max_queue_messages: int = 512
    stale_frame_s: float = 1.0
    too_slow_s: float = 3.0
    # A class of 300 joining at once was 32,000 user_joined each way (docs/performance/abuse.md)
    roster_interval_s: float = 0.25
    resume_grace_s: float = 10.0
    rate_limit_per_s: float = 200.0
    rate_burst: float = 400.0
    rate_strikes: int = 200
    rate_strike_window_s: float = 5.0
    bad_frame_strikes: int = 20
    grab_rate_per_s: float = 10.0
    grab_burst: float = 20.0
    drag_rate_per_s: float = 125.0
    drag_burst: float = 125.0
    ping_rate_per_s: float = 125.0
    ping_burst: float = 125.0
    idle_poll_s: float = 1.0
    max_engine_failures: int = 10
    material_thread_min_nodes: int = 10_000

    def __post_init__(self) -> None:
        for name in ("physics_hz", "cycle_hz", "send_hz", "stats_hz"):
            value = getattr(self, name)
            if not 0 < value <= 1e5:
                raise ValueError(f"{name}: expected a rate in (0, 1e5] Hz, got {value!r}")
        if self.cycle_hz > self.physics_hz:
            object.__setattr__(self, "cycle_hz", self.physics_hz)
        if self.send_hz > self.cycle_hz:  # one send a cycle at most: the welcome says so (§7.1)
            object.__setattr__(self, "send_hz", self.cycle_hz)
        if self.depth_policy not in DEPTH_POLICIES:
            raise ValueError(
                f"depth_policy: expected one of {DEPTH_POLICIES}, got {self.depth_policy!r}"
            )
        if not 1 <= int(self.depth) <= 64 or int(self.depth) != self.depth:
            raise ValueError(f"depth: expected an integer in 1..64, got {self.depth!r}")
        for name in ("delta_threshold_m", "observer_threshold_m"):
            value = getattr(self, name)
            if value is not None and not 0 <= value <= self.box_margin_m:
                raise ValueError(
                    f"{name}: expected a distance in [0, box_margin_m = {self.box_margin_m}] m,"
                    f" got {value!r}"
                )
        warning_n, damage_n = self.force_warning_n, self.force_damage_n
        if warning_n is not None and damage_n is not None:
            check_force_limits(warning_n, damage_n)
        elif warning_n is not None or damage_n is not None:
            raise ValueError("force_warning_n and force_damage_n: expected both or neither")
        if self.task:
            task_named(self.task)
        failures = self.max_engine_failures
        if int(failures) != failures or failures < 1:
            raise ValueError(f"max_engine_failures: expected an integer ≥ 1, got {failures!r}")
        if int(self.rate_strikes) != self.rate_strikes or self.rate_strikes < 1:
            raise ValueError(f"rate_strikes: expected an integer ≥ 1, got {self.rate_strikes!r}")
        if not 0 < self.rate_strike_window_s <= 3600:
            raise ValueError(f"rate_strike_window_s: expected seconds in (0, 3600], "
                             f"got {self.rate_strike_window_s!r}")  # fmt: skip
        if self.material_thread_min_nodes < 0:
            raise ValueError("material_thread_min_nodes: expected >= 0 nodes, got "
                             f"{self.material_thread_min_nodes!r}")  # fmt: skip
        wake = self.ticks_per_wake
        if int(wake) != wake or wake < 0:
            raise ValueError(f"ticks_per_wake: expected an integer ≥ 0, got {wake!r}")
        if not 0 <= self.roster_interval_s <= 60:
            raise ValueError(
                f"roster_interval_s: expected seconds in [0, 60], got {self.roster_interval_s!r}"
            )
        limit = wire.LIMITS["max_users"]  # SPEC §4: the welcome lists every user
        if not 1 <= self.max_users <= limit:
            raise ValueError(f"max_users: expected 1..{limit}, got {self.max_users!r}")

    @property
    def ticks_per_cycle(self) -> int:
        """Physics ticks (1/physics_hz each) one loop cycle advances."""
        return max(1, round(self.physics_hz / self.cycle_hz))

    def with_changes(self, **changes) -> RoomConfig:
        return replace(self, **changes)


def check_force_limits(warning_n: float, damage_n: float) -> None:
    """ValueError unless 0 < warning_n <= damage_n <= the wire's max_force_n (SPEC §6.15)."""
    top = float(wire.LIMITS["max_force_n"])
    if not 0 < warning_n <= damage_n <= top:
        raise ValueError(
            f"force limits: expected 0 < warning_n <= damage_n <= {top:g} N,"
            f" got warning_n {warning_n!r}, damage_n {damage_n!r}"
        )


def adaptive_policy(depth: int) -> AdaptiveDepth:
    """The default adaptive table (above) scaled to at most ``depth``."""
    depths = [max(1, round(depth * f)) for f in ADAPTIVE_DEPTH_FRACTIONS]
    return AdaptiveDepth(forces=ADAPTIVE_FORCES_N, depths=tuple(np.maximum.accumulate(depths)))


def depth_policy(policy: str, depth: int) -> int | AdaptiveDepth:
    return adaptive_policy(int(depth)) if policy == "adaptive" else int(depth)
