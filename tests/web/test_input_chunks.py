"""web.input_chunks: a chunk of inputs reads back exactly (every float's bits), drags and other
entries interleaved, full-precision and whole-micrometre targets; JSON-lines chunks (format 1)
still read; damaged bytes and an unknown format are refused by name."""

import math
import struct
import zlib

import numpy as np
import pytest

import wire
from rooms import inputs as input_log
from rooms.inputs import Joined, LeaseExpired, Left, Requested
from web.input_chunks import decode, encode


def _drag(tick, user, seq, target):
    return Requested(tick, user, wire.Drag(seq=seq, target_m=tuple(target)))


def _entries():
    rng = np.random.default_rng(7)
    entries = [Joined(3, 1, "ana", "trainee"), Joined(3, 2, "bo", "trainee"),
               Requested(4, 1, wire.Grab(seq=1, node=17))]  # fmt: skip
    for k in range(200):
        tick = 8 + 4 * k
        for user in (1, 2):
            target = 0.02 + 0.01 * np.sin(k / 30 + user) + rng.normal(size=3) * 1e-5
            entries.append(_drag(tick, user, 2 + k - 50 * (k > 120), target))  # seq may go back
        if k % 50 == 0:
            entries.append(_drag(tick, 2, 900, [round(0.0123456 * (k - 100), 6), -1e-6, 10.0]))
    entries += [LeaseExpired(900, 2), Left(901, 1, "dropped"), _drag(5_000_000, 1, 3, [0, 0, 0])]
    return entries


def _bits(entries):
    return [np.array(e.message.target_m).view("<u8").tolist() for e in entries
            if isinstance(e, Requested) and isinstance(e.message, wire.Drag)]  # fmt: skip


def test_a_chunk_reads_back_exactly():
    entries = _entries()
    back = decode(encode(entries))
    assert back == entries and _bits(back) == _bits(entries)
    assert decode(encode([])) == []


def test_whole_micrometres_take_less_than_full_precision():
    steps = [(0.01 * math.sin(k / 40), 0.05, 0.01 * math.cos(k / 40)) for k in range(300)]
    full = [_drag(4 * k, 1, k + 1, target) for k, target in enumerate(steps)]
    whole = [
        _drag(4 * k, 1, k + 1, [round(v, 6) for v in target]) for k, target in enumerate(steps)
    ]
    assert decode(encode(whole)) == whole and _bits(decode(encode(whole))) == _bits(whole)
    assert len(encode(whole)) < len(encode(full)) / 2


def test_a_json_lines_chunk_still_reads():
    entries = _entries()[:20]
    assert decode(b"\x01" + zlib.compress(input_log.dumps(entries).encode())) == entries


@pytest.mark.parametrize(
    "damage, message",
    [(lambda b: b"\x09" + b[1:], "format b'\\\\t'"), (lambda b: b[:-5], "damaged"),
     (lambda b: b"\x02" + zlib.compress(struct.pack("<I", 9) + b"\x00"), "damaged"),
     (lambda b: b"", "format")],
)  # fmt: skip
def test_damaged_bytes_are_refused(damage, message):
    with pytest.raises(ValueError, match=message):
        decode(damage(encode(_entries())))


def test_ticks_that_go_back_are_refused():
    with pytest.raises(ValueError, match="ticks go forward"):
        encode([Joined(5, 1, "ana", "trainee"), Joined(4, 2, "bo", "trainee")])
