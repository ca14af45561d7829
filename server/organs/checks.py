"""Mesh-level checks that the engine's builder cannot make (issue 3, "bad input").

:func:`tissue.builder.build_model` already refuses NaN positions, self-loops, out-of-range,
duplicate and zero-length springs. Here the elements are checked before they become springs, so
a message can name the element: the node limit, non-finite coordinates, repeated elements,
elements with a repeated node or a zero-length edge, degenerate (flat) and inverted tetrahedra,
isolated nodes, and whether a surface is a manifold fit to be a hollow organ. Every check raises
on the first problem and names its index (and how many such problems there are in all).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from tissue.errors import InvalidMeshError

from .elastic import tetra_volumes, triangle_areas
from .errors import ElementError, NodeLimitError, NonManifoldError

#: Element quality below which an element is degenerate (flat): 6√2·|V| / l_rms³ for a
#: tetrahedron, 4√3·A / Σl² for a triangle; both are 1 for a regular element. 1e-6 is a flat
#: element up to round-off, far below any sliver a mesher leaves in a usable mesh.
DEGENERATE_QUALITY = 1e-6

TETRA_EDGES = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]])
TRIANGLE_EDGES = np.array([[0, 1], [1, 2], [2, 0]])


def check_node_limit(node_count: int, limit: int, source: str = "mesh") -> None:
    """Raise NodeLimitError if ``node_count`` exceeds ``limit``."""
    if node_count > limit:
        raise NodeLimitError(
            f"{source}: {node_count} nodes is over the node limit of {limit} "
            "(setting SOFTROOM_MESH_NODE_LIMIT, or node_limit=)"
        )


def check_points(node_position: np.ndarray) -> None:
    """Raise InvalidMeshError naming the first node with a NaN or infinite coordinate."""
    if node_position.ndim != 2 or node_position.shape[1] != 3 or len(node_position) == 0:
        raise InvalidMeshError(f"node positions: expected shape (N, 3), got {node_position.shape}")
    bad = np.flatnonzero(~np.all(np.isfinite(node_position), axis=1))
    if bad.size:
        raise InvalidMeshError(
            f"node {int(bad[0])} has a non-finite coordinate {node_position[bad[0]].tolist()} "
            f"({bad.size} such node(s) in all)"
        )


def check_extent(
    node_position: np.ndarray,
    min_extent_m: float,
    max_extent_m: float,
    max_coordinate_m: float | None = None,
    source: str = "mesh",
) -> None:
    """Raise InvalidMeshError if the bounding box's largest side (m) is outside
    [min_extent_m, max_extent_m] or a coordinate's magnitude is over ``max_coordinate_m``."""
    extent = float(np.ptp(node_position, axis=0).max())
    if not min_extent_m <= extent <= max_extent_m:
        raise InvalidMeshError(
            f"{source}: the mesh is {extent:.3g} m across (its bounding box's largest side); "
            f"a mesh must be {min_extent_m:g}..{max_extent_m:g} m (settings "
            "SOFTROOM_MESH_MIN_EXTENT_M, SOFTROOM_MESH_MAX_EXTENT_M); if the file is not in "
            "metres, give its units (m, cm, mm)"
        )
    if max_coordinate_m is None:
        return
    far = np.flatnonzero(np.any(np.abs(node_position) > max_coordinate_m, axis=1))
    if far.size:
        raise InvalidMeshError(
            f"{source}: node {int(far[0])} is at {node_position[far[0]].tolist()} m, over the "
            f"protocol's {max_coordinate_m:g} m from the origin ({far.size} such node(s)); "
            "move the mesh nearer the origin"
        )


def check_triangle_limit(triangle_count: int, limit: int | None, source: str = "mesh") -> None:
    """Raise InvalidMeshError if the render surface has more than ``limit`` triangles."""
    if limit is not None and triangle_count > limit:
        raise InvalidMeshError(
            f"{source}: its surface has {triangle_count} triangles, over the protocol's limit of "
            f"{limit} (max_triangles, SPEC §3): no client could receive it"
        )


def check_elements(elements: np.ndarray, node_count: int, kind: str) -> np.ndarray:
    """Check an (E, k) element table: integer, in range, no repeated node, no repeated element.

    Returns the table as int64. ``kind`` ("tetrahedron", "triangle") names elements in messages.
    """
    table = np.asarray(elements)
    if table.ndim != 2 or table.shape[0] == 0:
        raise ElementError(f"{kind} table: expected a non-empty (E, k) array, got {table.shape}")
    if not np.issubdtype(table.dtype, np.integer):
        raise ElementError(f"{kind} table: node indices must be integers, got {table.dtype}")
    table = table.astype(np.int64)
    outside = np.flatnonzero(np.any((table < 0) | (table >= node_count), axis=1))
    if outside.size:
        e = int(outside[0])
        raise ElementError(
            f"{kind} {e} names node(s) {table[e].tolist()} outside [0, {node_count})"
        )
    ordered = np.sort(table, axis=1)
    repeated = np.flatnonzero(np.any(ordered[:, 1:] == ordered[:, :-1], axis=1))
    if repeated.size:
        e = int(repeated[0])
        raise ElementError(
            f"{kind} {e} uses a node twice: {table[e].tolist()} ({repeated.size} such in all)"
        )
    _, first, counts = np.unique(ordered, axis=0, return_index=True, return_counts=True)
    if np.any(counts > 1):
        again = np.flatnonzero(np.all(ordered == ordered[first[np.argmax(counts > 1)]], axis=1))
        raise ElementError(
            f"{kind}s {int(again[0])} and {int(again[1])} have the same nodes "
            f"{table[again[0]].tolist()} (duplicate elements make duplicate edges)"
        )
    return table


