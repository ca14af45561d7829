"""A/B of docs/performance/wire.md: the by-hand frame readers that callers had before (copied
here) against wire.layout's, in one process, alternating rounds.

Run: .venv/bin/python docs/performance/wire_ab.py
"""

import statistics
import struct
import timeit

import numpy as np

import rooms.watch
import wire
from rooms.clients import Client
from rooms.config import RoomConfig
from rooms.delta import Quantiser
from rooms.watch import WatchView

rng = np.random.default_rng(0)
n = 13500  # the 30×15×30 box
value = rng.uniform(-0.01, 0.01, (n, 3)).astype(np.float32)
box = wire.Box.around(value, margin_m=0.01)
index = np.sort(rng.choice(n, 611, replace=False)).astype(np.uint32)  # the observers' median delta
delta = wire.encode_delta(
    2, 1, 5, 0.1, index, value[index], node_total=n, box=box, displacement=True
)

_COMMON = struct.Struct("<2sBBHH")  # SPEC §8.1
_STATE = struct.Struct("<IIdIIII")  # SPEC §8.3
_BOX = struct.Struct("<6f")  # SPEC §8.4
_QUANTISED, _INDEX_U16 = 1, 2
_SNAPSHOT = wire.frames.FRAME_KINDS["snapshot"]


def peek_node(data: bytes, node: int) -> tuple[int, np.ndarray | None]:
    """bench/server_bench.py before: (frame_seq, the (3,) float32 value the frame carries for
    ``node``, or None).

    Reads only the header, the index block and one node's values (SPEC §8.3–8.4), so that one
    load-generator process can follow many users' streams without decoding every node of every
    frame, work the latency figures would charge to the server (with 10 users the median went
    24.6 → 23.0 ms, the p99 stayed 45–46 ms). tests/bench/test_server_bench.py checks it
    against wire.decode_binary.
    """
    _, _, kind, flags, _ = _COMMON.unpack_from(data)
    frame_seq, _, _, _, _, count, _ = _STATE.unpack_from(data, _COMMON.size)
    offset = _COMMON.size + _STATE.size
    box = None
    if flags & _QUANTISED:
        box = _BOX.unpack_from(data, offset)
        offset += _BOX.size
    if kind == _SNAPSHOT:
        where = node if node < count else None
    else:
        width = 2 if flags & _INDEX_U16 else 4
        index = np.frombuffer(data, "<u2" if width == 2 else "<u4", count, offset)
        offset += count * width
        offset += -offset % 4
        where = int(np.searchsorted(index, node))
        if where >= count or index[where] != node:
            where = None
    if where is None:
        return frame_seq, None
    if box is None:
        return frame_seq, np.frombuffer(data, "<f4", 3, offset + 12 * where).copy()
    q = np.frombuffer(data, "<u2", 3, offset + 6 * where)
    return frame_seq, (np.asarray(box[:3]) + q * np.asarray(box[3:])).astype(np.float32)


_NUMBERS = struct.Struct("<II")


def old_renumbered(frame, frame_seq, base_seq):  # rooms/watch.py before
    view = memoryview(frame)
    return b"".join((view[:8], _NUMBERS.pack(frame_seq, base_seq), view[16:]))


_STATE_HEAD = struct.Struct("<2sBBHHIIdI")


def old_header(data):  # loadtest/client.py's observer before
    _, _, kind, _, _, frame_seq, _, _, _ = _STATE_HEAD.unpack_from(data)
    if kind == 1:
        return None
    return kind == 2, struct.unpack_from("<I", data, 32)[0], frame_seq


def new_header(data):  # loadtest/client.py's observer now
    header = wire.read_frame_header(data)
    if not isinstance(header, wire.StateHeader):
        return None
    return header.kind == "snapshot", header.node_count, header.frame_seq


node = int(index[300])
# WatchView.send to 100 observers in step (one group): the renumbering per client
rest = np.zeros((n, 3))
quantiser = Quantiser(rest, 0.05)
view = WatchView(quantiser, 50e-6, quantiser.shared(0, 0.0, rest))
position = rest.copy()
position[index] += 1e-3
view.advance(quantiser.shared(1, 0.001, position))
watchers = [Client(i, "o", "observer", RoomConfig(), n, 0.0) for i in range(100)]
for w in watchers:
    w.written(view.snapshot(w))  # all in step: one delta, renumbered 100 times


def send_with(renumber):
    def run():
        rooms.watch.wire.renumber_frame = renumber
        for w in watchers:
            w.send_state.last_serial = 1
            w.outbox.clear()
        view.send(watchers)

    return run


new_renumber = wire.renumber_frame
pairs = {
    "renumber (4954-byte delta)": (
        lambda: old_renumbered(delta, 41, 40),
        lambda: new_renumber(delta, 41, 40),
        2000,
    ),
    "observer header read": (lambda: old_header(delta), lambda: new_header(delta), 2000),
    "bench one-node read": (
        lambda: peek_node(delta, node),
        lambda: (wire.read_frame_header(delta).frame_seq, wire.read_node(delta, node)),
        500,
    ),
    "WatchView.send, 100 observers": (send_with(old_renumbered), send_with(new_renumber), 20),
}
for name, (old, new, number) in pairs.items():
    a, b = [], []
    for _ in range(200):  # alternating rounds
        a.append(timeit.timeit(old, number=number) / number * 1e9)
        b.append(timeit.timeit(new, number=number) / number * 1e9)
    wire.renumber_frame = new_renumber
    ratio = [y / x for x, y in zip(a, b, strict=True)]
    q = statistics.quantiles(ratio, n=10)
    print(
        f"{name}: before min {min(a):.0f} ns / median {statistics.median(a):.0f}; "
        f"after min {min(b):.0f} / median {statistics.median(b):.0f}; "
        f"after/before: of minima {min(b) / min(a):.2f}, "
        f"median ratio {statistics.median(ratio):.2f} (p10-p90 {q[0]:.2f}-{q[-1]:.2f})"
    )
