"""Binary frames: snapshot and delta (SPEC §8.3), and the decoder of every binary frame.

Little-endian, every array aligned to its element size from the start of the frame, so numpy
reads them with ``np.frombuffer`` and JavaScript with typed-array views, with no loop over nodes.
Encoders check their input with the decoder's rules and raise :class:`ProtocolError` with the
code the decoder would give.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from .binary import MAX_BINARY, MAX_NODES, check_finite, limit_size, pad, positions
from .codes import FRAME_KINDS, LIMITS
from .errors import ProtocolError
from .layout import (
    BOX,
    COMMON,
    DISPLACEMENT,
    INDEX_U16,
    MAGIC,
    QUANTISED,
    STATE,
    VERSION,
    check_common,
)
from .welcome import WelcomeFrame, decode_welcome

_MAX_U16_NODES = int(LIMITS["max_index_u16_nodes"])
_MAX_U32 = 0xFFFFFFFF
_QMAX = 65535
_FLOAT32_MAX = float(np.finfo(np.float32).max)


@dataclass(frozen=True)
class Box:
    """The quantisation box of a frame (SPEC §8.4), metres, float32 values.

    A coordinate x is sent as q = floor((x − minimum) / step + 0.5), 0 ≤ q ≤ 65535, and read back
    as float32(minimum + q · step), computed in double; so |x̂ − x| ≤ step/2 + ulp₃₂(x̂)/2.
    """

    minimum: tuple[float, float, float]
    step: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "minimum", _xyz(self.minimum))
        object.__setattr__(self, "step", _xyz(self.step))

    @classmethod
    def around(cls, points: np.ndarray, margin_m: float = 0.0) -> Box:
        """The smallest box (float32 bounds) holding ``points`` (k,3) m, grown by ``margin_m``."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        low = points.min(axis=0) - margin_m
        high = points.max(axis=0) + margin_m
        minimum = low.astype(np.float32)
        minimum = np.where(minimum > low, np.nextafter(minimum, np.float32(-np.inf)), minimum)
        wanted = np.maximum((high - minimum.astype(np.float64)) / _QMAX, 1e-12)
        step = wanted.astype(np.float32)
        step = np.where(step < wanted, np.nextafter(step, np.float32(np.inf)), step)
        return cls(_xyz(minimum), _xyz(step))

    @property
    def error_bound_m(self) -> tuple[float, float, float]:
        """Half a quantum per axis, m: the bound of SPEC §8.4 less float32 rounding."""
        return _xyz(s / 2 for s in self.step)


def _xyz(values: Iterable[float]) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in values)
    return (x, y, z)


@dataclass(frozen=True, eq=False)
class StateFrame:
    """A decoded snapshot or delta (SPEC §8.3).

    Attributes:
        kind: "snapshot" or "delta".
        frame_seq: this frame's number, ≥ 1. base_seq: the frame a delta is based on; 0 for a
            snapshot. tick: simulation tick. time_s: simulation time, s.
        node_total: N, nodes in the model.
        node_index: (k,) uint32, strictly increasing, < N; 0..N−1 for a snapshot.
        node_position: (k, 3) float32, m: positions, or displacements from rest when
            ``displacement``. Read-only when the frame was not quantised (a view of the bytes).
        box: the quantisation box, or None for the full float32 form.
    """

    kind: str
    frame_seq: int
    base_seq: int
    tick: int
    time_s: float
    node_total: int
    node_index: np.ndarray
    node_position: np.ndarray
    box: Box | None = None
    displacement: bool = False

    def apply_to(self, node_position: np.ndarray, rest_position: np.ndarray | None = None) -> None:
        """Write this frame into a client's (N, 3) positions (rest needed for displacements)."""
        values = self.node_position
        if self.displacement:
            if rest_position is None:
                raise ValueError("a displacement frame needs rest_position")
            values = rest_position[self.node_index] + values
        node_position[self.node_index] = values


