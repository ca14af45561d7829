"""A scikit-fem field's values at points, each point's element found by a widening search.

scikit-fem's own finder tries each point's 10 nearest element centroids and, if any point of
the batch is in none of them, tests every point of the batch against every element. On the
graded quarter meshes of studies.indentation 6 % of a finer mesh's nodes lie outside their 10
nearest centroids' elements, so nearly every batch fell back to the whole mesh, and
prolonging a level (studies.continuum.prolong) took minutes. Here only the points not yet found
widen their search: CANDIDATES nearest centroids, then every element. The probe matrix is
built as scikit-fem's ``Basis.probes`` builds it (scikit-fem 12.0.2).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse

#: Nearest element centroids tried per point, widening; then every element.
CANDIDATES = (10, 100)
#: Points tested against every element at once (the test's memory is points × elements).
EXHAUSTIVE_CHUNK = 16


def locate(mesh, mapping, points: np.ndarray) -> np.ndarray:
    """(K,) the element holding each of ``points`` (3, K); ValueError for one outside."""
    from scipy.spatial import cKDTree

    count = mesh.t.shape[1]
    tree = cKDTree(np.mean(mesh.p[:, mesh.t], axis=1).T)
    cells = np.full(points.shape[1], -1, np.int64)
    for candidates in CANDIDATES:
        left = np.flatnonzero(cells < 0)
        if left.size == 0:
            return cells
        nearest = tree.query(points[:, left].T, min(candidates, count))[1].reshape(left.size, -1)
        for rank in range(nearest.shape[1]):
            open_ = cells[left] < 0
            if not open_.any():
                break
            tried, elements = left[open_], nearest[open_, rank]
            local = mapping.invF(points[:, tried, None], tind=elements)[:, :, 0]
            cells[tried[_inside(local)]] = elements[_inside(local)]
    while (cells < 0).any():
        left = np.flatnonzero(cells < 0)[:EXHAUSTIVE_CHUNK]
        local = mapping.invF(points[:, None, left], tind=np.arange(count))  # (3, E, k)
        inside = _inside(local)
        if not inside.any(axis=0).all():
            raise ValueError("a point is outside the mesh")
        cells[left] = inside.argmax(axis=0)
    return cells


def _inside(local: np.ndarray) -> np.ndarray:
    """Whether reference coordinates (3, …) lie in the reference tetrahedron (skfem's test)."""
    eps = np.finfo(local.dtype).eps
    return (local >= -eps).all(axis=0) & (1.0 - local.sum(axis=0) >= -3.0 * eps)


def probe_matrix(basis, points: np.ndarray) -> scipy.sparse.coo_matrix:
    """(components·K, N): ``basis``'s field at ``points`` (3, K), component-major rows."""
    points = np.asarray(points, np.float64)
    cells = locate(basis.mesh, basis.mapping, points)
    local = basis.mapping.invF(points[:, :, None], tind=cells)
    values = np.array(
        [basis.elem.gbasis(basis.mapping, local, k, tind=cells)[0] for k in range(basis.Nbfun)]
    ).ravel()
    components = int(np.prod(basis._base_tensor_order))
    count = points.shape[1]
    rows = np.tile(np.arange(components * count), basis.Nbfun)
    cols = basis.element_dofs[:, np.tile(cells, components)].ravel()
    return scipy.sparse.coo_matrix((values, (rows, cols)), shape=(components * count, basis.N))
