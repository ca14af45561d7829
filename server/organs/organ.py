"""The organ: a tissue model plus what a room and its clients need around it (issue 3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tissue.model import Model

from .elastic import ElasticMaterial
from .surface import RenderSurface

KINDS = ("solid", "hollow")
#: How organs.load built a file's body: its tetrahedra; its surface filled (TetGen); its
#: surface as a wall; the boundary of its tetrahedra as a wall.
CONSTRUCTIONS = ("tetrahedra", "filled", "surface", "boundary")


@dataclass(frozen=True, eq=False)
class Shell:
    """What a hollow organ needs besides its springs.

    Attributes:
        closed: True when every edge has two triangles (the volume term needs it).
        rest_volume: m³, volume enclosed by the rest surface (0 when open).
        bulk_modulus: K, Pa. Stiffness of the contents: pressure p = −K·(V − V0)/V0.
        edge_spring_count: springs on the triangles' edges (springs 0 .. E−1).
        bending_spring_count: springs across edges, joining the two opposite vertices
            (springs E .. S−1).
    """

    closed: bool
    rest_volume: float
    bulk_modulus: float
    edge_spring_count: int
    bending_spring_count: int


@dataclass(frozen=True, eq=False)
class Organ:
    """A simulated organ: the engine's model, its render surface and where it came from.

    Attributes:
        name: what a room asks for ("liver") or the file name.
        kind: "solid" (tetrahedra) or "hollow" (a triangle shell).
        model: the engine's frozen model; positions in m.
        surface: the render surface (triangles over model nodes, maps to render vertices).
        material: the material the springs and masses came from.
        units: the unit the source's coordinates were in ("m", "cm", "mm"); the model is in m.
        source: a file name, or "phantom".
        element_tetra: (E, 4) int32 positively oriented tetrahedra of a solid, else None.
        shell: the hollow organ's :class:`Shell`, else None.
        units_source: how ``units`` was decided: "argument", "file header" or "default".
        face_spring_count: a solid's springs across interior faces (the last springs), else
            None (:mod:`organs.solid`).
        mass_scaled_nodes: nodes given mass for the stable step; added_mass: kg, in all
            (selective mass scaling, :mod:`organs.elastic`).
        construction: how a file's mesh became the body (:data:`CONSTRUCTIONS`), "" for arrays
            and phantoms.
    """

    name: str
    kind: str
    model: Model
    surface: RenderSurface
    material: ElasticMaterial
    units: str = "m"
    source: str = "arrays"
    element_tetra: np.ndarray | None = None
    shell: Shell | None = None
    units_source: str = "argument"
    face_spring_count: int | None = None
    mass_scaled_nodes: int = 0
    added_mass: float = 0.0
    construction: str = ""

    @property
    def surface_triangles(self) -> np.ndarray:
        """(T, 3) int32: render triangles over model node indices, outward."""
        return self.surface.surface_triangles

    @property
    def render_vertex_node(self) -> np.ndarray:
        """(V,) int32: the model node each render vertex shows."""
        return self.surface.render_vertex_node

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) float64, m: the rest shape's lower and upper corners."""
        position = self.model.node_rest_position
        return np.stack([position.min(axis=0), position.max(axis=0)])

    def summary(self) -> dict:
        """Plain numbers for a CLI or a room's welcome message."""
        low, high = self.bounds
        return {
            "name": self.name,
            "kind": self.kind,
            "source": self.source,
            "units": self.units,
            "units_source": self.units_source,
            "nodes": self.model.node_count,
            "springs": self.model.spring_count,
            "fixed_nodes": int(self.model.node_fixed.sum()),
            "surface_triangles": self.surface.triangle_count,
            "render_vertices": self.surface.vertex_count,
            "tetrahedra": None if self.element_tetra is None else len(self.element_tetra),
            "bending_springs": None if self.shell is None else self.shell.bending_spring_count,
            "face_springs": self.face_spring_count,
            "closed": None if self.shell is None else self.shell.closed,
            "bounds_m": [low.tolist(), high.tolist()],
            "size_m": (high - low).tolist(),
            "mass_kg": float(self.model.node_mass.sum()),
            "mass_scaled_nodes": self.mass_scaled_nodes,
            "added_mass_kg": self.added_mass,
        }