def encode_snapshot(
    frame_seq: int,
    tick: int,
    time_s: float,
    node_position: np.ndarray,
    *,
    box: Box | None = None,
    displacement: bool = False,
) -> bytes:
    """A snapshot: every node's position (N, 3) m (SPEC §8.3)."""
    position = positions(node_position)
    return _encode_state(
        FRAME_KINDS["snapshot"], frame_seq, 0, tick, time_s, len(position), None, position, box,
        displacement,
    )  # fmt: skip


def encode_delta(
    frame_seq: int,
    base_seq: int,
    tick: int,
    time_s: float,
    node_index: np.ndarray,
    node_position: np.ndarray,
    *,
    node_total: int,
    box: Box | None = None,
    displacement: bool = False,
) -> bytes:
    """A delta: the k nodes ``node_index`` (strictly increasing, < node_total) that moved since
    frame ``base_seq``, at ``node_position`` (k, 3) m (SPEC §8.3)."""
    index = np.asarray(node_index)
    if index.ndim != 1 or (index.size and not np.issubdtype(index.dtype, np.integer)):
        raise ProtocolError("bad_count", f"expected (k,) integer indices, got {index.shape}")
    position = positions(node_position)
    if len(position) != len(index):
        raise ProtocolError("bad_count", f"{len(index)} indices but {len(position)} positions")
    return _encode_state(
        FRAME_KINDS["delta"], frame_seq, base_seq, tick, time_s, node_total, index, position, box,
        displacement,
    )  # fmt: skip


def encode_quantised_delta(
    frame_seq: int,
    base_seq: int,
    tick: int,
    time_s: float,
    node_index: np.ndarray,
    node_quantised: np.ndarray,
    *,
    node_total: int,
    box: Box,
    displacement: bool = False,
) -> bytes:
    """As :func:`encode_delta` with the positions already quantised on ``box`` (SPEC §8.4):
    (k, 3) uint16. The same bytes, for a sender that quantises a state once for many clients.
    """
    index = np.asarray(node_index)
    if index.ndim != 1 or (index.size and not np.issubdtype(index.dtype, np.integer)):
        raise ProtocolError("bad_count", f"expected (k,) integer indices, got {index.shape}")
    quantised = np.asarray(node_quantised)
    if quantised.dtype != np.uint16 or quantised.ndim != 2 or quantised.shape[1:] != (3,):
        raise ProtocolError(
            "bad_count", f"expected (k, 3) uint16 values, got {quantised.dtype} {quantised.shape}"
        )
    if len(quantised) != len(index):
        raise ProtocolError("bad_count", f"{len(index)} indices but {len(quantised)} values")
    if box is None:
        raise ProtocolError("bad_value", "quantised values need their box")
    return _encode_state(
        FRAME_KINDS["delta"], frame_seq, base_seq, tick, time_s, node_total, index, quantised,
        box, displacement, quantised=True,
    )  # fmt: skip


def decode_binary(data: bytes | bytearray | memoryview) -> StateFrame | WelcomeFrame:
    """The frame in a binary WebSocket message; ProtocolError on anything else (SPEC §8.5)."""
    if not isinstance(data, bytes | bytearray | memoryview):
        raise ProtocolError("bad_length", f"expected bytes, got {type(data).__name__}")
    data = bytes(data)
    if len(data) > MAX_BINARY:
        raise ProtocolError("too_large", f"expected at most {MAX_BINARY} bytes, got {len(data)}")
    kind, flags = check_common(data)
    if kind == FRAME_KINDS["welcome"]:
        return decode_welcome(data, flags)
    return _decode_state(data, kind, flags)


def _check_uint(name: str, value: int) -> int:
    if (
        isinstance(value, bool)
        or not isinstance(value, int | np.integer)
        or not 0 <= value <= _MAX_U32
    ):
        raise ProtocolError("bad_value", f"expected {name} in 0..{_MAX_U32}, got {value!r}")
    return int(value)


def _check_sequence(kind: int, frame_seq: int, base_seq: int) -> None:
    """SPEC §8.3: frame_seq ≥ 1; a snapshot's base is 0; a delta's base is in 1..frame_seq−1."""
    if frame_seq == 0:
        raise ProtocolError("bad_sequence", "frame_seq must be at least 1")
    if kind == FRAME_KINDS["snapshot"] and base_seq != 0:
        raise ProtocolError("bad_sequence", f"a snapshot's base_seq must be 0, got {base_seq}")
    if kind == FRAME_KINDS["delta"] and not 1 <= base_seq < frame_seq:
        raise ProtocolError(
            "bad_sequence", f"expected base_seq in 1..{frame_seq - 1}, got {base_seq}"
        )


