"""Built-in organ phantoms, generated deterministically (issue 3; no downloads).

A room asks for one by name (:func:`phantom`). Each has a size in metres, the nodes where it is
attached fixed, and a default material:

* "paper-box": the paper's 30×15×30 lattice (docs/design.md §1), 4 mm spacing (12 × 6 × 12 cm),
  18 neighbours (the engine's well-posed default), k = 10 N/m, bottom face fixed.
* "liver": a liver-like solid: a wedge-shaped ellipsoid 20 × 7 × 12 cm (x right–left, y up,
  z front–back), thick right lobe, thin left lobe, flattened underside; filled with TetGen;
  fixed on the upper back surface (the coronal ligament against the diaphragm). E = 5 kPa.
* "stomach": a stomach-like hollow organ: a closed tube bent into a J about a 9 cm arc, wide at
  the fundus (radius 4.5 cm), narrow at the pylorus (1.5 cm); fixed around the cardia (where the
  oesophagus enters) and at the pylorus (where the duodenum leaves). Wall E = 10 kPa, 4 mm.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np

from tissue.errors import InvalidArgumentError
from tissue.lattice import PAPER_SHAPE, box_lattice

from .elastic import ElasticMaterial
from .fill import fill_surface
from .hollow import hollow_organ
from .organ import Organ
from .solid import solid_organ
from .surface import RenderSurface


@dataclass(frozen=True)
class PhantomInfo:
    """A phantom's catalogue entry: ``name``, ``kind`` ("solid"/"hollow"), ``description``."""

    name: str
    kind: str
    description: str


def paper_box() -> Organ:
    """The paper's 30×15×30 lattice as an organ, with its lattice boundary as render surface."""
    model = box_lattice(PAPER_SHAPE)
    node_count = model.node_count
    return Organ(
        name="paper-box",
        kind="solid",
        model=model,
        surface=RenderSurface.from_triangles(box_surface(PAPER_SHAPE), node_count),
        material=ElasticMaterial(spring_stiffness=10.0),
        source="phantom",
    )


def box_surface(shape) -> np.ndarray:
    """(T, 3) int64: the outward triangles of a lattice box's six faces (two per quad)."""
    nx, ny, nz = shape
    index = np.arange(nx * ny * nz).reshape(nx, ny, nz)
    faces = []
    # Each face as a 2-D index grid whose (u, v) axes, crossed, point outward.
    for grid in (
        index[0, :, :].T,
        index[-1, :, :],  # x = 0 (−x), x = max (+x)
        index[:, 0, :],
        index[:, -1, :].T,  # y = 0 (−y), y = max (+y)
        index[:, :, 0].T,
        index[:, :, -1],  # z = 0 (−z), z = max (+z)
    ):
        a, b = grid[:-1, :-1].ravel(), grid[1:, :-1].ravel()
        c, d = grid[1:, 1:].ravel(), grid[:-1, 1:].ravel()
        faces.append(np.column_stack([a, b, c]))
        faces.append(np.column_stack([a, c, d]))
    return np.concatenate(faces)


def liver_surface(subdivisions: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) m and (T, 3): the liver phantom's closed surface (a deformed icosphere)."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    x, y, z = np.asarray(sphere.vertices).T
    right = (1.0 + x) / 2.0  # 0 at the left lobe's tip, 1 at the right lobe
    height = 0.060 * (0.35 + 0.65 * right) * np.where(y > 0.0, 1.0, 0.6)
    depth = 0.075 * (0.55 + 0.45 * right)
    position = np.column_stack([0.10 * x, height * y, depth * z])
    return position, np.asarray(sphere.faces, dtype=np.int64)


def liver() -> Organ:
    surface_position, triangles = liver_surface()
    position, tetra = fill_surface(surface_position, triangles)
    top = position[:, 1].max()
    fixed = (position[:, 1] > 0.6 * top) & (position[:, 2] < -0.02)
    return solid_organ(
        position,
        tetra,
        material=ElasticMaterial(young_modulus=5000.0, poisson_ratio=0.45),
        fixed=fixed,
        name="liver",
        source="phantom",
    )


#: Stomach geometry, m: arc radius of the centreline, and the tube radius at fundus and pylorus.
STOMACH_ARC_RADIUS = 0.09
STOMACH_FUNDUS_RADIUS = 0.045
STOMACH_PYLORUS_RADIUS = 0.015


