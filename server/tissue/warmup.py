"""Compile the kernels a simulation uses before it is needed, so that none stalls a live room.

numba compiles a kernel at its first call (or loads it from its cache): with an empty cache,
``warm_up`` (and rooms.delta's) took 8.0 s here, 0.16 s with a filled one. A server that compiled
on first use would stall its first room that long; one CI run's load test received no frame in
its measured window, which such a stall explains (it did not recur with the warm-up in three
clean CI runs). ``warm_up`` runs a tiny scene through every path a room takes.
"""

from __future__ import annotations

import numpy as np

from .lattice import box_lattice, lattice_node
from .simulation import Simulation

#: The scene: a small lattice (every band kind: offsets below and above DIRECT_MIN_OFFSET).
WARM_UP_SHAPE = (4, 3, 90)


def warm_up() -> None:
    """Run a region, the whole body, a release, a push and a call's drag moved inside it
    (tissue.moving_batch) through a tiny lattice."""
    model = box_lattice(WARM_UP_SHAPE)
    nx, ny, nz = WARM_UP_SHAPE
    top = lattice_node(WARM_UP_SHAPE, nx // 2, ny - 1, nz // 2)
    lift = np.array([0.0, 0.002, 0.0])
    region = Simulation(model, depth=1)
    drag = region.add_drag(top, model.node_rest_position[top] + lift)
    region.advance(0.004)  # a region: the packed update
    region.remove_contact(drag)
    region.advance(0.004)  # lingering nodes: the settle check
    whole = Simulation(model, depth=50)
    pull = whole.add_drag(top, model.node_rest_position[top] + lift)
    whole.add_push(lattice_node(WARM_UP_SHAPE, 0, ny - 1, 0), [0.0, -0.01, 0.0])
    whole.advance(0.004)  # the whole body: the banded steps and their budget energy
    whole.reaction_force(pull)
    target = tuple((model.node_rest_position[top] + 2 * lift).tolist())
    whole.advance_moving(4, 0.001, [(2, pull, target)])  # a room call's drags in one call
