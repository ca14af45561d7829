"""The tangent stiffness K = −∂f/∂x of a set of nodes: tissue.static's Newton matrix.

Per spring: B = k_t u uᵀ + (T/L)(I − u uᵀ), k_t = k(1 + 3β(e/l)²), with the geometric term T/L
clamped at zero in compression unless the exact tangent is asked for (as in tissue.implicit).
Per volume element (tissue.volume), W = ½ κ V0 (V/V0 − 1)²: the Gauss–Newton block
(κ/V0) ∂V ∂Vᵀ, and in the exact tangent its geometric part κ (V/V0 − 1) ∂²V, summed over the
element's tets, with which Newton converges quadratically under a moderate push (tissue.static
uses it only when asked: docs/studies/continuum.md, "The static solve"). Drags add their
stiffness on the diagonal, and a Tikhonov term REGULARISATION · mean(diag K) keeps a
semi-definite tangent solvable.

:class:`Tangent` finds the sparse pattern once for a set of nodes and fills its values at each
position, so a Newton iteration pays no sort.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse

from .volume import subset_node_gradients, tet_volumes

#: Relative Tikhonov regularisation of the tangent (tissue.static's module docstring).
REGULARISATION = 1e-9
AXES = np.arange(3)


class Tangent:
    """K of ``nodes`` over ``springs`` (the springs touching them), for one model; ``local``
    maps a model node to its index among ``nodes`` (−1 outside)."""

    def __init__(self, model, springs: np.ndarray, nodes: np.ndarray, local: np.ndarray) -> None:
        self.model, self.springs, self.nodes, self.local = model, springs, nodes, local
        self.size = 3 * nodes.size
        pair = model.spring_node[springs]
        a, b = local[pair[:, 0]], local[pair[:, 1]]
        self.spring_keep = [
            ((first >= 0) & (second >= 0), first, second, sign)
            for first, second, sign in ((a, a, 1.0), (b, b, 1.0), (a, b, -1.0), (b, a, -1.0))
        ]
        volume = model.volume
        self.volume = volume if volume is not None and volume.is_active else None
        rows, cols = self._pattern()
        key = rows * self.size + cols
        unique, self.slot = np.unique(key, return_inverse=True)
        self.indices = (unique % self.size).astype(np.int32)
        self.indptr = np.searchsorted(unique // self.size, np.arange(self.size + 1))

    def _pattern(self) -> tuple[np.ndarray, np.ndarray]:
        rows, cols = [], []
        for keep, first, second, _ in self.spring_keep:
            r, c = _blocks(first[keep], second[keep])
            rows.append(r)
            cols.append(c)
        if self.volume is not None:
            p, q, tp, tq = self._volume_pairs()
            for first, second in ((p, q), (tp, tq)):
                r, c = _blocks(first, second)
                rows.append(r)
                cols.append(c)
        diagonal = np.arange(self.size)
        rows.append(diagonal)
        cols.append(diagonal)
        return np.concatenate(rows).astype(np.int64), np.concatenate(cols).astype(np.int64)

    def _volume_pairs(self):
        """The local node pairs of the Gauss–Newton blocks of every element touching a solved
        node and of its tets' corner pairs (the geometric part), both among solved nodes."""
        volume, local = self.volume, self.local
        solved_tet = (local[volume.tet_node] >= 0).any(axis=1)
        tet_element = np.repeat(np.arange(volume.element_count), np.diff(volume.tet_offset))
        self.elements = np.unique(tet_element[solved_tet])
        first, count = volume.tet_offset[self.elements], np.diff(volume.tet_offset)[self.elements]
        self.tets = (
            np.repeat(first, count)
            + np.arange(int(count.sum()))
            - np.repeat(np.cumsum(count) - count, count)
        )
        self.tet_owner = np.repeat(np.arange(self.elements.size), count)
        offset, node, _ = subset_node_gradients(
            self.model.node_rest_position, volume, self.elements
        )
        self.pair_keep = local[node] >= 0
        owner = np.repeat(np.arange(self.elements.size), np.diff(offset))[self.pair_keep]
        node = local[node[self.pair_keep]]
        starts = np.searchsorted(owner, np.arange(self.elements.size + 1))
        counts = np.diff(starts)
        pair_counts = counts**2
        pair_owner = np.repeat(np.arange(counts.size), pair_counts)
        begin = np.repeat(np.cumsum(pair_counts) - pair_counts, pair_counts)
        within = np.arange(pair_counts.sum()) - begin
        self.pair_p = starts[pair_owner] + within // counts[pair_owner]
        self.pair_q = starts[pair_owner] + within % counts[pair_owner]
        self.pair_element = self.elements[owner]
        corner = local[volume.tet_node[self.tets].astype(np.int64)]  # (T', 4)
        i, j = np.meshgrid(np.arange(4), np.arange(4), indexing="ij")
        tp, tq = corner[:, i.ravel()], corner[:, j.ravel()]  # (T', 16)
        self.tet_keep = (tp >= 0) & (tq >= 0)
        return node[self.pair_p], node[self.pair_q], tp[self.tet_keep], tq[self.tet_keep]

    def at(self, position: np.ndarray, contacts, *, exact: bool = False, volume_geometric=None):
        """K (CSR, N/m) at ``position`` (model nodes, m) with ``contacts``' drag stiffness;
        ``exact``: the geometric terms kept, the volume's unless ``volume_geometric`` is
        False (the springs' exact, the volume's Gauss–Newton)."""
        values = [self._spring_values(position, exact)]
        if self.volume is not None:
            geometric = exact if volume_geometric is None else volume_geometric
            values += self._volume_values(position, geometric)
        slot = contacts.node_contact[self.nodes]
        diagonal = np.zeros(self.nodes.size)
        touched = slot >= 0
        diagonal[touched] = contacts.contact_stiffness[slot[touched]]
        values.append(np.repeat(diagonal, 3))
        data = np.bincount(self.slot, np.concatenate(values), minlength=self.indices.size)
        K = scipy.sparse.csr_matrix((data, self.indices, self.indptr), (self.size, self.size))
        mean_diagonal = float(np.mean(K.diagonal())) if self.size else 1.0
        K.setdiag(K.diagonal() + REGULARISATION * mean_diagonal)
        return K

    def _spring_values(self, position: np.ndarray, exact: bool) -> np.ndarray:
        model, springs = self.model, self.springs
        pair = model.spring_node[springs]
        delta = position[pair[:, 1]] - position[pair[:, 0]]
        length = np.linalg.norm(delta, axis=1)
        u = delta / length[:, None]
        rest = model.spring_rest_length[springs]
        k = model.spring_stiffness[springs]
        beta = model.spring_stiffening[springs]
        strain = (length - rest) / rest
        tension = k * (length - rest) * (1.0 + beta * strain**2)
        stiff = k * (1.0 + 3.0 * beta * strain**2)
        transverse = tension / length if exact else np.maximum(0.0, tension / length)
        outer = u[:, :, None] * u[:, None, :]
        block = (stiff - transverse)[:, None, None] * outer + transverse[:, None, None] * np.eye(3)
        return np.concatenate(
            [(sign * block[keep]).ravel() for keep, _, _, sign in self.spring_keep]
        )

    def _volume_values(self, position: np.ndarray, exact: bool) -> list[np.ndarray]:
        volume = self.volume
        _, _, gradient = subset_node_gradients(position, volume, self.elements)
        gradient = gradient[self.pair_keep]
        weight = (volume.modulus / volume.rest_volume)[self.pair_element[self.pair_p]]
        gauss_newton = weight[:, None, None] * gradient[self.pair_p][:, :, None]
        gauss_newton = gauss_newton * gradient[self.pair_q][:, None, :]
        geometric = np.zeros((int(self.tet_keep.sum()), 3, 3))
        if exact:
            tets = volume.tet_node[self.tets]
            current = np.bincount(self.tet_owner, tet_volumes(position, tets), self.elements.size)
            kappa, rest = volume.modulus[self.elements], volume.rest_volume[self.elements]
            pressure = kappa * (current / rest - 1.0)  # κ(J − 1), Pa
            hessian = tet_volume_hessian(position, tets)  # (T', 16, 3, 3)
            geometric = (pressure[self.tet_owner][:, None, None, None] * hessian)[self.tet_keep]
        return [gauss_newton.ravel(), geometric.ravel()]


