"""The mixed P2–P1 continuum (studies.continuum) against solutions known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize

from studies.continuum import ContinuumError, Elastic, MixedElasticity, l2_error

YOUNG = 5000.0


def cube(cells: int):
    from skfem import MeshTet

    axis = np.linspace(0.0, 1.0, cells + 1)
    return MeshTet.init_tensor(axis, axis, axis)


def _g(t, order: int):
    """sin²(πt) and its derivatives."""
    k = math.pi
    return [
        np.sin(k * t) ** 2,
        k * np.sin(2 * k * t),
        2 * k**2 * np.cos(2 * k * t),
        -4 * k**3 * np.sin(2 * k * t),
    ][order]


def swirl(x):
    """A divergence-free displacement, zero on ∂Ω: curl (0, 0, ψ), ψ = Π sin²(π x_i)."""
    gx, gy, gz = (_g(x[i], 0) for i in range(3))
    return np.array([gx * _g(x[1], 1) * gz, -_g(x[0], 1) * gy * gz, 0 * gx])


def swirl_body_force(material: Elastic):
    """f = −div σ(u) = −μ Δu for :func:`swirl` (div u = 0, so no pressure)."""

    def force(x):
        g = [[_g(x[i], n) for n in range(4)] for i in range(3)]
        laplace_x = (
            g[0][2] * g[1][1] * g[2][0] + g[0][0] * g[1][3] * g[2][0] + g[0][0] * g[1][1] * g[2][2]
        )
        laplace_y = -(
            g[0][3] * g[1][0] * g[2][0] + g[0][1] * g[1][2] * g[2][0] + g[0][1] * g[1][0] * g[2][2]
        )
        return -material.mu * np.array([laplace_x, laplace_y, 0 * laplace_x])

    return force


def manufactured_error(cells: int, poisson: float) -> float:
    material = Elastic(YOUNG, poisson)
    problem = MixedElasticity(cube(cells), material)
    fixed = problem.dofs(lambda x: np.ones(x.shape[1], bool))
    solution = problem.solve(problem.body_load(swirl_body_force(material)), fixed)
    zero = type(solution)(0 * solution.u, solution.p, solution.basis_u, solution.basis_p, 0)
    return l2_error(solution, swirl) / l2_error(zero, swirl)


def test_linear_error_falls_at_the_quadratic_elements_order_and_does_not_lock():
    # P2 displacements: the L2 error falls as h³ (a wrong form would not converge at all); a
    # locking element's error on this volume-preserving field grows with λ/μ (49 at ν = 0.49).
    errors = {nu: [manufactured_error(n, nu) for n in (2, 4)] for nu in (0.3, 0.49)}
    for coarse, fine in errors.values():
        assert math.log2(coarse / fine) > 2.5, errors
    assert errors[0.49][1] < 1.5 * errors[0.3][1], errors


def uniaxial_stretch(material: Elastic, traction: float) -> tuple[float, float]:
    """The neo-Hookean bar's stretches (along, across) under a dead traction (Pa)."""
    mu, lam = material.mu, material.lam

    def equations(stretch):
        a, b = stretch
        p = lam * math.log(a * b * b)
        return [mu * (a - 1 / a) + p / a - traction, mu * (b - 1 / b) + p / b]

    a, b = scipy.optimize.fsolve(equations, [1.0, 1.0], xtol=1e-13)
    return float(a), float(b)


def bar(material: Elastic, traction: float, law: str, solver: str = "direct"):
    """A unit cube on three symmetry planes, pulled on x = 1: the homogeneous uniaxial bar."""
    from skfem import MeshTet

    mesh = MeshTet.init_tensor(*(np.linspace(0.0, 1.0, 3),) * 3)
    problem = MixedElasticity(mesh, material)
    fixed = np.concatenate(
        [problem.dofs(lambda x, c=c: np.isclose(x[c], 0.0), (c,)) for c in range(3)]
    )
    pulled = mesh.facets_satisfying(lambda x: np.isclose(x[0], 1.0))
    load = problem.traction_load(pulled, np.array([traction, 0.0, 0.0]))
    solution = problem.solve(load, fixed, law=law, steps=3, solver=solver)
    return solution.displacement_at(np.array([[1.0, 1.0, 1.0]]))[0]


