"""``softroom study continuum``: the engine's lattice against the continuum reference.

The lattice is the engine's as it is: the 18-neighbour box of the reference's shape (bottom
clamped), springs by studies.fem's rule (k = 2Eh/5 times the spring's cell share; a pair-spring
lattice has ν = 1/4 whatever ν is asked, and no volume term). The load is the reference's: the
same total force spread equally over the 3×3 top-centre nodes (the patch's nodes). Three loads:

* the springs-only lattice at SMALL_FORCE_N (peak well under a millimetre) against the
  linear reference, scaled;
* each ν's (E, ν) lattice (springs for μ, the volume term for κ) at the reference's FORCE_N
  against the neo-Hookean reference, its static solve in LOAD_STEPS load steps, and at
  SMALL_FORCE_N against the linear reference.

For each Poisson's ratio, depth n in DEPTHS (the depth-n region of the patch's nodes, the rest
held at rest) and the full body: the field's relative L2 error, the energy norm, the max nodal
error and the tip (the patch's centre node) against the reference at the lattice's nodes
(studies.common.ErrorNorms), and the tool-force error: the push the lattice needs for the
reference's indentation at the tip (secant iterations), against the reference's push.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tissue.propagation import PropagationSearch
from tissue.volume import volume_change

from .common import MAX_NEWTON, ErrorNorms, Progress, pyplot, save_figure, write_json
from .fem import lattice_model, load_patch, spring_classes
from .indentation import Block
from .refinement import (
    FIELDS_FILE,
    POISSON_RATIOS,
    QUICK_SHAPE,
    SHAPE,
    YOUNG_MODULUS,
    read_fields,
    run_indentation,
)

#: Depths compared; None is the full body.
DEPTHS = (5, 10, None)
QUICK_DEPTHS = (1, 2, None)
SMALL_FORCE_N = 0.01
#: The secant search for the tool force stops within this fraction of the reference's tip.
FORCE_TOLERANCE = 0.002
MAX_SECANT = 6


def engine_lattice(block: Block):
    """The 18-neighbour box of ``block``'s shape with the spring rule (module docstring)."""
    from tissue.lattice import box_lattice

    base = box_lattice(block.shape, spacing=block.spacing, neighbours=18)
    _, share = spring_classes(base, block.shape)
    return lattice_model(block.shape, 0.4 * YOUNG_MODULUS * block.spacing * share)


#: Load steps of the lattice's static solve at LARGE_FORCE_N and above (tissue.static: at
#: 0.25 N the whole push from rest did not converge in 40 Newton iterations).
LOAD_STEPS = 4
LARGE_FORCE_N = 0.05


class PatchPush:
    """Static pushes of the lattice's patch: the tip's displacement for a total force. Each
    set of nodes keeps its last equilibrium and its solver's factorisation
    (tissue.tangent_solve), so the secant search's solves start from the last one's."""

    def __init__(self, model, block: Block) -> None:
        self.model = model
        self.patch = load_patch(block.shape)
        self.tip = int(self.patch[4])
        self.last: dict[bytes | None, tuple] = {}

    def contacts(self, force: float):
        from tissue.contacts import Contacts

        contacts = Contacts(self.model, max_force=1.0)
        for node in self.patch:
            contacts.add_push(int(node), [0.0, -force / self.patch.size, 0.0])
        return contacts.kernel()

    def solve(self, force: float, nodes) -> tuple[np.ndarray, bool]:
        """(N, 3) m under ``force`` N down over the patch, over ``nodes`` (None: all), in
        push_steps load steps from the last equilibrium of these nodes (or from rest)."""
        from tissue.static import solve_static
        from tissue.tangent_solve import TangentSolver

        key = None if nodes is None else np.asarray(nodes, np.int32).tobytes()
        solved = self.model.free_nodes if nodes is None else np.asarray(nodes, np.int32)
        solver, before, state = self.last.get(key, (None, None, None))
        if solver is None:
            solver = TangentSolver(self.model.node_rest_position[solved])
        contacts = self.contacts(force)
        start = None if before is None else self.contacts(before)
        result = solve_static(
            self.model, contacts, nodes, initial=state, max_iterations=MAX_NEWTON,
            load_steps=push_steps(abs(force - (before or 0.0))), solver=solver, start=start,
        )  # fmt: skip
        if result.converged:
            self.last[key] = (solver, force, result.state)
        u = result.state.node_position - self.model.node_rest_position
        return u, bool(result.converged)

    def force_for_tip(self, target: float, force: float, tip: float, nodes) -> float:
        """The force (N) whose tip indentation is ``target`` m, from one solved (force, tip)."""
        lower_force, lower_tip = 0.0, 0.0
        for _ in range(MAX_SECANT):
            if abs(tip - target) <= FORCE_TOLERANCE * abs(target):
                break
            guess = lower_force + (force - lower_force) * (target - lower_tip) / (tip - lower_tip)
            lower_force, lower_tip = force, tip
            force = guess
            tip = float(self.solve(force, nodes)[0][self.tip, 1])
        return force


