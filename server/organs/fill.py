"""Filling a closed surface into a solid tetrahedral mesh (issue 3: hollow or solid, one organ).

TetGen (Si 2015) through the ``tetgen`` package: a constrained Delaunay tetrahedralisation with
quality refinement (radius-edge ratio ≤ ``min_ratio``) that keeps the input surface as it is
(switch Y, no Steiner points on the boundary), so the filled organ draws the same triangles and
its first N nodes are the surface's N nodes, in order.
"""

from __future__ import annotations

import contextlib
import os

import numpy as np

from .checks import check_elements, check_manifold, check_points, check_triangles
from .errors import NonManifoldError

#: Radius-edge ratio bound for TetGen's quality refinement (its -q switch); 1.5 is a good mesh
#: with few added nodes for the organ sizes we use.
DEFAULT_MIN_RATIO = 1.5


def fill_surface(
    node_position: np.ndarray,
    triangles: np.ndarray,
    *,
    max_volume: float | None = None,
    min_ratio: float = DEFAULT_MIN_RATIO,
) -> tuple[np.ndarray, np.ndarray]:
    """Tetrahedralise the inside of a closed, oriented surface.

    Args:
        node_position: (N, 3) float64, m.
        triangles: (T, 3) int, a closed manifold surface.
        max_volume: m³, the largest tetrahedron allowed (TetGen's -a), or None for no bound.
        min_ratio: radius-edge ratio bound (TetGen's -q).

    Returns:
        (M, 3) float64 node positions (m; the first N are the input's) and (E, 4) int64
        tetrahedra.

    Raises:
        NonManifoldError: the surface is not closed (it has no inside to fill).
        InvalidMeshError: bad positions or triangles, or TetGen failed (self-intersections).
    """
    import tetgen

    position = np.asarray(node_position, dtype=np.float64)
    check_points(position)
    triangles = check_elements(triangles, len(position), "triangle")
    check_triangles(position, triangles)
    topology = check_manifold(triangles, len(position))
    if not topology["closed"]:
        raise NonManifoldError(
            f"the surface has {topology['boundary_edges']} boundary edge(s): it is not closed, "
            "so it has no inside to fill"
        )
    options = {"quality": True, "minratio": float(min_ratio), "nobisect": True, "quiet": True}
    if max_volume is not None:
        options.update(fixedvolume=True, maxvolume=float(max_volume))
    try:
        with _no_skipped_files():
            mesher = tetgen.TetGen(position, triangles.astype(np.int32))
            points, tetra, *_ = mesher.tetrahedralize(**options)
    except RuntimeError as error:
        from tissue.errors import InvalidMeshError

        raise InvalidMeshError(f"TetGen could not fill the surface: {error}") from None
    points = np.asarray(points, dtype=np.float64)
    if len(points) < len(position) or not np.array_equal(points[: len(position)], position):
        from tissue.errors import InvalidMeshError

        raise InvalidMeshError("TetGen changed the surface nodes; cannot keep the surface")
    return points, np.asarray(tetra, dtype=np.int64)


#: What TetGen writes into the working directory when it finds self-intersections.
_SKIPPED_FILES = ("_skipped.face", "_skipped.node")


@contextlib.contextmanager
def _no_skipped_files():
    """Remove the debug files TetGen leaves in the working directory (a server's, a user's) when
    it refuses a surface; files that were there before are not touched."""
    before = {name for name in _SKIPPED_FILES if os.path.exists(name)}
    try:
        yield
    finally:
        for name in set(_SKIPPED_FILES) - before:
            with contextlib.suppress(FileNotFoundError):
                os.remove(name)
