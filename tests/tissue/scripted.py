"""Scripted runs of one Simulation per stepping path, for the determinism and golden tests.

A run applies a fixed script (drags added, moved, released) at given ticks and advances by
Simulation.advance_ticks in calls of sizes drawn in turn from ``grouping`` (split at the
script's ticks, as a room applies requests at tick boundaries), recording the state hash after
every call.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from tissue import Material, box_lattice, lattice_node, top_centre_node
from tissue.builder import build_model
from tissue.depth import AdaptiveDepth
from tissue.pressure import EnclosedVolume
from tissue.simulation import Simulation

TICK_S = 1e-3
TICKS = 80
BOX = (12, 6, 12)
GROUPINGS = {"one": (1,), "four": (4,), "irregular": (3, 1, 4, 1, 16, 2, 7)}


@dataclass
class Run:
    """What a scripted run saw: the hash after each call, keyed by tick, and its reports."""

    hashes: dict[int, str] = field(default_factory=dict)
    rejected: int = 0
    fell_back: bool = False
    most_active: int = 0
    depths: set = field(default_factory=set)
    sim: Simulation | None = None


def _box(**material):
    return box_lattice(BOX, neighbours=18, material=Material(**material) if material else None)


def _balloon(bulk_modulus: float):
    """A closed icosphere shell (springs on its edges, bottom cap fixed) and its contents'
    pressure: a hollow organ made with tissue alone."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.03)
    position = np.asarray(sphere.vertices, dtype=np.float64)
    triangles = np.asarray(sphere.faces, dtype=np.int64)
    edges = np.unique(
        np.sort(triangles[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1), axis=0
    )
    fixed = position[:, 1] < -0.025
    model = build_model(position, edges, node_mass=2e-4, node_fixed=fixed, spring_stiffness=20.0)
    return model, EnclosedVolume(triangles, fixed, bulk_modulus, position)


#: Settle tolerances loose enough that released regions are let go within the script.
SETTLE = {"settle_displacement": 1e-3, "settle_velocity": 0.3}


def _box_sim(**options):
    model = _box(**options.pop("material", {}))
    sim = Simulation(model, **SETTLE, **options)
    return sim, [top_centre_node(BOX), lattice_node(BOX, 3, 5, 3)]


def _balloon_sim(bulk_modulus):
    model, enclosed = _balloon(bulk_modulus)
    sim = Simulation(model, depth=3, **SETTLE)
    sim.set_body_force(enclosed)
    top = int(np.argmax(model.node_rest_position[:, 1]))
    side = int(np.argmax(model.node_rest_position[:, 0]))
    return sim, [top, side]


ADAPTIVE = AdaptiveDepth(forces=(0.005, 0.02, 0.05), depths=(2, 3, 5))

#: Each stepping path: a function returning the simulation and the two nodes the script drags.
PATHS = {
    "banded": lambda: _box_sim(depth=10),
    "region": lambda: _box_sim(depth=3),
    "sweep": lambda: _box_sim(depth=3, ordered=True),
    "velocity_verlet": lambda: _box_sim(depth=3, integrator="velocity_verlet"),
    "explicit_euler": lambda: _box_sim(depth=3, integrator="explicit_euler"),
    "viscoelastic": lambda: _box_sim(
        depth=3, material={"relaxation_ratio": 0.5, "retardation_time": 0.002}
    ),
    "adaptive_depth": lambda: _box_sim(depth=ADAPTIVE),
    "pressure": lambda: _balloon_sim(2e4),
    "guard": lambda: _balloon_sim(3e5),  # past the stable step: rejected, substepped
}

#: tick -> (action, drag index, lift in m).
SCRIPT = {
    0: [("add", 0, 0.003)],
    5: [("add", 1, 0.002)],
    9: [("move", 0, 0.006)],
    13: [("move", 0, 0.001)],
    22: [("release", 0, 0.0)],
    31: [("release", 1, 0.0)],
}


def scripted_run(path: str, grouping=(4,), ticks: int = TICKS) -> Run:
    """The script on ``path``'s simulation, advanced in calls of ``grouping``'s sizes."""
    sim, nodes = PATHS[path]()
    rest = sim.model.node_rest_position
    drags: dict[int, int] = {}
    run = Run(sim=sim)
    sizes = itertools.cycle(grouping)
    tick = 0
    while tick < ticks:
        for action, index, lift in SCRIPT.get(tick, []):
            target = rest[nodes[index]] + [0.0, lift, 0.0]
            if action == "add":
                drags[index] = sim.add_drag(nodes[index], target)
            elif action == "move":
                sim.move_drag(drags[index], target)
            else:
                sim.remove_contact(drags.pop(index))
        following = min([t for t in SCRIPT if t > tick] + [ticks])
        size = min(next(sizes), following - tick)
        report = sim.advance_ticks(size, TICK_S)
        tick += size
        run.hashes[tick] = sim.state_hash()
        run.rejected += report.rejected
        run.fell_back |= report.fell_back
        run.most_active = max(run.most_active, sim.active_node_count)
        run.depths |= {sim.contact_depth(c) for c in drags.values()}
    return run
