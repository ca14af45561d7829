"""The engine bench's chart: Fig. 6, the full-body panel and the threading panel."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bench.engine_cases import PAPER_SHAPE
from bench.engine_targets import TARGET_FULL_S, TARGET_QUEUE_S, TARGET_REGION_S
from bench.threading_study import aggregate
from bench.timing import shape_name

#: The paper's figures (Java, Pentium III 800 MHz), for the chart.
PAPER_DEPTH10_UPDATE_S = 5e-3


def write_chart(document: dict, path: Path) -> None:
    """Fig. 6 (time against region nodes), the full-body panel and the threading panel."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = document["cases"]
    figure, (fig6, full, threads) = plt.subplots(1, 3, figsize=(18, 5.5))
    _fig6_panel(fig6, cases)
    _full_body_panel(full, cases)
    _threading_panel(threads, document.get("threading", {}))
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def _fig6_panel(fig6, cases: list[dict]) -> None:
    """Time against region nodes for init, queue and update, with the paper's and the targets."""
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


def _full_body_panel(full, cases: list[dict]) -> None:
    """The full-body step per box: engine, bare kernels and the numpy baseline."""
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
        np.arange(len(bodies)), [f"{shape_name(c['lattice'])}\nn{c['neighbours']}" for c in bodies]
    )
    full.set(yscale="log", ylabel="time per step, s", title="Full-body symplectic step")
    full.legend(fontsize=7)
    full.grid(True, axis="y", which="both", alpha=0.3)


def _threading_panel(threads, threading: dict) -> None:
    """Serial against parallel per layer and other-core state, medians and 90th percentiles."""
    runs = [r for r in threading.get("runs", []) if "rows" in r]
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
