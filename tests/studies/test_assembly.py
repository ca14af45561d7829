"""studies.assembly: the displacement tangent against scikit-fem's own assembly of its form."""

from __future__ import annotations

import numpy as np

from studies.assembly import DisplacementTangent
from studies.continuum import Elastic, MixedElasticity
from studies.indentation import Block, quarter_mesh


def test_the_tangent_is_scikit_fems_form_at_a_deformed_state():
    from skfem import BilinearForm, asm
    from skfem.helpers import ddot, grad, inv, mul, transpose

    problem = MixedElasticity(quarter_mesh(Block((7, 3, 7)), 1, 1.5), Elastic(5000.0, 0.45))
    rng = np.random.default_rng(3)
    u = problem.basis_u.interpolate(2e-4 * rng.standard_normal(problem.size_u))
    pressure = np.asarray(
        problem.basis_p.interpolate(300.0 * rng.standard_normal(problem.basis_p.N))
    )
    inverse_t = transpose(inv(grad(u) + np.eye(3)[:, :, None, None]))
    mu = problem.material.mu

    @BilinearForm
    def form(du, v, w):
        turned = mul(inverse_t, mul(transpose(grad(du)), inverse_t))
        return mu * ddot(grad(du), grad(v)) + (mu - pressure) * ddot(turned, grad(v))

    expected = asm(form, problem.basis_u)
    tangent = DisplacementTangent(problem.basis_u)(inverse_t, mu, pressure)
    assert abs(tangent - expected).max() < 1e-12 * abs(expected).max()
