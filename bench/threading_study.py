"""The engine bench's threading study: serial against parallel kernels per threading layer,
the other core idle and busy, each layer in its own subprocess (numba fixes it per process)."""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

from bench.engine_cases import jacobi_step, perturbed_states
from bench.timing import median_p90, time_samples

ROOT = Path(__file__).resolve().parent.parent
#: The numba threading layers the threading study compares (tbb is not installed here).
LAYERS = ("workqueue", "omp")
#: Longest a busy-loop competitor may live, s, whatever happens to this process.
BUSY_LIFETIME_S = 300


def threading_probe(shapes, repeats: int) -> dict:
    """In this process: serial and parallel kernel medians per 18-neighbour box (JSON-ready).

    Run by :func:`threading_study` in a subprocess per threading layer.
    """
    from tissue import parallelism

    rows = [_probe_shape(shape, repeats) for shape in shapes]
    return {
        "layer": parallelism.threading_layer(),
        "threads": parallelism.thread_count(),
        "rows": rows,
    }


def _probe_shape(shape, repeats: int) -> dict:
    """threading_probe's row for one box."""
    import numba

    import tissue
    from tissue import integrators, parallelism
    from tissue.forces import kernel_model, no_contacts
    from tissue.jacobi import JACOBI_KERNELS
    from tissue.stability import stable_time_step

    model = tissue.box_lattice(shape, neighbours=18)
    M, C, free = kernel_model(model), no_contacts(model.node_count), model.free_nodes
    dt = stable_time_step(model)
    pair = list(perturbed_states(model))
    count = max(10, int(repeats * 13_500 / model.node_count))
    row = {"lattice": list(shape), "nodes": model.node_count, "repeats": count}

    def run(kernel):
        jacobi_step(kernel, free, pair, M, C, dt)

    serial = JACOBI_KERNELS[("symplectic_euler", False, False)]
    parallel = JACOBI_KERNELS[("symplectic_euler", False, True)]
    row["serial_s"], row["serial_p90_s"] = median_p90(
        time_samples(lambda: run(serial), count, warmup=2)[0]
    )
    threads = numba.config.NUMBA_NUM_THREADS
    for n in sorted({1, threads}, reverse=True):
        numba.set_num_threads(n)
        row[f"parallel_{n}t_s"], row[f"parallel_{n}t_p90_s"] = median_p90(
            time_samples(lambda: run(parallel), count, warmup=2)[0]
        )
    numba.set_num_threads(threads)
    row["parallel_s"] = row[f"parallel_{threads}t_s"]
    row["parallel_p90_s"] = row[f"parallel_{threads}t_p90_s"]
    row["engine_default_s"], row["engine_default_p90_s"] = median_p90(
        time_samples(
            lambda: integrators.symplectic_euler(model, pair[0], pair[1], None, dt),
            count,
            warmup=2,
        )[0]
    )
    row["engine_uses_parallel"] = bool(parallelism.use_parallel(free.size))
    return row


def _start_busy_core() -> subprocess.Popen:
    """A process that spins on one core for at most BUSY_LIFETIME_S (the server's event loop)."""
    code = (
        "import time\n"
        f"end = time.monotonic() + {BUSY_LIFETIME_S}\n"
        "while time.monotonic() < end:\n"
        "    pass\n"
    )
    return subprocess.Popen([sys.executable, "-c", code])


def _stop(process: subprocess.Popen) -> None:
    process.kill()
    process.wait(timeout=10)


