"""What a room simulates, as the database keeps it: a phantom, a lattice or an uploaded file,
written as a small JSON ``spec`` that rebuilds the same body after a restart (issue 18 item 2).

Uploaded files are kept by content hash in the data directory (store.datadir); rebuilding one
runs the loader in its child process again, with the same limits as the upload.
"""

from __future__ import annotations

from typing import Any

from rooms import RoomSource, lattice_source, phantom_source
from rooms.sources import organ_source
from store import DataDirectory, StoreError

from .settings import Settings
from .uploads import UploadError, load_upload

Spec = dict[str, Any]


class BodyError(Exception):
    """A room's body cannot be built (its file went missing, the loader refuses it)."""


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
            return phantom_source(spec["name"])
        if kind == "lattice":
            return lattice_source(
                tuple(spec["shape"]), neighbours=spec["neighbours"], spacing_m=spec["spacing_m"],
                fixed=spec["fixed"], max_nodes=settings.max_lattice_nodes,
            )  # fmt: skip
        if kind == "upload":
            organ = await load_upload(
                data.read_body(spec["body"]), spec["filename"], units=spec["units"],
                build=spec["build"], fixed=spec["fixed"], timeout_s=settings.upload_timeout_s,
                memory_bytes=settings.upload_memory_bytes,
            )  # fmt: skip
            return organ_source(organ)
    except (StoreError, UploadError) as error:
        raise BodyError(error.message) from None
    except (KeyError, TypeError, ValueError) as error:
        raise BodyError(f"the room's body ({kind}) cannot be rebuilt: {error}") from None
    raise BodyError(f"unknown kind of body {kind!r}")
