"""``softroom study indentation``: the converged continuum reference and its refinement study.

For each Poisson's ratio and each law (linear elasticity, neo-Hookean), the indentation problem
(studies.indentation) is solved on graded meshes of rising resolution, LEVELS, until the
profile changes by less than PROFILE_TOLERANCE of its peak between two levels. The last level's
displacement at the lattice nodes is the reference: it is cached in ``DIR/indentation_fields.json``
(the quarter's nodes, mirrored on reading) for ``softroom study continuum``.

Linear answers scale with the force, so the linear reference is solved at FORCE_N and scaled;
the neo-Hookean one is solved at FORCE_N itself (a tool's push of about a fifth of the patch's
width, well outside the linear range): its coarsest level from rest over load steps, each finer
level by Newton at the whole load from the level before's solution prolonged onto its mesh
(2–5 Newton steps a level, where load steps from rest took 13–16; docs/studies/continuum.md).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .common import Progress, pyplot, save_figure, write_json
from .continuum import LAWS, Elastic
from .indentation import PROFILE_TOLERANCE, Block, indent

YOUNG_MODULUS = 5000.0
POISSON_RATIOS = (0.3, 0.45, 0.49)
SHAPE = (31, 15, 31)
QUICK_SHAPE = (9, 4, 9)
#: The total push on the patch, N.
FORCE_N = 0.25
QUICK_FORCE_N = 0.05
#: (cells across the patch's half-width, growth of each further cell), coarse to fine, solved
#: by MINRES (studies.saddle): its time grows about as the unknowns, where the direct solve's
#: grew as their square (docs/studies/continuum.md, "How the reference is solved").
LEVELS = dict.fromkeys(LAWS, ((1, 1.6), (2, 1.4), (3, 1.3), (4, 1.25), (5, 1.2), (6, 1.17)))
QUICK_LEVELS = {"linear": ((1, 1.6), (2, 1.4)), "neo-hookean": ((1, 1.6), (2, 1.4))}
SOLVER = "iterative"
FIELDS_FILE = "indentation_fields.json"


def refine(
    block: Block,
    material: Elastic,
    force: float,
    law: str,
    levels,
    progress,
    *,
    prolonged: bool = True,
    on_level: Callable[[dict], None] | None = None,
) -> dict:
    """Solve on ``levels`` until the profile settles; the levels' record and the last field.
    A nonlinear level after the first starts from the level before's solution, ``prolonged``
    onto its mesh, at the whole load (the first from rest over load steps).
    ``on_level(case)`` gets the case so far after each level (to keep it on disk)."""
    if not levels:
        raise ValueError("levels: expected at least one (cells, growth)")
    record: list[dict] = []
    previous: np.ndarray | None = None
    start = None
    for cells, growth in levels:
        began, origin = time.perf_counter(), "rest" if start is None else "prolonged"
        result = indent(
            block, material, force, law=law, cells=cells, growth=growth, solver=SOLVER,
            start=start,
        )  # fmt: skip
        if prolonged and law != "linear":
            start = result.solution
        profile = result.profile(block)
        record.append(level_record(cells, growth, result, profile, previous, began, origin))
        progress.advance(f"nu={material.poisson} {law} level {cells}")
        previous = profile
        case = {
            "levels": record,
            "converged": settled(record[-1]),
            "profile_m": profile.tolist(),
            "field": result.lattice_field(block),
        }
        if on_level is not None:
            on_level(case)
        if case["converged"]:
            break
    progress.advance(f"nu={material.poisson} {law} done", steps=len(levels) - len(record))
    return case


def settled(level: dict) -> bool:
    return level["profile_change"] is not None and level["profile_change"] < PROFILE_TOLERANCE


def level_record(cells, growth, result, profile, previous, began, origin) -> dict:
    """One level's row of the refinement study."""
    peak = float(np.abs(profile).max())
    return {
        "cells_on_patch_half": cells,
        "growth": growth,
        "unknowns": result.unknowns,
        "start": origin,
        "newton_iterations": result.newton_iterations,
        "minres_iterations": sum(result.minres_iterations),
        "minres_per_solve": list(result.minres_iterations),
        "seconds": time.perf_counter() - began,
        "phase_seconds": result.seconds,
        "load_average": os.getloadavg()[0],
        "peak_m": peak,
        "tip_m": float(-profile[0]),
        "profile_change": None
        if previous is None
        else float(np.abs(profile - previous).max() / peak),
        "tip_change": None if previous is None else float(abs(profile[0] / previous[0] - 1)),
    }


