"""``softroom study accuracy``: error of depth-n propagation against speed (issue 7, docs/design.md
§5).

For each body (the paper's 30×15×30 box and each organ phantom), a push on a top surface node
near the middle, at three force sizes chosen so that the full body's peak displacement is
about PEAK_TARGETS_M (a probe solve measures the compliance first: the bodies differ in
stiffness, so one force in newtons would barely move one and crush another), and for each
depth n in DEPTHS and the full body:

* error: the static equilibrium of the depth-n region (others held at rest: the propagation
  model's static answer) against the full body's equilibrium, RMS over the deformed zone and
  max over every node, both relative to the peak displacement (studies.common.field_error);
* time per step: the engine's region update (``propagation``: every region node from the
  step's start positions), the paper's queue-order sweep (``ordered``, which needs a smaller
  stable step, so its cost per simulated millisecond is also recorded) and the full-body
  update (``full``), studies.common.time_per_step.

The chart plots RMS error against time per step, one point per method and depth, and marks
the Pareto front; a second chart plots error against depth with the 1 % and 5 % lines, from
which ``depth_for_error`` (also in the JSON) reads the smallest depth meeting each level.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tissue.lattice import PAPER_SHAPE, box_lattice, top_centre_node
from tissue.propagation import PropagationSearch

from .common import (
    Progress,
    field_error,
    pareto_front,
    pick_contact,
    push_displacement,
    pyplot,
    region,
    save_figure,
    surface_nodes,
    time_per_step,
    write_json,
)

DEPTHS = tuple(range(1, 21))
QUICK_DEPTHS = (1, 2, 4, 8)
#: Full-body peak displacements the three force sizes aim at, m (the lattice spacing is 4 mm).
PEAK_TARGETS_M = (0.5e-3, 1.5e-3, 3e-3)
QUICK_PEAK_TARGETS_M = (0.5e-3, 3e-3)
QUICK_BOX = (14, 7, 14)
#: Error levels the JSON reads depths off for (fractions of the peak).
LEVELS = (0.01, 0.05)
METHODS = ("propagation", "ordered", "full")
PROBE_FORCE_N = 1e-3


def bodies(quick: bool) -> list[tuple[str, object, int]]:
    """(name, model, contact node) for the box and each phantom."""
    import organs

    shape = QUICK_BOX if quick else PAPER_SHAPE
    box = box_lattice(shape)
    result = [(f"box {'x'.join(map(str, shape))}", box, top_centre_node(shape))]
    for name in organs.phantom_names():
        if name == "paper-box":
            continue
        organ = organs.phantom(name)
        node = pick_contact(organ.model, surface_nodes(organ.surface_triangles))
        result.append((name, organ.model, node))
    return result


def study_body(name, model, node, depths, targets, *, repeats: int, progress: Progress) -> dict:
    """The error and timing table of one body (see the module docstring)."""
    down = np.array([0.0, -1.0, 0.0])
    probe = push_displacement(model, node, PROBE_FORCE_N * down)
    compliance = float(np.linalg.norm(probe, axis=1).max()) / PROBE_FORCE_N  # m/N
    forces = [target / compliance for target in targets]
    search = PropagationSearch(model)
    cases = []
    for force in forces:
        reference = push_displacement(model, node, force * down)
        rows = []
        for depth in depths:
            nodes = region(model, node, depth, search)
            u = push_displacement(model, node, force * down, nodes)
            error = field_error(u, reference)
            rows.append({"depth": depth, "nodes": int(nodes.size), **error.as_dict()})
            progress.advance(f"{name} {force:.3g} N depth {depth}")
        cases.append(
            {
                "force_n": force,
                "peak_m": float(np.linalg.norm(reference, axis=1).max()),
                "depths": rows,
                "depth_for_error": depth_for_error(rows),
            }
        )
    timing = {method: [] for method in METHODS}
    middle = forces[len(forces) // 2] * down
    for depth in depths:
        for method, ordered in (("propagation", False), ("ordered", True)):
            t = time_per_step(model, node, middle, depth=depth, ordered=ordered, repeats=repeats)
            timing[method].append({"depth": depth, **t})
        progress.advance(f"{name} timing depth {depth}")
    timing["full"].append(
        {"depth": None, **time_per_step(model, node, middle, method="full", repeats=repeats)}
    )
    return {
        "body": name,
        "nodes": model.node_count,
        "free_nodes": int(model.free_nodes.size),
        "contact_node": node,
        "compliance_m_per_n": compliance,
        "cases": cases,
        "timing": timing,
    }


def depth_for_error(rows: list[dict]) -> dict:
    """Smallest depth whose RMS (and whose max) error is at most each level; None if none."""
    found = {}
    for level in LEVELS:
        for measure in ("rms", "max"):
            depth = next((r["depth"] for r in rows if r[measure] <= level), None)
            found[f"{measure}<={level:g}"] = depth
    return found


def run_accuracy(out: Path, quick: bool = False) -> dict:
    """Run the study; write ``out/accuracy.json``, ``accuracy.png``, ``accuracy_depth.png``."""
    out = Path(out)
    depths = QUICK_DEPTHS if quick else DEPTHS
    targets = QUICK_PEAK_TARGETS_M if quick else PEAK_TARGETS_M
    chosen = bodies(quick)
    total = len(chosen) * (len(targets) * len(depths) + len(depths))
    progress = Progress(total, "accuracy")
    results = [
        study_body(name, model, node, depths, targets, repeats=3 if quick else 5, progress=progress)
        for name, model, node in chosen
    ]
    progress.close()
    document = {
        "study": "accuracy",
        "quick": quick,
        "depths": list(depths),
        "peak_targets_m": list(targets),
        "error_measure": "fractions of the full body's peak displacement: RMS over nodes with "
        "|u| >= 1 % of the peak, max over every node",
        "bodies": results,
    }
    write_json(document, out, "accuracy")
    chart_pareto(document, out / "accuracy.png")
    chart_depth(document, out / "accuracy_depth.png")
    return document


def chart_points(body: dict) -> list[dict]:
    """One point per method and depth: the middle force's RMS error against time per step."""
    case = body["cases"][len(body["cases"]) // 2]
    error = {r["depth"]: r["rms"] for r in case["depths"]}
    points = []
    for method in METHODS:
        for t in body["timing"][method]:
            rms = 0.0 if t["depth"] is None else error[t["depth"]]
            points.append(
                {"method": method, "depth": t["depth"], "step_s": t["step_s"], "rms": rms}
            )
    return points


def chart_pareto(document: dict, path: Path):
    plt = pyplot()
    count = len(document["bodies"])
    figure, axes = plt.subplots(1, count, figsize=(5 * count, 4.2), squeeze=False)
    style = {"propagation": ("o", "C0"), "ordered": ("s", "C1"), "full": ("*", "C3")}
    for ax, body in zip(axes[0], document["bodies"], strict=True):
        points = chart_points(body)
        floor = 1e-6
        for method, (marker, colour) in style.items():
            mine = [p for p in points if p["method"] == method]
            ax.scatter(
                [p["step_s"] * 1e6 for p in mine],
                [max(p["rms"], floor) * 100 for p in mine],
                marker=marker,
                color=colour,
                s=60 if method == "full" else 22,
                label=method,
                zorder=3,
            )
            for p in mine:
                if p["depth"] in (1, 2, 4, 8, 10, 15, 20):
                    ax.annotate(
                        str(p["depth"]), (p["step_s"] * 1e6, max(p["rms"], floor) * 100), fontsize=7
                    )
        front = pareto_front([(p["step_s"], p["rms"]) for p in points])
        ax.plot(
            [points[i]["step_s"] * 1e6 for i in front],
            [max(points[i]["rms"], floor) * 100 for i in front],
            "k--",
            lw=1,
            label="Pareto front",
        )
        for level in (1, 5):
            ax.axhline(level, color="grey", lw=0.6, ls=":")
        force = body["cases"][len(body["cases"]) // 2]["force_n"]
        ax.set(
            xscale="log",
            yscale="log",
            xlabel="time per step, µs",
            ylabel="RMS error, % of peak",
            title=f"{body['body']}: push {force:.3g} N",
        )
        ax.legend(fontsize=7)
    figure.suptitle("Accuracy against speed (labels: penetration depth; full body at 1e-4 %)")
    figure.tight_layout()
    save_figure(figure, path)


def chart_depth(document: dict, path: Path):
    plt = pyplot()
    count = len(document["bodies"])
    figure, axes = plt.subplots(1, count, figsize=(5 * count, 4), squeeze=False)
    for ax, body in zip(axes[0], document["bodies"], strict=True):
        for index, case in enumerate(body["cases"]):
            depth = [r["depth"] for r in case["depths"]]
            colour = f"C{index}"
            label = f"{case['force_n']:.3g} N"
            ax.plot(
                depth,
                [max(r["rms"], 1e-7) * 100 for r in case["depths"]],
                "-o",
                ms=3,
                color=colour,
                label=f"RMS {label}",
            )
            ax.plot(
                depth,
                [max(r["max"], 1e-7) * 100 for r in case["depths"]],
                "--",
                color=colour,
                lw=1,
                label=f"max {label}",
            )
        for level in (1, 5):
            ax.axhline(level, color="grey", lw=0.6, ls=":")
        ax.set(
            yscale="log",
            xlabel="penetration depth n",
            ylabel="error, % of peak",
            title=body["body"],
        )
        ax.legend(fontsize=6)
    figure.tight_layout()
    save_figure(figure, path)
