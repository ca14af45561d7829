"""The engine bench's targets (issue 2): each figure measured against its target."""

from __future__ import annotations

from bench.engine_cases import PAPER_SHAPE
from bench.threading_study import aggregate
from bench.timing import shape_name

#: Targets of issue 2 (2-core machine).
TARGET_REGION_S = 10e-6
TARGET_QUEUE_S = 100e-6
TARGET_FULL_S = 0.3e-3
TARGET_SPEEDUP = 20.0
TARGET_BUSY_RATIO = 2.0
#: Issue 22: the packed region step per active node-step (the banded whole-body step: ~24 ns).
TARGET_REGION_NODE_STEP_S = 30e-9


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
    room = _find(cases, kind="room_cycle")
    if room:
        add(
            "packed region step per active node-step (room of 5, depth 5)",
            room["step_per_node_s"],
            TARGET_REGION_NODE_STEP_S,
            "s",
            room["step_per_node_s"] <= TARGET_REGION_NODE_STEP_S,
        )
    figures = aggregate((threading or {}).get("runs", []))
    for (layer, core, lattice), busy in figures.items():
        idle = figures.get((layer, "idle", lattice))
        if layer != "workqueue" or core != "busy" or idle is None:
            continue
        ratio = busy["engine_default_s"] / idle["engine_default_s"]
        add(
            f"no busy-core cliff: engine default {shape_name(lattice)}, busy/idle",
            ratio,
            TARGET_BUSY_RATIO,
            "x",
            ratio <= TARGET_BUSY_RATIO,
        )
    return rows
