"""studies.newton: the inexact Newton's forcing term and its convergence."""

from __future__ import annotations

import numpy as np
import pytest

from studies.continuum import Elastic, MixedElasticity
from studies.newton import FORCING_GAMMA, FORCING_MAX, forcing_term


def test_the_first_step_is_solved_loosely():
    assert forcing_term(None) == FORCING_MAX


def test_the_forcing_term_follows_the_residuals_fall_squared():
    # a fast fall (quadratic convergence) asks for a tight solve ...
    assert forcing_term(1e-3) == pytest.approx(FORCING_GAMMA * 1e-6)
    # ... a slow one for no more than the cap
    assert forcing_term(0.9) == FORCING_MAX


def stretched_bar(solver: str):
    from skfem import MeshTet

    mesh = MeshTet.init_tensor(*(np.linspace(0.0, 1.0, 3),) * 3)
    problem = MixedElasticity(mesh, Elastic(5000.0, 0.45))
    fixed = np.concatenate(
        [problem.dofs(lambda x, c=c: np.isclose(x[c], 0.0), (c,)) for c in range(3)]
    )
    pulled = mesh.facets_satisfying(lambda x: np.isclose(x[0], 1.0))
    load = problem.traction_load(pulled, np.array([2000.0, 0.0, 0.0]))
    return problem, problem.solve(load, fixed, law="neo-hookean", steps=2, solver=solver)


def test_inexact_steps_loosen_early_and_still_reach_the_exact_newtons_answer():
    problem, iterative = stretched_bar("iterative")
    _, direct = stretched_bar("direct")
    assert np.abs(iterative.u - direct.u).max() < 1e-8 * np.abs(direct.u).max()
    # the first step of each load step is solved to FORCING_MAX only: fewer iterations than
    # the tighter steps after it
    counts = problem.minres_iterations
    assert counts[0] < max(counts[1:]), counts
