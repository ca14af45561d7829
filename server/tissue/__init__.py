"""softroom's physics engine: the force propagation model of Choi, Sun and Heng (docs/design.md §1,
§4).

Imports numpy, numba and scipy only: no web framework (a test proves it).
"""

from .builder import apply_material, build_model
from .errors import InvalidArgumentError, InvalidMeshError, TissueError
from .lattice import box_lattice, lattice_node, top_centre_node
from .materials import ISOTROPIC, TRANSVERSELY_ISOTROPIC, VISCOELASTIC, Material
from .model import Model, State

__all__ = [
    "ISOTROPIC",
    "TRANSVERSELY_ISOTROPIC",
    "VISCOELASTIC",
    "InvalidArgumentError",
    "InvalidMeshError",
    "Material",
    "Model",
    "State",
    "TissueError",
    "apply_material",
    "box_lattice",
    "build_model",
    "lattice_node",
    "top_centre_node",
]
