"""The server's settings: every limit one named field with a default, overridable from the
environment as ``SOFTROOM_<FIELD>`` (``SOFTROOM_SEND_HZ=60``).

The room fields (rates, depth, locks, client limits) are :class:`rooms.RoomConfig`'s own, read
from the environment by its field names, types and defaults (``settings.room``); a room created
over REST may change its rates, depth and material (:meth:`Settings.room_config`).
"""

from __future__ import annotations

import dataclasses
import functools
import os
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import wire
from organs.settings import DEFAULT_MAX_EXTENT_M, DEFAULT_MIN_EXTENT_M, MeshLimits
from rooms import RoomConfig
from store import StoreLimits

from .collector import FullCollectionPolicy
from .physics_placement import (
    INLINE_PHYSICS_S,
    INLINE_SHARE,
    INLINE_WHEN_SLOW_S,
    SLOW_HANDOFF_S,
    PlacementLimits,
)

PREFIX = "SOFTROOM_"
#: RoomConfig fields not read from the environment: a room's material, force limits and
#: exercise are its organ's and its creator's (POST /api/rooms, SPEC §6.10, §6.15).
NOT_FROM_ENVIRONMENT = frozenset({"material", "force_warning_n", "force_damage_n", "task"})
#: The least a room's summary may be bounded to: its figures without clients and users fit.
MIN_ROOM_SUMMARY_BYTES = 4096
#: The most worker processes one ``softroom serve`` starts (each holds its own interpreter).
MAX_WORKERS = 64
_TRUE, _FALSE = ("1", "true", "yes"), ("0", "false", "no")


