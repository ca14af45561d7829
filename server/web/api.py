"""The REST API under ``/api`` (OpenAPI at ``/docs`` and ``/openapi.json``).

* ``GET /api/phantoms`` — the built-in organs.
* ``POST /api/rooms`` — a room on a phantom or a lattice (JSON :class:`RoomRequest`).
* ``POST /api/rooms/upload`` — a room on an uploaded mesh file (multipart ``file``, ``units``,
  ``build``, ``fixed``: "bottom" or "none" (organs.load), ``options``: a RoomRequest as JSON
  without phantom/lattice).
* ``GET /api/rooms`` — every room with its users and figures; ``GET /api/rooms/{room}`` one;
  ``GET /api/rooms/{room}/stats`` its figures (tick time p50/p99, achieved physics rate, active
  nodes and regions, per client bytes/s, queue depth, round-trip time).
* ``DELETE /api/rooms/{room}`` — close it.

Every route but the phantoms needs ``Authorization: Bearer``: creating and listing an operator's
or an instructor's token (who creates a room owns it), one room's figures its manager's or an
instructor's or observer's invitation of it, closing its manager's (web.access_api). Access to a
room is by invitation (``POST /api/rooms/{room}/invitations``). Errors are
``{"detail": {"code", "message"}}`` with a 4xx status.
"""

from __future__ import annotations

import asyncio
import json
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, File, Form, HTTPException, Request, Response, UploadFile
from pydantic import BaseModel, ConfigDict, Field, ValidationError

import tissue
import wire
from rooms import RequestError, Room, RoomRegistry, lattice_source, phantom_source
from rooms.materials import MATERIAL_BOUNDS, material_from_wire, material_to_wire
from rooms.sources import organ_source

from .access import Principal
from .access_api import access_of, caller, managed_room, watched_room
from .settings import Settings
from .uploads import UploadError, load_upload

router = APIRouter(prefix="/api")
RoomId = Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]{1,64}$")]


def _bounded(name: str, *default: float) -> Any:
    """A material field (its default, if given) with the wire's bounds (rooms.materials) as
    pydantic's constraints."""
    bounds = MATERIAL_BOUNDS[name]
    low = (bounds.minimum, None) if bounds.exclusive_minimum else (None, bounds.minimum)
    high = (bounds.maximum, None) if bounds.exclusive_maximum else (None, bounds.maximum)
    return Field(*default, gt=low[0], ge=low[1], lt=high[0], le=high[1])


_DEFAULT_MATERIAL = material_to_wire(tissue.Material())
_Stiffness = Annotated[float, _bounded("stiffness_n_per_m")]


class MaterialModel(BaseModel):
    """Spring material (SPEC §6.10): per-axis stiffness and viscoelasticity."""

    model_config = ConfigDict(extra="forbid")
    stiffness_n_per_m: tuple[_Stiffness, _Stiffness, _Stiffness] = (
        _DEFAULT_MATERIAL.stiffness_n_per_m
    )
    retardation_time_s: float = _bounded("retardation_time_s", _DEFAULT_MATERIAL.retardation_time_s)
    relaxation_ratio: float = _bounded("relaxation_ratio", _DEFAULT_MATERIAL.relaxation_ratio)
    relaxation_time_s: float = _bounded("relaxation_time_s", _DEFAULT_MATERIAL.relaxation_time_s)
    stiffening: float = _bounded("stiffening", _DEFAULT_MATERIAL.stiffening)

    def to_tissue(self) -> tissue.Material:
        return material_from_wire(wire.Material(**self.model_dump()))


class LatticeModel(BaseModel):
    """A box lattice: node counts per axis, neighbours, spacing, attachment."""

    model_config = ConfigDict(extra="forbid")
    shape: tuple[
        Annotated[int, Field(ge=2, le=512)],
        Annotated[int, Field(ge=2, le=512)],
        Annotated[int, Field(ge=2, le=512)],
    ]
    neighbours: Literal[6, 18, 26] = 18
    spacing_m: float = Field(0.004, gt=0, le=1.0)
    fixed: Literal["bottom", "none"] = "bottom"


class RoomOptions(BaseModel):
    """What a room may choose; absent fields take the server's settings."""

    model_config = ConfigDict(extra="forbid")
    room: RoomId | None = Field(None, description="room id; default a random one")
    material: MaterialModel | None = None
    depth_policy: Literal["fixed", "adaptive"] | None = None
    depth: int | None = Field(None, ge=1, le=64, description="penetration depth n (springs)")
    physics_hz: float | None = Field(None, gt=0, le=1e5)
    send_hz: float | None = Field(None, gt=0, le=1000)
    lock_radius_m: float | None = Field(None, ge=0, le=1.0)


class RoomRequest(RoomOptions):
    """A room on a phantom (``organs.phantom_names()``) or a lattice: exactly one of them."""

    phantom: str | None = None
    lattice: LatticeModel | None = None


class RoomCreated(BaseModel):
    room: str
    owner: str = Field(description="the principal who owns it (created it)")
    websocket: str = Field(description="path of the WebSocket endpoint")
    info: dict


