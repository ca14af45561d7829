"""The REST API under ``/api`` (OpenAPI at ``/docs`` and ``/openapi.json``).

* ``GET /api/phantoms`` — the built-in organs.
* ``POST /api/rooms`` — a room on a phantom or a lattice (JSON :class:`RoomRequest`).
* ``POST /api/rooms/upload`` — a room on an uploaded mesh file (multipart ``file``, ``units``,
  ``build``, ``fixed``: "bottom" or "none" (organs.load), ``options``: a RoomRequest as JSON
  without phantom/lattice).
* ``GET /api/rooms`` — every room with its users and figures; ``GET /api/rooms/{room}`` one;
  ``GET /api/rooms/{room}/stats`` its figures (tick time p50/p99, achieved physics rate, active
  nodes and regions, per client bytes/s, queue depth, round-trip time).
* ``DELETE /api/rooms/{room}`` — close it (``Authorization: Bearer <instructor credential>``).

Creating a room answers one credential per role, once; they are secrets and compared in
constant time. Errors are ``{"detail": {"code", "message"}}`` with a 4xx status.
"""

from __future__ import annotations

import json
from typing import Annotated, Any, Literal

from fastapi import APIRouter, File, Form, Header, HTTPException, Request, Response, UploadFile
from pydantic import BaseModel, ConfigDict, Field, ValidationError

import tissue
import wire
from rooms import RequestError, Room, RoomRegistry, lattice_source, phantom_source
from rooms.materials import MATERIAL_BOUNDS, material_from_wire, material_to_wire
from rooms.sources import organ_source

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
    credentials: dict[str, str] = Field(description="one secret per role, shown once")
    websocket: str = Field(description="path of the WebSocket endpoint")
    info: dict


def _fail(status: int, code: str, message: str) -> HTTPException:
    return HTTPException(status, detail={"code": code, "message": message})


def _registry(request: Request) -> RoomRegistry:
    return request.app.state.registry


def _settings(request: Request) -> Settings:
    return request.app.state.settings


async def create_room(
    registry: RoomRegistry, settings: Settings, source, options: RoomOptions
) -> Room:
    config_changes = {
        "depth_policy": options.depth_policy, "depth": options.depth,
        "physics_hz": options.physics_hz, "send_hz": options.send_hz,
        "lock_radius_m": options.lock_radius_m,
    }  # fmt: skip
    try:
        config = settings.room_config(**config_changes)
        material = options.material.to_tissue() if options.material else None
        return await registry.create(source, config, room_id=options.room, material=material)
    except RequestError as error:
        status = 409 if "exists" in error.message else 422
        raise _fail(status, error.code, error.message) from None
    except (tissue.TissueError, ValueError) as error:
        raise _fail(422, "bad_value", str(error)) from None


def _created(room: Room) -> RoomCreated:
    return RoomCreated(
        room=room.id, credentials=room.credentials.as_dict(), websocket="/ws", info=room.describe()
    )


@router.get("/phantoms", summary="the built-in organ phantoms")
def list_phantoms() -> list[str]:
    from organs import phantom_names

    return phantom_names()


@router.post("/rooms", status_code=201, summary="create a room on a phantom or a lattice")
async def post_room(body: RoomRequest, request: Request) -> RoomCreated:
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
    room = await create_room(_registry(request), settings, source, body)
    return _created(room)


@router.post("/rooms/upload", status_code=201, summary="create a room on an uploaded mesh file")
async def post_room_upload(
    request: Request,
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
            limits=settings.mesh_limits(),
        )  # fmt: skip
    except UploadError as error:
        raise _fail(error.status, "bad_value", error.message) from None
    room = await create_room(_registry(request), settings, organ_source(organ), room_options)
    return _created(room)


@router.get("/rooms", summary="every room with its users and figures")
def get_rooms(request: Request) -> list[dict]:
    return [room.describe() for room in _registry(request).rooms.values()]


def _room(request: Request, room_id: str) -> Room:
    room = _registry(request).get(room_id)
    if room is None:
        raise _fail(404, "no_such_room", f"no room {room_id!r}")
    return room


@router.get("/rooms/{room_id}", summary="one room")
def get_room(room_id: str, request: Request) -> dict:
    return _room(request, room_id).describe()


@router.get("/rooms/{room_id}/stats", summary="a room's figures")
def get_room_stats(room_id: str, request: Request) -> dict:
    return _room(request, room_id).figures()


@router.delete("/rooms/{room_id}", status_code=204, summary="close a room (instructor)")
async def delete_room(
    room_id: str, request: Request, authorization: Annotated[str | None, Header()] = None
) -> Response:
    room = _room(request, room_id)
    token = (authorization or "").removeprefix("Bearer ").strip()
    if not room.credentials.check("instructor", token):
        raise _fail(403, "unauthorised", "closing a room needs its instructor credential")
    await _registry(request).close(room_id)
    return Response(status_code=204)
