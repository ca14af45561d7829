"""Inexact Newton for the mixed continuum (studies.continuum): each step's linear solve is only
as accurate as the step needs.

The forcing term η bounds each step's linear residual, ‖r + K·s‖ ≤ η‖r‖, in the linear
solver's scaled norm. Eisenstat and Walker's second choice (SIAM J. Sci. Comput. 17, 1996):
η_k = γ (‖r_k‖ / ‖r_{k−1}‖)², at most FORCING_MAX (their safeguard, max(η_k, γ η_{k−1}²)
while γ η_{k−1}² > 0.1, cannot act under that cap, so it is left out); and never tighter than
the Newton tolerance itself needs (a step that ends within ``goal`` needs no more). Early
steps, far from the solution, are solved loosely; the last ones, where Newton converges
quadratically, tightly (docs/decisions/continuum-solver.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: Newton stops when the scaled residual is below this fraction of the whole load's.
NEWTON_RESIDUAL_TOLERANCE = 1e-9
#: Newton iterations per load step before giving up.
MAX_NEWTON = 25
#: The first step's forcing term, and the largest any step gets.
FORCING_MAX = 0.1
#: Eisenstat–Walker's γ.
FORCING_GAMMA = 0.9
#: A step may end this fraction of ``goal`` above it (the floor on η), so the next check passes.
GOAL_MARGIN = 0.5


class NewtonError(RuntimeError):
    """Newton did not reach its tolerance in MAX_NEWTON iterations."""


def forcing_term(ratio: float | None) -> float:
    """η for the next step from ‖r_k‖ / ‖r_{k−1}‖ (None before the first step)."""
    if ratio is None:
        return FORCING_MAX
    return min(FORCING_GAMMA * ratio**2, FORCING_MAX)


def newton(problem: Any, x: np.ndarray, target: np.ndarray, free: np.ndarray, linear, goal: float):
    """Drive the mixed state ``x`` (updated in place) to equilibrium with the load ``target``
    on the ``free`` unknowns, until the scaled residual ‖linear.scale · r‖ ≤ ``goal``;
    ``problem`` is a studies.continuum.MixedElasticity. Returns the linear solves taken."""
    last: float | None = None
    for solves in range(MAX_NEWTON + 1):
        internal = problem.residual(x)
        residual = (target - internal)[free]
        size = float(np.linalg.norm(linear.scale * residual))
        if size <= goal:
            return solves
        if solves == MAX_NEWTON:
            break
        forcing = max(
            forcing_term(None if last is None else size / last), GOAL_MARGIN * goal / size
        )
        tangent, _ = problem.tangent_and_residual(x)
        x[free] += linear.solve(tangent[free][:, free], residual, forcing)
        last = size
    raise NewtonError(f"Newton: residual {size:.3g} above {goal:.3g} after {MAX_NEWTON} iterations")