@pytest.mark.parametrize("poisson", [0.3, 0.49])
def test_neo_hookean_bar_matches_the_closed_form_stretch(poisson):
    material = Elastic(YOUNG, poisson)
    traction = 0.4 * YOUNG  # 30–40 % stretch: far from linear
    a, b = uniaxial_stretch(material, traction)
    corner = bar(material, traction, "neo-hookean")
    assert corner == pytest.approx([a - 1.0, b - 1.0, b - 1.0], rel=1e-7, abs=1e-10)
    linear = bar(material, traction, "linear")
    assert linear[0] == pytest.approx(traction / YOUNG, rel=1e-9)
    assert abs(linear[0] - corner[0]) > 0.05  # the two laws differ at this stretch


def test_the_iterative_newton_solve_matches_the_direct_one():
    material = Elastic(YOUNG, 0.49)
    traction = 0.4 * YOUNG
    direct = bar(material, traction, "neo-hookean")
    iterative = bar(material, traction, "neo-hookean", solver="iterative")
    assert iterative == pytest.approx(direct, rel=1e-7, abs=1e-10)


def test_an_unfixed_body_is_refused():
    problem = MixedElasticity(cube(1), Elastic(YOUNG, 0.3))
    with pytest.raises(ContinuumError, match="singular"):
        problem.solve(problem.body_load(lambda x: np.ones((3, *x.shape[1:]))), np.array([], int))


def test_bad_material_is_refused():
    with pytest.raises(ValueError, match="poisson"):
        Elastic(YOUNG, 0.5)
    with pytest.raises(ValueError, match="law"):
        MixedElasticity(cube(1), Elastic(YOUNG, 0.3)).solve(np.zeros(1), np.array([]), law="x")
    with pytest.raises(ValueError, match="solver"):
        MixedElasticity(cube(1), Elastic(YOUNG, 0.3)).solve(np.zeros(1), np.array([]), solver="x")


def test_prolonging_reproduces_a_field_the_finer_mesh_can_hold():
    # a quadratic displacement and a linear pressure lie in both meshes' spaces, so the
    # prolonged state equals them at every unknown of the finer (not nested) mesh
    from skfem import MeshTet

    from studies.continuum import Solution, prolong

    coarse = MixedElasticity(cube(2), Elastic(YOUNG, 0.3))
    fine = MixedElasticity(
        MeshTet.init_tensor(*(np.linspace(0, 1, 4) ** 1.3,) * 3), coarse.material
    )

    def displacement(x):
        return np.array([x[0] * x[1], x[2] ** 2 - x[0], 0.5 * x[1] * x[2] + x[0] ** 2])

    def exact(problem):
        component = np.arange(problem.size_u) % 3
        u = displacement(problem.basis_u.doflocs)[component, np.arange(problem.size_u)]
        p = 2.0 + np.array([1.0, -3.0, 0.5]) @ problem.basis_p.doflocs
        return u, p

    u, p = exact(coarse)
    state = prolong(Solution(u, p, coarse.basis_u, coarse.basis_p, 0), fine)
    fine_u, fine_p = exact(fine)
    assert np.abs(state[: fine.size_u] - fine_u).max() < 1e-12
    assert np.abs(state[fine.size_u :] - fine_p).max() < 1e-12


def test_a_start_needs_the_whole_load_at_once():
    problem = MixedElasticity(cube(1), Elastic(YOUNG, 0.3))
    with pytest.raises(ValueError, match="start"):
        problem.solve(
            np.zeros(problem.size), np.array([], int), steps=2, start=np.zeros(problem.size)
        )
