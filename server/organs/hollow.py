"""Hollow organs from triangle surfaces: a thin shell of springs (docs/design.md §1, issue 3).

Springs:
* Edge springs on every triangle edge, Van Gelder's membrane stiffness
  k = E·t·Σ A_e / l² (:mod:`organs.elastic`).
* Bending springs across every interior edge e, joining the two vertices opposite e (the
  classic cloth "flexion" springs, Provot 1995). Stiffness from the plate's bending stiffness
  D = E·t³/(12(1 − ν²)): a hinge of length |e| resists a fold θ with moment D·|e|·θ / h̄
  (discrete shells, Grinspun et al. 2003), h̄ = (A1 + A2)/|e| the mean height of the two
  triangles over e; a spring between the opposite vertices acts at a lever arm of order h̄, so
      k_b = D·|e| / h̄³.
  (For equilateral triangles of side l this is 1.54·D/l².) Using the triangles' heights rather
  than the spring's length keeps k_b bounded on long thin triangles (near a tube's poles).
  A cross spring resists a fold only to second order about a flat hinge, so on flat patches it
  mainly adds in-plane stiffness; the shell's shape under a pull is held chiefly by the volume
  term (:mod:`organs.volume`), which a closed surface always gets.
Masses: ρ·A·t/3 per triangle corner. The render surface is the triangles themselves, made
outward (all flipped if the enclosed volume comes out negative).
"""

from __future__ import annotations

import numpy as np

from tissue.builder import build_model, fixed_mask

from .checks import (
    check_elements,
    check_isolated,
    check_manifold,
    check_node_limit,
    check_points,
    check_triangles,
)
from .elastic import (
    ElasticMaterial,
    edge_measure,
    lumped_mass,
    scaled_mass,
    triangle_areas,
    van_gelder_stiffness,
)
from .organ import Organ, Shell
from .settings import node_limit as default_node_limit
from .solid import spring_material
from .surface import RenderSurface
from .volume import enclosed_volume


def hollow_organ(
    node_position: np.ndarray,
    triangles: np.ndarray,
    *,
    material: ElasticMaterial | None = None,
    fixed: np.ndarray | None = None,
    bending: bool = True,
    bulk_modulus: float | None = None,
    name: str = "hollow",
    units: str = "m",
    source: str = "arrays",
    node_limit: int | None = None,
) -> Organ:
    """Build a hollow organ from (N, 3) node positions (m) and (T, 3) triangles.

    Args:
        fixed: (N,) bool mask or node indices of the attachment; default none fixed.
        bending: add bending springs across edges (module docstring).
        bulk_modulus: K, Pa, of the contents; default ``material.bulk_modulus``.
        node_limit: the most nodes allowed; default :func:`organs.settings.node_limit`.

    Raises:
        InvalidMeshError (or a subclass from :mod:`organs.errors`) naming the node, triangle or
        edge; NonManifoldError for a surface that is not an oriented manifold.
    """
    material = material or ElasticMaterial()
    position = np.asarray(node_position, dtype=np.float64)
    node_count = len(position)
    check_node_limit(node_count, node_limit or default_node_limit())
    triangles, topology, volume = _checked_surface(position, triangles)
    edges = topology["edges"]
    area = triangle_areas(position, triangles)
    all_springs, all_k, bend_count = _shell_springs(
        position, triangles, topology, area, material, bending
    )
    lumped = lumped_mass(triangles, material.density * area * material.wall_thickness, node_count)
    mass = scaled_mass(lumped, all_springs, all_k, fixed_mask(fixed, node_count))
    arguments = spring_material(all_k, material)
    if material.spring_stiffness is not None:
        arguments["spring_weight"] = all_k / material.spring_stiffness
    model = build_model(
        position,
        all_springs,
        node_mass=mass,
        node_damping=material.damping_rate * mass,
        node_fixed=fixed,
        **arguments,
        name=name,
        metadata={"organ_kind": "hollow", "source": source},
    )
    shell = Shell(
        closed=topology["closed"],
        rest_volume=volume,
        bulk_modulus=material.bulk_modulus if bulk_modulus is None else float(bulk_modulus),
        edge_spring_count=len(edges),
        bending_spring_count=bend_count,
    )
    return Organ(
        name=name,
        kind="hollow",
        model=model,
        surface=RenderSurface.from_triangles(triangles, node_count),
        material=material,
        units=units,
        source=source,
        shell=shell,
        mass_scaled_nodes=int(np.sum(mass > lumped)),
        added_mass=float(mass.sum() - lumped.sum()),
    )


