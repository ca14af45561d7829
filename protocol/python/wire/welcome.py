"""The binary welcome frame (SPEC §8.2): the welcome message as JSON, the rest geometry and
the render surface, in one frame a client reads with typed-array views."""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from typing import cast

import numpy as np

from .binary import MAX_NODES, check_finite, limit_size, pad, positions
from .codes import FRAME_KINDS, LIMITS, OBJECTS
from .control import _dump, check_message, from_dict, object_to_dict, parse_json
from .control import to_dict as _to_dict
from .errors import ProtocolError
from .layout import COMMON, MAGIC, VERSION, WELCOME_COUNTS
from .messages import Welcome
from .objects import User
from .schema import check_object

MAX_TRIANGLES = int(LIMITS["max_triangles"])
MAX_USERS = int(LIMITS["max_users"])


@dataclass(frozen=True, eq=False)
class WelcomeFrame:
    """A decoded welcome (SPEC §8.2): the message, rest positions (N,3) float32 m, and the
    render surface as (T,3) uint32 node indices, counter-clockwise seen from outside."""

    welcome: Welcome
    rest_position: np.ndarray
    triangle: np.ndarray


def encode_welcome(welcome: Welcome, rest_position: np.ndarray, triangle: np.ndarray) -> bytes:
    """The welcome frame: the message as JSON, rest geometry (N,3) m, surface (T,3) (SPEC §8.2)."""
    text = welcome_json(welcome).encode("utf-8")
    rest = positions(rest_position)
    tri = np.asarray(triangle)
    if tri.size == 0:
        tri = tri.reshape(0, 3)
    if (
        tri.ndim != 2
        or tri.shape[1] != 3
        or (tri.size and not np.issubdtype(tri.dtype, np.integer))
    ):
        raise ProtocolError("bad_count", f"expected (T, 3) integer triangles, got {tri.shape}")
    _check_welcome_counts(len(text), len(rest), len(tri))
    if tri.size and (tri.min() < 0 or tri.max() >= len(rest)):
        raise ProtocolError("index_out_of_range", f"triangle corners must be < {len(rest)}")
    check_finite(rest, "rest position")
    head = COMMON.pack(MAGIC, VERSION, FRAME_KINDS["welcome"], 0, 0)
    head += WELCOME_COUNTS.pack(len(text), len(rest), len(tri), 0)
    parts = [head, text, bytes(pad(len(head) + len(text)))]
    parts += [rest.astype("<f4").tobytes(), tri.astype("<u4").tobytes()]
    return limit_size(b"".join(parts))


def welcome_json(welcome: Welcome) -> str:
    """The welcome's canonical JSON (SPEC §4.1), checked as a decoder checks it. Each user
    entry is checked and written once and kept: every welcome lists every user, so a class
    joining at once would write n² entries (docs/performance/wire.md)."""
    users = welcome.users
    if len(users) > MAX_USERS:
        raise ProtocolError("too_large", f"'users' holds more than {MAX_USERS}", welcome.seq)
    checked = check_message("welcome", _to_dict(replace(welcome, users=[])))
    listed = "[" + ",".join(_user_json(user) for user in users) + "]"
    return "{" + ",".join(
        f"{_dump(key)}:{listed if key == 'users' else _dump(value)}"
        for key, value in checked.items()
    ) + "}"  # fmt: skip


@lru_cache(maxsize=4 * MAX_USERS)
def _user_json(user: User) -> str:
    return _dump(check_object(object_to_dict(user, "user"), OBJECTS["user"], None, "users[]."))


# Welcome (SPEC §8.2).


def _check_welcome_counts(json_bytes: int, node_total: int, triangle_count: int) -> None:
    if json_bytes > LIMITS["max_text_bytes"]:
        raise ProtocolError("too_large", f"welcome JSON over {LIMITS['max_text_bytes']} bytes")
    if node_total > MAX_NODES or triangle_count > MAX_TRIANGLES:
        raise ProtocolError("too_large", f"over {MAX_NODES} nodes or {MAX_TRIANGLES} triangles")
    if node_total == 0:
        raise ProtocolError("bad_count", "a welcome needs at least one node")


def decode_welcome(data: bytes, flags: int) -> WelcomeFrame:
    if flags:
        raise ProtocolError("bad_header", f"a welcome has no flags, got {flags:#x}")
    header = COMMON.size + WELCOME_COUNTS.size
    if len(data) < header:
        raise ProtocolError("truncated", f"expected a {header}-byte header, got {len(data)} bytes")
    json_bytes, node_total, triangle_count, reserved = WELCOME_COUNTS.unpack_from(data, COMMON.size)
    if reserved:
        raise ProtocolError("bad_header", f"reserved word must be 0, got {reserved:#x}")
    _check_welcome_counts(json_bytes, node_total, triangle_count)
    rest_at = header + json_bytes + pad(header + json_bytes)
    triangle_at = rest_at + node_total * 12
    expected = triangle_at + triangle_count * 12
    if len(data) != expected:
        raise ProtocolError("bad_length", f"counts give {expected} bytes, frame has {len(data)}")
    if any(data[header + json_bytes : rest_at]):
        raise ProtocolError("bad_header", "padding bytes must be 0")
    obj = parse_json(data[header : header + json_bytes])
    if obj.get("type") != "welcome":
        raise ProtocolError("unknown_type", f"expected a welcome, got {obj.get('type')!r}")
    welcome = cast(Welcome, from_dict("welcome", check_message("welcome", obj)))
    rest = np.frombuffer(data, "<f4", node_total * 3, rest_at).reshape(node_total, 3)
    check_finite(rest, "rest position")
    triangle = np.frombuffer(data, "<u4", triangle_count * 3, triangle_at).reshape(-1, 3)
    if triangle.size and triangle.max() >= node_total:
        raise ProtocolError("index_out_of_range", f"triangle corners must be < {node_total}")
    return WelcomeFrame(
        welcome, rest.astype(np.float32, copy=False), triangle.astype(np.uint32, copy=False)
    )
