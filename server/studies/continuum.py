"""A mixed displacement–pressure continuum on scikit-fem: linear elasticity and neo-Hookean.

Elements. Taylor–Hood tetrahedra: quadratic displacement (P2), continuous linear pressure (P1).
The pair is inf-sup stable, so it does not lock as ν → 1/2 (docs/studies/README.md, "The
continuum reference"); a displacement-only P1 or Hex1 mesh does.

Energy (compressible neo-Hookean, the form whose small-strain limit is linear elasticity with
Lamé λ, μ), with the volumetric part λ/2 (ln J)² carried by the pressure p (perturbed
Lagrangian): Π(u, p) = ∫ μ/2 (tr FᵀF − 3) − μ ln J + p ln J − p²/(2λ) dV − ∫ t·u dA, whose
stationarity in p gives p = λ ln J. First Piola stress P = μ (F − F⁻ᵀ) + p F⁻ᵀ. Linear
elasticity is the same system's tangent at rest (F = I, p = 0), solved once.

Loads are dead (given per unit reference area, as a tool's patch pressing a fixed total force);
the nonlinear solve is Newton's method with the exact tangent (studies.newton): over equal load
steps from rest, or at the whole load from a start, e.g. a coarser mesh's solution prolonged
(:func:`prolong`; docs/decisions/continuum-solver.md). Each linear system is solved directly
(SuperLU) or by preconditioned MINRES (studies.saddle) to the inexact Newton's forcing term.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from .assembly import DisplacementTangent
from .newton import NEWTON_RESIDUAL_TOLERANCE, NewtonError, newton
from .probes import probe_matrix

#: Quadrature degree: 2 integrates the P2 stiffness at rest exactly; residual and tangent share
#: it, so Newton converges quadratically (the tests check the h³ rate and the bar).
QUADRATURE_ORDER = 2
LAWS = ("linear", "neo-hookean")
#: "direct": a sparse LU per solve; "iterative": MINRES with studies.saddle's preconditioner,
#: built once per mesh (docs/studies/continuum.md, "How the reference is solved").
SOLVERS = ("direct", "iterative")
#: MINRES's relative residual for the linear solve (Newton's steps use studies.newton's).
LINEAR_SOLVE_TOLERANCE = 1e-8
#: A direct solve whose residual exceeds this fraction of the load means a singular system.
SOLVE_TOLERANCE = 1e-6
PHASES = ("assembly", "preconditioner", "minres", "prolongation")


class ContinuumError(RuntimeError):
    """Newton did not converge, or the deformation inverted an element (J <= 0)."""


@dataclass(frozen=True)
class Elastic:
    """Young's modulus (Pa) and Poisson's ratio, with the Lamé parameters they give."""

    young: float
    poisson: float

    def __post_init__(self) -> None:
        if not self.young > 0.0:
            raise ValueError(f"young: expected > 0 Pa, got {self.young!r}")
        if not -1.0 < self.poisson < 0.5:
            raise ValueError(f"poisson: expected in (-1, 0.5), got {self.poisson!r}")

    @property
    def mu(self) -> float:
        return self.young / (2.0 * (1.0 + self.poisson))

    @property
    def lam(self) -> float:
        return self.young * self.poisson / ((1.0 + self.poisson) * (1.0 - 2.0 * self.poisson))


@dataclass
class Solution:
    """A solved field: ``u`` on ``basis_u`` (m), ``p`` on ``basis_p`` (Pa)."""

    u: np.ndarray
    p: np.ndarray
    basis_u: Any  # skfem.Basis (skfem is untyped: mypy ignores it)
    basis_p: Any
    newton_iterations: int

    def displacement_at(self, points: np.ndarray) -> np.ndarray:
        """(K, 3) m: the displacement at ``points`` (K, 3) m inside the mesh."""
        points = np.asarray(points, np.float64).reshape(-1, 3)
        if len(points) == 0:
            return np.zeros((0, 3))
        return (probe_matrix(self.basis_u, points.T) @ self.u).reshape(3, -1).T


class MixedElasticity:
    """The Taylor–Hood discretisation of one mesh: bases, forms, Newton."""

    def __init__(self, mesh, material: Elastic) -> None:
        from skfem import Basis, ElementTetP1, ElementTetP2, ElementVector

        self.mesh = mesh
        self.material = material
        self.basis_u = Basis(mesh, ElementVector(ElementTetP2()), intorder=QUADRATURE_ORDER)
        self.basis_p = Basis(mesh, ElementTetP1(), intorder=QUADRATURE_ORDER)
        self.size_u = self.basis_u.N
        self.size = self.size_u + self.basis_p.N
        #: MINRES iterations of each iterative solve, in order (empty for direct solves).
        self.minres_iterations: list[int] = []
        self._displacement_tangent: DisplacementTangent | None = None  # built when first used
        #: Wall seconds spent in each phase of the solves (the refinement study records them).
        self.seconds = dict.fromkeys(PHASES, 0.0)

    def dofs(self, test, components: tuple[int, ...] = (0, 1, 2)) -> np.ndarray:
        """Displacement unknowns of ``components`` on the boundary facets where ``test(x)``
        holds (x: (3, K) facet midpoints), as indices into the mixed system."""
        names = [f"u^{c + 1}" for c in components]
        facets = self.mesh.facets_satisfying(test, boundaries_only=True)
        return np.asarray(self.basis_u.get_dofs(facets).all(names), np.int64)

    def traction_load(self, facets, traction: np.ndarray) -> np.ndarray:
        """(size,) N: the dead load of ``traction`` (3,) Pa on boundary ``facets``."""
        from skfem import FacetBasis, LinearForm, asm

        facet_basis = FacetBasis(self.mesh, self.basis_u.elem, facets=facets, intorder=3)
        t = np.asarray(traction, np.float64)

        @LinearForm
        def load(v, w):
            return t[0] * v[0] + t[1] * v[1] + t[2] * v[2]

        f = np.zeros(self.size)
        f[: self.size_u] = asm(load, facet_basis)
        return f

    def body_load(self, force) -> np.ndarray:
        """(size,) N: the load of a body force ``force(x)`` → (3, …) N/m³."""
        from skfem import LinearForm, asm

        @LinearForm
        def load(v, w):
            b = force(w.x)
            return b[0] * v[0] + b[1] * v[1] + b[2] * v[2]

        f = np.zeros(self.size)
        f[: self.size_u] = asm(load, self.basis_u)
        return f

    def tangent_and_residual(self, x: np.ndarray) -> tuple[scipy.sparse.csr_matrix, np.ndarray]:
        """The exact tangent and the internal-force residual at the mixed state ``x``."""
        tangent, residual = self._assemble(x, with_tangent=True)
        assert tangent is not None
        return tangent, residual

    def residual(self, x: np.ndarray) -> np.ndarray:
        """The internal-force residual alone (a twentieth of the tangent's cost)."""
        return self._assemble(x, with_tangent=False)[1]

    def _assemble(self, x: np.ndarray, with_tangent: bool):
        from skfem import BilinearForm, LinearForm, asm
        from skfem.helpers import ddot, det, grad, inv, transpose

        started = time.perf_counter()
        mu, lam = self.material.mu, self.material.lam
        u = self.basis_u.interpolate(x[: self.size_u])
        p = self.basis_p.interpolate(x[self.size_u :])
        F = grad(u) + np.eye(3)[:, :, None, None]
        J = det(F)
        if np.any(J <= 0.0):
            raise ContinuumError("an element inverted (J <= 0): lower the load or refine")
        inverse_t = transpose(inv(F))
        pressure = np.asarray(p)

        @BilinearForm
        def pu(dp, v, w):  # row u, column p
            return dp * ddot(inverse_t, grad(v))

        @BilinearForm
        def pp(dp, q, w):
            return -dp * q / lam

        @LinearForm
        def residual_u(v, w):
            stress = mu * (F - inverse_t) + pressure * inverse_t
            return ddot(stress, grad(v))

        @LinearForm
        def residual_p(q, w):
            return (np.log(J) - pressure / lam) * q

        residual = np.concatenate([asm(residual_u, self.basis_u), asm(residual_p, self.basis_p)])
        tangent = None
        if with_tangent:
            if self._displacement_tangent is None:
                self._displacement_tangent = DisplacementTangent(self.basis_u)
            coupling = asm(pu, self.basis_p, self.basis_u)
            tangent = scipy.sparse.bmat(
                [
                    [self._displacement_tangent(inverse_t, mu, pressure), coupling],
                    [coupling.T, asm(pp, self.basis_p)],
                ],
                format="csr",
            )
        self.seconds["assembly"] += time.perf_counter() - started
        return tangent, residual

    def solve(
        self,
        load: np.ndarray,
        fixed: np.ndarray,
        *,
        law: str = "linear",
        steps: int = 4,
        solver: str = "direct",
        start: np.ndarray | None = None,
    ) -> Solution:
        """Equilibrium under the dead ``load`` (size,) N with the unknowns ``fixed`` at zero:
        from rest over ``steps`` equal load steps, or from the mixed state ``start`` (size,)
        at the whole load (``steps`` must then be 1)."""
        if law not in LAWS:
            raise ValueError(f"law: expected one of {', '.join(LAWS)}, got {law!r}")
        if solver not in SOLVERS:
            raise ValueError(f"solver: expected one of {', '.join(SOLVERS)}, got {solver!r}")
        if start is not None and (steps != 1 or np.shape(start) != (self.size,)):
            raise ValueError(f"start: expected ({self.size},) with steps=1, got steps={steps}")
        free = np.setdiff1d(np.arange(self.size), fixed)
        x = np.zeros(self.size)
        rest, _ = self.tangent_and_residual(x)
        linear = self._linear_solver(rest, free, solver)
        if law == "linear":
            x[free] = linear.solve(rest[free][:, free], load[free], LINEAR_SOLVE_TOLERANCE)
            return Solution(x[: self.size_u], x[self.size_u :], self.basis_u, self.basis_p, 1)
        if start is not None:
            x[free] = np.asarray(start, np.float64)[free]
        goal = NEWTON_RESIDUAL_TOLERANCE * float(np.linalg.norm(linear.scale * load[free]))
        iterations = 0
        for step in range(1, steps + 1):
            try:
                iterations += newton(self, x, load * (step / steps), free, linear, goal)
            except (ContinuumError, NewtonError) as error:
                raise ContinuumError(f"load step {step}/{steps}: {error}") from error
        return Solution(x[: self.size_u], x[self.size_u :], self.basis_u, self.basis_p, iterations)

    def _linear_solver(self, rest, free: np.ndarray, solver: str) -> LinearSolver:
        """The solver on the free unknowns; the iterative one's preconditioner is built here,
        once, from the tangent at rest."""
        started = time.perf_counter()
        if solver == "direct":
            scale = 1.0 / np.sqrt(np.abs(rest[free][:, free].diagonal()))
            return LinearSolver(lambda matrix, rhs, tolerance: _solve(matrix, rhs), scale)
        from .saddle import SaddleError, SaddlePreconditioner, minres_solve

        preconditioner = SaddlePreconditioner.at_rest(
            rest, free, self.size_u, self.basis_u, self.basis_p, self.mesh,
            self.material.mu, self.material.lam,
        )  # fmt: skip
        self.seconds["preconditioner"] += time.perf_counter() - started

        def iterate(matrix, rhs, tolerance):
            began = time.perf_counter()
            try:
                x, count = minres_solve(matrix, rhs, preconditioner, tolerance)
            except SaddleError as error:
                raise ContinuumError(str(error)) from error
            self.minres_iterations.append(count)
            self.seconds["minres"] += time.perf_counter() - began
            return x

        return LinearSolver(iterate, preconditioner.scale())


@dataclass
class LinearSolver:
    """``solve(matrix, rhs, tolerance)`` on the free unknowns, and ``scale`` (free,): the
    symmetric scaling in whose norm a residual is measured (the tolerance's and Newton's)."""

    solve: Callable[[scipy.sparse.csr_matrix, np.ndarray, float], np.ndarray]
    scale: np.ndarray


def prolong(solution: Solution, problem: MixedElasticity) -> np.ndarray:
    """(problem.size,): ``solution`` (another mesh of the same domain) interpolated at
    ``problem``'s unknowns, a start for its Newton solve."""
    started = time.perf_counter()
    basis_u, basis_p = problem.basis_u, problem.basis_p
    # The vector basis interleaves the components: unknowns 3k, 3k+1, 3k+2 share a location.
    points = basis_u.doflocs[:, 0::3].T
    x = np.zeros(problem.size)
    x[: problem.size_u] = solution.displacement_at(points).ravel()
    x[problem.size_u :] = probe_matrix(solution.basis_p, basis_p.doflocs) @ solution.p
    problem.seconds["prolongation"] += time.perf_counter() - started
    return x


def _solve(matrix: scipy.sparse.csr_matrix, rhs: np.ndarray) -> np.ndarray:
    """A sparse direct solve of the saddle system. It is quasi-definite (K_uu positive, the
    pressure block −M/λ negative definite), so SuperLU may keep its diagonal pivots in a
    symmetric fill-reducing order: partial pivoting made it 100× slower."""
    try:
        factor = scipy.sparse.linalg.splu(
            matrix.tocsc(),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
        solution = factor.solve(rhs)
    except RuntimeError as error:  # "Factor is exactly singular"
        raise ContinuumError(
            f"the mixed system is singular: check the fixed unknowns ({error})"
        ) from error
    left = np.linalg.norm(matrix @ solution - rhs) if np.all(np.isfinite(solution)) else np.inf
    if not left <= SOLVE_TOLERANCE * max(float(np.linalg.norm(rhs)), 1e-300):
        raise ContinuumError("the mixed system is singular: check the fixed unknowns")
    return solution


def l2_error(solution: Solution, exact) -> float:
    """√∫ |u_h − u(x)|² dV for an exact displacement ``exact(x)`` → (3, …) m."""
    from skfem import Functional, asm

    u = solution.basis_u.interpolate(solution.u)

    @Functional
    def squared(w):
        e = np.asarray(w["u"]) - np.asarray(exact(w.x))
        return (e**2).sum(axis=0)

    return math.sqrt(asm(squared, solution.basis_u, u=u))
