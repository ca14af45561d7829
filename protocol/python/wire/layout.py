"""The binary frames' byte layout (SPEC §8), and the readers that need no full decode.

:mod:`wire.frames` and :mod:`wire.welcome` encode and decode whole frames with these structures.
A sender that encodes a frame once for many clients renumbers it per client
(:func:`renumber_frame`, SPEC §1.6), and a load generator that follows many streams reads a
frame's header (:func:`read_frame_header`) or one node's value (:func:`read_node`) without
decoding every node.
"""

from __future__ import annotations

import struct
from typing import NamedTuple

import numpy as np

from .codes import FRAME, FRAME_FLAGS, FRAME_KINDS, SUPPORTED_VERSIONS
from .errors import ProtocolError

Buffer = bytes | bytearray | memoryview

MAGIC = FRAME["magic"].encode("ascii")
VERSION = SUPPORTED_VERSIONS[-1]
QUANTISED, INDEX_U16, DISPLACEMENT = (
    FRAME_FLAGS[k] for k in ("quantised", "index_u16", "displacement")
)
ALL_FLAGS = QUANTISED | INDEX_U16 | DISPLACEMENT
WELCOME, SNAPSHOT, DELTA = (FRAME_KINDS[k] for k in ("welcome", "snapshot", "delta"))
KIND_NAMES = {number: name for name, number in FRAME_KINDS.items()}

COMMON = struct.Struct("<2sBBHH")  # SPEC §8.1: magic, version, kind, flags, reserved
STATE = struct.Struct("<IIdIIII")  # SPEC §8.3: frame_seq, base_seq, time_s, tick, N, k, reserved
BOX = struct.Struct("<6f")  # SPEC §8.4: box minimum xyz, step xyz
WELCOME_COUNTS = struct.Struct("<IIII")  # SPEC §8.2: json_bytes, node_total, triangles, reserved
_NUMBERS = struct.Struct("<II")  # SPEC §8.3: frame_seq, base_seq, right after the common header
_STATE_HEAD = struct.Struct(COMMON.format + STATE.format[1:])
_WELCOME_HEAD = struct.Struct(COMMON.format + WELCOME_COUNTS.format[1:])
_STATE_SIZE = _STATE_HEAD.size
_KIND_AT = 3  # the kind's byte in the common header
_NUMBERS_AT, _NUMBERS_END = COMMON.size, COMMON.size + _NUMBERS.size
_STATE_NAMES = {SNAPSHOT: "snapshot", DELTA: "delta"}
_new_tuple = tuple.__new__


class StateHeader(NamedTuple):
    """The header of a snapshot or delta (SPEC §8.3), as written.

    kind: "snapshot" or "delta". flags: the frame's flag bits (SPEC §8.1). node_count: k, the
    nodes the frame carries; the other fields as :class:`wire.StateFrame`'s.
    """

    kind: str
    flags: int
    frame_seq: int
    base_seq: int
    time_s: float
    tick: int
    node_total: int
    node_count: int


class WelcomeHeader(NamedTuple):
    """The header of a welcome (SPEC §8.2), as written."""

    kind: str
    json_bytes: int
    node_total: int
    triangle_count: int


def check_common(data: Buffer) -> tuple[int, int]:
    """The (kind, flags) of the common header (SPEC §8.1); ProtocolError as SPEC §8.5 says."""
    if len(data) < COMMON.size:
        raise ProtocolError("truncated", f"expected at least {COMMON.size} bytes, got {len(data)}")
    magic, version, kind, flags, reserved = COMMON.unpack_from(data)
    if magic != MAGIC:
        raise ProtocolError("bad_magic", f"expected {MAGIC!r}, got {magic!r}")
    if version not in SUPPORTED_VERSIONS:
        raise ProtocolError("unsupported_version", f"expected {SUPPORTED_VERSIONS}, got {version}")
    if kind not in KIND_NAMES:
        raise ProtocolError("bad_kind", f"expected one of {sorted(KIND_NAMES)}, got {kind}")
    if flags & ~ALL_FLAGS or reserved:
        raise ProtocolError("bad_header", f"unknown flags {flags:#x} or reserved {reserved:#x}")
    return kind, flags


