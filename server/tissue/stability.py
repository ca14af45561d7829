"""Stability: a time step the explicit integrators can take, and the guard against blow-ups.

Stable step (docs/design.md §4, derivations and figures in docs/decisions/stable-step-bound.md).
Linearised, the body is M ü + C u̇ + K u = 0. Every eigenvalue ω² of M⁻¹K is at most the largest
Gershgorin row sum of M⁻¹K. Spring ij (stiffness k, unit rest direction u) puts k·u uᵀ in the
diagonal block of node i and −k·u uᵀ off it, so scalar row (i, a) of K sums to at most
2·Σ_j k̂_ij·|u_a|·‖u‖₁ at rest ("axis" rows), and every 3×3 block has norm at most k̂ in any
state whose springs are stretched, or compressed by less than half (its eigenvalues are k along
the spring and the tension over the length across it), so 2·Σ_j k̂_ij per node ("block" rows)
bounds ω² under load too. k̂ is the stiffest the spring gets (k + k1 for a standard linear
solid, whose Maxwell arm is instantaneous; ×(1 + 3β·ε²) for stiffening, at the strain ε =
STIFFENING_STRAIN).

The volume term (tissue.volume) adds its Hessian at rest, (κ/V0)·g gᵀ per element, to both
rows (:func:`tissue.volume.volume_rows`); its geometric part κ(ΔV/V0)·∂²V is left out, small
while |ΔV/V0| is.

Loaded rows. A body whose springs all lie along the axes (the 6-neighbour lattice) has exact
axis rows at rest and no shear stiffness, so the tension of a loaded spring adds stiffness
that rest rows do not hold: its ω²_max grows past them (1.2–1.9× on the paper box under
0.005–0.1 N). Its step uses the block rows, which hold in the loaded state; a body with
shear-stiff springs keeps the axis rows, whose slack its loaded spectrum stays within (0.59
of them on the 18-neighbour box under the same loads).

Per mode (γ = damping rate, ω² = stiffness over mass, h = step), from the Jury conditions of
each method's 2×2 amplification matrix:

* symplectic Euler: h²ω² + 2hγ < 4 and hγ < 2, i.e. h < (−γ + √(γ² + 4ω²)) / ω², at γ_max;
* velocity Verlet (both half kicks damped): hγ < 4 and
  γω²h³ + (2γ² − 4ω²)h² − 8γh + 16 > 0; 2/ω undamped, down to 1.82/ω at hγ = 4 − 2√2;
* explicit Euler: h < γ/ω² and h²ω² − 2hγ + 4 > 0; over the spectrum, h < γ_min/ω²_max and
  h < 2/γ_max. Unstable undamped at any h.

A drag's coupling (k_c, c_c) counts for explicit Euler and Verlet, which take it explicitly;
symplectic Euler takes it implicitly (tissue.forces.implicit_coupling), stable for any k_c and
c_c, so its step is the springs'. Implicit Euler is unconditionally stable.

The paper's propagation sweep (symplectic Euler node by node in queue order, each node seeing
its shallower neighbours' new positions) is not symplectic, and its stable step is smaller:
measured by bisection on drag-loaded boxes (bench/engine.py reproduces it) it was 0.19–0.40 of
the block bound, so the sweep takes SWEEP_FACTOR of that bound (times SAFETY).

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
from .volume import volume_rows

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

    block: (N,) float64, N/m. 2·Σ_j k̂_ij, the rows' bound by block norms (holds loaded).
    axis: (N,) float64, N/m. max over axes a of 2·Σ_j k̂_ij·|u_a|·‖u‖₁, the scalar rows at rest.
    damping: (N,) float64, N·s/m. The row sums of C.
    loaded: (N,) float64, N/m. The rows the step uses: ``axis``, or ``block`` for a body whose
        springs all lie along the axes (module docstring, "Loaded rows").
    """

    block: np.ndarray
    axis: np.ndarray
    damping: np.ndarray
    loaded: np.ndarray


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
    along_axes = bool(np.all(np.abs(direction).max(axis=1) > 1.0 - 1e-9))
    volume_block, volume_axis = volume_rows(model)
    block += volume_block
    axis = (axis + volume_axis).max(axis=1)
    return NodeBounds(block, axis, damping, block if along_axes else axis)