@dataclass(frozen=True)
class Settings:
    """Server settings. Units are in the names; ``room`` holds the room defaults.

    host, port: where ``softroom serve`` listens.
    demo_room: start with a room called ``demo_room_id`` on ``demo_phantom`` ("" for none).
    max_rooms: rooms one process holds open.
    data_dir: the data directory (store.datadir: the database and uploaded bodies).
    database_url: a database other than the data directory's SQLite file, as an SQLAlchemy URL
        (``postgresql+psycopg://user:password@host/db``; "" for SQLite; issue 21). The uploaded
        bodies stay in the data directory.
    redis_url: the room directory and worker presence in this Redis (``redis://host:6379/0``,
        shared by several machines; "" for the database's own tables; issue 21, package
        directory, docs/decisions/room-directory.md).
    lease_ttl_s: a worker owns a room for this long past its last renewal; lease_renew_s: how
        often it renews (several renewals fit in a lease, so one missed heartbeat keeps the room).
    worker_presence_ttl_s: a worker counts as alive this long past its last heartbeat, and
        the summaries of its rooms it published (their users and figures, for the room lists
        and figures of every worker) are shown this long.
    room_summary_max_bytes: the most JSON one room's summary may take in the directory; a
        bigger one drops its per-client figures, then its users (web.summaries).
    lease_margin_s: a worker stops a room by itself this long before its lease would run out
        on its own clock without a renewal (the directory unreachable, or the worker stalled:
        docs/decisions/store-outage.md).
    store_outage_queue_bytes: while the database cannot be reached, rooms' newest checkpoints
        and their recordings' chunks wait in memory up to this many bytes in all; past it a room
        says it is not saved and its recording gets a gap (docs/decisions/store-outage.md).
    store_connect_timeout_s: how long connecting to the database may take.
    store_statement_timeout_s: how long one statement may run (PostgreSQL).
    store_retry_s: how often the writer tries a database that could not be reached.
    public_url: the address links carry (``https://sim.example.org``; "" for
        http://host:port).
    workers: worker processes ``softroom serve`` runs (0: the machine's cores; 1: one process
        as before issue 21; docs/decisions/workers.md). worker_id: this worker's name in the
        room directory ("" for host-port-pid). worker_url: the address this worker's clients
        reach it at, what a ``moved`` answer carries (SPEC §1.7; "" for http://host:port;
        ``{worker}`` is replaced by the worker's index, ``{port}`` by its port). internal_url:
        where the other workers forward REST to it (the same placeholders; "" for
        http://host:port, loopback when host is every address).
        worker_restart_s: a worker that died is started again after this long.
        forward_timeout_s: how long a REST request forwarded to another worker may take (an
        upload's build included: web.forwarding).
    xapi_base: the IRI our xAPI activities and extensions are named under ("" for
        public_url's ``/xapi``; web.reports_api, docs/decisions/reports.md).
    xapi_homepage: the homePage of the xAPI actors' accounts ("" for public_url).
    checkpoint_interval_s: a room that changed is checkpointed at least this often; a crash
        loses at most this much (docs/decisions/durable-rooms.md).
    record_hash_interval_s, record_keyframe_interval_s: a room's recorded session takes a state
        hash at the first cycle boundary after each of these of room time, and a keyframe
        (docs/decisions/recording.md); record_max_chunk_inputs: inputs after which a chunk is
        written anyway (a frozen room's requests).
    capture_thread_min_nodes: a room's checkpoint or recorded mark of a body this large or
        larger is copied on a thread while its loop waits, so the event loop does not; a smaller
        one costs less than the hop (web.keeper; figures: docs/performance/abuse.md, session 32).
    restart_grace_s: after a restart, how long a room keeps its users for their clients to
        reconnect and resume.
    room_idle_close_s: a room with no client connected this long is closed (its state kept;
        its instructor may reopen it).
    max_open_rooms_per_instructor: rooms one instructor may have open at once.
    max_server_nodes: the nodes every open room's body holds together; a room past it is
        refused (what a node costs in memory: docs/decisions/durable-rooms.md).
    replay_linger_s: a replay room closes this long after its last watcher left (or after it
        was opened, if no one joins); replay_max_lag_s: how far behind a replay that cannot
        keep up with its speed falls before it drops the debt (docs/decisions/replay-room.md).
    join_timeout_s, idle_timeout_s: SPEC §1.5 (close 4002, 4008).
    max_messages_before_join: messages a connection may send before its join (pings answered,
        other requests refused not_joined); one more → close 4000 (SPEC §1.5).
    max_text_bytes: a text frame's limit (SPEC §1.3; larger → error too_large, close 4009).
    max_frame_bytes: any frame the WebSocket layer accepts at all (beyond → close 1009).
    ws_compression: offer permessage-deflate. Off by default: profiled with 10 trainees on the
        30×15×30 box, compressing every client's binary deltas took a fifth of the server's
        CPU, which the physics needs more than the link needs the bytes (quantised deltas are
        already ≤ 10 bytes a node).
    max_connections, max_connections_per_ip: open TCP connections in all and from one address
        (beyond → 503 and closed; web.guard). One address may be a whole class behind a NAT.
    http_head_timeout_s: a request head must be complete this long after the connection opened
        or its last response (else closed); http_body_timeout_s: a body, after its head.
    http_keep_alive_s: an idle kept-alive connection is closed after this long.
    max_head_bytes: a request head's limit (h11; beyond → 400).
    ws_close_timeout_s: how long the close of a connection that never joined waits for the
        client's answer before the socket is dropped (web.guard); also how long a stopping
        server waits for its rooms' close frames to go out, and how long a peer that sends
        on past ``ws_read_ahead_bytes`` after the server's close has to read it
        (web.frame_reader).
    ws_read_ahead_bytes: a socket's received messages (text in characters) queued and not yet
        taken by the app before its reading pauses (web.frame_reader; at least 1: 1 pauses
        after every message, as uvicorn does).
    join_burst, join_rate_per_s: joins into one room let through at once, then a second; a
        join over the pace waits its turn inside its join deadline, and one whose turn comes
        after it is closed 4002 (web.join_gate).
    accept_lag_s, accepts_per_probe, accept_probe_s, accept_wait_max_s: a new connection is
        read at once only while the event loop lags by at most accept_lag_s (measured by a
        probe timer every accept_probe_s) and fewer than accepts_per_probe have been let in
        since the last probe; else it waits its turn, at most accept_wait_max_s (and at most a
        quarter of join_timeout_s, which the wait counts against; web.accept_pace,
        docs/decisions/accept-pace.md).
    accepts_per_pass: connections accepted from the kernel's queue in one pass of the event
        loop (asyncio accepts up to its server's backlog a pass, and each then costs its
        transport in the next; the kernel's queue stays listening.LISTEN_BACKLOG long).
    joins_per_pass, ends_per_pass: joins whose welcome and snapshot are made, and joined
        connections ended (the room's leave, the sender's end, the ASGI stack's), in one pass of
        the event loop; the others wait for a later pass (web.pass_budget).
    full_collection_check_s, full_collection_growth, full_collection_min_objects,
        full_collection_wait_s: a server that froze its start's heap collects the oldest
        generation itself: due once it has grown by full_collection_growth of what the last
        full collection left and by at least full_collection_min_objects objects, looked at
        every full_collection_check_s; a due collection waits until half that growth has been
        freed again (the class has left) and then runs if what is left is still as much growth,
        or runs full_collection_wait_s after it became due (web.collector,
        docs/decisions/full-collections.md).
    allowed_origins: comma-separated origins (``https://school.example``, or "*") whose pages
        may open sockets and change rooms besides the server's own and ``public_url``'s
        (web.origins).
    max_upload_bytes: a mesh upload's limit (larger → 413).
    log_interval_s: a repeated log line (a failing room cycle, a broken request) is written once
        per this interval with the count held back (web.logs).
    inline_physics_s: a room's physics call expected (from its measured CPU per tick) to take
        less than this runs in line on the event loop, not in the room's thread, whose handoff
        costs the loop more (web.physics_placement).
    slow_handoff_s, inline_when_slow_s, inline_share: while a room's hand-offs to its thread
        wait more than slow_handoff_s on average, its calls expected under inline_when_slow_s
        run in line too, within inline_share of the loop's time over all rooms (0: never;
        web.physics_placement, docs/decisions/physics-placement.md).
    upload_timeout_s, upload_memory_bytes: a mesh is loaded in a child process with this much
        time and address space; past either it is killed and the request gets a 4xx.
    build_timeout_s, build_memory_bytes: a lattice room's body is built in a child process with
        this much time and address space (web.builder_process); past either it is killed and
        the request gets a 4xx (413 for memory). The time is wall time and the child is niced:
        four 64³ lattices at once took 80–90 s on a 2-core host at load 15 (2 s alone, idle).
        build_child_min_nodes: a smaller lattice is
        built on a thread of the server instead (a child's start costs more than its build).
    max_body_overhead_bytes: what a request body may carry beyond ``max_upload_bytes`` (an
        upload's other form fields and boundaries); a longer body is refused with 413 before
        it is read (web.body_limit).
    max_lattice_nodes: the largest lattice a room may ask for.
    max_name_bytes: a person's name on an invitation (at most the wire's max_name_bytes).
    max_room_invitations: invitations one room may have (a class link enrols within it).
    max_batch_invitations: names in one batch of invitations.
    mesh_min_extent_m, mesh_max_extent_m: an uploaded mesh's smallest and largest bounding-box
        side (organs.settings.MeshLimits; beyond → 422). Its triangles and coordinates are held
        to the protocol's max_triangles and max_coordinate_m (SPEC §3).
    room: the defaults of every room (:class:`rooms.RoomConfig`).
    """

    host: str = "127.0.0.1"
    port: int = 8000
    demo_room_id: str = "demo"
    demo_phantom: str = "paper-box"
    max_rooms: int = 32
    data_dir: str = "softroom-data"
    database_url: str = ""
    redis_url: str = ""
    lease_ttl_s: float = 5.0
    lease_renew_s: float = 1.0
    worker_presence_ttl_s: float = 5.0
    room_summary_max_bytes: int = 65_536
    lease_margin_s: float = 0.5
    store_outage_queue_bytes: int = 256 << 20
    store_connect_timeout_s: float = 5.0
    store_statement_timeout_s: float = 30.0
    store_retry_s: float = 1.0
    public_url: str = ""
    workers: int = 0
    worker_id: str = ""
    worker_url: str = ""
    internal_url: str = ""
    worker_restart_s: float = 1.0
    forward_timeout_s: float = 180.0
    xapi_base: str = ""
    xapi_homepage: str = ""
    checkpoint_interval_s: float = 5.0
    record_hash_interval_s: float = 1.0
    record_keyframe_interval_s: float = 10.0
    record_max_chunk_inputs: int = 4096
    capture_thread_min_nodes: int = 10_000
    restart_grace_s: float = 120.0
    room_idle_close_s: float = 1800.0
    max_open_rooms_per_instructor: int = 4
    max_server_nodes: int = 1_000_000
    replay_linger_s: float = 60.0
    replay_max_lag_s: float = 0.25
    join_timeout_s: float = 10.0
    max_messages_before_join: int = 16
    idle_timeout_s: float = 30.0
    max_text_bytes: int = 16384
    max_frame_bytes: int = 1 << 20
    ws_compression: bool = False
    max_connections: int = 4096
    max_connections_per_ip: int = 256
    http_head_timeout_s: float = 10.0
    http_body_timeout_s: float = 120.0
    http_keep_alive_s: float = 5.0
    max_head_bytes: int = 16384
    ws_close_timeout_s: float = 1.0
    ws_read_ahead_bytes: int = 64 << 10
    join_rate_per_s: float = 128.0
    join_burst: int = 32
    accept_lag_s: float = 0.010
    accepts_per_probe: int = 4
    accept_probe_s: float = 0.005
    accept_wait_max_s: float = 2.0
    accepts_per_pass: int = 16
    joins_per_pass: int = 8
    ends_per_pass: int = 8
    full_collection_check_s: float = 1.0
    full_collection_growth: float = 0.25
    full_collection_min_objects: int = 50_000
    full_collection_wait_s: float = 30.0
    allowed_origins: str = ""
    max_upload_bytes: int = 16 << 20
    upload_timeout_s: float = 120.0
    upload_memory_bytes: int = 4 << 30
    build_timeout_s: float = 300.0
    build_memory_bytes: int = 2 << 30
    build_child_min_nodes: int = 16384
    max_body_overhead_bytes: int = 64 << 10
    max_lattice_nodes: int = 262_144
    max_name_bytes: int = 64
    max_room_invitations: int = 1000
    max_batch_invitations: int = 500
    mesh_min_extent_m: float = DEFAULT_MIN_EXTENT_M
    mesh_max_extent_m: float = DEFAULT_MAX_EXTENT_M
    log_level: str = "info"
    log_interval_s: float = 10.0
    inline_physics_s: float = INLINE_PHYSICS_S
    slow_handoff_s: float = SLOW_HANDOFF_S
    inline_when_slow_s: float = INLINE_WHEN_SLOW_S
    inline_share: float = INLINE_SHARE
    room: RoomConfig = field(default_factory=RoomConfig)

    def __post_init__(self) -> None:
        for name in ("record_hash_interval_s", "record_keyframe_interval_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{_variable(name)}: expected a positive number of seconds")
        if not 0 <= self.workers <= MAX_WORKERS:
            raise ValueError(f"{_variable('workers')}: expected 0 (one a core) to {MAX_WORKERS}")
        if not self.worker_restart_s >= 0:
            raise ValueError(f"{_variable('worker_restart_s')}: expected seconds >= 0")
        if self.record_max_chunk_inputs < 1:
            raise ValueError(f"{_variable('record_max_chunk_inputs')}: expected >= 1")
        if self.capture_thread_min_nodes < 0:
            raise ValueError(f"{_variable('capture_thread_min_nodes')}: expected >= 0 nodes")
        for name in ("replay_linger_s", "replay_max_lag_s"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{_variable(name)}: expected a number of seconds >= 0")
        positive = ("lease_ttl_s", "lease_renew_s", "worker_presence_ttl_s", "store_retry_s",
                    "store_connect_timeout_s", "store_statement_timeout_s")  # fmt: skip
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"{_variable(name)}: expected a positive number of seconds")
        if self.room_summary_max_bytes < MIN_ROOM_SUMMARY_BYTES:
            raise ValueError(f"{_variable('room_summary_max_bytes')}: expected at least "
                             f"{MIN_ROOM_SUMMARY_BYTES} bytes")  # fmt: skip
        if not self.lease_renew_s < self.lease_ttl_s:
            raise ValueError(
                f"{_variable('lease_renew_s')}: expected less than "
                f"{_variable('lease_ttl_s')} ({self.lease_ttl_s}), or one late renewal loses "
                "the room"
            )
        if not (self.join_rate_per_s > 0 and self.join_burst >= 1):
            raise ValueError(f"{_variable('join_rate_per_s')} and {_variable('join_burst')}: "
                             "expected a positive rate and a burst >= 1")  # fmt: skip
        if not 0 <= self.lease_margin_s < self.lease_ttl_s - self.lease_renew_s:
            raise ValueError(
                f"{_variable('lease_margin_s')}: expected seconds >= 0 and less than "
                f"{_variable('lease_ttl_s')} less {_variable('lease_renew_s')} "
                f"({self.lease_ttl_s - self.lease_renew_s:g}), or a room stops before its "
                "next renewal"
            )
        if not (self.accept_lag_s >= 0 and self.accepts_per_probe >= 1
                and self.accept_probe_s > 0 and self.accept_wait_max_s >= 0
                and self.accepts_per_pass >= 1):  # fmt: skip
            raise ValueError(f"{_variable('accept_lag_s')}, {_variable('accepts_per_probe')}, "
                             f"{_variable('accept_probe_s')}, {_variable('accept_wait_max_s')}, "
                             f"{_variable('accepts_per_pass')}: expected seconds >= 0, a "
                             "count >= 1, a positive probe interval, seconds >= 0 and a count "
                             ">= 1")  # fmt: skip
        if not (self.joins_per_pass >= 1 and self.ends_per_pass >= 1):
            raise ValueError(f"{_variable('joins_per_pass')} and {_variable('ends_per_pass')}: "
                             "expected counts >= 1")  # fmt: skip
        self.full_collection_policy()  # its own checks, named by this server's variables
        self.physics_placement()  # its own checks, named by this server's variables
        if self.max_messages_before_join < 1:
            raise ValueError(f"{_variable('max_messages_before_join')}: expected a count >= 1")
        if self.ws_read_ahead_bytes < 1:
            raise ValueError(f"{_variable('ws_read_ahead_bytes')}: expected bytes >= 1")
        if self.store_outage_queue_bytes < 0:
            raise ValueError(f"{_variable('store_outage_queue_bytes')}: expected bytes >= 0")

    @classmethod
    def from_env(cls, environ: Mapping[str, str] | None = None, **overrides: Any) -> Settings:
        """Defaults, then ``SOFTROOM_*`` variables, then ``overrides`` (server or room field
        names; None leaves a field as it is). ValueError names a bad variable."""
        environ = os.environ if environ is None else environ
        server = _read(environ, server_fields())
        room = _read(environ, room_fields())
        for name, value in overrides.items():
            if name not in server_fields() and name not in room_fields():
                raise TypeError(f"no setting {name!r}")
            if value is not None:
                (server if name in server_fields() else room)[name] = value
        try:
            config = RoomConfig(**room)
        except ValueError as error:  # RoomConfig's messages start with the field's name
            name = str(error).partition(":")[0]
            where = _variable(name) if name in room else "room settings"
            raise ValueError(f"{where}: {error}") from None
        return cls(**server, room=config)

    def store_limits(self) -> StoreLimits:
        """The store's timeouts and what waits in memory through an outage (store.writer)."""
        return StoreLimits(
            connect_timeout_s=self.store_connect_timeout_s,
            statement_timeout_s=self.store_statement_timeout_s,
            outage_bytes=self.store_outage_queue_bytes, retry_s=self.store_retry_s,
        )  # fmt: skip

    def full_collection_policy(self) -> FullCollectionPolicy:
        """When a server that froze its heap collects the oldest generation (web.collector)."""
        try:
            return FullCollectionPolicy(
                check_s=self.full_collection_check_s, growth=self.full_collection_growth,
                min_objects=self.full_collection_min_objects,
                wait_s=self.full_collection_wait_s,
            )  # fmt: skip
        except ValueError:
            names = ", ".join(_variable(f"full_collection_{n}")
                              for n in ("check_s", "growth", "min_objects", "wait_s"))  # fmt: skip
            raise ValueError(f"{names}: expected a positive interval, a positive fraction, "
                             "objects >= 0 and seconds >= 0") from None  # fmt: skip

    def physics_placement(self) -> PlacementLimits:
        """When a room's physics call runs in line on the event loop (web.physics_placement)."""
        try:
            return PlacementLimits(
                inline_s=self.inline_physics_s, slow_handoff_s=self.slow_handoff_s,
                slow_call_s=self.inline_when_slow_s, share=self.inline_share,
            )  # fmt: skip
        except ValueError:
            fields_ = ("inline_physics_s", "slow_handoff_s", "inline_when_slow_s", "inline_share")
            names = ", ".join(_variable(n) for n in fields_)
            raise ValueError(f"{names}: expected seconds >= 0, seconds >= 0, seconds >= 0 and a "
                             "fraction from 0 to 1") from None  # fmt: skip

    def room_config(self, **changes: Any) -> RoomConfig:
        """A room's configuration: ``room`` with ``changes`` (None leaves a field as it is)."""
        return self.room.with_changes(**{k: v for k, v in changes.items() if v is not None})

    def mesh_limits(self) -> MeshLimits:
        """What an uploaded mesh may be: these settings and the protocol's limits."""
        return MeshLimits(
            triangle_limit=int(wire.LIMITS["max_triangles"]),
            min_extent_m=self.mesh_min_extent_m,
            max_extent_m=self.mesh_max_extent_m,
            max_coordinate_m=float(wire.LIMITS["max_coordinate_m"]),
        )

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@functools.cache
def server_fields() -> dict[str, type]:
    """The server's own fields and their types (not ``room``)."""
    return {name: kind for name, kind in _types(Settings).items() if name != "room"}


