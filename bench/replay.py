"""How fast a recorded session replays and seeks (`softroom bench replay`; issue 19 item 2).

Per organ: a session of ``seconds`` of room time is recorded (rooms.recording.Recorder at the
server's defaults: a hash each second, a keyframe each 10 s) with one trainee dragging a free
surface node in a 1 cm circle, as a room's cycles would (4 ticks a cycle). Then, on a
rooms.replayer.Replayer:

* play-through: the whole session in cycles of 32 ticks (8x at 250 cycles a second), the
  replay's rate as a multiple of real time (what the top speed needs: 8);
* seeks: to each keyframe's tick (a restore only) and to 9.9 s after it (a restore and the
  longest re-simulation), backwards and forwards, the wall time of each, median and range over
  ``repeats`` rounds.

Writes ``DIR/replay.json``. The figures and what they mean: docs/performance/replay.md.
"""

from __future__ import annotations

import json
import math
import statistics
import time
from pathlib import Path

import numpy as np

ORGANS = ("lattice", "liver")
CYCLE_TICKS = 4
PLAY_TICKS = 32  # one cycle at 8x


def _source(name: str):
    from rooms.sources import lattice_source, phantom_source

    return lattice_source((10, 6, 10)) if name == "lattice" else phantom_source(name)


def record(source, seconds: float):
    """A recording of one trainee dragging a free surface node in a circle for ``seconds``."""
    import wire
    from rooms.config import RoomConfig
    from rooms.core import RoomCore
    from rooms.inputs import Joined, Requested
    from rooms.recording import Recorder, Recording

    config = RoomConfig()
    core = RoomCore(source, config)
    recorder = Recorder(core)
    chunks = [recorder.boundary()]
    model = source.model
    surface = np.unique(np.asarray(source.triangles).ravel())
    node = int(surface[~model.node_fixed[surface]][0])
    rest = model.node_rest_position[node]
    core.apply(Joined(core.tick, 1, "ana", "trainee"))
    core.apply(Requested(core.tick, 1, wire.Grab(seq=1, node=node)))
    seq, end = 2, round(seconds * config.physics_hz)
    while core.tick < end:
        if core.tick % 40 == 0:  # a drag every 40 ms
            angle = core.tick / config.physics_hz
            offset = 0.01 * np.array([math.cos(angle) - 1, 0.3, math.sin(angle)])
            core.apply(Requested(core.tick, 1, wire.Drag(seq=seq, target_m=tuple(rest + offset))))
            seq += 1
        core.advance(CYCLE_TICKS)
        chunk = recorder.boundary()
        if chunk is not None:
            chunks.append(chunk)
    chunks.append(recorder.finish())
    return config, Recording.from_chunks(chunks)


def _timed(call) -> float:
    start = time.perf_counter()
    call()
    return time.perf_counter() - start


def _spread(values: list[float]) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def bench_organ(name: str, seconds: float, repeats: int) -> dict:
    from rooms.replayer import Replayer

    source = _source(name)
    config, recording = record(source, seconds)
    replayer = Replayer(source, recording, config)
    span_s = (recording.end_tick - recording.start_tick) / config.physics_hz

    def play_through() -> None:
        while not replayer.at_end:
            replayer.advance(PLAY_TICKS)

    played = _timed(play_through)
    assert replayer.mismatch_tick is None, "a recorded hash did not match"
    keyframes = [k.tick for k in recording.keyframes]
    hz = config.physics_hz
    targets = {
        "to a keyframe": keyframes[1:],  # the first is where a seek from the start is
        "9.9 s after a keyframe": [t + round(9.9 * hz) for t in keyframes
                                   if t + round(9.9 * hz) <= recording.end_tick],
    }  # fmt: skip
    seeks = {}
    for what, ticks in targets.items():
        times = []
        for _ in range(repeats):
            for tick in ticks[::-1] + ticks:  # backwards, then forwards
                replayer.seek(recording.start_tick)
                times.append(_timed(lambda tick=tick: replayer.seek(tick)))
        seeks[what] = _spread(times)
    return {
        "nodes": source.model.node_count, "recorded_s": span_s,
        "keyframes": len(keyframes), "inputs": len(recording.inputs),
        "play_through_wall_s": played, "replay_x_real_time": span_s / played,
        "seek_s": seeks,
    }  # fmt: skip


def run_replay_benchmark(out: Path, *, quick: bool = False) -> dict:
    """Every organ's figures (module docstring), written to ``out/replay.json``."""
    seconds, repeats = (12.0, 1) if quick else (31.0, 3)
    results = {name: bench_organ(name, seconds, repeats) for name in ORGANS}
    out.mkdir(parents=True, exist_ok=True)
    (out / "replay.json").write_text(json.dumps(results, indent=2))
    return results