def _checked_surface(position: np.ndarray, triangles: np.ndarray):
    """The triangles (outward), the surface's topology (:func:`organs.checks.check_manifold`)
    and its enclosed volume (0 if open); raises on a mesh the checks refuse."""
    node_count = len(position)
    check_points(position)
    triangles = check_elements(triangles, node_count, "triangle")
    check_isolated(node_count, triangles)
    check_triangles(position, triangles)
    topology = check_manifold(triangles, node_count)
    volume = enclosed_volume(triangles, position) if topology["closed"] else 0.0
    if volume < 0.0:  # inward-facing file: flip every triangle (edge/topology data unchanged)
        triangles = triangles[:, [0, 2, 1]]
        volume = -volume
    return triangles, topology, volume


def _shell_springs(position, triangles, topology, area, material, bending: bool):
    """Every spring (the edges first, then the bending pairs), its stiffness (module
    docstring) and the number of bending springs."""
    node_count = len(position)
    edges = topology["edges"]
    rest_length = np.linalg.norm(position[edges[:, 1]] - position[edges[:, 0]], axis=1)
    edge_k = van_gelder_stiffness(
        edge_measure(topology["triangle_edge"], area, len(edges)),
        rest_length,
        material.young_modulus,
        material.wall_thickness,
    )
    springs, stiffness = [edges], [edge_k]
    bend = np.zeros((0, 2), dtype=np.int64)
    if bending:
        bend, hinge = _bending_pairs(triangles, topology, node_count)
        edge_triangles = topology["edge_triangles"]
        e = rest_length[hinge]
        height = (area[edge_triangles[hinge, 0]] + area[edge_triangles[hinge, 1]]) / e
        bend_k = material.plate_bending_stiffness * e / height**3
        if material.spring_stiffness is not None:  # keep the rule's bending/edge ratio
            bend_k = bend_k * material.spring_stiffness / np.median(edge_k)
        springs.append(bend)
        stiffness.append(bend_k)
    all_springs = np.concatenate(springs)
    all_k = np.concatenate(stiffness)
    if material.spring_stiffness is not None:
        all_k[: len(edges)] = material.spring_stiffness
    return all_springs, all_k, len(bend)


def _bending_pairs(triangles: np.ndarray, topology: dict, node_count: int):
    """The (B, 2) opposite-vertex pairs across interior edges, and each one's hinge edge index.

    Pairs that are already an edge (a small closed mesh such as a tetrahedron's surface) or that
    repeat another pair are dropped, so no spring is duplicated.
    """
    edges, edge_triangles = topology["edges"], topology["edge_triangles"]
    hinge = np.flatnonzero(edge_triangles[:, 1] >= 0)
    opposite = []
    for side in (0, 1):
        corners = triangles[edge_triangles[hinge, side]]
        is_edge_node = (corners == edges[hinge, :1]) | (corners == edges[hinge, 1:])
        opposite.append(corners[~is_edge_node])
    low = np.minimum(opposite[0], opposite[1])
    high = np.maximum(opposite[0], opposite[1])
    key = low * node_count + high
    edge_key = edges[:, 0] * node_count + edges[:, 1]
    _, first = np.unique(key, return_index=True)
    keep = np.zeros(len(key), dtype=bool)
    keep[first] = True
    keep &= ~np.isin(key, edge_key) & (low != high)
    return np.column_stack([low[keep], high[keep]]), hinge[keep]