def check_isolated(node_count: int, elements: np.ndarray) -> None:
    """Raise InvalidMeshError naming the first node that belongs to no element."""
    used = np.zeros(node_count, dtype=bool)
    used[elements.ravel()] = True
    isolated = np.flatnonzero(~used)
    if isolated.size:
        raise InvalidMeshError(
            f"node {int(isolated[0])} belongs to no element (isolated; {isolated.size} isolated "
            "node(s) in all): it would have no spring and could never move"
        )


def check_edge_lengths(node_position: np.ndarray, elements: np.ndarray, kind: str) -> None:
    """Raise ElementError naming the first element with a zero-length edge (coincident nodes)."""
    pairs = TETRA_EDGES if elements.shape[1] == 4 else TRIANGLE_EDGES
    delta = node_position[elements[:, pairs[:, 1]]] - node_position[elements[:, pairs[:, 0]]]
    length = np.linalg.norm(delta, axis=2)
    zero = np.argwhere(~(length > 1e-12))
    if zero.size:
        e, k = (int(v) for v in zero[0])
        a, b = (int(elements[e, pairs[k, c]]) for c in (0, 1))
        raise ElementError(
            f"{kind} {e} has a zero-length edge between nodes {a} and {b} (coincident nodes)"
        )


def check_tetrahedra(node_position: np.ndarray, tetra: np.ndarray) -> np.ndarray:
    """Check tetrahedra for flat and inverted elements; return them positively oriented.

    A file's orientation convention is its own: if every tetrahedron has negative volume the
    whole mesh is flipped (not an error). Inverted means a tetrahedron whose orientation disagrees
    with the majority: it overlaps its neighbours (a folded mesh).
    """
    check_edge_lengths(node_position, tetra, "tetrahedron")
    volume = tetra_volumes(node_position, tetra)
    pairs = TETRA_EDGES
    delta = node_position[tetra[:, pairs[:, 1]]] - node_position[tetra[:, pairs[:, 0]]]
    rms_length = np.sqrt(np.mean(np.einsum("ekj,ekj->ek", delta, delta), axis=1))
    quality = 6.0 * np.sqrt(2.0) * np.abs(volume) / rms_length**3
    flat = np.flatnonzero(quality < DEGENERATE_QUALITY)
    if flat.size:
        e = int(flat[0])
        raise ElementError(
            f"tetrahedron {e} (nodes {tetra[e].tolist()}) is degenerate: volume "
            f"{volume[e]:.3g} m³, quality {quality[e]:.2g} < {DEGENERATE_QUALITY:g} "
            f"({flat.size} degenerate in all)"
        )
    negative = volume < 0.0
    if np.all(negative):
        return tetra[:, [0, 2, 1, 3]]
    if np.any(negative):
        minority = negative if negative.sum() <= (~negative).sum() else ~negative
        bad = np.flatnonzero(minority)
        e = int(bad[0])
        raise ElementError(
            f"tetrahedron {e} (nodes {tetra[e].tolist()}) is inverted: its orientation "
            f"(volume {volume[e]:.3g} m³) disagrees with {int((~minority).sum())} of "
            f"{len(tetra)} tetrahedra ({bad.size} inverted in all)"
        )
    return tetra


def check_triangles(node_position: np.ndarray, triangles: np.ndarray) -> None:
    """Raise ElementError naming the first triangle with a zero-length edge or no area."""
    check_edge_lengths(node_position, triangles, "triangle")
    area = triangle_areas(node_position, triangles)
    delta = node_position[triangles[:, [1, 2, 0]]] - node_position[triangles]
    quality = 4.0 * np.sqrt(3.0) * area / np.einsum("ekj,ekj->e", delta, delta)
    flat = np.flatnonzero(quality < DEGENERATE_QUALITY)
    if flat.size:
        t = int(flat[0])
        raise ElementError(
            f"triangle {t} (nodes {triangles[t].tolist()}) is degenerate: area {area[t]:.3g} m², "
            f"quality {quality[t]:.2g} < {DEGENERATE_QUALITY:g} ({flat.size} degenerate in all)"
        )