def volume_lattice(block: Block, poisson: float):
    """The 18-neighbour box of ``block``'s shape given as (E, ν): springs for μ and the volume
    term for κ = λ − μ (tissue.materials.Material, tissue.volume)."""
    from tissue import Material
    from tissue.lattice import box_lattice

    material = Material(young_modulus=YOUNG_MODULUS, poisson_ratio=poisson)
    return box_lattice(block.shape, spacing=block.spacing, neighbours=18, material=material)


def study_volume_lattices(block, references, force, nodes_by_depth, progress) -> list[dict]:
    """:func:`study_load` under ``force`` N for each ν's (E, ν) lattice against its reference."""
    rows = []
    for poisson, reference in references.items():
        model = volume_lattice(block, poisson)
        push = PatchPush(model, block)
        found = study_load(
            push, ErrorNorms(model), {poisson: reference}, force, nodes_by_depth,
            progress, f"volume nu {poisson}",
        )  # fmt: skip
        rows += found
    return rows


#: The column of the uniaxial pull (cells 4 × 12 × 4) and its axial strain.
COLUMN = (5, 13, 5)
PULL_STRAIN = 1e-3


def column_pull(model) -> dict:
    """A uniaxial pull of a column clamped below (uniform traction E·PULL_STRAIN on its top):
    the E and ν measured in its middle and the body's relative volume change."""
    from tissue.contacts import Contacts
    from tissue.static import solve_static

    nx, ny, nz = COLUMN
    h = float(model.metadata["spacing"])
    grid = np.stack(
        np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1
    ).reshape(-1, 3)
    area = (nx - 1) * (nz - 1) * h**2
    top = np.flatnonzero(grid[:, 1] == ny - 1)
    share = np.where(np.isin(grid[top, 0], (0, nx - 1)), 0.5, 1.0) * np.where(
        np.isin(grid[top, 2], (0, nz - 1)), 0.5, 1.0
    )
    contacts = Contacts(model, max_force=1.0)
    stress = YOUNG_MODULUS * PULL_STRAIN
    for node, weight in zip(top, share / share.sum(), strict=True):
        contacts.add_push(int(node), [0.0, stress * area * weight, 0.0])
    result = solve_static(model, contacts.kernel())
    u = result.state.displacement(model)
    low, high, middle = ny // 2 - 2, ny // 2 + 2, ny // 2
    axial = (u[grid[:, 1] == high, 1].mean() - u[grid[:, 1] == low, 1].mean()) / ((high - low) * h)
    at = grid[:, 1] == middle
    across = (u[at & (grid[:, 0] == nx - 1), 0].mean() - u[at & (grid[:, 0] == 0), 0].mean()) / (
        (nx - 1) * h
    )
    return {
        "converged": bool(result.converged),
        "young_modulus_pa": stress / axial,
        "poisson_ratio": -across / axial,
        "volume_change": volume_change(model, result.state.node_position),
        "axial_strain": axial,
    }