@functools.cache
def room_fields() -> dict[str, type]:
    """The RoomConfig fields read from the environment, and their types."""
    kinds = _types(RoomConfig)
    return {name: kinds[name] for name in kinds if name not in NOT_FROM_ENVIRONMENT}


def _types(cls: type) -> dict[str, type]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in fields(cls)}


def _variable(name: str) -> str:
    return PREFIX + name.upper()


def _read(environ: Mapping[str, str], kinds: dict[str, type]) -> dict[str, Any]:
    values = {}
    for name, kind in kinds.items():
        raw = environ.get(_variable(name))
        if raw is not None:
            values[name] = _parse(_variable(name), kind, raw)
    return values


def _parse(variable: str, kind: Any, raw: str) -> Any:
    """``raw`` as a ``kind`` (bool, int, float, str, or one of them | None)."""
    optional = isinstance(kind, types.UnionType) and type(None) in typing.get_args(kind)
    if optional:
        if raw.strip().lower() in ("", "none"):
            return None
        (kind,) = (k for k in typing.get_args(kind) if k is not type(None))
    try:
        if kind is bool:
            if raw.strip().lower() not in _TRUE + _FALSE:
                raise ValueError(raw)
            return raw.strip().lower() in _TRUE
        if kind in (int, float):
            return kind(raw)
        if kind is str:
            return raw
    except ValueError:
        expected = f"{kind.__name__}{' or none' if optional else ''}"
        raise ValueError(f"{variable}: expected {expected}, got {raw!r}") from None
    raise TypeError(f"{variable}: no reader for a setting of type {kind}")  # a new field's type
