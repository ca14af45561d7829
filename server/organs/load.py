"""Loading an organ from a mesh file, as a room does (issue 3; ``softroom mesh check``).

How a file becomes an organ (``build``):
* "auto" (default): tetrahedra → solid; a surface only → hollow.
* "solid": tetrahedra → solid; a closed surface only → filled with TetGen, then solid.
* "hollow": a surface → hollow; tetrahedra only → their boundary surface, hollow.
* "fill": the surface (given, or the tetrahedra's boundary) filled anew with TetGen → solid.
When a file holds both tetrahedra and triangles (Gmsh often stores boundary triangles too),
the tetrahedra are the body and their own boundary is drawn.

Where it is attached (``fixed``): "bottom" (default) fixes the nodes within BOTTOM_BAND of the
organ's height from its lowest point, y being up (as in three.js, the client, and SOFA's
scenes); "none" fixes nothing; or a mask or node indices over the file's nodes. Why a default
attachment: a body with no fixed node is held only by the nodes past the penetration depth, and
once a pull's region covers it all (a small mesh, or the whole-body switch) a drag carries the
whole organ away, and released it stays there (docs/decisions/mesh-attachment.md). The box
lattice is attached by its bottom face the same way.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from tissue.errors import InvalidArgumentError, InvalidMeshError

from .checks import (
    check_elements,
    check_extent,
    check_node_limit,
    check_points,
    check_tetrahedra,
    check_triangle_limit,
)
from .elastic import ElasticMaterial
from .errors import MeshFileError
from .files import read_mesh
from .fill import fill_surface
from .hollow import hollow_organ
from .organ import Organ
from .settings import MeshLimits
from .settings import node_limit as default_node_limit
from .solid import solid_organ
from .surface import boundary_faces

BUILDS = ("auto", "solid", "hollow", "fill")
#: The named attachments ``fixed`` takes besides a mask or indices (module docstring).
ATTACHMENTS = ("bottom", "none")
#: "bottom" fixes the nodes this fraction of the organ's height (dimensionless) above its lowest.
BOTTOM_BAND = 0.1


def load_organ(
    path: str | Path,
    *,
    units: str | None = None,
    build: str = "auto",
    material: ElasticMaterial | None = None,
    fixed: np.ndarray | str | None = "bottom",
    node_limit: int | None = None,
    name: str | None = None,
    limits: MeshLimits | None = None,
) -> Organ:
    """Read a mesh file and build an organ from it (see the module docstring for ``build``).

    Args:
        units: the file's unit ("m", "cm", "mm"); None reads the header, else metres.
        fixed: "bottom", "none" (or None), or node indices or an (N,) mask of the attachment
            over the file's nodes (module docstring).
        node_limit: the most nodes allowed; default ``limits.node_limit``, else
            :func:`organs.settings.node_limit`.
        limits: extent, coordinate and triangle limits (:class:`organs.settings.MeshLimits`;
            default its defaults).

    Raises:
        MeshFileError, NodeLimitError, NonManifoldError, InvalidMeshError: each names the file
        and the node or element at fault.
    """
    if build not in BUILDS:
        raise MeshFileError(f"build: expected one of {BUILDS}, got {build!r}")
    if isinstance(fixed, str) and fixed not in ATTACHMENTS:
        raise MeshFileError(f"fixed: expected one of {ATTACHMENTS} or node indices, got {fixed!r}")
    limits = limits or MeshLimits()
    limit = node_limit or limits.node_limit or default_node_limit()
    mesh = read_mesh(path, units)
    try:
        check_points(mesh.node_position)
        check_extent(mesh.node_position, limits.min_extent_m, limits.max_extent_m,
                     limits.max_coordinate_m, mesh.source)  # fmt: skip
        organ = _build(mesh, build, material, fixed, limit, name or mesh.source)
        check_triangle_limit(organ.surface.triangle_count, limits.triangle_limit, mesh.source)
    except InvalidArgumentError:
        raise
    except InvalidMeshError as error:  # name the file in every mesh error
        if str(error).startswith(mesh.source):
            raise
        raise type(error)(f"{mesh.source}: {error}") from None
    return replace(organ, units_source=mesh.units_source)


def _build(mesh, build, material, fixed, limit, name) -> Organ:
    position, tetra, triangles = mesh.node_position, mesh.tetra, mesh.triangles
    check_node_limit(len(position), limit, mesh.source)
    check_points(position)
    named = fixed if isinstance(fixed, str) else None  # resolved over the nodes built on
    given = None if named is not None else fixed
    common = {"material": material, "name": name, "units": mesh.units, "source": mesh.source}
    if tetra is not None and build in ("auto", "solid"):
        fixed = _attachment(named, position, given)
        organ = solid_organ(position, tetra, fixed=fixed, node_limit=limit, **common)
        return replace(organ, construction="tetrahedra")
    from_volume = tetra is not None
    if from_volume:  # "hollow" or "fill" from a volume mesh: take its boundary
        tetra = check_tetrahedra(position, check_elements(tetra, len(position), "tetrahedron"))
        surface = boundary_faces(tetra, len(position))
        position, triangles, given = _compact(position, surface, given)
    if build in ("auto", "hollow"):
        fixed = _attachment(named, position, given)
        organ = hollow_organ(position, triangles, fixed=fixed, node_limit=limit, **common)
        return replace(organ, construction="boundary" if from_volume else "surface")
    filled, filled_tetra = fill_surface(position, triangles)
    check_node_limit(len(filled), limit, f"{mesh.source} (filled)")
    given = None if given is None else _mask(given, len(position), len(filled))
    fixed = _attachment(named, filled, given)
    organ = solid_organ(filled, filled_tetra, fixed=fixed, node_limit=limit, **common)
    return replace(organ, construction="filled")


def _attachment(named: str | None, position: np.ndarray, given):
    """The fixed nodes: ``given`` (a mask or indices) when no attachment is named, else the
    named one over ``position`` (m), the nodes the organ is built on."""
    if named is None:
        return given
    if named == "none":
        return None
    height = position[:, 1] - position[:, 1].min()
    bottom = height <= BOTTOM_BAND * height.max()
    if bottom.all():
        raise InvalidMeshError(
            "fixed='bottom' would fix every node: the mesh is flat in y (its height is "
            f"{height.max():.3g} m); pass fixed='none' or the nodes to fix"
        )
    return bottom


def _compact(position, triangles, fixed):
    """Keep only the nodes the triangles use, renumbered in their original order."""
    used = np.unique(triangles)
    renumber = np.full(len(position), -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    fixed = None if fixed is None else _mask(fixed, len(position), len(position))[used]
    return position[used], renumber[triangles], fixed


def _mask(fixed, node_count: int, size: int) -> np.ndarray:
    """An (size,) bool mask from a mask or indices over ``node_count`` nodes (padded False)."""
    given = np.asarray(fixed)
    mask = np.zeros(size, dtype=bool)
    if given.dtype == bool:
        if given.shape != (node_count,):
            raise InvalidArgumentError("fixed", given.shape, f"a mask of shape ({node_count},)")
        mask[:node_count] = given
    else:
        index = given.astype(np.int64).ravel()
        if index.size and (index.min() < 0 or index.max() >= node_count):
            raise InvalidArgumentError("fixed", int(index.max()), f"indices in [0, {node_count})")
        mask[index] = True
    return mask
