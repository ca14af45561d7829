"""What a room's checkpoint costs (rooms.checkpoint): capture() on the physics thread, encode()
on another, the blob's size, and decode() + restore() at a restart; docs/performance/checkpoint.md.

Three rooms, each after 0.2 s of one user's drag: the 12x6x12 lattice, the paper's box (the
30x15x30 "paper-box" phantom) and the liver phantom. The steps are timed in alternating rounds
(capture, each encoding, a cycle's physics, ...) so that the machine's drift falls on all alike;
prints one JSON object of medians and ranges, ms, and sizes, bytes.

    .venv/bin/python docs/performance/checkpoint_cost.py [--rounds 21]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import zlib

import numpy as np

import wire
from rooms import RoomConfig, lattice_source
from rooms import checkpoint as ck
from rooms.core import RoomCore
from rooms.inputs import Joined, Requested
from rooms.sources import phantom_source

CHECKPOINT_PERIOD_S = 5.0  # the shell's planned period (issue 18: "every few seconds")


def rooms():
    yield "lattice 12x6x12", lattice_source((12, 6, 12))
    yield "paper box 30x15x30", phantom_source("paper-box")
    yield "liver phantom", phantom_source("liver")


def dragged_core(source) -> RoomCore:
    """A core with one trainee dragging the highest free node up by 4 mm for 0.2 s."""
    core = RoomCore(source, RoomConfig())
    model = source.model
    height = np.where(model.node_fixed, -np.inf, model.node_rest_position[:, 1])
    node = int(np.argmax(height))
    core.apply(Joined(0, 1, "ana", "trainee"))
    grab = json.dumps({"type": "grab", "seq": 1, "node": node})
    core.apply(Requested(0, 1, wire.decode_control(grab, "client")))
    for step in range(50):
        target = model.node_rest_position[node] + [0.0, 0.004 * min(1.0, step / 25), 0.0]
        text = json.dumps({"type": "drag", "seq": 2 + step, "target_m": target.tolist()})
        core.apply(Requested(core.tick, 1, wire.decode_control(text, "client")))
        core.advance(4)
    core.take_outputs()
    return core


def timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return (time.perf_counter() - start) * 1e3


def summary(samples: list[float]) -> dict:
    return {"median": round(statistics.median(samples), 3),
            "range": [round(min(samples), 3), round(max(samples), 3)]}  # fmt: skip


def position_sizes(snapshot, model) -> dict:
    """zlib-1 bytes of the positions as they are and XORed with the rest positions (nodes at
    rest become zero bytes): what a rest-relative encoding would save."""
    position = np.ascontiguousarray(snapshot.arrays["node_position"]).view(np.uint64)
    rest = np.ascontiguousarray(model.node_rest_position).view(np.uint64)
    return {
        "bytes_positions_zlib1": len(zlib.compress(position.tobytes(), 1)),
        "bytes_positions_xor_rest_zlib1": len(zlib.compress((position ^ rest).tobytes(), 1)),
    }


def measure(source, rounds: int) -> dict:
    core = dragged_core(source)
    snapshot = ck.capture(core)
    blob = ck.encode(snapshot)
    ck.restore(source, core.config, ck.decode(blob))  # the first restore's one-off costs
    steps = {
        "capture": lambda: ck.capture(core),
        "state_hash": core.state_hash,  # what capture would cost more if it took the hash
        "snapshot_hash": lambda: ck.snapshot_hash(snapshot),  # encode takes it instead
        "encode_zlib1": lambda: ck.encode(snapshot),
        "encode_plain": lambda: ck.encode(snapshot, compress=False),
        "decode": lambda: ck.decode(blob),
        "restore": lambda: ck.restore(source, core.config, ck.decode(blob)),
        "new_core": lambda: RoomCore(source, core.config),  # what a restart pays anyway
        "cycle_physics": lambda: core.step_physics(4),  # one 4 ms cycle's ticks (not committed)
    }
    samples: dict[str, list[float]] = {name: [] for name in steps}
    for _ in range(rounds):
        for name, fn in steps.items():
            samples[name].append(timed(fn))
    raw = ck.encode(snapshot, compress=False)
    _, _, _, header_bytes, array_bytes = ck.PREFIX.unpack_from(raw)
    records = raw[ck.PREFIX.size + header_bytes :][:array_bytes]
    result = {
        "nodes": source.model.node_count,
        "springs": source.model.spring_count,
        "active_nodes": core.active_nodes,
        "bytes_plain": len(raw),
        "bytes_zlib1": len(blob),
        "bytes_zlib6": len(raw) - array_bytes + len(zlib.compress(records, 6)),
        "ms_zlib6": round(timed(lambda: zlib.compress(records, 6)), 3),
        "ms": {name: summary(v) for name, v in samples.items()},
        **position_sizes(snapshot, source.model),
    }
    capture_ms = statistics.median(samples["capture"])
    result["capture_share_of_physics_thread_at_5s"] = capture_ms / (CHECKPOINT_PERIOD_S * 1e3)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=21)
    args = parser.parse_args()
    print(json.dumps({name: measure(source, args.rounds) for name, source in rooms()}, indent=1))


if __name__ == "__main__":
    main()