def _fail(status: int, code: str, message: str) -> HTTPException:
    return HTTPException(status, detail={"code": code, "message": message})


def _registry(request: Request) -> RoomRegistry:
    return request.app.state.registry


def _settings(request: Request) -> Settings:
    return request.app.state.settings


async def create_room(request: Request, owner: Principal, source, options: RoomOptions) -> Room:
    registry, settings = _registry(request), _settings(request)
    config_changes = {
        "depth_policy": options.depth_policy, "depth": options.depth,
        "physics_hz": options.physics_hz, "send_hz": options.send_hz,
        "lock_radius_m": options.lock_radius_m,
    }  # fmt: skip
    try:
        config = settings.room_config(**config_changes)
        material = options.material.to_tissue() if options.material else None
        room = await registry.create(source, config, room_id=options.room, material=material)
    except RequestError as error:
        status = 409 if "exists" in error.message else 422
        raise _fail(status, error.code, error.message) from None
    except (tissue.TissueError, ValueError) as error:
        raise _fail(422, "bad_value", str(error)) from None
    room.owner_id = owner.id
    access = access_of(request)
    await asyncio.wrap_future(access.record_room(room.id, owner.id))
    access.attach(room)
    return room


def _created(room: Room) -> RoomCreated:
    return RoomCreated(
        room=room.id, owner=room.owner_id or "", websocket="/ws", info=room.describe()
    )


@router.get("/phantoms", summary="the built-in organ phantoms")
def list_phantoms() -> list[str]:
    from organs import phantom_names

    return phantom_names()


@router.post("/rooms", status_code=201, summary="create a room on a phantom or a lattice")
async def post_room(
    body: RoomRequest, request: Request, owner: Annotated[Principal, Depends(caller)]
) -> RoomCreated:
    settings = _settings(request)
    phantom, lattice = body.phantom, body.lattice
    try:
        if phantom is not None and lattice is None:
            source = phantom_source(phantom)
        elif lattice is not None and phantom is None:
            source = lattice_source(
                lattice.shape, neighbours=lattice.neighbours, spacing_m=lattice.spacing_m,
                fixed=lattice.fixed, max_nodes=settings.max_lattice_nodes,
            )  # fmt: skip
        else:
            raise _fail(422, "bad_value", "give exactly one of phantom and lattice")
    except (tissue.TissueError, ValueError) as error:
        raise _fail(422, "bad_value", str(error)) from None
    room = await create_room(request, owner, source, body)
    return _created(room)


@router.post("/rooms/upload", status_code=201, summary="create a room on an uploaded mesh file")
async def post_room_upload(
    request: Request,
    owner: Annotated[Principal, Depends(caller)],
    file: Annotated[UploadFile, File(description="a mesh: .msh .vtk .vtu .mesh .obj .stl …")],
    units: Annotated[Literal["m", "cm", "mm"] | None, Form()] = None,
    build: Annotated[Literal["auto", "solid", "hollow", "fill"], Form()] = "auto",
    fixed: Annotated[
        Literal["bottom", "none"],
        Form(description="attachment: the bottom tenth of the organ's height (y up), or none"),
    ] = "bottom",
    options: Annotated[str, Form(description="RoomOptions as JSON")] = "{}",
) -> RoomCreated:
    settings = _settings(request)
    try:
        room_options = RoomOptions.model_validate(json.loads(options or "{}"))
    except (ValueError, ValidationError) as error:
        raise _fail(422, "bad_value", f"options: {error}") from None
    limit = settings.max_upload_bytes
    data = await file.read(limit + 1)
    if len(data) > limit:
        raise _fail(413, "too_large", f"the file is over {limit} bytes")
    try:
        organ = await load_upload(
            data, file.filename or "", units=units, build=build, fixed=fixed,
            timeout_s=settings.upload_timeout_s, memory_bytes=settings.upload_memory_bytes,
        )  # fmt: skip
    except UploadError as error:
        raise _fail(error.status, "bad_value", error.message) from None
    room = await create_room(request, owner, organ_source(organ), room_options)
    return _created(room)


@router.get("/rooms", summary="the rooms the caller manages, with their users and figures")
def get_rooms(request: Request, principal: Annotated[Principal, Depends(caller)]) -> list[dict]:
    rooms = _registry(request).rooms.values()
    return [room.describe() for room in rooms if access_of(request).may_manage(principal, room)]


@router.get("/rooms/{room_id}", summary="one room (its manager, instructors and observers)")
def get_room(room: Annotated[Room, Depends(watched_room)]) -> dict:
    return room.describe()


@router.get("/rooms/{room_id}/stats", summary="a room's figures (as one room)")
def get_room_stats(room: Annotated[Room, Depends(watched_room)]) -> dict:
    return room.figures()


@router.delete("/rooms/{room_id}", status_code=204, summary="close a room (its manager)")
async def delete_room(request: Request, room: Annotated[Room, Depends(managed_room)]) -> Response:
    await _registry(request).close(room.id)
    return Response(status_code=204)