def pull_volumes() -> list[dict]:
    """The column pull for each ν: the (E, ν) lattice with the volume term, and the lattice
    of the same springs without it (what the springs alone give)."""
    from dataclasses import replace

    from tissue import Material
    from tissue.lattice import box_lattice

    rows = []
    for poisson in POISSON_RATIOS:
        material = Material(young_modulus=YOUNG_MODULUS, poisson_ratio=poisson)
        model = box_lattice(COLUMN, neighbours=18, material=material)
        for label, body in (("with volume", model), ("springs only", replace(model, volume=None))):
            rows.append({"asked_poisson_ratio": poisson, "lattice": label, **column_pull(body)})
    return rows


def regions(model, patch: np.ndarray, depths) -> dict:
    search = PropagationSearch(model)
    return {
        depth: None
        if depth is None
        else search.search(patch.astype(np.int32), np.full(patch.size, depth)).order
        for depth in depths
    }


def study_load(push, norms, references, force, nodes_by_depth, progress, label) -> list[dict]:
    """Every depth's errors under one load against each ν's reference field."""
    rows = []
    for depth, nodes in nodes_by_depth.items():
        u, converged = push.solve(force, nodes)
        tip = float(u[push.tip, 1])
        rest = push.model.node_rest_position
        change = volume_change(push.model, rest + u)
        for poisson, reference in references.items():
            errors = norms.of(u, reference, push.tip).as_dict()
            target = float(reference[push.tip, 1])
            needed = push.force_for_tip(target, force, tip, nodes)
            rows.append(
                {
                    "poisson_ratio": poisson,
                    "depth": depth,
                    "nodes": push.model.free_nodes.size if nodes is None else len(nodes),
                    "converged": converged,
                    **errors,
                    "tip_m": tip,
                    "reference_tip_m": target,
                    "tool_force_n": needed,
                    "force_error": needed / force - 1.0,
                    "volume_change": change,
                    "reference_volume_change": volume_change(push.model, rest + reference),
                }
            )
        progress.advance(f"{label} depth {depth}")
    return rows


def run_continuum(out: Path, quick: bool = False) -> dict:
    """Run the study; write ``out/continuum.json`` and ``out/continuum.png``. Reads the cached
    reference ``out/indentation_fields.json``, running ``study indentation`` if it is missing."""
    out = Path(out)
    block = Block(QUICK_SHAPE if quick else SHAPE)
    cache = out / FIELDS_FILE
    if not cache.exists() or read_shape(cache) != block.shape:
        run_indentation(out, quick=quick)
    force, fields = read_fields(cache, block)
    depths = QUICK_DEPTHS if quick else DEPTHS
    progress = Progress((1 + 2 * len(POISSON_RATIOS)) * len(depths), "continuum")
    loads = [
        springs_load(block, fields, force, SMALL_FORCE_N, depths, progress),
        volume_load(block, fields, force, POISSON_RATIOS, depths, progress, force=force),
        volume_load(block, fields, force, POISSON_RATIOS, depths, progress),
    ]
    progress.close()
    return write_continuum(out, block, loads, quick)


def springs_load(block, fields, reference_force, force, depths, progress) -> dict:
    """The springs-only lattice's rows: against the linear reference (scaled) below
    LARGE_FORCE_N, against the neo-Hookean one (solved at ``reference_force``) otherwise."""
    model = engine_lattice(block)
    push = PatchPush(model, block)
    nodes_by_depth = regions(model, push.patch, depths)
    law = "neo-hookean" if force >= LARGE_FORCE_N else "linear"
    scale = 1.0 if law == "neo-hookean" else force / reference_force
    references = {nu: fields[f"{nu}/{law}"] * scale for nu in POISSON_RATIOS}
    label = "l" if law == "neo-hookean" else "s"
    rows = study_load(push, ErrorNorms(model), references, force, nodes_by_depth, progress, label)
    return {"force_n": force, "reference": law, "load_steps": push_steps(force), "rows": rows}


