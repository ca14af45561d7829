"""What every study shares: a fast static reference, error measures, timing, output.

Static reference (:func:`equilibrium`). tissue.static.solve_static solves each Newton step with
scipy's sparse LU (SuperLU, COLAMD ordering); on the paper's 30×15×30 box (37,800 unknowns)
one solve took 214 s here, against 0.7 s for conjugate gradients with a Jacobi preconditioner
on the same matrix. The studies need hundreds of such solves, so this module runs the same
Newton iteration (the engine's residual, tissue.forces.compute_forces, and its tangent,
tissue.static.tangent_stiffness, with the same line search and the same treatment of viscoelastic
arms) and only swaps the linear solver. The tangent is positive definite on a body with
shear-stiff springs and fixed nodes, which CG needs; a 6-neighbour lattice's singular tangent
gets the engine's Tikhonov term.

Errors (:func:`field_error`) compare a displacement field u with a reference u*, both (N, 3) m,
relative to the reference's peak |u*|: the RMS of |u − u*| over the deformed zone (nodes where
|u*| >= 1 % of the peak: a far-field of near-zero nodes would dilute an RMS over the body) and
the max of |u − u*| over every node.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from tissue.contacts import Contacts
from tissue.forces import KernelContacts, no_contacts
from tissue.integrators import incident_springs
from tissue.model import Model
from tissue.propagation import PropagationSearch
from tissue.simulation import Simulation
from tissue.static import FORCE_TOLERANCE, StaticResult, solve_static, tangent_stiffness

#: Relative residual at which one conjugate-gradient solve stops.
CG_RTOL = 1e-9
#: Newton iterations before giving up.
MAX_NEWTON = 40
#: Nodes whose reference displacement is at least this fraction of the peak form the RMS zone.
ZONE_FRACTION = 0.01


class Progress:
    """A one-line progress bar on stderr: ``label [#####.....] 12/40 note``."""

    def __init__(self, total: int, label: str, *, stream=None, width: int = 30) -> None:
        self.total = max(1, int(total))
        self.label = label
        self.done = 0
        self.width = width
        self.stream = stream if stream is not None else sys.stderr
        self.start = time.perf_counter()
        self._draw("")

    def advance(self, note: str = "", steps: int = 1) -> None:
        self.done = min(self.total, self.done + steps)
        self._draw(note)

    def close(self) -> None:
        self.done = self.total
        self._draw("done")
        self.stream.write("\n")
        self.stream.flush()

    def _draw(self, note: str) -> None:
        filled = int(self.width * self.done / self.total)
        elapsed = time.perf_counter() - self.start
        bar = "#" * filled + "." * (self.width - filled)
        line = f"\r{self.label} [{bar}] {self.done}/{self.total} {elapsed:6.1f} s {note[:40]:<40}"
        self.stream.write(line)
        self.stream.flush()


def equilibrium(
    model: Model,
    contacts: KernelContacts | None = None,
    nodes: np.ndarray | None = None,
    *,
    tolerance: float = FORCE_TOLERANCE,
    max_iterations: int = MAX_NEWTON,
) -> StaticResult:
    """Static equilibrium of ``nodes`` (default every free node), others held at rest: the
    engine's tissue.static.solve_static (exact-tangent Newton with CG). ``tolerance`` is the
    largest residual force accepted, N."""
    return solve_static(model, contacts, nodes, tolerance=tolerance, max_iterations=max_iterations)


def tangent(model, C, position, springs, nodes, local, *, exact: bool = True):
    """The tangent stiffness −∂f/∂x of ``nodes`` (3n × 3n CSR, N/m) at ``position``: the
    engine's (tissue.static), exact in compression by default."""
    return tangent_stiffness(model, C, position, springs, nodes, local, exact=exact)


def push_displacement(
    model: Model,
    node: int,
    force: np.ndarray,
    nodes: np.ndarray | None = None,
    *,
    extra: dict[int, np.ndarray] | None = None,
) -> np.ndarray:
    """(N, 3) m: static displacement under a push ``force`` (N) on ``node`` (plus ``extra``
    pushes, node → N), solved over ``nodes`` (default the whole free body)."""
    loads = {int(node): np.asarray(force, np.float64), **(extra or {})}
    largest = max(float(np.linalg.norm(f)) for f in loads.values())
    contacts = Contacts(model, max_force=max(1.0, 2.0 * largest))
    for where, load in loads.items():
        contacts.add_push(where, load)
    result = equilibrium(model, contacts.kernel(), nodes)
    return result.state.node_position - model.node_rest_position


def region(model: Model, node: int, depth: int, search: PropagationSearch | None = None):
    """(K,) int32: the depth-``depth`` propagation region of a contact on ``node``."""
    search = search or PropagationSearch(model)
    return search.search(np.array([node], np.int32), np.array([depth])).order


@dataclass(frozen=True)
class FieldError:
    """Error of a displacement field against a reference, as fractions of the reference peak."""

    rms: float
    max: float
    peak_m: float

    def as_dict(self) -> dict:
        return {"rms": self.rms, "max": self.max, "peak_m": self.peak_m}


def field_error(u: np.ndarray, reference: np.ndarray, zone_fraction=ZONE_FRACTION) -> FieldError:
    """See the module docstring: RMS over the deformed zone, max over every node."""
    magnitude = np.linalg.norm(reference, axis=1)
    peak = float(magnitude.max())
    if peak == 0.0:
        return FieldError(0.0, 0.0, 0.0)
    difference = np.linalg.norm(u - reference, axis=1)
    zone = magnitude >= zone_fraction * peak
    rms = float(np.sqrt(np.mean(difference[zone] ** 2)))
    return FieldError(rms / peak, float(difference.max()) / peak, peak)


def time_per_step(
    model: Model,
    node: int,
    force: np.ndarray,
    *,
    depth: int = 10,
    method: str = "propagation",
    ordered: bool = False,
    integrator: str = "symplectic_euler",
    steps: int = 200,
    repeats: int = 5,
) -> dict:
    """Median wall time of one step, s, of a simulation pushed on ``node`` with ``force`` (N).

    Timed as ``sim.run_steps(steps, dt)`` (one numba call for the symplectic kernels) divided
    by ``steps``, guard off, the first (compiling) call left out. Returns seconds per step, the
    step dt (s, the engine's stable step), the active node count and the cost per simulated ms.
    """
    sim = Simulation(
        model, depth=depth, method=method, ordered=ordered, integrator=integrator, guard=False,
        whole_body_fraction=None,  # the region's own cost at every depth, as the paper's Fig. 6
    )  # fmt: skip
    sim.add_push(node, force)
    dt = sim.max_dt
    dt = dt if math.isfinite(dt) else 1e-3
    sim.run_steps(max(1, steps // 10), dt)
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        sim.run_steps(steps, dt)
        samples.append((time.perf_counter() - start) / steps)
    seconds = float(np.median(samples))
    return {
        "step_s": seconds,
        "dt_s": dt,
        "active_nodes": int(sim.active_node_count),
        "cost_per_simulated_ms": seconds * 1e-3 / dt,
    }


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats in both coordinates (lower is better),
    ordered by the first coordinate."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def surface_nodes(triangles: np.ndarray) -> np.ndarray:
    """(K,) int: the nodes a triangle list touches, ascending."""
    return np.unique(np.asarray(triangles).ravel())


def pick_contact(model: Model, candidates: np.ndarray) -> int:
    """A free candidate node on top near the middle: max y − ½(|x − x̄| + |z − z̄|) (m)."""
    candidates = np.asarray(candidates)
    candidates = candidates[~model.node_fixed[candidates]]
    position = model.node_rest_position
    centre = 0.5 * (position.min(axis=0) + position.max(axis=0))
    p = position[candidates]
    score = p[:, 1] - 0.5 * (np.abs(p[:, 0] - centre[0]) + np.abs(p[:, 2] - centre[2]))
    return int(candidates[int(np.argmax(score))])


def with_stiffness(model: Model, stiffness: np.ndarray) -> Model:
    """A copy of ``model`` whose springs have ``stiffness`` (S,) N/m, unvalidated (any >= 0):
    for assembling one class's share of a stiffness matrix."""
    stiffness = np.asarray(stiffness, np.float64)
    return replace(
        model,
        spring_stiffness=stiffness,
        adjacency_stiffness=stiffness[model.adjacency_spring],
        spring_stiffening=np.zeros(model.spring_count),
    )


def rest_stiffness(model: Model, nodes: np.ndarray | None = None) -> scipy.sparse.csr_matrix:
    """The tangent stiffness at rest of ``nodes`` (default the free nodes), 3n × 3n, N/m."""
    nodes = model.free_nodes if nodes is None else np.asarray(nodes, np.int32)
    springs = incident_springs(model, nodes)
    local = np.full(model.node_count, -1, np.int64)
    local[nodes] = np.arange(nodes.size)
    C = no_contacts(model.node_count)
    return tangent(model, C, model.node_rest_position, springs, nodes, local)


def write_json(document: dict, out: Path, name: str) -> Path:
    """Write ``document`` to ``out/name.json`` (the directory is made if needed)."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.json"
    path.write_text(json.dumps(document, indent=1, default=_plain) + "\n")
    return path


def _plain(value):
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} as JSON")


def pyplot():
    """matplotlib's pyplot on the file-only Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(figure, path: Path) -> Path:
    figure.savefig(path, dpi=80)
    pyplot().close(figure)
    return path


Study = Callable[..., dict]
