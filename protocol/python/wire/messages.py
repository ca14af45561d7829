"""Control messages as dataclasses, one per ``type`` (SPEC §6 client → server, §7 server → client).

Field names, order and units follow the field tables of ``codes.json``; a test checks that every
class here has exactly its table's fields. Physical fields carry their SI unit in the name
(``target_m``, ``force_n``). Values are plain Python: ``int``, ``float``, ``str``, ``bool``,
tuples for vectors and lists of numbers, nested dataclasses for objects. The classes do not
validate on construction; :func:`wire.encode_control` does, with the same checks as decoding.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from .objects import (
    ClientStats,
    Departure,
    ForceLimits,
    Material,
    Organ,
    Settings,
    User,
    UserForce,
    Vec3,
)


@dataclass(frozen=True, kw_only=True)
class Message:
    """Base of every control message; ``type`` is the wire name."""

    type: ClassVar[str] = ""


# Client → server (SPEC §6). Every request carries ``seq``, the client's sequence number.


@dataclass(frozen=True, kw_only=True)
class Join(Message):
    """SPEC §6.1: enter ``room`` with ``role``; ``protocol`` is the client's version."""

    type: ClassVar[str] = "join"
    seq: int
    room: str
    role: str
    credentials: str
    protocol: int
    client: str
    resume_token: str | None = None


@dataclass(frozen=True, kw_only=True)
class Grab(Message):
    """SPEC §6.2: grab ``node``, or the surface point ``barycentric`` of ``triangle``."""

    type: ClassVar[str] = "grab"
    seq: int
    node: int | None = None
    triangle: int | None = None
    barycentric: Vec3 | None = None


@dataclass(frozen=True, kw_only=True)
class Drag(Message):
    """SPEC §6.3: move the grab's tool target to ``target_m`` (world frame, m)."""

    type: ClassVar[str] = "drag"
    seq: int
    target_m: Vec3


@dataclass(frozen=True, kw_only=True)
class Push(Message):
    """SPEC §6.4: apply ``force_n`` (N) at the grabbed contact."""

    type: ClassVar[str] = "push"
    seq: int
    force_n: Vec3


@dataclass(frozen=True, kw_only=True)
class Release(Message):
    """SPEC §6.5: end this client's grab."""

    type: ClassVar[str] = "release"
    seq: int


@dataclass(frozen=True, kw_only=True)
class Ping(Message):
    """SPEC §6.6: ``time_s`` is the client's clock, echoed in ``pong``."""

    type: ClassVar[str] = "ping"
    seq: int
    time_s: float


@dataclass(frozen=True, kw_only=True)
class Ack(Message):
    """SPEC §6.7: the client holds state frame ``frame``; deltas may be based on it."""

    type: ClassVar[str] = "ack"
    seq: int
    frame: int


@dataclass(frozen=True, kw_only=True)
class Freeze(Message):
    """SPEC §6.8 (instructor): stop the simulation clock at the next tick."""

    type: ClassVar[str] = "freeze"
    seq: int


@dataclass(frozen=True, kw_only=True)
class Resume(Message):
    """SPEC §6.8 (instructor): restart the simulation clock."""

    type: ClassVar[str] = "resume"
    seq: int


@dataclass(frozen=True, kw_only=True)
class Reset(Message):
    """SPEC §6.9 (instructor): return every node to rest, end every grab."""

    type: ClassVar[str] = "reset"
    seq: int


@dataclass(frozen=True, kw_only=True)
class SetMaterial(Message):
    """SPEC §6.10 (instructor): replace the room's material at the next tick."""

    type: ClassVar[str] = "set_material"
    seq: int
    material: Material


@dataclass(frozen=True, kw_only=True)
class SetDepth(Message):
    """SPEC §6.11 (instructor): penetration depth ``policy``; ``depth`` fixed or maximum."""

    type: ClassVar[str] = "set_depth"
    seq: int
    policy: str
    depth: int


@dataclass(frozen=True, kw_only=True)
class SetAssessment(Message):
    """SPEC §6.15 (instructor): the room's force limits and exercise (``task``, "" none)."""

    type: ClassVar[str] = "set_assessment"
    seq: int
    force_limits: ForceLimits
    task: str


@dataclass(frozen=True, kw_only=True)
class ReplayPlay(Message):
    """SPEC §6.16 (replay rooms): play from the current tick at the current speed."""

    type: ClassVar[str] = "replay_play"
    seq: int


@dataclass(frozen=True, kw_only=True)
class ReplayPause(Message):
    """SPEC §6.16 (replay rooms): stop at the current tick."""

    type: ClassVar[str] = "replay_pause"
    seq: int


@dataclass(frozen=True, kw_only=True)
class ReplaySeek(Message):
    """SPEC §6.16 (replay rooms): go to ``tick``, within the recording."""

    type: ClassVar[str] = "replay_seek"
    seq: int
    tick: int


@dataclass(frozen=True, kw_only=True)
class ReplaySpeed(Message):
    """SPEC §6.16 (replay rooms): play at ``speed`` times real time, 0.25 to 8."""

    type: ClassVar[str] = "replay_speed"
    seq: int
    speed: float


@dataclass(frozen=True, kw_only=True)
class ReleaseUser(Message):
    """SPEC §6.12 (instructor): end ``user``'s grab."""

    type: ClassVar[str] = "release_user"
    seq: int
    user: int


@dataclass(frozen=True, kw_only=True)
class RemoveUser(Message):
    """SPEC §6.13 (instructor): disconnect ``user`` (close code 4004)."""

    type: ClassVar[str] = "remove_user"
    seq: int
    user: int
    reason: str | None = None


