"""What a room simulates, as the database keeps it: a phantom, a lattice or an uploaded file,
written as a small JSON ``spec`` that rebuilds the same body after a restart (issue 18 item 2).

Uploaded files are kept by content hash in the data directory (store.datadir); rebuilding one
runs the loader in its child process again, with the same limits as the upload. A lattice, whose
size its caller chooses, is built in a child process too (web.builder_process, issue 16) unless
it has fewer than ``build_child_min_nodes``, which cost less than a child's start. A phantom is
built-in, small and built once per process (organs.phantom's cache), on a thread.
"""

from __future__ import annotations

import asyncio
import math
from typing import Any

import tissue
from rooms import RoomSource, phantom_source
from rooms.sources import organ_source
from store import DataDirectory, StoreError

from .builder_process import BuildError, build_in_child, lattice
from .settings import Settings
from .uploads import UploadError, load_upload

Spec = dict[str, Any]


class BodyError(Exception):
    """A room's body cannot be built (its file went missing, the loader refuses it, it is past
    the builder's limits); ``status`` the HTTP status a request for it gets."""

    def __init__(self, message: str, status: int = 422) -> None:
        super().__init__(message)
        self.message, self.status = message, status


def phantom_spec(name: str) -> Spec:
    return {"kind": "phantom", "name": name}


def lattice_spec(
    shape: tuple[int, int, int], neighbours: int, spacing_m: float, fixed: str
) -> Spec:
    return {"kind": "lattice", "shape": [int(n) for n in shape], "neighbours": int(neighbours),
            "spacing_m": float(spacing_m), "fixed": fixed}  # fmt: skip


def upload_spec(digest: str, filename: str, units: str | None, build: str, fixed: str) -> Spec:
    return {"kind": "upload", "body": digest, "filename": filename, "units": units,
            "build": build, "fixed": fixed}  # fmt: skip


async def build_source(spec: Spec, data: DataDirectory, settings: Settings) -> RoomSource:
    """The body ``spec`` describes; BodyError saying what is wrong otherwise."""
    kind = spec.get("kind")
    try:
        if kind == "phantom":
            return await asyncio.to_thread(phantom_source, spec["name"])
        if kind == "lattice":
            shape = tuple(spec["shape"])
            args = (shape, spec["neighbours"], spec["spacing_m"], spec["fixed"],
                    settings.max_lattice_nodes)  # fmt: skip
            if math.prod(int(n) for n in shape) < settings.build_child_min_nodes:
                return await asyncio.to_thread(lattice, *args)  # a child would cost more
            return await build_in_child(lattice, *args, timeout_s=settings.build_timeout_s,
                                        memory_bytes=settings.build_memory_bytes)  # fmt: skip
        if kind == "upload":
            organ = await load_upload(
                data.read_body(spec["body"]), spec["filename"], units=spec["units"],
                build=spec["build"], fixed=spec["fixed"], timeout_s=settings.upload_timeout_s,
                memory_bytes=settings.upload_memory_bytes,
            )  # fmt: skip
            return organ_source(organ)
    except (StoreError, UploadError, BuildError) as error:
        raise BodyError(error.message, getattr(error, "status", 422)) from None
    except tissue.TissueError as error:  # a lattice's own arguments, as the child says them
        raise BodyError(str(error)) from None
    except (KeyError, TypeError, ValueError) as error:
        raise BodyError(f"the room's body ({kind}) cannot be rebuilt: {error}") from None
    raise BodyError(f"unknown kind of body {kind!r}")