def threading_study(shapes, repeats: int, rounds: int = 1) -> dict:
    """threading_probe on each layer, other core idle and busy, each in its own subprocess.

    ``rounds`` repeats the four conditions, interleaved, so that a burst of load from some other
    process on a shared machine lands on one round, not on one condition.
    """
    code = (
        "import json, sys\n"
        "from bench.threading_study import threading_probe\n"
        "print(json.dumps(threading_probe(json.loads(sys.argv[1]), int(sys.argv[2]))))"
    )
    runs = []
    conditions = [
        (r, layer, busy) for r in range(rounds) for layer in LAYERS for busy in (False, True)
    ]
    for round_index, layer, busy in conditions:
        env = {**os.environ, "NUMBA_THREADING_LAYER": layer}
        competitor = _start_busy_core() if busy else None
        try:
            time.sleep(0.2 if busy else 0.0)
            done = subprocess.run(
                [
                    sys.executable,
                    "-c",
                    code,
                    json.dumps([list(s) for s in shapes]),
                    str(repeats),
                ],
                env=env,
                cwd=ROOT,
                capture_output=True,
                text=True,
                timeout=BUSY_LIFETIME_S,
                check=False,
            )
        finally:
            if competitor is not None:
                _stop(competitor)
        if done.returncode != 0:
            runs.append(
                {
                    "round": round_index,
                    "requested_layer": layer,
                    "other_core": "busy" if busy else "idle",
                    "error": done.stderr.strip().splitlines()[-1:],
                }
            )
            continue
        result = json.loads(done.stdout.strip().splitlines()[-1])
        runs.append(
            {
                "round": round_index,
                "requested_layer": layer,
                "other_core": "busy" if busy else "idle",
                **result,
            }
        )
    return {"rounds": rounds, "runs": runs, "recommendation": recommend(runs)}


def aggregate(runs: list[dict]) -> dict:
    """{(layer, other_core, lattice): {figure: median over rounds}} of the runs' rows."""
    grouped: dict[tuple, dict[str, list]] = {}
    for run in runs:
        for row in run.get("rows", []):
            key = (run["layer"], run["other_core"], tuple(row["lattice"]))
            figures = grouped.setdefault(key, {})
            for name, value in row.items():
                if name.endswith("_s"):
                    figures.setdefault(name, []).append(value)
            figures.setdefault("nodes", []).append(row["nodes"])
    return {
        key: {name: statistics.median(values) for name, values in figures.items()}
        for key, figures in grouped.items()
    }


def recommend(runs: list[dict]) -> dict:
    """Per box size, the option whose worst case (other core idle or busy) is fastest.

    Options: the serial kernel, and the parallel kernel on each layer measured. The worst case
    is the larger of the idle and busy figures, each the median over rounds of a run's median
    (``worst_case_s``) or of its 90th percentile (``worst_case_p90_s``): the busy-core cliff
    shows first in the tail, and a server tick feels the tail. ``best`` minimises the p90.
    """
    options: dict[tuple, dict] = {}
    for (layer, core, lattice), figures in aggregate(runs).items():
        entry = options.setdefault(lattice, {"nodes": int(figures["nodes"]), "times": {}})
        for option, prefix in (("serial", "serial"), (f"parallel {layer}", "parallel")):
            times = entry["times"].setdefault(option, {})
            for stat, suffix in (("median", "_s"), ("p90", "_p90_s")):
                value = figures.get(prefix + suffix)
                if value is not None:
                    key = f"{core} {stat}"
                    times[key] = max(times.get(key, 0.0), value)
    choice = []
    for lattice, entry in options.items():
        worst, worst_p90 = {}, {}
        for option, times in entry["times"].items():
            medians = [v for k, v in times.items() if k.endswith("median")]
            tails = [v for k, v in times.items() if k.endswith("p90")]
            if len(medians) == 2:
                worst[option] = max(medians)
            if len(tails) == 2:
                worst_p90[option] = max(tails)
        ranking = worst_p90 or worst
        best = min(ranking, key=ranking.get) if ranking else None
        choice.append(
            {
                "lattice": list(lattice),
                "nodes": entry["nodes"],
                "times_s": entry["times"],
                "worst_case_s": worst,
                "worst_case_p90_s": worst_p90,
                "best": best,
                "serial_over_best": ranking["serial"] / ranking[best] if best else None,
            }
        )
    return {"per_size": choice}
