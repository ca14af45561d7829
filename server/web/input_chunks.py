"""A recorded chunk of a room's input log as bytes, and back, exactly (issue 19).

Most of a busy room's log is drags (60 a second from each trainee dragging, SPEC §6.14), and a
drag target is three float64s a pointer made, full of noise in their low bits: rooms.inputs'
JSON lines spell each in ~19 digits. Here a chunk is columns instead: every entry's tick as a
delta, a kind byte, and for the drags their user, their seq as a delta from that user's last,
and their target's bits XOR'd with that user's last target (a slowly moving point shares its
sign, exponent and top mantissa bits with the last), the eight bytes of those words in planes
so zlib finds the zeros; a target whose coordinates are whole micrometres (a client that rounds
them) as micrometre deltas from that user's last instead; any other entry as rooms.inputs' JSON
lines. Figures:
docs/performance/recording.md; the format: docs/decisions/recording.md.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Sequence

import numpy as np

import wire
from rooms import inputs as input_log
from rooms.inputs import Input, Requested

#: The first byte of a chunk this module writes (format 1, zlib'd JSON lines, is read too).
FORMAT = b"\x02"
JSON_LINES = b"\x01"
#: zlib level: a chunk is a second of inputs, compressed on the store's writer thread.
ZLIB_LEVEL = 9
_DRAG, _OTHER, _MICRO_DRAG = 0, 1, 2
_SECTIONS = 7
_LENGTH = struct.Struct("<I")
#: Largest coordinate in micrometres the micrometre form takes (SPEC §3's max_coordinate_m).
_MAX_MICROS = round(float(wire.LIMITS["max_coordinate_m"]) * 1e6)


def encode(entries: Sequence[Input]) -> bytes:
    ticks, kinds, users, seqs = bytearray(), bytearray(), bytearray(), bytearray()
    micros: bytearray = bytearray()
    targets, others = [], []
    last_tick = 0
    last_seq: dict[int, int] = {}
    last_target: dict[int, np.ndarray] = {}
    last_micros: dict[int, tuple[int, ...]] = {}
    for entry in entries:
        _varint(ticks, entry.tick - last_tick)
        last_tick = entry.tick
        message = _plain_drag(entry)
        if message is not None:
            _varint(users, entry.user)
            _varint(seqs, _zigzag(message.seq - last_seq.get(entry.user, 0)))
            last_seq[entry.user] = message.seq
            whole = _micrometres(message.target_m)
            if whole is not None:
                kinds.append(_MICRO_DRAG)
                before = last_micros.get(entry.user, (0, 0, 0))
                for value, previous in zip(whole, before, strict=True):
                    _varint(micros, _zigzag(value - previous))
                last_micros[entry.user] = whole
                continue
            kinds.append(_DRAG)
            bits = np.array(message.target_m, dtype="<f8").view("<u8")
            targets.append(bits ^ last_target.get(entry.user, 0))
            last_target[entry.user] = bits
        else:
            kinds.append(_OTHER)
            others.append(entry)
    words = np.array(targets, dtype="<u8").reshape(-1)
    planes = words.view(np.uint8).reshape(-1, 8).T.tobytes()
    text = input_log.dumps(others).encode()
    sections = [bytes(ticks), bytes(kinds), bytes(users), bytes(seqs), planes, bytes(micros), text]
    body = b"".join(_LENGTH.pack(len(s)) + s for s in sections)
    return FORMAT + zlib.compress(body, ZLIB_LEVEL)


def decode(data: bytes) -> list[Input]:
    """The entries of a chunk :func:`encode` wrote (or format 1); ValueError for other bytes."""
    data = bytes(data)
    if data[:1] not in (FORMAT, JSON_LINES):
        raise ValueError(f"a chunk of inputs in format {data[:1]!r}: this server reads 1 and 2")
    try:
        body = zlib.decompress(data[1:])
        if data[:1] == JSON_LINES:
            return input_log.loads(body.decode())
        return _columns(body)
    except (zlib.error, UnicodeDecodeError, struct.error, IndexError, StopIteration) as error:
        raise ValueError(f"a damaged chunk of inputs: {error!r}") from None


def _columns(body: bytes) -> list[Input]:
    sections, at = [], 0
    for _ in range(_SECTIONS):
        (length,) = _LENGTH.unpack_from(body, at)
        sections.append(body[at + 4 : at + 4 + length])
        at += 4 + length
        if at > len(body):
            raise ValueError("a damaged chunk of inputs: a section runs past its end")
    ticks, kinds, users, seqs, planes, micro_bytes, text = sections
    drags = kinds.count(_DRAG)
    if len(planes) != drags * 24:
        raise ValueError(f"a damaged chunk of inputs: {len(planes)} bytes for {drags} targets")
    words = np.frombuffer(planes, np.uint8).reshape(8, -1).T.copy().view("<u8").reshape(-1, 3)
    others = iter(input_log.loads(text.decode()))
    tick_values, user_values, seq_values = _varints(ticks), _varints(users), _varints(seqs)
    micro_values = iter(_unzigzag(v) for v in _varints(micro_bytes))
    entries: list[Input] = []
    tick, drag, dragged = 0, 0, 0
    last_seq: dict[int, int] = {}
    last_target: dict[int, np.ndarray] = {}
    last_micros: dict[int, tuple[int, ...]] = {}
    for number, kind in enumerate(kinds):
        tick += tick_values[number]
        if kind == _OTHER:
            entry = next(others)
            if entry.tick != tick:
                raise ValueError(f"a damaged chunk of inputs: entry {number} at another tick")
            entries.append(entry)
            continue
        user = user_values[dragged]
        seq = last_seq.get(user, 0) + _unzigzag(seq_values[dragged])
        last_seq[user] = seq
        dragged += 1
        if kind == _MICRO_DRAG:
            before = last_micros.get(user, (0, 0, 0))
            whole = (before[0] + next(micro_values), before[1] + next(micro_values),
                     before[2] + next(micro_values))  # fmt: skip
            last_micros[user] = whole
            target = (whole[0] / 1e6, whole[1] / 1e6, whole[2] / 1e6)
        else:
            bits = words[drag] ^ last_target.get(user, 0)
            last_target[user] = bits
            x, y, z = (float(v) for v in bits.view("<f8"))
            target = (x, y, z)
            drag += 1
        entries.append(Requested(tick, user, wire.Drag(seq=seq, target_m=target)))
    return entries


def _micrometres(target) -> tuple[int, ...] | None:
    """``target`` in whole micrometres, when each coordinate is exactly the double nearest to
    one (k / 1e6 is that double: a correctly rounded division), else None."""
    whole = tuple(round(v * 1e6) for v in target)
    if all(abs(k) <= _MAX_MICROS and k / 1e6 == v for k, v in zip(whole, target, strict=True)):
        return whole
    return None


def _plain_drag(entry: Input) -> wire.Drag | None:
    """The drag ``entry`` requests, if it is one with nothing but a seq and a target."""
    if not isinstance(entry, Requested) or not isinstance(entry.message, wire.Drag):
        return None
    message = entry.message
    return message if message == wire.Drag(seq=message.seq, target_m=message.target_m) else None


def _varint(out: bytearray, value: int) -> None:
    if value < 0:
        raise ValueError(f"a negative count {value} (ticks go forward)")
    while value >= 0x80:
        out.append((value & 0x7F) | 0x80)
        value >>= 7
    out.append(value)


def _varints(data: bytes) -> list[int]:
    values, value, shift = [], 0, 0
    for byte in data:
        value |= (byte & 0x7F) << shift
        if byte & 0x80:
            shift += 7
        else:
            values.append(value)
            value, shift = 0, 0
    return values


def _zigzag(value: int) -> int:
    return value * 2 if value >= 0 else -value * 2 - 1


def _unzigzag(value: int) -> int:
    return value // 2 if value % 2 == 0 else -(value + 1) // 2
