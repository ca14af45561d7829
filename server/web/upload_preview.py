"""``POST /api/rooms/upload/preview``: what the server makes of a mesh file, before any room.

The instructor's upload form shows it (issue 20, item 1): the unit read or guessed and how, the
size, the node and element counts, the mass, solid or hollow, the attachment, what the loader
did to the file's mesh (a surface filled, a volume's boundary taken, mass added on degenerate
elements) and the hints ``softroom mesh check`` prints; or, with the status the upload would
answer, why the file is refused. It loads the file exactly as ``POST /api/rooms/upload`` does
(web.uploads: the same child process, size, time, memory and mesh limits, the same token), and
keeps nothing: no body is stored and no room is made. A sample of the rest surface comes with
it, for a thumbnail.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from fastapi import APIRouter, Depends, File, Form, HTTPException, Request, UploadFile
from pydantic import BaseModel, Field

from organs.describe import PLAUSIBLE_SIZE
from tissue.stability import stable_time_step

from .access import Principal
from .access_api import caller
from .settings import Settings
from .uploads import UploadError, load_upload

router = APIRouter(prefix="/api")

#: Most triangles of the rest surface a preview carries (a thumbnail's; more are simplified).
MAX_PREVIEW_TRIANGLES = 4000
#: Grid cubes along the largest side of the first clustering of a surface over the limit.
CLUSTER_CELLS = 64
#: Where the organ is attached (organs.load.ATTACHMENTS).
Attachment = Literal["bottom", "none"]
#: Decimals of a surface coordinate in m (0.1 mm: finer than a thumbnail's pixel).
PREVIEW_DECIMALS = 4


class PreviewSurface(BaseModel):
    positions_m: list[float] = Field(description="x, y, z of each vertex, m, flat")
    triangles: list[int] = Field(description="three vertex indices per triangle, flat")
    simplified: bool = Field(description="true when the surface was simplified to fit")


class UploadPreview(BaseModel):
    file: str
    units: str = Field(description='the unit the file was read in: "m", "cm" or "mm"')
    units_source: str = Field(description='"argument", "file header" or "guessed from its size"')
    size_mm: tuple[float, float, float]
    kind: Literal["solid", "hollow"]
    nodes: int
    tetrahedra: int | None
    surface_triangles: int
    springs: int
    mass_kg: float
    fixed: Attachment
    fixed_nodes: int
    closed: bool | None = Field(description="a hollow organ's shell: closed (has a volume)")
    stable_step_ms: float
    substeps: int = Field(description="physics substeps per 1 ms tick the stable step needs")
    changes: list[str] = Field(description="what was done to the file's mesh to build it")
    hints: list[str] = Field(description="what the user may want to change")
    surface: PreviewSurface


def describe_upload(organ, build: str, fixed: Attachment) -> UploadPreview:
    """The preview of ``organ`` (organs.Organ), loaded with ``build`` and ``fixed``."""
    summary = organ.summary()
    x, y, z = (round(v * 1e3, 2) for v in summary["size_m"])
    step = stable_time_step(organ.model)
    return UploadPreview(
        file=organ.source, units=summary["units"], units_source=summary["units_source"],
        size_mm=(x, y, z), kind=summary["kind"],
        nodes=summary["nodes"], tetrahedra=summary["tetrahedra"],
        surface_triangles=summary["surface_triangles"], springs=summary["springs"],
        mass_kg=summary["mass_kg"], fixed=fixed, fixed_nodes=summary["fixed_nodes"],
        closed=summary["closed"], stable_step_ms=step * 1e3,
        substeps=math.ceil(1e-3 / step) if 0 < step < 1e-3 else 1,
        changes=_changes(summary, organ.construction), hints=_hints(summary, build),
        surface=_surface(organ),
    )  # fmt: skip


def _changes(summary: dict, construction: str) -> list[str]:
    changes = []
    if construction == "filled":
        changes.append(
            f"the closed surface was filled with tetrahedra (TetGen): {summary['nodes']:,} "
            f"nodes, {summary['tetrahedra']:,} tetrahedra"
        )
    if construction == "boundary":
        changes.append("the volume's boundary surface was taken as a hollow wall")
    if summary["mass_scaled_nodes"]:
        added = 100 * summary["added_mass_kg"] / (summary["mass_kg"] - summary["added_mass_kg"])
        changes.append(
            f"{summary['mass_scaled_nodes']} nodes of degenerate elements were given "
            f"{added:.2g} % more mass, so the physics keeps a stable step (organs.elastic)"
        )
    return changes


def _hints(summary: dict, build: str) -> list[str]:
    """The hints of ``softroom mesh check`` (organs.describe), worded for the form."""
    hints = []
    if summary["kind"] == "hollow" and summary["closed"] and build != "hollow":
        hints.append(
            "built as a hollow wall around contents; if this is a solid organ (a liver, a "
            "kidney), choose solid to fill it"
        )
    if summary["kind"] == "hollow" and summary["closed"] is False:
        hints.append("the surface is open: it has no volume, so it sags like a cloth")
    extent = max(summary["size_m"])
    low, high = PLAUSIBLE_SIZE
    if not low <= extent <= high:
        hints.append(
            f"the mesh is {extent * 1e3:.4g} mm across, unlike an organ; if the file is not in "
            f"{summary['units']}, choose its unit"
        )
    return hints


def _surface(organ) -> PreviewSurface:
    """The rest surface, simplified by vertex clustering on ever coarser grids until it has at
    most MAX_PREVIEW_TRIANGLES triangles (every k-th triangle, the last resort), its vertices
    renumbered from 0."""
    surface, position = _compact(organ.surface_triangles, organ.model.node_rest_position)
    triangles, cells = surface, CLUSTER_CELLS  # the surface's vertices only: no interior node
    while len(triangles) > MAX_PREVIEW_TRIANGLES and cells >= 2:
        triangles, merged_position = _clustered(surface, position, cells)
        cells = cells * 3 // 4
    if triangles is not surface:
        triangles, position = _compact(triangles, merged_position)
    triangles = triangles[:: max(1, math.ceil(len(triangles) / MAX_PREVIEW_TRIANGLES))]
    triangles, position = _compact(triangles, position)
    return PreviewSurface(
        positions_m=position.round(PREVIEW_DECIMALS).ravel().tolist(),
        triangles=triangles.ravel().astype(int).tolist(),
        simplified=len(triangles) != len(surface),
    )


def _compact(triangles: np.ndarray, position: np.ndarray):
    """Only the vertices the triangles use, renumbered from 0 in their order."""
    used, local = np.unique(triangles, return_inverse=True)
    return local.reshape(-1, 3), position[used]


def _clustered(triangles: np.ndarray, position: np.ndarray, cells: int):
    """Vertex clustering (Rossignac and Borrel 1993): the vertices in each cube of a grid with
    ``cells`` cubes along the largest side merged at their mean; collapsed and repeated
    triangles dropped."""
    low = position.min(axis=0)
    side = max(float(np.ptp(position, axis=0).max()) / cells, 1e-12)
    key = np.floor((position - low) / side).astype(np.int64)
    _, cluster = np.unique(key, axis=0, return_inverse=True)
    cluster = cluster.ravel()
    count = np.bincount(cluster)
    centre = np.stack([np.bincount(cluster, weights=position[:, k]) for k in range(3)], axis=1)
    merged = cluster[triangles]
    whole = (
        (merged[:, 0] != merged[:, 1])
        & (merged[:, 1] != merged[:, 2])
        & (merged[:, 0] != merged[:, 2])
    )
    merged = merged[whole]
    _, first = np.unique(np.sort(merged, axis=1), axis=0, return_index=True)
    return merged[np.sort(first)], centre / count[:, None]


def _fail(status: int, code: str, message: str) -> HTTPException:
    return HTTPException(status, detail={"code": code, "message": message})


@router.post(
    "/rooms/upload/preview",
    summary="what an uploaded mesh would become (units, size, mass, kind), without a room",
)
async def post_upload_preview(
    request: Request,
    _: Annotated[Principal, Depends(caller)],
    file: Annotated[UploadFile, File(description="a mesh: .msh .vtk .vtu .mesh .obj .stl …")],
    units: Annotated[Literal["m", "cm", "mm"] | None, Form()] = None,
    build: Annotated[Literal["auto", "solid", "hollow", "fill"], Form()] = "auto",
    fixed: Annotated[Attachment, Form()] = "bottom",
) -> UploadPreview:
    settings: Settings = request.app.state.settings
    limit = settings.max_upload_bytes
    data = await file.read(limit + 1)
    if len(data) > limit:
        raise _fail(413, "too_large", f"the file is over {limit} bytes")
    name = file.filename or ""
    try:
        organ = await load_upload(
            data, name, units=units, build=build, fixed=fixed,
            timeout_s=settings.upload_timeout_s, memory_bytes=settings.upload_memory_bytes,
            limits=settings.mesh_limits(),
        )  # fmt: skip
    except UploadError as error:
        raise _fail(error.status, "bad_value", error.message) from None
    return describe_upload(organ, build, fixed)
