"""Fast solves of tissue.static's Newton systems: a sparse LU in nested-dissection order,
reused as the preconditioner of CG while the tangent changes little (docs/studies/continuum.md,
"The static solve").

The nodes are ordered by nested dissection on their rest positions: split at the median of the
longest extent, the nodes of the lower half that touch the upper half (in the matrix's graph)
are the separator, numbered last, each half ordered the same way. On a box lattice a separator
is one plane of nodes, so SuperLU's fill stays a few times the matrix's, where its own
orderings (COLAMD, MMD) fill many times more. The tangent is symmetric and, where Newton uses
it, positive definite, so the factorisation keeps its diagonal pivots.

A later tangent is first solved by CG preconditioned with the last factorisation; only when CG
needs more than REUSE_ITERATIONS is the new tangent factorised. A solution with x·Kx <= 0
(negative curvature) is refused (None), as tissue.static expects of its solver.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from .tangent import REGULARISATION

#: CG's relative residual tolerance (the same as tissue.static's Jacobi-CG).
RTOL = 1e-6
#: CG preconditioned by the last factorisation may take this many iterations; past them the
#: tangent is factorised anew.
REUSE_ITERATIONS = 15
#: Nested dissection stops splitting below this many nodes.
LEAF_NODES = 64


def dissection_order(points: np.ndarray, graph: scipy.sparse.csr_matrix) -> np.ndarray:
    """A nested-dissection order (a permutation of the nodes) for ``points`` (n, 3) whose
    couplings are ``graph``'s pattern (n × n): module docstring."""
    graph = scipy.sparse.csr_matrix(graph, dtype=bool)
    return _dissect(points, graph, np.arange(points.shape[0]))


def _dissect(points, graph, index: np.ndarray) -> np.ndarray:
    low, separator, high = _split(points, graph, index)
    if low is None:
        return index
    return np.concatenate([_dissect(points, graph, low), _dissect(points, graph, high), separator])


def _split(points, graph, index):
    """(low, separator, high) of ``index``, or (None, None, None) for a leaf."""
    if index.size <= LEAF_NODES:
        return None, None, None
    p = points[index]
    axis = int(np.argmax(np.ptp(p, axis=0)))
    coord = p[:, axis]
    lower = coord < np.median(coord)
    if not lower.any() or lower.all():
        return None, None, None
    low, high = index[lower], index[~lower]
    touching = graph[low][:, high].getnnz(axis=1) > 0
    if touching.all():
        return None, None, None
    return low[~touching], low[touching], high


class TangentSolver:
    """``solver(matrix, rhs, direct=False) -> x or None`` for tissue.static.solve_static over
    nodes at rest ``points`` (n, 3), m: module docstring. It keeps its factorisation between
    calls, so one solver may serve a sequence of solves of the same nodes."""

    def __init__(self, points: np.ndarray) -> None:
        self.points = np.asarray(points, np.float64)
        self.permutation: np.ndarray | None = None
        self.factor = None
        self.factorisations = 0
        self.iterations = 0

    def __call__(self, matrix, rhs: np.ndarray, *, direct: bool = False) -> np.ndarray | None:
        if 3 * self.points.shape[0] != rhs.size:
            raise ValueError(f"rhs: {3 * self.points.shape[0]} entries expected, got {rhs.size}")
        if not rhs.size or not np.any(rhs):
            return np.zeros_like(rhs)
        matrix = scipy.sparse.csr_matrix(matrix)
        if self.factor is not None:
            solution = self._reused(matrix, rhs)
            if solution is not None:
                return solution
        return self._factorised(matrix, rhs, direct)

    def _reused(self, matrix, rhs: np.ndarray) -> np.ndarray | None:
        count = [0]

        def counted(_):
            count[0] += 1

        preconditioner = scipy.sparse.linalg.LinearOperator(
            matrix.shape, matvec=self._apply, dtype=np.float64
        )
        solution, info = scipy.sparse.linalg.cg(
            matrix, rhs, rtol=RTOL, M=preconditioner, maxiter=REUSE_ITERATIONS, callback=counted
        )
        self.iterations += count[0]
        if info == 0 and float(solution @ (matrix @ solution)) > 0.0:
            return solution
        return None

    def _factorised(self, matrix, rhs: np.ndarray, direct: bool) -> np.ndarray | None:
        if self.permutation is None:
            graph = _node_graph(matrix)
            order = dissection_order(self.points, graph)
            self.permutation = (3 * order[:, None] + np.arange(3)).ravel()
        perm = self.permutation
        permuted = matrix[perm][:, perm].tocsc()
        try:
            factor = scipy.sparse.linalg.splu(
                permuted,
                permc_spec="NATURAL",
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )
        except RuntimeError:  # an exactly singular pivot: indefinite or singular
            self.factor = None
            if not direct:
                return None
            regular = matrix + scipy.sparse.identity(rhs.size) * (
                REGULARISATION * matrix.diagonal().mean()
            )
            return scipy.sparse.linalg.spsolve(regular.tocsc(), rhs)
        self.factor = factor
        self.factorisations += 1
        solution = self._apply(rhs)
        if float(solution @ (matrix @ solution)) > 0.0 or direct:
            return solution
        self.factor = None  # indefinite: not a preconditioner for CG
        return None

    def _apply(self, vector: np.ndarray) -> np.ndarray:
        perm = self.permutation
        result = np.empty_like(vector)
        result[perm] = self.factor.solve(vector[perm])
        return result


def _node_graph(matrix) -> scipy.sparse.csr_matrix:
    """The nodes' coupling pattern of a 3n × 3n matrix (a node couples to another when any of
    their 3 × 3 block is stored)."""
    coo = matrix.tocoo()
    n = matrix.shape[0] // 3
    ones = np.ones(coo.row.size, bool)
    return scipy.sparse.csr_matrix((ones, (coo.row // 3, coo.col // 3)), shape=(n, n))