def read_frame_header(frame: Buffer) -> StateHeader | WelcomeHeader:
    """The header of a binary frame, read without its arrays.

    The common header is checked as :func:`wire.decode_binary` checks it (ProtocolError), and a
    frame shorter than its header is ``truncated``; the counts, numbers and length are not
    checked: decode the frame for that.
    """
    if len(frame) >= _STATE_SIZE:  # one unpack for a state frame: observers read each one
        head = _STATE_HEAD.unpack_from(frame)  # magic, version, kind, flags, reserved, state...
        name = _STATE_NAMES.get(head[2])
        valid = head[0] == MAGIC and head[1] in SUPPORTED_VERSIONS
        if name is not None and valid and not (head[3] & ~ALL_FLAGS or head[4] or head[11]):
            # tuple.__new__ of a tuple display: NamedTuple's own __new__ (a Python call) and a
            # starred slice each cost as much as the unpack itself.
            values = (name, head[3], head[5], head[6], head[7], head[8], head[9], head[10])
            return _new_tuple(StateHeader, values)
    kind, flags = check_common(frame)  # a welcome, or the error decode_binary would raise
    layout = _WELCOME_HEAD if kind == WELCOME else _STATE_HEAD
    if len(frame) < layout.size:
        raise ProtocolError(
            "truncated", f"expected a {layout.size}-byte header, got {len(frame)} bytes"
        )
    head = layout.unpack_from(frame)
    if head[-1]:
        raise ProtocolError("bad_header", f"reserved word must be 0, got {head[-1]:#x}")
    if kind != WELCOME:
        return StateHeader(_STATE_NAMES[kind], flags, *head[5:11])
    if flags:
        raise ProtocolError("bad_header", f"a welcome has no flags, got {flags:#x}")
    return WelcomeHeader("welcome", head[5], head[6], head[7])


def renumber_frame(frame: bytes, frame_seq: int, base_seq: int) -> bytes:
    """``frame``, a snapshot or delta, numbered ``frame_seq`` on base ``base_seq`` (SPEC §8.3):
    the rest of its bytes unchanged, so one encoding serves many clients (SPEC §1.6).

    ProtocolError (``bad_kind``, ``bad_sequence``) when the frame is not a state frame or the
    numbers break SPEC §8.3's rule for its kind; the rest of the frame is not checked.
    """
    if not (len(frame) >= _STATE_SIZE and frame[_KIND_AT] == DELTA and 1 <= base_seq < frame_seq):
        _check_numbering(frame, frame_seq, base_seq)  # a snapshot, or an error
    try:
        numbers = _NUMBERS.pack(frame_seq, base_seq)
    except struct.error:
        raise ProtocolError("bad_value", f"frame_seq {frame_seq} over 32 bits") from None
    view = memoryview(frame)
    return b"".join((view[:_NUMBERS_AT], numbers, view[_NUMBERS_END:]))


def _check_numbering(frame: bytes, frame_seq: int, base_seq: int) -> None:
    kind = frame[_KIND_AT] if len(frame) >= _STATE_SIZE else None
    if kind == DELTA:
        raise ProtocolError("bad_sequence", f"expected base_seq in 1..{frame_seq - 1}")
    if kind != SNAPSHOT:
        raise ProtocolError("bad_kind", "only a snapshot or delta frame is renumbered")
    if base_seq != 0 or frame_seq < 1:
        raise ProtocolError("bad_sequence", "a snapshot is numbered from 1 on base 0")


def read_node(frame: Buffer, node: int) -> np.ndarray | None:
    """The (3,) float32 value a snapshot or delta carries for ``node`` (m, as decoded), or None
    when it does not carry it.

    Reads the header, the index block and that node's values only (SPEC §8.3–8.4); the frame is
    assumed whole (ProtocolError ``truncated`` where a part read lies past its end).
    """
    header = read_frame_header(frame)
    if not isinstance(header, StateHeader):
        raise ProtocolError("bad_kind", "a welcome carries no node values")
    offset = COMMON.size + STATE.size
    box = None
    if header.flags & QUANTISED:
        box = BOX.unpack_from(frame, offset)
        offset += BOX.size
    count = header.node_count
    if header.kind == "snapshot":
        where = node if 0 <= node < count else None
    else:
        width = 2 if header.flags & INDEX_U16 else 4
        index = _array(frame, f"<u{width}", count, offset)
        offset += count * width
        offset += -offset % 4  # SPEC §8.1: the values start aligned to 4
        where = int(np.searchsorted(index, node))
        if where >= count or index[where] != node:
            where = None
    if where is None:
        return None
    if box is None:
        return _array(frame, "<f4", 3, offset + 12 * where).astype(np.float32)
    q = _array(frame, "<u2", 3, offset + 6 * where)
    value: np.ndarray = (np.asarray(box[:3]) + q * np.asarray(box[3:])).astype(np.float32)
    return value


def _array(frame: Buffer, dtype: str, count: int, offset: int) -> np.ndarray:
    try:
        return np.frombuffer(frame, dtype, count, offset)
    except ValueError:
        raise ProtocolError("truncated", f"the frame ends before byte {offset}") from None