def _blocks(first: np.ndarray, second: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The 3×3 blocks' (row, col) entries, row-major, for local node pairs (first, second)."""
    r = (3 * first)[:, None, None] + AXES[None, :, None]
    c = (3 * second)[:, None, None] + AXES[None, None, :]
    shape = (first.size, 3, 3)
    return np.broadcast_to(r, shape).ravel(), np.broadcast_to(c, shape).ravel()


def _skew(v: np.ndarray) -> np.ndarray:
    """(T, 3, 3) [v]×, with [v]× w = v × w."""
    zero = np.zeros(v.shape[0])
    x, y, z = v[:, 0], v[:, 1], v[:, 2]
    return np.stack([zero, -z, y, z, zero, -x, -y, x, zero], axis=1).reshape(-1, 3, 3)


def tet_volume_hessian(position: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """(T, 16, 3, 3) ∂²V/∂x_i∂x_j of each tet's signed volume V = (e1 · e2 × e3)/6,
    e_k = x_k − x_0, corner pairs (i, j) row-major: between edges, ∂²V/∂e1∂e2 = −[e3]×/6,
    ∂²V/∂e1∂e3 = [e2]×/6, ∂²V/∂e2∂e3 = −[e1]×/6, each pair's transpose the negative."""
    x0 = position[tets[:, 0]]
    e1, e2, e3 = (position[tets[:, q]] - x0 for q in (1, 2, 3))
    edge = np.zeros((tets.shape[0], 3, 3, 3, 3))
    for (i, j), block in (((0, 1), -_skew(e3)), ((0, 2), _skew(e2)), ((1, 2), -_skew(e1))):
        edge[:, i, j] = block / 6.0
        edge[:, j, i] = -block / 6.0
    corner = np.zeros((tets.shape[0], 4, 4, 3, 3))
    corner[:, 1:, 1:] = edge
    corner[:, 0, 1:] = -edge.sum(axis=1)
    corner[:, 1:, 0] = -edge.sum(axis=2)
    return corner.reshape(-1, 16, 3, 3)


def tangent_stiffness(
    model, C, position, springs, nodes, local, *, exact: bool = False
) -> scipy.sparse.csr_matrix:
    """The sparse tangent stiffness K (3n × 3n, N/m) of ``nodes`` at ``position``, over the
    ``springs`` touching them (module docstring); with ``exact`` the geometric terms keep
    their sign (the true Jacobian), else the springs' is clamped and the volume's left out."""
    return Tangent(model, springs, nodes, local).at(position, C, exact=exact)
