"""An iterative solve of the Taylor–Hood saddle system: MINRES with a block preconditioner.

The mixed system [[A, B], [Bᵀ, −C]] (studies.continuum) is symmetric and indefinite. MINRES
is preconditioned by diag(Â⁻¹, Ŝ⁻¹) (docs/studies/continuum.md, "How the reference is
solved"), both symmetric positive definite, built once per mesh from the body at rest and
reused by every Newton step of the neo-Hookean solve:

* Â⁻¹: a two-level method on the displacement block A at rest (2μ ε:ε): a symmetric
  Gauss–Seidel sweep, the exact correction on the linear (P1) displacements of the same mesh
  (Galerkin, PᵀAP by a sparse LU: an eighth of the unknowns), a second sweep. The linear
  space is a coarse space that follows the graded mesh, which smoothed aggregation on the
  quadratic unknowns did not (200 CG iterations and more on 10,000 unknowns).
* Ŝ⁻¹: the lumped pressure mass times (1/μ + 1/λ)⁻¹, the Schur complement's scale.

The system is scaled symmetrically by the preconditioner's diagonal so that MINRES's stopping
test compares like with like (displacement rows are N, pressure rows m³).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

#: MINRES gives up after this many iterations (a singular system does not converge).
MAX_ITERATIONS = 3000
#: MINRES restarts from its last iterate at most this many times (see minres_solve).
MAX_RESTARTS = 20
#: MINRES's own tolerance, as a fraction of the one asked: its test is against ‖A‖‖x‖, far
#: above the right-hand side here (docs/decisions/continuum-solver.md).
INNER_FACTOR = 1e-3


#: SuperLU's column ordering of the coarse (P1) system: COLAMD both factors and solves it
#: faster than MMD_AT_PLUS_A, for a little more fill (docs/decisions/continuum-solver.md).
COARSE_ORDERING = "COLAMD"


class SaddleError(RuntimeError):
    """MINRES did not reach its tolerance (a singular or wrongly fixed system)."""


def linear_prolongation(basis_u, mesh) -> scipy.sparse.csr_matrix:
    """(N_u, 3V): the quadratic vector displacement of the linear one with the same vertex
    values (each edge's midpoint unknown is the mean of its ends')."""
    vertices = mesh.p.shape[1]
    edges = mesh.edges
    rows, cols, values = [], [], []
    for component in range(3):
        nodal = basis_u.nodal_dofs[component]
        rows.append(nodal)
        cols.append(3 * np.arange(vertices) + component)
        values.append(np.ones(vertices))
        middle = basis_u.edge_dofs[component]
        for end in (0, 1):
            rows.append(middle)
            cols.append(3 * edges[end] + component)
            values.append(np.full(middle.size, 0.5))
    return scipy.sparse.csr_matrix(
        (np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))),
        shape=(basis_u.N, 3 * vertices),
    )


@dataclass
class SaddlePreconditioner:
    """diag(Â⁻¹, Ŝ⁻¹) on the free unknowns (module docstring); ``free_u`` displacement
    unknowns come first, then the pressure's."""

    stiffness: scipy.sparse.csr_matrix  # A on the free displacement unknowns
    prolongation: scipy.sparse.csr_matrix  # free quadratic <- linear unknowns
    coarse: Any  # scipy.sparse.linalg.SuperLU of PᵀAP
    pressure_weight: np.ndarray  # Ŝ⁻¹'s diagonal

    @classmethod
    def at_rest(cls, rest_tangent, free, size_u, basis_u, basis_p, mesh, mu, lam):
        """Built from the tangent at rest ``rest_tangent`` (the full mixed system)."""
        from pyamg.relaxation.relaxation import gauss_seidel  # noqa: F401 (fail early)
        from skfem import BilinearForm, asm

        free_u = free[free < size_u]
        stiffness = rest_tangent[free_u][:, free_u].tocsr()
        prolongation = linear_prolongation(basis_u, mesh)[free_u]
        used = np.flatnonzero(np.diff(prolongation.tocsc().indptr) > 0)
        prolongation = prolongation[:, used].tocsr()
        coarse = scipy.sparse.linalg.splu(
            (prolongation.T @ stiffness @ prolongation).tocsc(), permc_spec=COARSE_ORDERING
        )
        mass = asm(BilinearForm(lambda p, q, w: p * q), basis_p)
        lumped = np.asarray(mass.sum(axis=1)).ravel()
        free_p = free[free >= size_u] - size_u
        weight = 1.0 / (lumped[free_p] * (1.0 / mu + 1.0 / lam))
        return cls(stiffness, prolongation, coarse, weight)

    def displacement(self, residual: np.ndarray) -> np.ndarray:
        """Â⁻¹ r: sweep, coarse correction, sweep (symmetric, so MINRES may use it)."""
        from pyamg.relaxation.relaxation import gauss_seidel

        A, P = self.stiffness, self.prolongation
        z = np.zeros_like(residual)
        gauss_seidel(A, z, residual, iterations=1, sweep="symmetric")
        z += P @ self.coarse.solve(P.T @ (residual - A @ z))
        gauss_seidel(A, z, residual, iterations=1, sweep="symmetric")
        return z

    def apply(self, residual: np.ndarray) -> np.ndarray:
        split = self.stiffness.shape[0]
        return np.concatenate(
            [self.displacement(residual[:split]), self.pressure_weight * residual[split:]]
        )

    def scale(self) -> np.ndarray:
        """The symmetric scaling: 1/√diag(A) on displacements, √Ŝ⁻¹ on pressures."""
        return np.concatenate(
            [1.0 / np.sqrt(self.stiffness.diagonal()), np.sqrt(self.pressure_weight)]
        )


def minres_solve(
    matrix: scipy.sparse.csr_matrix,
    rhs: np.ndarray,
    preconditioner: SaddlePreconditioner,
    tolerance: float,
) -> tuple[np.ndarray, int]:
    """x with matrix·x = rhs to ``tolerance`` (relative residual of the scaled system), and
    the iterations taken."""
    d = preconditioner.scale()
    scaled = (scipy.sparse.diags(d) @ matrix @ scipy.sparse.diags(d)).tocsr()
    operator = scipy.sparse.linalg.LinearOperator(
        matrix.shape, matvec=lambda r: preconditioner.apply(r / d) / d, dtype=np.float64
    )
    count = [0]

    def counted(_):
        count[0] += 1

    # scipy's MINRES also stops on a residual small against ‖A‖‖x‖, early for a Newton step's
    # small right-hand side: restart it until the residual itself is small against the rhs.
    b = d * rhs
    target = tolerance * float(np.linalg.norm(b))
    y = np.zeros_like(b)
    for _ in range(MAX_RESTARTS):
        y, info = scipy.sparse.linalg.minres(
            scaled, b, x0=y, M=operator, rtol=INNER_FACTOR * tolerance, maxiter=MAX_ITERATIONS,
            callback=counted,
        )  # fmt: skip
        left = float(np.linalg.norm(b - scaled @ y))
        if left <= target or info != 0 or count[0] >= MAX_ITERATIONS:
            break
    if not left <= target:
        raise SaddleError(
            f"MINRES did not converge in {count[0]} iterations (the system may be singular: "
            "check the fixed unknowns)"
        )
    x = d * y
    return x, count[0]
