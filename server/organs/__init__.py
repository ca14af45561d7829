"""Organs: meshes and built-in phantoms for the tissue engine (docs/design.md §1, "any mesh").

Loads solid (tetrahedral) and hollow (triangle) meshes with meshio and trimesh, checks them,
fills surfaces into solids with TetGen, and builds :class:`tissue.Model` s through
:func:`tissue.builder.build_model`. The engine package imports nothing from here.
"""

from importlib import import_module
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .elastic import ElasticMaterial
    from .errors import ElementError, MeshFileError, NodeLimitError, NonManifoldError
    from .files import MeshData, read_mesh
    from .fill import fill_surface
    from .hollow import hollow_organ
    from .load import load_organ
    from .organ import Organ, Shell
    from .phantoms import PHANTOMS, phantom, phantom_names
    from .settings import DEFAULT_NODE_LIMIT, node_limit
    from .solid import solid_organ
    from .surface import RenderSurface
    from .volume import enclosed_volume, volume_preserving_forces

#: Loaded on first use (PEP 562): ``softroom --help`` registers ``softroom mesh``
#: (:mod:`organs.commands`) without loading TetGen, trimesh and the engine.
_EXPORTS = {
    "ElasticMaterial": ".elastic",
    "ElementError": ".errors",
    "MeshFileError": ".errors",
    "NodeLimitError": ".errors",
    "NonManifoldError": ".errors",
    "MeshData": ".files",
    "read_mesh": ".files",
    "fill_surface": ".fill",
    "hollow_organ": ".hollow",
    "load_organ": ".load",
    "Organ": ".organ",
    "Shell": ".organ",
    "PHANTOMS": ".phantoms",
    "phantom": ".phantoms",
    "phantom_names": ".phantoms",
    "DEFAULT_NODE_LIMIT": ".settings",
    "node_limit": ".settings",
    "solid_organ": ".solid",
    "RenderSurface": ".surface",
    "enclosed_volume": ".volume",
    "volume_preserving_forces": ".volume",
}


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'organs' has no attribute {name!r}")
    return getattr(import_module(_EXPORTS[name], __name__), name)


__all__ = [
    "DEFAULT_NODE_LIMIT",
    "PHANTOMS",
    "ElasticMaterial",
    "ElementError",
    "MeshData",
    "MeshFileError",
    "NodeLimitError",
    "NonManifoldError",
    "Organ",
    "RenderSurface",
    "Shell",
    "enclosed_volume",
    "fill_surface",
    "hollow_organ",
    "load_organ",
    "node_limit",
    "phantom",
    "phantom_names",
    "read_mesh",
    "solid_organ",
    "volume_preserving_forces",
]
