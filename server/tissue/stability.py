"""Stability: a time step the explicit integrators can take, and the guard against blow-ups.

Stable step (docs/design.md §4). Linearised about rest, the body is M ü + C u̇ + K u = 0. Every
eigenvalue ω² of M⁻¹K is at most the largest Gershgorin row sum of M⁻¹K. Spring ij (stiffness
k, unit rest direction u) puts k·u uᵀ in the diagonal block of node i and −k·u uᵀ off it, so
scalar row (i, a) of K sums to at most 2·Σ_j k̂_ij·|u_a|·‖u‖₁, and

    ω²_max <= max_(i,a) 2·Σ_j k̂_ij·|u_a|·‖u‖₁ / m_i,

where k̂ is the stiffest the spring gets (k + k1 for a standard linear solid, whose Maxwell arm
is instantaneous; ×(1 + 3β·ε²) for stiffening, at the strain ε = STIFFENING_STRAIN). Bounding
each 3×3 block by its norm instead (2·Σ_j k̂_ij per node, rotation-invariant) loses the
directions: on the 30×15×30 box with 18 neighbours it gave ω² ≤ 5.6·10⁶ s⁻² against 3.1·10⁶
per row and 1.9·10⁶ exact (Lanczos), so a stable step of 0.76 ms against 1.01 ms, two substeps
per 1 ms tick instead of one; with 6 neighbours the rows are exact (6.25·10⁵ against 6.23·10⁵)
and the block bound 3× too high. The rows hold at rest; a body deformed far from it turns its
springs, which the safety factor and the guard below absorb. The same bound on M⁻¹C gives
γ_max. Symplectic Euler on x'' + γx' + ω²x = 0 has amplification matrix [[1 − hγ, −hω²],
[h(1 − hγ), 1 − h²ω²]]: trace 2 − hγ − h²ω², determinant 1 − hγ; the Jury conditions give
stability iff h²ω² + 2hγ < 4 and hγ < 2, i.e.

    h < (−γ + √(γ² + 4ω²)) / ω²      (= 2/ω undamped).

Velocity Verlet has the same undamped limit 2/ω. A drag's coupling (k_c, c_c) counts for
explicit Euler and Verlet, which take it explicitly; symplectic Euler takes it implicitly
(tissue.forces.implicit_coupling), stable for any k_c and c_c, so its step is the springs'.

The paper's propagation sweep (symplectic Euler node by node in queue order, each node seeing
its shallower neighbours' new positions) is not symplectic: a single node's kick uses a row of
the Hessian, not the whole, so its map is not a symplectic shear, and its stable step is
smaller. Measured by bisection on drag-loaded boxes (12×8×12 to 30×15×30, depths 5 to 20,
6/18/26 neighbours; bench/engine.py reproduces it), the sweep's critical step was 0.19–0.40 of
the block bound (2·Σ_j k̂_ij per node, with the drags' couplings), falling with region size and
neighbour count and levelling off near 0.2 at depth 10–20. So the sweep keeps that bound and
takes SWEEP_FACTOR of it (times SAFETY), and the guard substeps if a scene still finds an
instability. Explicit Euler is unstable undamped for any h
(its amplification |1 + iωh| > 1); damped, it needs h < 2γ/(γ² + ω²) per mode, for which the
bound below uses the smallest γ against the largest ω. Implicit Euler is unconditionally
stable. The bound is conservative: tests check it lies below the true critical step computed
from the exact ω_max.

Guard. A step is accepted only if its energy estimate (tissue.integrators) is finite and within
:class:`EnergyBudget`: the mechanical energy of a damped body under fixed loads never grows, so
an estimate above GROWTH × the budget means the step is unstable. Loads that do work (a drag
target moved, a force changed) raise the budget by the energy they inject.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .forces import KernelContacts
from .model import Model

#: Fraction of the computed bound that integrators actually use.
SAFETY = 0.9
#: The propagation sweep's stable step as a fraction of the symplectic bound (see above).
SWEEP_FACTOR = 0.1
#: Strain at which the stiffening term is evaluated for the bound (50 % stretch).
STIFFENING_STRAIN = 0.5
#: A step whose energy exceeds GROWTH × budget + FLOOR is rejected.
GROWTH = 2.0
#: Energy below which the guard never rejects, J (round-off at rest).
FLOOR = 1e-9


class NodeBounds(NamedTuple):
    """Per node, without contacts: Gershgorin row sums (module docstring).

    block: (N,) float64, N/m. 2·Σ_j k̂_ij, the rows' bound by block norms.
    axis: (N,) float64, N/m. max over axes a of 2·Σ_j k̂_ij·|u_a|·‖u‖₁, the scalar rows.
    damping: (N,) float64, N·s/m. The row sums of C.
    """

    block: np.ndarray
    axis: np.ndarray
    damping: np.ndarray


def node_bounds(model: Model) -> NodeBounds:
    """Per node: the Gershgorin row sums of K (N/m) and of C (N·s/m), without contacts."""
    stiffest = (model.spring_stiffness + model.spring_relaxation_stiffness) * (
        1.0 + 3.0 * model.spring_stiffening * STIFFENING_STRAIN**2
    )
    rest = model.node_rest_position
    direction = rest[model.spring_node[:, 1]] - rest[model.spring_node[:, 0]]
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    weight = np.abs(direction) * np.abs(direction).sum(axis=1)[:, None]  # |u_a|·‖u‖₁
    block = np.zeros(model.node_count)
    axis = np.zeros((model.node_count, 3))
    damping = model.node_damping.copy()
    for end in (0, 1):
        node = model.spring_node[:, end]
        block += np.bincount(node, 2.0 * stiffest, model.node_count)
        for a in range(3):
            axis[:, a] += np.bincount(node, 2.0 * stiffest * weight[:, a], model.node_count)
        damping += np.bincount(node, 2.0 * model.spring_damping, model.node_count)
    return NodeBounds(block, axis.max(axis=1), damping)


def stiffness_bounds(
    model: Model,
    contacts: KernelContacts | None = None,
    rows: NodeBounds | None = None,
    by: str = "axis",
):
    """(ω²_max 1/s², γ_max 1/s, γ_min 1/s): Gershgorin bounds on M⁻¹K and M⁻¹C, free nodes.

    ``by``: "axis" (scalar rows) or "block" (block norms); ``contacts``: couplings to add (None:
    none). ``rows`` is :func:`node_bounds` of the model, if the caller keeps it.
    """
    rows = rows if rows is not None else node_bounds(model)
    row, damping = (rows.axis if by == "axis" else rows.block), rows.damping
    if contacts is not None:
        slot = contacts.node_contact
        touched = np.flatnonzero(slot >= 0)
        row = row.copy()
        damping = damping.copy()
        row[touched] += contacts.contact_stiffness[slot[touched]]
        damping[touched] += contacts.contact_damping[slot[touched]]
    free = ~model.node_fixed
    omega2 = float(np.max(row[free] / model.node_mass[free]))
    gamma = damping[free] / model.node_mass[free]
    return omega2, float(np.max(gamma)), float(np.min(gamma))


def stable_time_step(
    model: Model,
    contacts: KernelContacts | None = None,
    method: str = "symplectic_euler",
    safety: float = SAFETY,
    rows: NodeBounds | None = None,
) -> float:
    """The largest step, s, that ``method`` can take on ``model`` by the module's bound, × safety.

    ``contacts`` count where the method takes them explicitly (explicit Euler, Verlet, and the
    propagation sweep's calibrated bound); symplectic Euler's implicit coupling leaves its step
    to the springs. Returns math.inf for implicit Euler; for explicit Euler without damping,
    0.0 (no step is stable).
    """
    if method == "implicit_euler":
        return math.inf
    if method not in ("symplectic_euler", "velocity_verlet", "propagation", "explicit_euler"):
        raise ValueError(f"method: expected an integrator name, got {method!r}")
    coupled = None if method == "symplectic_euler" else contacts
    by = "block" if method == "propagation" else "axis"
    omega2, gamma_max, gamma_min = stiffness_bounds(model, coupled, rows, by)
    if omega2 <= 0.0:
        return math.inf
    if method == "explicit_euler":
        return safety * 2.0 * gamma_min / (gamma_min**2 + omega2)
    if method == "velocity_verlet":
        gamma_max = 0.0  # Verlet's kicks split the damping; undamped limit 2/ω
    # (−γ + √(γ² + 4ω²)) / ω², rationalised: the difference cancels to 0.0 when γ ≫ ω (a
    # retardation time of 1e6 s made the stable step 0 and every tick divide by it, issue 16).
    limit = 4.0 / (gamma_max + math.sqrt(gamma_max**2 + 4.0 * omega2))
    limit = min(limit, 2.0 / gamma_max if gamma_max > 0 else math.inf)
    return safety * limit * (SWEEP_FACTOR if method == "propagation" else 1.0)


class EnergyBudget:
    """The guard's bookkeeping: the largest energy a step may end with, J.

    Reset whenever the loads change, with the body's exact mechanical energy E0 under the new
    loads (so it includes the work they injected) and an energy scale S0 >= 0 of the motion
    those loads can drive. Under fixed loads a damped body's energy only falls, and symplectic
    Euler's oscillates about a constant by a fraction of the motion's energy, so an estimate
    above E0 + GROWTH·S0 + FLOOR is growth the physics cannot produce: an unstable step.

    E0 alone is no scale: a push's potential −F·u makes E negative and E0 = 0 for a push applied
    at rest. The limit does not follow accepted steps upwards, so a slow instability (an
    amplification a little above 1 per step) is caught too, a few steps later.
    """

    def __init__(self, growth: float = GROWTH, floor: float = FLOOR) -> None:
        self.growth = growth
        self.floor = floor
        self._limit = math.inf

    def reset(self, energy: float | None, scale: float = 0.0) -> None:
        """Start a new budget at ``energy`` with ``scale`` (J), or lift it with None."""
        if energy is None:
            self._limit = math.inf
        else:
            self._limit = float(energy) + self.growth * max(0.0, float(scale)) + self.floor

    def limit(self) -> float:
        """The largest acceptable energy estimate, J (inf while no budget is set)."""
        return self._limit

    def set_limit(self, limit: float) -> None:
        """Put back a limit :meth:`limit` gave (a restored checkpoint, tissue.checkpoint)."""
        self._limit = float(limit)

    def accepts(self, energy: float) -> bool:
        return bool(math.isfinite(energy) and energy <= self._limit)
