"""The server's settings: every limit one named field with a default, overridable from the
environment as ``SOFTROOM_<FIELD>`` (``SOFTROOM_SEND_HZ=60``).

The per-room fields (rates, depth, locks, client limits) are :class:`rooms.RoomConfig`'s; a room
created over REST may set its rates, depth and material, the rest come from here.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, fields

from rooms import RoomConfig

PREFIX = "SOFTROOM_"


@dataclass(frozen=True)
class Settings:
    """Server settings. Units are in the names; see :class:`rooms.RoomConfig` for the room ones.

    host, port: where ``softroom serve`` listens.
    demo_room: start with a room called ``demo_room_id`` on ``demo_phantom`` ("" for none).
    max_rooms: rooms one process holds.
    join_timeout_s, idle_timeout_s: SPEC §1.5 (close 4002, 4008).
    max_text_bytes: a text frame's limit (SPEC §1.3; larger → error too_large, close 4009).
    max_frame_bytes: any frame the WebSocket layer accepts at all (beyond → close 1009).
    ws_compression: offer permessage-deflate. Off by default: profiled with 10 trainees on the
        30×15×30 box, compressing every client's binary deltas took a fifth of the server's
        CPU, which the physics needs more than the link needs the bytes (quantised deltas are
        already ≤ 10 bytes a node).
    max_upload_bytes: a mesh upload's limit (larger → 413).
    upload_timeout_s, upload_memory_bytes: a mesh is loaded in a child process with this much
        time and address space; past either it is killed and the request gets a 4xx.
    max_lattice_nodes: the largest lattice a room may ask for.
    """

    host: str = "127.0.0.1"
    port: int = 8000
    demo_room_id: str = "demo"
    demo_phantom: str = "paper-box"
    max_rooms: int = 32
    join_timeout_s: float = 10.0
    idle_timeout_s: float = 30.0
    max_text_bytes: int = 16384
    max_frame_bytes: int = 1 << 20
    ws_compression: bool = False
    max_upload_bytes: int = 16 << 20
    upload_timeout_s: float = 120.0
    upload_memory_bytes: int = 4 << 30
    max_lattice_nodes: int = 262_144
    log_level: str = "info"
    # Room defaults (rooms.RoomConfig):
    physics_hz: float = 1000.0
    cycle_hz: float = 250.0  # rooms.RoomConfig says why
    send_hz: float = 30.0
    stats_hz: float = 1.0
    depth_policy: str = "fixed"
    depth: int = 5
    max_catch_up_s: float = 0.25
    lock_radius_m: float = 0.0
    lease_timeout_s: float = 30.0
    delta_threshold_m: float | None = None
    observer_threshold_m: float = 50e-6  # rooms.watch says why
    box_margin_m: float = 0.05
    quantised: bool = True
    max_users: int = 128  # a class: 10 trainees, 100 observers, instructors
    max_queue_messages: int = 512
    too_slow_s: float = 3.0
    resume_grace_s: float = 10.0
    rate_limit_per_s: float = 200.0
    rate_burst: float = 400.0
    rate_strikes: int = 200
    bad_frame_strikes: int = 20

    @classmethod
    def from_env(cls, environ: dict[str, str] | None = None, **overrides) -> Settings:
        """Defaults, then ``SOFTROOM_*`` variables, then ``overrides``. ValueError names a bad
        variable."""
        environ = os.environ if environ is None else environ
        values = {}
        for f in fields(cls):
            raw = environ.get(PREFIX + f.name.upper())
            if raw is not None:
                values[f.name] = _parse(f, raw)
        values.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**values)

    def room_config(self, **changes) -> RoomConfig:
        """A room's configuration: these defaults with ``changes``."""
        names = {f.name for f in fields(RoomConfig)} - {"material"}
        values = {name: getattr(self, name) for name in names if hasattr(self, name)}
        values.update({k: v for k, v in changes.items() if v is not None})
        return RoomConfig(**values)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def _parse(f: dataclasses.Field, raw: str):
    kind = str(f.type)
    name = PREFIX + f.name.upper()
    try:
        if "bool" in kind:
            if raw.lower() not in ("1", "0", "true", "false", "yes", "no"):
                raise ValueError(raw)
            return raw.lower() in ("1", "true", "yes")
        if "None" in kind and raw.lower() in ("", "none"):
            return None
        if "int" in kind:
            return int(raw)
        if "float" in kind:
            return float(raw)
    except ValueError:
        raise ValueError(f"{name}: expected {kind}, got {raw!r}") from None
    return raw
