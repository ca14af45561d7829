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

Writes ``DIR/engine.json`` and ``DIR/engine.png``; returns the JSON document.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

PAPER_SHAPE = (30, 15, 30)
LARGE_SHAPE = (100, 50, 100)
FIG6_DEPTHS = tuple(range(1, 21))
QUICK_DEPTHS = (1, 5, 10)
BFS_DEPTHS = tuple(range(16))
BFS_SHAPE = (33, 17, 33)  # the top-centre node is 16 nodes from every side: a half-space to 15
PULL_M = 0.01  # the drag target: 1 cm above the grabbed node's rest position
ROOT = Path(__file__).resolve().parent.parent
#: The paper's figures (Java, Pentium III 800 MHz), for the chart.
PAPER_DEPTH10_UPDATE_S = 5e-3
#: Targets of issue 2 (2-core machine).
TARGET_REGION_S = 10e-6
TARGET_QUEUE_S = 100e-6
TARGET_FULL_S = 0.3e-3
TARGET_SPEEDUP = 20.0
TARGET_BUSY_RATIO = 2.0
#: The numba threading layers the threading study compares (tbb is not installed here).
LAYERS = ("workqueue", "omp")
#: Longest a busy-loop competitor may live, s, whatever happens to this process.
BUSY_LIFETIME_S = 300


def time_samples(fn: Callable[[], object], repeats: int, warmup: int = 1) -> tuple[list, float]:
    """(samples s, first-call s) of ``fn()``: ``warmup`` calls first (the first one timed)."""
    start = time.perf_counter()
    fn()
    first = time.perf_counter() - start
    for _ in range(warmup - 1):
        fn()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - start)
    return samples, first


def median_time(fn: Callable[[], object], repeats: int, warmup: int = 1) -> tuple[float, float]:
    """(median s, first-call s) of ``fn()``: ``warmup`` calls first (the first one timed)."""
    samples, first = time_samples(fn, repeats, warmup)
    return statistics.median(samples), first


def _median_p90(samples: list) -> tuple[float, float]:
    ordered = sorted(samples)
    return statistics.median(ordered), ordered[min(len(ordered) - 1, int(0.9 * len(ordered)))]


def _shape_name(shape) -> str:
    return "x".join(str(n) for n in shape)


# --- BFS counts ----------------------------------------------------------------------------------


def bfs_counts() -> dict:
    """{"6": [...], "18": [...], "26": [...]}: nodes within depth 0..15 of a half-space surface
    node (the top-centre node of BFS_SHAPE), and the 6-neighbour formula for comparison."""
    import tissue
    from tissue.propagation import PropagationSearch, half_space_count

    node = tissue.top_centre_node(BFS_SHAPE)
    counts: dict = {"lattice": list(BFS_SHAPE), "depths": list(BFS_DEPTHS)}
    for neighbours in (6, 18, 26):
        model = tissue.box_lattice(BFS_SHAPE, neighbours=neighbours)
        search = PropagationSearch(model)
        queue = search.search(np.array([node]), np.array([BFS_DEPTHS[-1]]))
        counts[str(neighbours)] = [int(queue.layer_start[n + 1]) for n in BFS_DEPTHS]
    counts["formula_6"] = [half_space_count(n) for n in BFS_DEPTHS]
    return counts


# --- Fig. 6 --------------------------------------------------------------------------------------


def _drag_target(model, node: int) -> np.ndarray:
    return model.node_rest_position[node] + np.array([0.0, PULL_M, 0.0])


def fig6_cases(neighbours: int, depths, repeats: int) -> list[dict]:
    """init, queue and region cases on the paper's lattice for each depth."""
    import tissue
    from tissue.propagation import PropagationSearch

    model = tissue.box_lattice(PAPER_SHAPE, neighbours=neighbours)
    node = tissue.top_centre_node(PAPER_SHAPE)
    target = _drag_target(model, node)
    search = PropagationSearch(model)
    cases = []
    for depth in depths:
        cases += _fig6_depth(model, search, node, target, depth, repeats)
    return cases