def run_indentation(out: Path, quick: bool = False) -> dict:
    """Run the refinement study; write ``out/indentation.json``, the cached fields and
    ``out/indentation.png``."""
    block = Block(QUICK_SHAPE if quick else SHAPE)
    force = QUICK_FORCE_N if quick else FORCE_N
    levels = QUICK_LEVELS if quick else LEVELS
    progress = Progress(len(POISSON_RATIOS) * sum(map(len, levels.values())), "indentation")
    cases = [
        run_case(block, poisson, law, force, levels[law], progress)
        for poisson in POISSON_RATIOS
        for law in LAWS
    ]
    progress.close()
    return write_study(out, block, force, cases, quick)


def run_case(block: Block, poisson: float, law: str, force: float, levels, progress) -> dict:
    """One ν and law's refinement (:func:`refine`), its field kept under ``"field"``."""
    case = refine(block, Elastic(YOUNG_MODULUS, poisson), force, law, levels, progress)
    return {"poisson_ratio": poisson, "law": law, **case}


def write_study(out: Path, block: Block, force: float, cases: list[dict], quick: bool) -> dict:
    """Write the study's JSON, the cached fields and the chart from :func:`run_case`'s cases."""
    out = Path(out)
    fields = {f"{c['poisson_ratio']}/{c['law']}": c["field"] for c in cases}
    cases = [{k: v for k, v in c.items() if k != "field"} for c in cases]
    document = {
        "study": "indentation",
        "quick": quick,
        "shape": list(block.shape),
        "spacing_m": block.spacing,
        "young_modulus_pa": YOUNG_MODULUS,
        "force_n": force,
        "patch_side_m": 2 * block.patch_half,
        "profile_tolerance": PROFILE_TOLERANCE,
        "elements": "Taylor-Hood P2-P1 tetrahedra (scikit-fem 12.0.2), quarter block, graded",
        "solver": "MINRES, block preconditioner (studies.saddle)"
        if SOLVER == "iterative"
        else "SuperLU",
        "load": "dead downward traction, uniform over the patch (total force_n)",
        "profile_points_m": block.profile_points().tolist(),
        "profile_top_count": block.shape[0] // 2 + 1,
        "cases": cases,
    }
    write_json(document, out, "indentation")
    write_fields(out / FIELDS_FILE, block, force, fields)
    chart(document, out / "indentation.png")
    return document


def write_fields(path: Path, block: Block, force: float, fields: dict) -> None:
    """The lattice-node fields, the quarter's nodes only, 5 significant digits, one line."""
    quarter = block.quarter_nodes()
    text = {
        key: [float(f"{value:.5g}") for value in field[quarter].ravel()]
        for key, field in fields.items()
    }
    path.write_text(
        json.dumps({"shape": list(block.shape), "force_n": force, "fields": text}) + "\n"
    )


def read_fields(path: Path, block: Block) -> tuple[float, dict[str, np.ndarray]]:
    """The cached reference: the force (N) and each ``"ν/law"`` field (N, 3) m at every node."""
    document = json.loads(Path(path).read_text())
    if tuple(document["shape"]) != block.shape:
        raise ValueError(f"{path}: a reference for shape {document['shape']}, not {block.shape}")
    partner, sign = block.mirror()
    fields = {
        key: np.asarray(values).reshape(-1, 3)[partner] * sign
        for key, values in document["fields"].items()
    }
    return float(document["force_n"]), fields


def chart(document: dict, path: Path):
    plt = pyplot()
    figure, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    points = np.array(document["profile_points_m"])
    count = document["profile_top_count"]
    for case in document["cases"]:
        colour = f"C{POISSON_RATIOS.index(case['poisson_ratio'])}"
        style = "-" if case["law"] == "neo-hookean" else "--"
        label = f"ν = {case['poisson_ratio']}, {case['law']}"  # noqa: RUF001
        rows = [r for r in case["levels"] if r["profile_change"] is not None]
        axes[0].loglog(
            [r["unknowns"] for r in rows],
            [100 * r["profile_change"] for r in rows],
            colour + style + "o",
            label=label,
        )
        profile = -1e3 * np.array(case["profile_m"])
        axes[1].plot(1e3 * points[:count, 0], profile[:count], colour + style, label=label)
        axes[2].plot(1e3 * (points[0, 1] - points[count:, 1]), profile[count:], colour + style)
    axes[0].axhline(100 * document["profile_tolerance"], color="k", lw=1, ls=":")
    axes[0].set(
        xlabel="unknowns (quarter mesh)",
        ylabel="max profile change from the coarser mesh, % of peak",
        title="Refinement study (dotted: the 0.5 % target)",
    )
    axes[1].set(xlabel="x along the top from the patch centre, mm", ylabel="indentation -u_y, mm")
    axes[2].set(xlabel="depth under the patch centre, mm", ylabel="-u_y, mm")
    axes[1].set_title(f"Profiles on the finest mesh, {document['force_n']:g} N on the patch")
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    figure.tight_layout()
    save_figure(figure, path)
