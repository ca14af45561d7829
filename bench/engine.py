"""``softroom bench engine``: the engine's timings (issue 2), the paper's Fig. 6 and more.

What it measures, all in one run on this machine (medians; compare figures as ratios):

* ``bfs_counts``: nodes the propagation search reaches from a top-face node of a box large
  enough to be a half-space, at depths 0..15, for 6, 18 and 26 neighbours (6 must equal
  N(n) = (n+1)(2n²+4n+3)/3, docs/design.md §1).
* Fig. 6 on the paper's 30x15x30 lattice, a drag on the top-centre node, depths 1..20, at 6
  neighbours (the paper's lattice) and 18 (the product default):
  - ``init``: creating the Simulation and adding the drag (the queue is not built yet);
  - ``queue``: one ``PropagationSearch.search`` at that depth;
  - ``region``: one position update of the region, timed as ``sim.run_steps`` of many steps
    in one numba call divided by the steps: ``median_s`` for the engine's default update (all
    region nodes from the step's start positions), ``ordered_median_s`` for the paper's sweep
    in queue order (``Simulation(ordered=True)``, which needs a smaller stable step: both steps
    and the cost per simulated ms are given); ``step_call_s`` is one guarded ``sim.step(dt)``
    call, Python overhead included.
  The first call of each is left out of the median and reported as ``first_call_s``.
* ``full``: the full-body symplectic Euler step (every free node) on 30x15x30 and 100x50x100
  at 6 and 18 neighbours: the public ``symplectic_euler`` (the engine's own serial/parallel
  choice), the bare serial and parallel kernels, and the plain numpy step of bench.baseline.
* ``threading``: serial against parallel kernels on the ``workqueue`` and ``omp`` layers, with
  the other core idle and with it held by a busy-loop process, each layer in its own
  subprocess (numba fixes the layer per process).
* the organ phantoms' region steps (bench.organs_bench, issue 3).
* ``room_cycle``: a room of five drags' cycle on 30x15x30, the packed region step per active
  node-step and the Python overhead per cycle (bench.room_cycle, issue 22).

The cases are in bench.engine_cases and bench.threading_study, the targets in
bench.engine_targets, the chart in bench.engine_chart. Writes ``DIR/engine.json`` and
``DIR/engine.png``; returns the JSON document.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from bench.engine_cases import (
    FIG6_DEPTHS,
    LARGE_SHAPE,
    PAPER_SHAPE,
    QUICK_DEPTHS,
    bfs_counts,
    fig6_cases,
    full_case,
)
from bench.engine_chart import write_chart
from bench.engine_targets import targets
from bench.room_cycle import room_cycle_case
from bench.threading_study import threading_study


def organ_cases(quick: bool) -> list[dict]:
    """The phantoms' cases (issue 3), or none if the organs package is not installed."""
    try:
        import organs  # noqa: F401
    except ImportError:
        return []
    from bench.organs_bench import phantom_cases

    return phantom_cases(quick)


def run_engine_benchmark(out, quick: bool = False) -> dict:
    """Run every case (module docstring), write DIR/engine.json and DIR/engine.png."""
    from bench.machine import machine_info

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    repeats = 3 if quick else 15
    depths = QUICK_DEPTHS if quick else FIG6_DEPTHS
    cases = []
    for neighbours in (6, 18):
        cases += fig6_cases(neighbours, depths, repeats)
    shapes = (PAPER_SHAPE,) if quick else (PAPER_SHAPE, LARGE_SHAPE)
    for shape in shapes:
        for neighbours in (6, 18):
            small = shape == PAPER_SHAPE
            cases.append(
                full_case(
                    shape,
                    neighbours,
                    repeats=(20 if quick else 200) if small else 20,
                    baseline_repeats=(3 if quick else 20) if small else 3,
                )
            )
    threading_shapes = (PAPER_SHAPE,) if quick else (PAPER_SHAPE, (60, 30, 60), LARGE_SHAPE)
    threading = threading_study(
        threading_shapes, repeats=10 if quick else 100, rounds=1 if quick else 3
    )
    cases += organ_cases(quick)
    cases.append(room_cycle_case(repeats=50 if quick else 400))
    document = {
        "benchmark": "engine",
        "quick": quick,
        "machine": machine_info(),
        "bfs_counts": bfs_counts(),
        "cases": cases,
        "threading": threading,
    }
    document["targets"] = targets(cases, threading)
    document["wall_s"] = time.perf_counter() - started
    (out / "engine.json").write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")
    write_chart(document, out / "engine.png")
    return document


if __name__ == "__main__":
    run_engine_benchmark(
        sys.argv[1] if len(sys.argv) > 1 else "bench-out", quick="--quick" in sys.argv
    )