def _fig6_depth(model, search, node: int, target, depth: int, repeats: int) -> list[dict]:
    """The init, queue and region cases of one depth (see fig6_cases)."""
    from tissue.simulation import Simulation

    neighbours = model.metadata["neighbours"]
    base = {"lattice": list(PAPER_SHAPE), "neighbours": neighbours}
    label = f"{_shape_name(PAPER_SHAPE)} n{neighbours}"

    def init():
        sim = Simulation(model, depth=depth, whole_body_fraction=None)
        sim.add_drag(node, target)
        return sim

    init_s, init_first = median_time(init, repeats)
    contact, contact_depth = np.array([node]), np.array([depth])
    queue_s, queue_first = median_time(lambda: search.search(contact, contact_depth), 5 * repeats)
    nodes = search.search(contact, contact_depth).node_count

    sim = Simulation(model, depth=depth, guard=False, whole_body_fraction=None)
    sim.add_drag(node, target)
    dt = sim.max_dt
    steps = max(20, 200_000 // max(nodes, 1))
    start = time.perf_counter()
    sim.run_steps(1, dt)
    region_first = time.perf_counter() - start
    batch_s, _ = median_time(lambda: sim.run_steps(steps, dt), repeats)

    ordered = Simulation(model, depth=depth, guard=False, ordered=True, whole_body_fraction=None)
    ordered.add_drag(node, target)
    ordered_dt = ordered.max_dt
    ordered.run_steps(1, ordered_dt)
    ordered_s, _ = median_time(lambda: ordered.run_steps(steps, ordered_dt), repeats)

    guarded = Simulation(model, depth=depth, whole_body_fraction=None)
    guarded.add_drag(node, target)
    call_s, call_first = median_time(lambda: guarded.step(dt), 10 * repeats, warmup=5)

    common = {**base, "depth": depth, "nodes": nodes}
    return [
        {
            "name": f"init {label} depth {depth}",
            "kind": "init",
            **common,
            "median_s": init_s,
            "first_call_s": init_first,
        },
        {
            "name": f"queue {label} depth {depth}",
            "kind": "queue",
            **common,
            "median_s": queue_s,
            "first_call_s": queue_first,
        },
        {
            "name": f"region {label} depth {depth}",
            "kind": "region",
            **common,
            "median_s": batch_s / steps,
            "steps_per_call": steps,
            "update": "unordered (engine default)",
            "dt_s": dt,
            "per_simulated_ms_s": batch_s / steps * 1e-3 / dt,
            "ordered_median_s": ordered_s / steps,
            "ordered_dt_s": ordered_dt,
            "ordered_per_simulated_ms_s": ordered_s / steps * 1e-3 / ordered_dt,
            "step_call_s": call_s,
            "first_call_s": region_first,
            "step_call_first_s": call_first,
            "active_nodes": sim.active_node_count,
        },
    ]


# --- full body -----------------------------------------------------------------------------------


def _perturbed_states(model, seed: int = 0):
    """Two states off rest (so no spring is trivially at its rest length), ping-pong buffers."""
    from tissue.model import State

    rng = np.random.default_rng(seed)
    state = State.at_rest(model)
    free = model.free_nodes
    spacing = float(np.min(model.spring_rest_length))
    state.node_position[free] += rng.normal(0.0, 0.01 * spacing, (free.size, 3))
    return state, state.copy()


def full_case(shape, neighbours: int, repeats: int, baseline_repeats: int) -> dict:
    """The full-body symplectic step: engine (public call, bare kernels) and numpy baseline."""
    import tissue
    from bench.baseline import NumpyMassSpring
    from tissue import integrators, parallelism
    from tissue.bands import spring_bands
    from tissue.forces import kernel_model, no_contacts
    from tissue.stability import stable_time_step

    model = tissue.box_lattice(shape, neighbours=neighbours)
    dt = stable_time_step(model)
    a, b = _perturbed_states(model)
    pair = [a, b]

    def api():
        integrators.symplectic_euler(model, pair[0], pair[1], None, dt)
        pair.reverse()

    api_s, api_first = median_time(api, repeats, warmup=3)
    M = kernel_model(model)
    C = no_contacts(model.node_count)
    free = model.free_nodes
    kernels = {}
    for parallel in (False, True):
        kernel = integrators._JACOBI_KERNELS[("symplectic_euler", False, parallel)]

        def raw(kernel=kernel):
            kernel(
                free,
                pair[0].node_position,
                pair[0].node_velocity,
                pair[0].spring_relaxation_force,
                pair[1].node_position,
                pair[1].node_velocity,
                M,
                C,
                dt,
            )
            pair.reverse()

        kernels[parallel] = median_time(raw, repeats, warmup=3)[0]

    force, share = integrators._whole_body_arrays(model)

    def springs_once():
        integrators._whole_body_symplectic(
            free,
            pair[0].node_position,
            pair[0].node_velocity,
            pair[1].node_position,
            pair[1].node_velocity,
            M,
            C,
            share,
            force,
            dt,
        )
        pair.reverse()

    springs_once_s = median_time(springs_once, repeats, warmup=3)[0]
    banded = spring_bands(model).complete
    stepper = NumpyMassSpring(model)
    position, velocity = a.node_position.copy(), a.node_velocity.copy()
    baseline_s, _ = median_time(lambda: stepper.step(position, velocity, dt), baseline_repeats)
    return {
        "name": f"full {_shape_name(shape)} n{neighbours} symplectic",
        "kind": "full",
        "lattice": list(shape),
        "neighbours": neighbours,
        "depth": None,
        "nodes": model.node_count,
        "free_nodes": int(free.size),
        "springs": model.spring_count,
        "median_s": api_s,
        "first_call_s": api_first,
        "kernel_used": "banded"
        if banded
        else ("parallel" if parallelism.use_parallel(free.size) else "springs-once"),
        "parallel_used": not banded and bool(parallelism.use_parallel(free.size)),
        "kernel_springs_once_s": springs_once_s,
        "kernel_serial_s": kernels[False],
        "kernel_parallel_s": kernels[True],
        "baseline_median_s": baseline_s,
        "speedup_vs_baseline": baseline_s / api_s,
        "dt_s": dt,
    }


# --- threading -----------------------------------------------------------------------------------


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
    from tissue.stability import stable_time_step

    model = tissue.box_lattice(shape, neighbours=18)
    M, C, free = kernel_model(model), no_contacts(model.node_count), model.free_nodes
    dt = stable_time_step(model)
    pair = list(_perturbed_states(model))
    count = max(10, int(repeats * 13_500 / model.node_count))
    row = {"lattice": list(shape), "nodes": model.node_count, "repeats": count}

    def run(kernel):
        kernel(
            free,
            pair[0].node_position,
            pair[0].node_velocity,
            pair[0].spring_relaxation_force,
            pair[1].node_position,
            pair[1].node_velocity,
            M,
            C,
            dt,
        )
        pair.reverse()

    serial = integrators._JACOBI_KERNELS[("symplectic_euler", False, False)]
    parallel = integrators._JACOBI_KERNELS[("symplectic_euler", False, True)]
    row["serial_s"], row["serial_p90_s"] = _median_p90(
        time_samples(lambda: run(serial), count, warmup=2)[0]
    )
    threads = numba.config.NUMBA_NUM_THREADS
    for n in sorted({1, threads}, reverse=True):
        numba.set_num_threads(n)
        row[f"parallel_{n}t_s"], row[f"parallel_{n}t_p90_s"] = _median_p90(
            time_samples(lambda: run(parallel), count, warmup=2)[0]
        )
    numba.set_num_threads(threads)
    row["parallel_s"] = row[f"parallel_{threads}t_s"]
    row["parallel_p90_s"] = row[f"parallel_{threads}t_p90_s"]
    row["engine_default_s"], row["engine_default_p90_s"] = _median_p90(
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
        "from bench.engine import threading_probe\n"
        "print(json.dumps(threading_probe(json.loads(sys.argv[1]), int(sys.argv[2]))))"
    )
    runs = []
    conditions = [
        (r, layer, busy) for r in range(rounds) for layer in LAYERS for busy in (False, True)
    ]
    for round_index, layer, busy in conditions:
        if True:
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


# --- targets, chart, run -------------------------------------------------------------------------


def _find(cases, **match) -> dict | None:
    for case in cases:
        if all(case.get(key) == value for key, value in match.items()):
            return case
    return None


def targets(cases: list[dict], threading: dict | None) -> list[dict]:
    """Each target of issue 2: the figure measured and whether it is met."""
    rows = []

    def add(name, measured, target, unit, met):
        rows.append(
            {"name": name, "measured": measured, "target": target, "unit": unit, "met": met}
        )

    paper = {"lattice": list(PAPER_SHAPE), "neighbours": 6, "depth": 10}
    region = _find(cases, kind="region", **paper)
    if region:
        add(
            "depth 10 n6 update step (891 nodes)",
            region["median_s"],
            TARGET_REGION_S,
            "s",
            region["median_s"] <= TARGET_REGION_S,
        )
    if region:
        add(
            "depth 10 n6 ordered sweep step, the paper's update (891 nodes)",
            region["ordered_median_s"],
            TARGET_REGION_S,
            "s",
            region["ordered_median_s"] <= TARGET_REGION_S,
        )
    queue = _find(cases, kind="queue", **paper)
    if queue:
        add(
            "depth 10 n6 queue build",
            queue["median_s"],
            TARGET_QUEUE_S,
            "s",
            queue["median_s"] <= TARGET_QUEUE_S,
        )
    full = _find(cases, kind="full", lattice=list(PAPER_SHAPE), neighbours=18)
    if full:
        add(
            "full 30x15x30 n18 symplectic step",
            full["median_s"],
            TARGET_FULL_S,
            "s",
            full["median_s"] <= TARGET_FULL_S,
        )
        add(
            "full 30x15x30 n18 speedup vs numpy",
            full["speedup_vs_baseline"],
            TARGET_SPEEDUP,
            "x",
            full["speedup_vs_baseline"] >= TARGET_SPEEDUP,
        )
    for case in cases:
        if case["kind"] == "full" and case is not full:
            add(
                f"{case['name']} speedup vs numpy",
                case["speedup_vs_baseline"],
                TARGET_SPEEDUP,
                "x",
                case["speedup_vs_baseline"] >= TARGET_SPEEDUP,
            )
    figures = aggregate((threading or {}).get("runs", []))
    for (layer, core, lattice), busy in figures.items():
        idle = figures.get((layer, "idle", lattice))
        if layer != "workqueue" or core != "busy" or idle is None:
            continue
        ratio = busy["engine_default_s"] / idle["engine_default_s"]
        add(
            f"no busy-core cliff: engine default {_shape_name(lattice)}, busy/idle",
            ratio,
            TARGET_BUSY_RATIO,
            "x",
            ratio <= TARGET_BUSY_RATIO,
        )
    return rows


def write_chart(document: dict, path: Path) -> None:
    """Fig. 6 (time against region nodes), the full-body panel and the threading panel."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = document["cases"]
    figure, (fig6, full, threads) = plt.subplots(1, 3, figsize=(18, 5.5))
    styles = {
        "init": ("tab:blue", "initialisation"),
        "queue": ("tab:orange", "queue build"),
        "region": ("tab:green", "position update (per step)"),
    }
    for neighbours, line in ((6, "-o"), (18, "--s")):
        for kind, (colour, label) in styles.items():
            points = sorted(
                (c["nodes"], c["median_s"])
                for c in cases
                if c["kind"] == kind
                and c["neighbours"] == neighbours
                and c["lattice"] == list(PAPER_SHAPE)
            )
            if points:
                x, y = zip(*points, strict=True)
                fig6.plot(x, y, line, color=colour, ms=3, label=f"{label}, n{neighbours}")
    for neighbours, line in ((6, ":^"), (18, ":v")):
        points = sorted(
            (c["nodes"], c["ordered_median_s"])
            for c in cases
            if c["kind"] == "region" and c["neighbours"] == neighbours and "ordered_median_s" in c
        )
        if points:
            x, y = zip(*points, strict=True)
            fig6.plot(
                x, y, line, color="tab:olive", ms=3, label=f"ordered sweep (paper's), n{neighbours}"
            )
    fig6.plot([891], [PAPER_DEPTH10_UPDATE_S], "k*", ms=10, label="paper: depth 10, 5 ms (PIII)")
    fig6.plot(
        [891],
        [TARGET_REGION_S],
        "v",
        color="tab:green",
        mfc="none",
        ms=10,
        label="target: update <= 10 µs",
    )
    fig6.plot(
        [891],
        [TARGET_QUEUE_S],
        "v",
        color="tab:orange",
        mfc="none",
        ms=10,
        label="target: queue <= 100 µs",
    )
    fig6.set(
        xscale="log",
        yscale="log",
        xlabel="nodes in region",
        ylabel="time, s",
        title="Fig. 6: 30x15x30 lattice, depth 1-20",
    )
    fig6.legend(fontsize=7)
    fig6.grid(True, which="both", alpha=0.3)

    bodies = [c for c in cases if c["kind"] == "full"]
    width = 0.2
    series = (
        ("median_s", "engine (default)"),
        ("kernel_serial_s", "kernel serial"),
        ("kernel_parallel_s", "kernel parallel"),
        ("baseline_median_s", "numpy baseline"),
    )
    for k, (key, label) in enumerate(series):
        full.bar(
            np.arange(len(bodies)) + (k - 1.5) * width, [c[key] for c in bodies], width, label=label
        )
    full.axhline(TARGET_FULL_S, color="red", ls=":", label="target 0.3 ms (30x15x30 n18)")
    full.set_xticks(
        np.arange(len(bodies)), [f"{_shape_name(c['lattice'])}\nn{c['neighbours']}" for c in bodies]
    )
    full.set(yscale="log", ylabel="time per step, s", title="Full-body symplectic step")
    full.legend(fontsize=7)
    full.grid(True, axis="y", which="both", alpha=0.3)

    runs = [r for r in document.get("threading", {}).get("runs", []) if "rows" in r]
    figures = aggregate(runs)
    labels, bars = [], {"serial": [], "parallel": [], "serial_p90": [], "parallel_p90": []}
    for (layer, core, _), row in sorted(figures.items(), key=lambda item: item[0][2]):
        labels.append(f"{layer}\n{core}\n{int(row['nodes']) // 1000}k")
        for key in bars:
            bars[key].append(row.get(key + "_s", np.nan))
    if labels:
        x = np.arange(len(labels))
        threads.bar(x - 0.2, bars["serial"], 0.4, label="serial kernel (median)")
        threads.bar(x + 0.2, bars["parallel"], 0.4, label=f"parallel, {runs[0]['threads']} threads")
        threads.plot(x - 0.2, bars["serial_p90"], "k_", ms=9, label="90th percentile")
        threads.plot(x + 0.2, bars["parallel_p90"], "k_", ms=9)
        threads.set_xticks(x, labels, fontsize=6)
    threads.set(
        yscale="log",
        ylabel="time per step, s",
        title="Threading: layer x other core idle/busy (n18)",
    )
    threads.legend(fontsize=7)
    threads.grid(True, axis="y", which="both", alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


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