def unique_edges(elements: np.ndarray, pairs: np.ndarray, node_count: int):
    """The undirected edges of an element table.

    Returns:
        edges: (S, 2) int64, i < j, sorted by (i, j).
        element_edge: (E, len(pairs)) int64, the edge index of each element edge.
    """
    a = elements[:, pairs[:, 0]].ravel()
    b = elements[:, pairs[:, 1]].ravel()
    low, high = np.minimum(a, b), np.maximum(a, b)
    key = low * node_count + high
    unique_key, inverse = np.unique(key, return_inverse=True)
    edges = np.column_stack([unique_key // node_count, unique_key % node_count])
    return edges, inverse.reshape(elements.shape[0], len(pairs))


def check_manifold(triangles: np.ndarray, node_count: int) -> dict:
    """Check that a triangle surface is an oriented manifold (fit to be a hollow organ).

    Raises NonManifoldError naming the first edge on three or more triangles, the first pair of
    triangles that disagree in orientation across an edge, or the first vertex where separate fans
    of triangles meet (a "bow-tie").

    Returns:
        {"edges": (S, 2) int64, "triangle_edge": (T, 3), "edge_triangles": (S, 2) int64 with -1
        for a boundary edge, "boundary_edges": int, "closed": bool}.
    """
    edges, triangle_edge = unique_edges(triangles, TRIANGLE_EDGES, node_count)
    count = np.bincount(triangle_edge.ravel(), minlength=len(edges))
    crowded = np.flatnonzero(count > 2)
    if crowded.size:
        s = int(crowded[0])
        on = np.flatnonzero(np.any(triangle_edge == s, axis=1))
        raise NonManifoldError(
            f"edge {edges[s].tolist()} is shared by {count[s]} triangles {on.tolist()} (a "
            f"manifold edge has 1 or 2; {crowded.size} such edge(s) in all)"
        )
    # Two triangles on an edge agree in orientation when they run it in opposite directions.
    directed = triangles[:, TRIANGLE_EDGES.T[0]] * node_count + triangles[:, TRIANGLE_EDGES.T[1]]
    flat = directed.ravel()
    order = np.argsort(flat, kind="stable")
    same = np.flatnonzero(flat[order][1:] == flat[order][:-1])
    if same.size:
        t1, t2 = sorted((int(order[same[0]]) // 3, int(order[same[0] + 1]) // 3))
        a, b = divmod(int(flat[order[same[0]]]), node_count)
        raise NonManifoldError(
            f"triangles {t1} and {t2} disagree in orientation across edge [{a}, {b}] (both run "
            f"it {a}→{b}; {same.size} such edge(s) in all): orient the surface consistently"
        )
    edge_triangles = np.full((len(edges), 2), -1, dtype=np.int64)
    slot = np.argsort(triangle_edge.ravel(), kind="stable")
    sorted_edges = triangle_edge.ravel()[slot]
    first = np.searchsorted(sorted_edges, np.arange(len(edges)))
    edge_triangles[:, 0] = slot[first] // 3
    two = count == 2
    edge_triangles[two, 1] = slot[first[two] + 1] // 3
    _check_vertex_fans(triangles, edges, edge_triangles, node_count)
    boundary = int(np.sum(count == 1))
    return {
        "edges": edges,
        "triangle_edge": triangle_edge,
        "edge_triangles": edge_triangles,
        "boundary_edges": boundary,
        "closed": boundary == 0,
    }


def _check_vertex_fans(triangles, edges, edge_triangles, node_count) -> None:
    """Each vertex's triangles must form one fan: corners (vertex, triangle) joined across the
    vertex's edges must be one connected component per vertex."""
    inner = np.flatnonzero(edge_triangles[:, 1] >= 0)
    corner_links = []
    for end in (0, 1):
        vertex = edges[inner, end]
        for side in (0, 1):
            t = edge_triangles[inner, side]
            corner = 3 * t + np.argmax(triangles[t] == vertex[:, None], axis=1)
            corner_links.append(corner)
    corner_count = triangles.size
    rows = np.concatenate([corner_links[0], corner_links[2]])
    cols = np.concatenate([corner_links[1], corner_links[3]])
    graph = coo_matrix((np.ones(rows.size), (rows, cols)), shape=(corner_count, corner_count))
    _, label = connected_components(graph, directed=False)
    vertex_of_corner = triangles.ravel()
    fans = np.unique(np.column_stack([vertex_of_corner, label]), axis=0)
    per_vertex = np.bincount(fans[:, 0], minlength=node_count)
    pinched = np.flatnonzero(per_vertex > 1)
    if pinched.size:
        v = int(pinched[0])
        raise NonManifoldError(
            f"vertex {v} joins {per_vertex[v]} separate fans of triangles (a non-manifold "
            f"'bow-tie' vertex; {pinched.size} such vertex(es) in all)"
        )
