"""``softroom bench protocol``: size and speed of the wire formats (protocol/SPEC.md §8).

Workload: the paper's 30 × 15 × 30 lattice (13 500 nodes, spacing 0.01 m) with every node
displaced a little (the snapshot), and the nodes a grab at depth 10 reaches (N(10) = 891 on the
6-neighbour lattice, a half octahedron under a top-face node; docs/design.md §1) moved (the delta).
Each
is encoded in the full float32 form, the quantised form, and as JSON of the same content
(``json.dumps`` of the index list and of the float32 positions as numbers), by the Python codec
and, in a subprocess, the JavaScript codec (``protocol/js/bench.mjs``). Times are medians over
the repeats, in the same run, on this machine. Writes ``DIR/protocol.json``.
"""

from __future__ import annotations

import json
import platform
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import wire

SHAPE = (30, 15, 30)
SPACING_M = 0.01
DEPTH = 10
ROOT = Path(__file__).resolve().parent.parent
JS_BENCH = ROOT / "protocol" / "js" / "bench.mjs"


def lattice_workload(seed: int = 0):
    """(snapshot positions (N,3), delta indices (k,), delta positions (k,3)), float32 m."""
    nx, ny, nz = SHAPE
    grid = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1)
    rest = (grid.reshape(-1, 3) * SPACING_M).astype(np.float32)
    rng = np.random.default_rng(seed)
    snapshot = rest + rng.normal(0, 1e-3, rest.shape).astype(np.float32)
    # Nodes within graph distance DEPTH of the top-face centre (the 6-neighbour BFS, docs/design.md
    # §1).
    contact = np.array([nx // 2, ny - 1, nz // 2])
    distance = np.abs(grid.reshape(-1, 3) - contact).sum(axis=1)
    index = np.flatnonzero(distance <= DEPTH).astype(np.uint32)
    pulled = np.exp(-distance[index] / 3.0)[:, None] * np.array([0.0, 0.02, 0.0])
    delta = (rest[index] + pulled).astype(np.float32)
    return snapshot, index, delta


def _time(fn, repeats: int) -> float:
    for _ in range(2):
        fn()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter_ns()
        fn()
        samples.append((time.perf_counter_ns() - start) / 1e6)
    return statistics.median(samples)


def _measure(k: int, encode, decode, repeats: int) -> dict:
    data = encode()
    return {
        "bytes": len(data),
        "bytes_per_moved_node": len(data) / k,
        "encode_ms": _time(encode, repeats),
        "decode_ms": _time(lambda: decode(data), repeats),
    }


def _json_encode(kind, frame_seq, base_seq, index, position):
    """The frame's content as compact JSON; a snapshot, like the binary one, lists no indices."""
    obj = {"kind": kind, "frame_seq": frame_seq, "base_seq": base_seq, "tick": 1000,
           "time_s": 1.0, "node_total": 13500}  # fmt: skip
    if kind == "delta":
        obj["node_index"] = index.tolist()
    obj["node_position"] = position.ravel().tolist()
    return json.dumps(obj, separators=(",", ":")).encode()


def _json_decode(data: bytes):
    obj = json.loads(data)
    index = np.asarray(obj.get("node_index", []), np.uint32)
    return index, np.asarray(obj["node_position"], np.float32).reshape(-1, 3)


def _python_forms(kind: str, index: np.ndarray, position: np.ndarray, repeats: int) -> dict:
    box = wire.Box.around(position, margin_m=0.01)
    total = 13500

    def encoder(box_):
        if kind == "snapshot":
            return lambda: wire.encode_snapshot(1, 1000, 1.0, position, box=box_)
        return lambda: wire.encode_delta(
            2, 1, 1000, 1.0, index, position, node_total=total, box=box_
        )

    k = len(position)
    frame_seq, base_seq = (1, 0) if kind == "snapshot" else (2, 1)
    return {
        "full": _measure(k, encoder(None), wire.decode_binary, repeats),
        "quantised": _measure(k, encoder(box), wire.decode_binary, repeats),
        "json": _measure(
            k,
            lambda: _json_encode(kind, frame_seq, base_seq, index, position),
            _json_decode,
            repeats,
        ),
    }


def _javascript(workload: Path, repeats: int) -> dict:
    node = shutil.which("node")
    if node is None:
        return {"skipped": "node not found"}
    out = subprocess.run(
        [node, str(JS_BENCH), str(workload), str(repeats)],
        capture_output=True, text=True, check=True, timeout=600,
    )  # fmt: skip
    return json.loads(out.stdout)


def _quantisation_error(position: np.ndarray) -> dict:
    box = wire.Box.around(position, margin_m=0.01)
    frame = wire.decode_binary(wire.encode_snapshot(1, 0, 0.0, position, box=box))
    error = np.abs(frame.node_position.astype(np.float64) - position)
    rounding = np.spacing(np.abs(frame.node_position)).astype(np.float64) / 2
    return {
        "box_step_m": list(box.step),
        "error_bound_m": [s / 2 for s in box.step],
        "max_error_m": error.max(axis=0).tolist(),
        "within_bound": bool((error <= np.array(box.step) / 2 + rounding).all()),
        "note": "bound = step/2 plus float32 rounding of the result (SPEC §8.4)",
    }


def run_protocol_benchmark(out_dir: str | Path, quick: bool = False) -> dict:
    """Measure, write ``out_dir/protocol.json``, and return the figures."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    repeats = 5 if quick else 40
    snapshot, index, delta = lattice_workload()
    python = {
        "snapshot": _python_forms("snapshot", np.arange(len(snapshot)), snapshot, repeats),
        "delta": _python_forms("delta", index, delta, repeats),
    }
    frames = [
        wire.encode_snapshot(1, 1000, 1.0, snapshot),
        wire.encode_delta(2, 1, 1000, 1.0, index, delta, node_total=len(snapshot)),
    ]
    workload = out / "protocol-workload.bin"
    workload.write_bytes(b"".join(len(f).to_bytes(4, "little") + f for f in frames))
    try:
        javascript = _javascript(workload, repeats)
    finally:
        workload.unlink()
    quantised_delta = python["delta"]["quantised"]
    per_node, delta_bytes = quantised_delta["bytes_per_moved_node"], quantised_delta["bytes"]
    result = {
        "workload": {
            "model": f"{SHAPE[0]}x{SHAPE[1]}x{SHAPE[2]} lattice, spacing {SPACING_M} m",
            "node_total": len(snapshot), "delta_nodes": len(index), "depth": DEPTH,
            "adjacency": 6,
        },
        "python": python,
        "javascript": javascript,
        "quantisation": _quantisation_error(snapshot),
        "targets": {
            "quantised_bytes_per_moved_node_max": 10,
            "quantised_bytes_per_moved_node": per_node,
            "depth10_delta_bytes_max": 10_000,
            "depth10_delta_bytes": delta_bytes,
            "met": per_node <= 10 and delta_bytes < 10_000,
        },
        "notes": "bytes_per_moved_node = whole frame bytes / nodes in it (headers included); "
                 "times are medians in ms; json = the same content as JSON text",
        "repeats": repeats,
        "statistic": "median",
        "environment": {
            "python": sys.version.split()[0], "numpy": np.__version__,
            "platform": platform.platform(), "machine": platform.machine(),
        },
    }  # fmt: skip
    (out / "protocol.json").write_text(json.dumps(result, indent=2) + "\n")
    return result
