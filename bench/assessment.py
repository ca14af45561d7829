"""What assessing costs a room's physics (`softroom bench assessment`).

A room core on an organ, three trainees dragging (a target moved every 4-tick cycle, as the
room's loop does), stepped in short runs of each kind in alternating order on the same core:
plain, split as an assessor splits but sampling nothing, and assessed; the figures are the
median paired rate ratios to plain (the machine is noisy: docs/performance/assessment.md), and
the least time one sample and one tick took (min of 7), with the share of a 10-tick span the
sample is. Writes ``DIR/assessment.json``.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

ORGANS = ("liver", "paper-box")
TICKS_PER_CYCLE = 4


def _core(organ: str):
    import wire
    from rooms.assessment import Assessor
    from rooms.config import RoomConfig
    from rooms.core import RoomCore
    from rooms.inputs import Joined, Requested
    from rooms.sources import phantom_source

    source = phantom_source(organ)
    core = RoomCore(source, RoomConfig())
    assessor = Assessor(core)
    surface = np.unique(np.asarray(source.triangles).ravel())
    free = surface[~source.model.node_fixed[surface]]
    nodes = [int(n) for n in free[np.linspace(0, free.size - 1, 3).astype(int)]]
    for user, node in enumerate(nodes, start=1):
        core.apply(Joined(0, user, f"t{user}", "trainee"))
        core.apply(Requested(0, user, wire.Grab(seq=1, node=node)))
    return core, assessor, nodes


def _drive(core, nodes, cycles: int) -> float:
    """Wall seconds of ``cycles`` cycles: a drag per trainee, then the cycle's ticks."""
    import wire
    from rooms.inputs import Requested

    rest = core.source.model.node_rest_position
    start = time.perf_counter()
    for _ in range(cycles):
        phase = core.tick * core.tick_s
        for user, node in enumerate(nodes, start=1):
            offset = 0.015 * np.array([math.sin(phase + user), 0.6, math.cos(phase)])
            drag = wire.Drag(seq=2, target_m=(rest[node] + offset).tolist())
            core.apply(Requested(core.tick, user, drag))
        core.take_outputs()
        core.advance(TICKS_PER_CYCLE)
    return time.perf_counter() - start


def _sample_cost(core, assessor, repeats: int = 7, samples: int = 200) -> float:
    """The least wall seconds one sample took, over ``repeats`` runs of ``samples``."""
    best = math.inf
    from rooms.assessment import SAMPLE_TICKS

    tick = core.tick // SAMPLE_TICKS * SAMPLE_TICKS
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(samples):
            assessor.sample(core, tick)
        best = min(best, (time.perf_counter() - start) / samples)
    return best


def _tick_cost(core, nodes, repeats: int = 7, cycles: int = 100) -> float:
    """The least wall seconds one tick took (no assessor), over ``repeats`` runs."""
    core.assessor = None
    return min(_drive(core, nodes, cycles) for _ in range(repeats)) / (cycles * TICKS_PER_CYCLE)


class _NoSample:
    """Splits the advance as an assessor does, samples nothing: the split's own cost."""

    def sample(self, core, tick: int) -> None:
        pass


def _alternated(core, assessor, nodes, reps: int, cycles: int) -> dict:
    """Short runs of each kind in alternating order; the median paired rate ratio to plain."""
    kinds = (("plain", None), ("split", _NoSample()), ("assessed", assessor))
    times: dict[str, list[float]] = {kind: [] for kind, _ in kinds}
    for rep in range(reps):
        for kind, attached in kinds if rep % 2 == 0 else kinds[::-1]:
            core.assessor = attached
            times[kind].append(_drive(core, nodes, cycles))
    plain = times["plain"]
    return {
        f"{kind}_ratio": float(np.median([p / t for p, t in zip(plain, times[kind], strict=True)]))
        for kind in ("split", "assessed")
    }


def run_assessment_benchmark(out: Path, *, reps: int = 60, cycles: int = 10) -> dict:
    results = {}
    for organ in ORGANS:
        core, assessor, nodes = _core(organ)
        core.assessor = assessor
        _drive(core, nodes, 250)  # warm: the kernels compiled, the regions grown
        row = {"nodes": core.node_count, "trainees": len(nodes), "reps": reps, "cycles": cycles}
        row |= _alternated(core, assessor, nodes, reps, cycles)
        sample_s, tick_s = _sample_cost(core, assessor), _tick_cost(core, nodes)
        row |= {"sample_us": 1e6 * sample_s, "tick_us": 1e6 * tick_s,
                "sample_share": sample_s / (10 * tick_s + sample_s)}  # fmt: skip
        results[organ] = row
        print(organ, row, flush=True)
    out.mkdir(parents=True, exist_ok=True)
    (out / "assessment.json").write_text(json.dumps(results, indent=1) + "\n")
    return results
