"""Settings of the organ layer: the limits a room enforces on the meshes users bring.

The node limit protects a room's physics rate: the engine's full-body update and a mesh's
adjacency scale with N, and a mesh far beyond what a browser can draw is a mistake, not an organ.
The extent limits refuse a mesh whose size no organ has (a coordinate of 1e30 m made a room
fail every cycle, issue 16); the server passes its own (web.settings) as :class:`MeshLimits`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

#: Default node limit: the most nodes a loaded mesh may have (filled meshes count Steiner points).
DEFAULT_NODE_LIMIT = 200_000

#: Environment variable that overrides the default node limit for a whole server.
NODE_LIMIT_VARIABLE = "SOFTROOM_MESH_NODE_LIMIT"


def node_limit() -> int:
    """The node limit in force: ``$SOFTROOM_MESH_NODE_LIMIT`` if set to a positive integer, else
    :data:`DEFAULT_NODE_LIMIT`."""
    raw = os.environ.get(NODE_LIMIT_VARIABLE, "")
    try:
        value = int(raw)
    except ValueError:
        return DEFAULT_NODE_LIMIT
    return value if value > 0 else DEFAULT_NODE_LIMIT


#: An organ's size, m: the largest side of its bounding box (a kidney ~11 cm, a liver ~25 cm).
#: A file without units is read in the unit that puts it nearest this range (organs.files).
ORGAN_EXTENT_M = (0.05, 0.30)
#: The smallest and largest bounding-box side a mesh may have, m.
DEFAULT_MIN_EXTENT_M = 0.001
DEFAULT_MAX_EXTENT_M = 2.0


@dataclass(frozen=True)
class MeshLimits:
    """What a mesh may be, checked before a model is built (organs.checks.check_limits).

    node_limit: the most nodes (None: :func:`node_limit`).
    triangle_limit: the most render-surface triangles (None: no limit; the server passes the
        protocol's ``max_triangles``, SPEC §3).
    min_extent_m, max_extent_m: bounds on the largest side of the bounding box, m.
    max_coordinate_m: the largest |coordinate| (None: no limit; the server passes the
        protocol's ``max_coordinate_m``).
    """

    node_limit: int | None = None
    triangle_limit: int | None = None
    min_extent_m: float = DEFAULT_MIN_EXTENT_M
    max_extent_m: float = DEFAULT_MAX_EXTENT_M
    max_coordinate_m: float | None = None