# Server → client (SPEC §7). ``seq`` here echoes the request a message answers.


@dataclass(frozen=True, kw_only=True)
class Welcome(Message):
    """SPEC §7.1: the JSON part of the binary welcome frame (geometry travels beside it)."""

    type: ClassVar[str] = "welcome"
    seq: int
    client_id: int
    room: str
    role: str
    protocol: int
    tick: int
    settings: Settings
    users: list[User] = field(default_factory=list)
    resume_token: str
    organ: Organ


@dataclass(frozen=True, kw_only=True)
class Pong(Message):
    """SPEC §7.4: answers ``ping``; ``time_s`` echoed, ``server_time_s`` the room clock, s."""

    type: ClassVar[str] = "pong"
    seq: int
    time_s: float
    server_time_s: float


@dataclass(frozen=True, kw_only=True)
class Error(Message):
    """SPEC §7.3: a refused request; ``seq`` is its sequence number or None when unreadable."""

    type: ClassVar[str] = "error"
    seq: int | None
    code: str
    message: str
    supported_versions: tuple[int, ...] | None = None
    location: str | None = None  # with code "moved": where the room is served (SPEC §1.7)


@dataclass(frozen=True, kw_only=True)
class Roster(Message):
    """SPEC §7.5: the users who ``joined`` and ``left`` the room since what the client was last
    told (its welcome or its previous roster); a receiver applies ``joined``, then ``left``."""

    type: ClassVar[str] = "roster"
    joined: list[User] = field(default_factory=list)
    left: list[Departure] = field(default_factory=list)


@dataclass(frozen=True, kw_only=True)
class GrabGranted(Message):
    """SPEC §7.6: ``user``'s grab request ``seq`` holds contact ``node`` from ``tick``."""

    type: ClassVar[str] = "grab_granted"
    user: int
    seq: int
    node: int
    tick: int


@dataclass(frozen=True, kw_only=True)
class GrabRefused(Message):
    """SPEC §7.6: ``user``'s grab request ``seq`` was refused with error ``code``."""

    type: ClassVar[str] = "grab_refused"
    user: int
    seq: int
    code: str
    holder: int | None = None


@dataclass(frozen=True, kw_only=True)
class GrabEnded(Message):
    """SPEC §7.6: ``user``'s grab ended at ``tick`` for ``reason``."""

    type: ClassVar[str] = "grab_ended"
    user: int
    reason: str
    tick: int


@dataclass(frozen=True, kw_only=True)
class Lock(Message):
    """SPEC §7.7: ``user`` now holds (``held``) or no longer holds the locks on ``nodes``."""

    type: ClassVar[str] = "lock"
    user: int
    held: bool
    nodes: tuple[int, ...]


@dataclass(frozen=True, kw_only=True)
class RoomChanged(Message):
    """SPEC §7.8: request ``seq`` of ``user`` changed the room at ``tick``; new ``settings``."""

    type: ClassVar[str] = "room_changed"
    user: int
    seq: int
    change: str
    tick: int
    settings: Settings


@dataclass(frozen=True, kw_only=True)
class Force(Message):
    """SPEC §7.9: the reaction force ``force_n`` (N) on ``user``'s tool at ``tick``."""

    type: ClassVar[str] = "force"
    user: int
    tick: int
    force_n: Vec3


@dataclass(frozen=True, kw_only=True)
class Forces(Message):
    """SPEC §7.9: every grabbing user's reaction force at ``tick``, for observers and
    instructors, one message per send."""

    type: ClassVar[str] = "forces"
    tick: int
    forces: list[UserForce] = field(default_factory=list)


@dataclass(frozen=True, kw_only=True)
class ForceBreach(Message):
    """SPEC §7.11: ``user``'s reaction force rose to ``force_n`` (N), past the room's
    ``level`` limit, at ``tick``."""

    type: ClassVar[str] = "force_breach"
    user: int
    tick: int
    level: str
    force_n: float


@dataclass(frozen=True, kw_only=True)
class Replay(Message):
    """SPEC §7.12: where a replay room's playback is: ``tick`` in [start_tick, end_tick],
    playing or not at ``speed``; the recorded hashes matched up to ``checked_tick``, and first
    failed at ``mismatch_tick`` (None: none failed); ``truncated``: the recording has no end."""

    type: ClassVar[str] = "replay"
    tick: int
    start_tick: int
    end_tick: int
    playing: bool
    speed: float
    checked_tick: int
    mismatch_tick: int | None
    truncated: bool


@dataclass(frozen=True, kw_only=True)
class Stats(Message):
    """SPEC §7.10: room figures for observers: tick time ms, physics Hz, active nodes, bytes/s."""

    type: ClassVar[str] = "stats"
    tick: int
    time_s: float
    tick_ms: float
    physics_hz: float
    active_nodes: int
    bytes_out_per_s: float
    clients: list[ClientStats] = field(default_factory=list)


MESSAGE_CLASSES: dict[str, type[Message]] = {
    cls.type: cls
    for cls in (
        Join, Grab, Drag, Push, Release, Ping, Ack, Freeze, Resume, Reset, SetMaterial, SetDepth,
        SetAssessment, ReplayPlay, ReplayPause, ReplaySeek, ReplaySpeed, ReleaseUser,
        RemoveUser, Welcome, Pong, Error, Roster, GrabGranted, GrabRefused,
        GrabEnded, Lock, RoomChanged, Force, Forces, ForceBreach, Replay, Stats,
    )
}  # fmt: skip