def stomach_surface(rings: int = 40, around: int = 32):
    """(N, 3) m, (T, 3), and (N,) the centreline parameter s ∈ [0, 1] of each node.

    The centreline is an arc from φ = 0.85π (upper left, the fundus) through the bottom (the
    greater curvature) to φ = 2.1π (upper right, the pylorus); rings of ``around`` nodes at
    ``rings`` − 1 interior stations, and a pole at each end.
    """
    s = np.linspace(0.0, 1.0, rings + 1)
    phi = np.pi * (0.85 + 1.25 * s)
    centre = STOMACH_ARC_RADIUS * np.column_stack([np.cos(phi), np.sin(phi), np.zeros_like(s)])
    taper = STOMACH_FUNDUS_RADIUS + (STOMACH_PYLORUS_RADIUS - STOMACH_FUNDUS_RADIUS) * s
    radius = taper * np.sqrt(np.sin(np.pi * s))
    radial = np.column_stack([np.cos(phi), np.sin(phi), np.zeros_like(s)])
    # End caps: the poles sit one end-radius beyond the centreline ends along the tangent.
    tangent = np.column_stack([-np.sin(phi), np.cos(phi), np.zeros_like(s)])
    theta = 2.0 * np.pi * np.arange(around) / around
    ring_points = (
        centre[1:-1, None, :]
        + radius[1:-1, None, None]
        * (
            np.cos(theta)[None, :, None] * radial[1:-1, None, :]
            + np.sin(theta)[None, :, None] * np.array([0.0, 0.0, 1.0])
        )
    ).reshape(-1, 3)
    start = centre[0] - tangent[0] * 0.3 * STOMACH_FUNDUS_RADIUS
    end = centre[-1] + tangent[-1] * 0.3 * STOMACH_PYLORUS_RADIUS
    position = np.vstack([start, ring_points, end])
    ring = lambda i: 1 + i * around + np.arange(around)  # noqa: E731  (node ids of ring i)
    triangles = []
    for i in range(rings - 2):
        a, b = ring(i), ring(i + 1)
        a2, b2 = np.roll(a, -1), np.roll(b, -1)
        triangles += [np.column_stack([a, b, b2]), np.column_stack([a, b2, a2])]
    first, last = ring(0), ring(rings - 2)
    pole_end = len(position) - 1
    triangles.append(np.column_stack([np.zeros(around, int), first, np.roll(first, -1)]))
    triangles.append(np.column_stack([np.full(around, pole_end), np.roll(last, -1), last]))
    node_s = np.concatenate([[0.0], np.repeat(s[1:-1], around), [1.0]])
    return position, np.concatenate(triangles).astype(np.int64), node_s


def stomach() -> Organ:
    position, triangles, node_s = stomach_surface()
    # The cardia: the lesser-curvature side (towards the arc's centre) of the fundus, s ≈ 0.15.
    phi = np.pi * (0.85 + 1.25 * 0.15)
    cardia = STOMACH_ARC_RADIUS * np.array([np.cos(phi), np.sin(phi), 0.0]) * 0.6
    fixed = (np.linalg.norm(position - cardia, axis=1) < 0.02) | (node_s > 0.95)
    return hollow_organ(
        position,
        triangles,
        material=ElasticMaterial(young_modulus=10_000.0, poisson_ratio=0.45, wall_thickness=0.004),
        fixed=fixed,
        name="stomach",
        source="phantom",
    )


PHANTOMS: dict[str, tuple[PhantomInfo, Callable[[], Organ]]] = {
    "paper-box": (
        PhantomInfo("paper-box", "solid", "the paper's 30x15x30 lattice, 12x6x12 cm"),
        paper_box,
    ),
    "liver": (
        PhantomInfo(
            "liver", "solid", "liver-like solid: thick right lobe, thin left, fixed at the back"
        ),
        liver,
    ),
    "stomach": (
        PhantomInfo("stomach", "hollow", "stomach-like hollow J-tube, fixed at cardia and pylorus"),
        stomach,
    ),
}


def phantom_names() -> list[str]:
    """The names a room can ask for."""
    return list(PHANTOMS)


@cache
def phantom(name: str) -> Organ:
    """The built-in phantom called ``name`` (built once per process; models are frozen)."""
    if name not in PHANTOMS:
        raise InvalidArgumentError("phantom", name, f"one of {phantom_names()}")
    return PHANTOMS[name][1]()