def _check_counts(kind: int, node_total: int, node_count: int) -> None:
    if node_total > MAX_NODES or node_count > MAX_NODES:
        raise ProtocolError("too_large", f"more than {MAX_NODES} nodes")
    if node_total == 0:
        raise ProtocolError("bad_count", "node_total must be at least 1")
    if kind == FRAME_KINDS["snapshot"] and node_count != node_total:
        raise ProtocolError(
            "bad_count", f"a snapshot carries all {node_total} nodes, not {node_count}"
        )
    if node_count > node_total:
        raise ProtocolError("bad_count", f"{node_count} nodes of {node_total}")


def _check_time(time_s: float) -> float:
    if isinstance(time_s, bool) or not isinstance(time_s, int | float | np.floating | np.integer):
        raise ProtocolError("bad_value", f"expected time_s in seconds, got {time_s!r}")
    if not math.isfinite(time_s):
        raise ProtocolError("not_finite", "time_s is NaN or infinite")
    if time_s < 0:
        raise ProtocolError("bad_value", f"time_s must be ≥ 0, got {time_s!r}")
    return float(time_s)


def _check_box(minimum: tuple[float, ...], step: tuple[float, ...]) -> None:
    if not all(math.isfinite(v) for v in (*minimum, *step)):
        raise ProtocolError("not_finite", "the quantisation box is NaN or infinite")
    if not all(s > 0 for s in step):
        raise ProtocolError("bad_value", f"quantisation steps must be > 0, got {step}")
    if any(m + _QMAX * s > _FLOAT32_MAX for m, s in zip(minimum, step, strict=True)):
        raise ProtocolError("bad_value", "the quantisation box reaches beyond float32")


@functools.lru_cache(maxsize=256)
def _box_head(box: Box) -> tuple[bytes, np.ndarray, np.ndarray]:
    """A box's header bytes and float32 corners, checked once per box: a room sends every frame
    on one box (docs/performance/server.md, issue 22)."""
    minimum = np.asarray(box.minimum, dtype=np.float32)
    step = np.asarray(box.step, dtype=np.float32)
    _check_box(tuple(minimum.tolist()), tuple(step.tolist()))
    minimum.setflags(write=False)
    step.setflags(write=False)
    return BOX.pack(*minimum.tolist(), *step.tolist()), minimum, step


def _check_indices(index: np.ndarray, node_total: int) -> None:
    # Strictly increasing indices lie in range when their ends do: one comparison, not a min,
    # max and diff (the errors as before: out of range first).
    if index.size > 1 and not (index[1:] > index[:-1]).all():
        if index.min() < 0 or index.max() >= node_total:
            raise ProtocolError("index_out_of_range", f"node indices must be < {node_total}")
        raise ProtocolError("bad_order", "node indices must be strictly increasing")
    if index.size and (index[0] < 0 or index[-1] >= node_total):
        raise ProtocolError("index_out_of_range", f"node indices must be < {node_total}")


# State frames (SPEC §8.3).


