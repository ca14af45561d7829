"""tissue.tangent_solve: the static solve's nested-dissection LU, reused as CG's preconditioner."""

import numpy as np
import pytest
import scipy.sparse
import scipy.sparse.linalg

from tissue import Material, box_lattice
from tissue.forces import no_contacts
from tissue.integrators import incident_springs
from tissue.tangent import Tangent
from tissue.tangent_solve import RTOL, TangentSolver, _node_graph, _split, dissection_order

SHAPE = (12, 6, 12)


def lattice_tangent(nu=0.49, shape=SHAPE):
    model = box_lattice(shape, material=Material(young_modulus=5e3, poisson_ratio=nu))
    nodes = model.free_nodes
    local = np.full(model.node_count, -1, np.int64)
    local[nodes] = np.arange(nodes.size)
    K = Tangent(model, incident_springs(model, nodes), nodes, local).at(
        model.node_rest_position, no_contacts(model.node_count), exact=True
    )
    return model.node_rest_position[nodes], K


def load(size, seed=0):
    rhs = np.zeros(size)
    rhs[np.random.default_rng(seed).integers(0, size, 12)] = 1e-3
    return rhs


def fill(K, order):
    perm = (3 * order[:, None] + np.arange(3)).ravel()
    factor = scipy.sparse.linalg.splu(
        K[perm][:, perm].tocsc(), permc_spec="NATURAL", diag_pivot_thresh=0.0,
        options={"SymmetricMode": True},
    )  # fmt: skip
    return factor.L.nnz + factor.U.nnz


def test_a_split_s_separator_cuts_every_coupling_between_its_halves():
    points, K = lattice_tangent()
    graph = _node_graph(K)
    everything = np.arange(points.shape[0])
    low, separator, high = _split(points, graph, everything)
    assert np.array_equal(np.sort(np.concatenate([low, separator, high])), everything)
    assert low.size and separator.size and high.size
    assert graph[low][:, high].nnz == 0
    assert separator.size < 0.15 * points.shape[0]


def test_the_dissection_order_is_a_permutation_that_fills_less_than_the_lattice_s_own():
    points, K = lattice_tangent()
    order = dissection_order(points, _node_graph(K))
    assert np.array_equal(np.sort(order), np.arange(points.shape[0]))
    assert fill(K, order) < 0.9 * fill(K, np.arange(points.shape[0]))


def test_a_solve_matches_a_direct_one_and_a_nearby_matrix_reuses_the_factorisation():
    points, K = lattice_tangent()
    solver = TangentSolver(points)
    rhs = load(K.shape[0])
    first = solver(K, rhs)
    direct = scipy.sparse.linalg.spsolve(K.tocsc(), rhs)
    assert np.abs(first - direct).max() < 1e-9 * np.abs(direct).max()
    assert solver.factorisations == 1
    _, nearby = lattice_tangent(nu=0.485)
    second = solver(nearby, rhs)
    assert solver.factorisations == 1 and solver.iterations > 0
    assert np.linalg.norm(nearby @ second - rhs) < RTOL * np.linalg.norm(rhs)


def test_a_matrix_far_from_the_factorised_one_is_factorised_anew():
    points, K = lattice_tangent()
    solver = TangentSolver(points)
    rhs = load(K.shape[0])
    solver(K, rhs)
    _, other = lattice_tangent(nu=0.3)
    far = other * 100.0 + scipy.sparse.diags(np.linspace(0.0, 1.0, K.shape[0]) * K.diagonal())
    solution = solver(far, rhs)
    assert solver.factorisations == 2
    assert np.linalg.norm(far @ solution - rhs) < 1e-9 * np.linalg.norm(rhs)


def test_negative_curvature_is_refused_unless_a_direct_answer_is_asked_for():
    points, K = lattice_tangent(shape=(5, 4, 5))
    indefinite = K - scipy.sparse.identity(K.shape[0]) * 2.0 * K.diagonal().max()
    rhs = load(K.shape[0])
    solver = TangentSolver(points)
    assert solver(indefinite, rhs) is None
    forced = solver(indefinite, rhs, direct=True)
    assert np.linalg.norm(indefinite @ forced - rhs) < 1e-9 * np.linalg.norm(rhs)
    with pytest.raises(ValueError, match="rhs"):
        solver(K, rhs[:-3])