def volume_load(block, fields, reference_force, poissons, depths, progress, force=None) -> dict:
    """Each ν's (E, ν) lattice against its reference: the linear one (scaled) at
    SMALL_FORCE_N, the neo-Hookean one at its own ``reference_force`` from LARGE_FORCE_N."""
    force = SMALL_FORCE_N if force is None else force
    nodes_by_depth = regions(engine_lattice(block), load_patch(block.shape), depths)
    law = "neo-hookean" if force >= LARGE_FORCE_N else "linear"
    scale = 1.0 if law == "neo-hookean" else force / reference_force
    references = {nu: fields[f"{nu}/{law}"] * scale for nu in poissons}
    return {
        "force_n": force,
        "reference": law,
        "load_steps": push_steps(force),
        "lattice": "(E, nu): springs for mu, the volume term for kappa = lambda - mu",
        "rows": study_volume_lattices(block, references, force, nodes_by_depth, progress),
    }


def push_steps(force: float) -> int:
    return LOAD_STEPS if force >= LARGE_FORCE_N else 1


def write_continuum(out: Path, block: Block, loads: list[dict], quick: bool) -> dict:
    """Write ``continuum.json`` (with the column pulls) and its chart from the loads' rows."""
    document = {
        "study": "continuum",
        "quick": quick,
        "shape": list(block.shape),
        "spacing_m": block.spacing,
        "young_modulus_pa": YOUNG_MODULUS,
        "lattice": "18 neighbours, k = 2Eh/5 x cell share (studies.fem's rule), no volume term",
        "reference": f"{FIELDS_FILE} (softroom study indentation)",
        "loads": loads,
        "column_pull": {"shape": list(COLUMN), "strain": PULL_STRAIN, "rows": pull_volumes()},
    }
    write_json(document, out, "continuum")
    chart(document, out / "continuum.png")
    return document


def read_shape(path: Path) -> tuple[int, ...]:
    import json

    return tuple(json.loads(Path(path).read_text())["shape"])


MEASURES = (
    ("rel_l2", "field relative L2 error, %"),
    ("tip", "tip error |u − u*| / |u*| at the patch centre, %"),  # noqa: RUF001
    ("force_error", "tool-force error at the reference's tip indentation, %"),
)


def chart(document: dict, path: Path):
    plt = pyplot()
    loads = document["loads"]
    figure, axes = plt.subplots(len(loads), 3, figsize=(16, 4.2 * len(loads)), squeeze=False)
    for row, load in enumerate(loads):
        depths = list(dict.fromkeys(r["depth"] for r in load["rows"]))
        ticks = ["full" if d is None else str(d) for d in depths]
        for column, (key, label) in enumerate(MEASURES):
            ax = axes[row][column]
            ax.plot(ticks, [np.nan] * len(ticks), alpha=0)  # the depths' order on the axis
            for index, poisson in enumerate(POISSON_RATIOS):
                found = [
                    (tick, 100 * r[key])
                    for d, tick in zip(depths, ticks, strict=True)
                    for r in load["rows"]
                    if r["depth"] == d and r["poisson_ratio"] == poisson
                ]
                if found:
                    ax.plot(*zip(*found, strict=True), f"C{index}o-", label=f"ν = {poisson}")  # noqa: RUF001
            ax.axhline(0.0, color="k", lw=0.5)
            ax.set(
                xlabel="depth n (region of the patch's nodes)",
                ylabel=label,
                title=f"{load['force_n']:g} N, against the {load['reference']} reference"
                + ("\n(E, ν) lattice with the volume term" if "lattice" in load else "")  # noqa: RUF001
                + (
                    ""
                    if all(r["converged"] for r in load["rows"])
                    else "\n(lattice solves UNCONVERGED)"
                ),
            )
            ax.legend(fontsize=7)
    figure.suptitle(
        "The engine's lattice (springs only unless a panel says (E, ν)) "  # noqa: RUF001
        "against the P2-P1 continuum reference"
    )
    figure.tight_layout()
    save_figure(figure, path)
