"""What the client draws: a model's render surface and its smooth normals (docs/design.md §2).

The render surface is a triangle list over *render vertices*, with a map from each render
vertex to the model node it shows (``render_vertex_node``) and back (``node_render_vertex``,
−1 for interior nodes). The server's deltas carry node positions; a client writes each moved
node's position into its render vertex and the picture follows, with no re-meshing.

Smoothness near a contact: the paper re-meshes locally around the contact. We do not change the
topology (a re-meshed surface would have to be re-sent to every client); instead smooth,
area-weighted vertex normals are recomputed for the changed region only: the triangles touching
a moved node and the normals of their vertices (:func:`update_normals`). Shading is then smooth
across the dent, which is what the eye reads as a smooth surface at the mesh sizes we draw.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Outward faces of a positively oriented tetrahedron (p0, p1, p2, p3): each face's normal,
# by the right-hand rule, points away from the opposite corner.
TETRA_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])


def boundary_faces(tetra: np.ndarray, node_count: int) -> np.ndarray:
    """(T, 3) int64: the faces of positively oriented tetrahedra that belong to one element only,
    oriented outward, in element order."""
    faces = tetra[:, TETRA_FACES].reshape(-1, 3)
    ordered = np.sort(faces, axis=1)
    key = (ordered[:, 0] * node_count + ordered[:, 1]) * node_count + ordered[:, 2]
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    return faces[counts[inverse] == 1]


@dataclass(frozen=True, eq=False)
class RenderSurface:
    """Triangles to draw and the map between render vertices and model nodes.

    Attributes:
        surface_triangles: (T, 3) int32, model node indices, outward (counter-clockwise seen
            from outside).
        render_triangles: (T, 3) int32, the same triangles over render vertex indices.
        render_vertex_node: (V,) int32, the model node each render vertex shows, ascending.
        node_render_vertex: (N,) int32, the render vertex of each node, −1 if not drawn.
        vertex_triangle_offset: (V + 1,) int64 and vertex_triangle: (3T,) int32: CSR of the
            triangles around each render vertex (for local normal updates).
    """

    surface_triangles: np.ndarray
    render_triangles: np.ndarray
    render_vertex_node: np.ndarray
    node_render_vertex: np.ndarray
    vertex_triangle_offset: np.ndarray
    vertex_triangle: np.ndarray

    @classmethod
    def from_triangles(cls, triangles: np.ndarray, node_count: int) -> RenderSurface:
        vertex_node, render = np.unique(triangles, return_inverse=True)
        render = render.reshape(-1, 3).astype(np.int32)
        node_vertex = np.full(node_count, -1, dtype=np.int32)
        node_vertex[vertex_node] = np.arange(len(vertex_node), dtype=np.int32)
        corner_vertex = render.ravel()
        order = np.argsort(corner_vertex, kind="stable")
        offset = np.zeros(len(vertex_node) + 1, dtype=np.int64)
        np.cumsum(np.bincount(corner_vertex, minlength=len(vertex_node)), out=offset[1:])
        return cls(
            surface_triangles=np.ascontiguousarray(triangles, dtype=np.int32),
            render_triangles=render,
            render_vertex_node=vertex_node.astype(np.int32),
            node_render_vertex=node_vertex,
            vertex_triangle_offset=offset,
            vertex_triangle=(order // 3).astype(np.int32),
        )

    @property
    def triangle_count(self) -> int:
        return int(self.surface_triangles.shape[0])

    @property
    def vertex_count(self) -> int:
        return int(self.render_vertex_node.shape[0])

    def vertex_positions(self, node_position: np.ndarray) -> np.ndarray:
        """(V, 3) float64, m: render vertex positions from (N, 3) node positions."""
        return node_position[self.render_vertex_node]

    def vertex_normals(self, node_position: np.ndarray) -> np.ndarray:
        """(V, 3) float64, unit: area-weighted smooth normals of every render vertex."""
        face = _face_normals(node_position, self.surface_triangles)
        normal = np.zeros((self.vertex_count, 3))
        for corner in range(3):
            np.add.at(normal, self.render_triangles[:, corner], face)
        return _unit(normal)

    def update_normals(
        self, node_position: np.ndarray, normals: np.ndarray, moved_node: np.ndarray
    ) -> np.ndarray:
        """Recompute, in place, the normals of the region changed by ``moved_node``.

        Args:
            node_position: (N, 3) float64, m, current positions.
            normals: (V, 3) float64, the normals to update (from :meth:`vertex_normals`).
            moved_node: (M,) int, the nodes that moved (a delta's node ids).

        Returns:
            (U,) int32, the render vertices whose normals were recomputed: every vertex of a
            triangle that touches a moved node (a normal depends on all its triangles).
        """
        moved_vertex = self.node_render_vertex[np.asarray(moved_node, dtype=np.int64)]
        moved_vertex = moved_vertex[moved_vertex >= 0]
        if moved_vertex.size == 0:
            return np.zeros(0, dtype=np.int32)
        touched = np.unique(self.render_triangles[self._triangles_of(moved_vertex)])
        ring = self._triangles_of(touched)
        face = _face_normals(node_position, self.surface_triangles[ring])
        accumulated = np.zeros((self.vertex_count, 3))
        for corner in range(3):
            np.add.at(accumulated, self.render_triangles[ring, corner], face)
        normals[touched] = _unit(accumulated[touched])
        return touched.astype(np.int32)

    def _triangles_of(self, vertex: np.ndarray) -> np.ndarray:
        start = self.vertex_triangle_offset[vertex]
        stop = self.vertex_triangle_offset[vertex + 1]
        pieces = [self.vertex_triangle[a:b] for a, b in zip(start, stop, strict=True)]
        return np.unique(np.concatenate(pieces)) if pieces else np.zeros(0, np.int32)


def _face_normals(node_position: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(T, 3): cross products of the triangles' edges: normal times twice the area."""
    p0, p1, p2 = (node_position[triangles[:, k]] for k in range(3))
    return np.cross(p1 - p0, p2 - p0)


def _unit(vectors: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(vectors, axis=1, keepdims=True)
    return vectors / np.where(length > 0.0, length, 1.0)