def stiffness_bounds(
    model: Model,
    contacts: KernelContacts | None = None,
    rows: NodeBounds | None = None,
    by: str = "loaded",
):
    """(ω²_max 1/s², γ_max 1/s, γ_min 1/s): Gershgorin bounds on M⁻¹K and M⁻¹C, free nodes.

    ``by``: "loaded" (the rows the step uses), "axis" (scalar rows at rest) or "block" (block
    norms); ``contacts``: couplings to add (None: none). ``rows`` is :func:`node_bounds` of the
    model, if the caller keeps it. γ_min is the nodes' own damping (springs' dashpots damp the
    stiff modes more, never less).
    """
    if by not in ("loaded", "axis", "block"):
        raise ValueError(f"by: expected 'loaded', 'axis' or 'block', got {by!r}")
    rows = rows if rows is not None else node_bounds(model)
    row, damping = getattr(rows, by), rows.damping
    if contacts is not None:
        slot = contacts.node_contact
        touched = np.flatnonzero(slot >= 0)
        row = row.copy()
        damping = damping.copy()
        row[touched] += contacts.contact_stiffness[slot[touched]]
        damping[touched] += contacts.contact_damping[slot[touched]]
    free = ~model.node_fixed
    omega2 = float(np.max(row[free] / model.node_mass[free]))
    gamma_max = float(np.max(damping[free] / model.node_mass[free]))
    gamma_min = float(np.min(model.node_damping[free] / model.node_mass[free]))
    return omega2, gamma_max, gamma_min


def symplectic_limit(omega2: float, gamma: float) -> float:
    """Symplectic Euler's critical step, s, for x'' + γx' + ω²x = 0 (module docstring)."""
    # (−γ + √(γ² + 4ω²)) / ω², rationalised: the difference cancels to 0.0 when γ ≫ ω (a
    # retardation time of 1e6 s made the stable step 0 and every tick divide by it, issue 16).
    limit = 4.0 / (gamma + math.sqrt(gamma**2 + 4.0 * omega2))
    return min(limit, 2.0 / gamma if gamma > 0 else math.inf)


def verlet_limit(omega2: float, gamma: float) -> float:
    """Velocity Verlet's critical step, s, for x'' + γx' + ω²x = 0, both half kicks damped: the
    smallest positive root of γω²h³ + (2γ² − 4ω²)h² − 8γh + 16, and h < 4/γ."""
    roots = np.roots([gamma * omega2, 2.0 * gamma**2 - 4.0 * omega2, -8.0 * gamma, 16.0])
    real = roots[(np.abs(roots.imag) <= 1e-12 * np.abs(roots)) & (roots.real > 0)].real
    limit = float(real.min()) if real.size else math.inf
    return min(limit, 4.0 / gamma if gamma > 0 else math.inf)


def explicit_euler_limit(omega2: float, gamma_min: float, gamma_max: float) -> float:
    """Explicit Euler's critical step, s, over modes with ω² <= omega2 and γ in [γ_min, γ_max]:
    min(γ_min/ω², 2/γ_max) (module docstring); 0.0 undamped."""
    if gamma_min <= 0.0:
        return 0.0
    return min(gamma_min / omega2, 2.0 / gamma_max)


#: Damping rates between γ_min and γ_max at which Verlet's limit is evaluated (it is not
#: monotonic in γ).
VERLET_GAMMA_SAMPLES = 33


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
    by = "block" if method == "propagation" else "loaded"
    omega2, gamma_max, gamma_min = stiffness_bounds(model, coupled, rows, by)
    if omega2 <= 0.0:
        return math.inf
    if method == "explicit_euler":
        return safety * explicit_euler_limit(omega2, gamma_min, gamma_max)
    if method == "velocity_verlet":
        gammas = np.unique(
            np.r_[np.linspace(gamma_min, gamma_max, VERLET_GAMMA_SAMPLES), gamma_min, gamma_max]
        )
        return safety * min(verlet_limit(omega2, float(g)) for g in gammas)
    limit = symplectic_limit(omega2, gamma_max)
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