def _encode_state(
    kind: int, frame_seq: int, base_seq: int, tick: int, time_s: float, node_total: int,
    index: np.ndarray | None, position: np.ndarray, box: Box | None, disp: bool,
    quantised: bool = False,
) -> bytes:  # fmt: skip
    frame_seq = _check_uint("frame_seq", frame_seq)
    base_seq = _check_uint("base_seq", base_seq)
    tick = _check_uint("tick", tick)
    node_total = _check_uint("node_total", node_total)
    _check_counts(kind, node_total, len(position))
    _check_sequence(kind, frame_seq, base_seq)
    time_s = _check_time(time_s)
    flags = DISPLACEMENT if disp else 0
    if index is not None and node_total <= _MAX_U16_NODES:
        flags |= INDEX_U16  # SPEC §8.3: an encoder uses u16 indices whenever N ≤ 65536
    head_box = b""
    if box is not None:
        head_box, minimum, step = _box_head(box)
        flags |= QUANTISED
    parts = [COMMON.pack(MAGIC, VERSION, kind, flags, 0)]
    parts.append(STATE.pack(frame_seq, base_seq, time_s, tick, node_total, len(position), 0))
    parts.append(head_box)
    length = COMMON.size + STATE.size + len(head_box)
    if index is not None:
        _check_indices(index, node_total)
        block = index.astype("<u2" if flags & INDEX_U16 else "<u4").tobytes()
        parts += [block, bytes(pad(length + len(block)))]
    if quantised:
        parts.append(position.astype("<u2", copy=False).tobytes())
        return limit_size(b"".join(parts))
    check_finite(position, "node position")
    if box is None:
        parts.append(position.astype("<f4").tobytes())
    else:
        parts.append(_quantise(position, minimum, step).tobytes())
    return limit_size(b"".join(parts))


def _quantise(position: np.ndarray, minimum: np.ndarray, step: np.ndarray) -> np.ndarray:
    """SPEC §8.4: q = floor((x − minimum)/step + 0.5) in double; 0 ≤ q ≤ 65535."""
    q = np.floor((position.astype(np.float64) - minimum.astype(np.float64)) / step + 0.5)
    if q.size and (q.min() < 0 or q.max() > _QMAX):
        raise ProtocolError("bad_value", "a position lies outside the quantisation box")
    grid: np.ndarray = q.astype("<u2")
    return grid


def _decode_state(data: bytes, kind: int, flags: int) -> StateFrame:
    quantised = bool(flags & QUANTISED)
    header = COMMON.size + STATE.size + (BOX.size if quantised else 0)
    if len(data) < header:
        raise ProtocolError("truncated", f"expected a {header}-byte header, got {len(data)} bytes")
    frame_seq, base_seq, time_s, tick, node_total, node_count, reserved = STATE.unpack_from(
        data, COMMON.size
    )
    if reserved:
        raise ProtocolError("bad_header", f"reserved word must be 0, got {reserved:#x}")
    _check_counts(kind, node_total, node_count)
    u16 = bool(flags & INDEX_U16)
    if u16 and (kind == FRAME_KINDS["snapshot"] or node_total > _MAX_U16_NODES):
        raise ProtocolError("bad_header", "u16 indices only in a delta with N ≤ 65536")
    _check_sequence(kind, frame_seq, base_seq)
    time_s = _check_time(time_s)
    box = None
    if quantised:
        values = BOX.unpack_from(data, COMMON.size + STATE.size)
        _check_box(values[:3], values[3:])
        box = Box(values[:3], values[3:])
    offset = header
    index_bytes = 0 if kind == FRAME_KINDS["snapshot"] else node_count * (2 if u16 else 4)
    position_at = offset + index_bytes + pad(offset + index_bytes)
    expected = position_at + node_count * (6 if quantised else 12)
    if len(data) != expected:
        raise ProtocolError("bad_length", f"counts give {expected} bytes, frame has {len(data)}")
    if any(data[offset + index_bytes : position_at]):
        raise ProtocolError("bad_header", "padding bytes must be 0")
    if kind == FRAME_KINDS["snapshot"]:
        index = np.arange(node_count, dtype=np.uint32)
    else:
        raw = np.frombuffer(data, "<u2" if u16 else "<u4", node_count, offset)
        _check_indices(raw, node_total)
        index = raw.astype(np.uint32)
    if box is not None:
        q = np.frombuffer(data, "<u2", node_count * 3, position_at).reshape(node_count, 3)
        position = (np.asarray(box.minimum) + q * np.asarray(box.step)).astype(np.float32)
    else:
        position = np.frombuffer(data, "<f4", node_count * 3, position_at).reshape(node_count, 3)
        check_finite(position, "node position")
        position = position.astype(np.float32, copy=False)
    name = "snapshot" if kind == FRAME_KINDS["snapshot"] else "delta"
    return StateFrame(name, frame_seq, base_seq, tick, time_s, node_total, index, position, box,
                      bool(flags & DISPLACEMENT))  # fmt: skip
