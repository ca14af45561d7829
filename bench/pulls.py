"""What force a trainee feels pulling a built-in organ 1–3 cm (`softroom bench pulls`).

The literature's damage thresholds (issue 19: liver rupture about 34 N, bowel perforation
10–13.5 N) are forces on real organs; the simulated organs have their own force scale (their
springs' stiffness, the drag's coupling). The room's default limits (rooms.limits) are set
against what these pulls measure: docs/decisions/assessment.md.

Each pull runs a room core (the room's own defaults: 1 kHz ticks, depth 5, the organ's volume
term) on one free surface node, moves its drag target ``distance`` m over 1 s in 25 moves (as a
mouse does), holds it 1 s, and reads the reaction force (the gauge's figure) every 10 ticks.
Directions: straight up (+y, a lift) and away from the nearest fixed node (a retraction).
Writes ``DIR/pulls.json``: per organ, distance and direction, the median and range over the
nodes of the peak force and of the force at the end of the hold, N.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

DISTANCES_M = (0.01, 0.02, 0.03)
ORGANS = ("liver", "stomach", "paper-box", "lattice")
#: The lattice a room makes when asked for one with no shape (web.api's default box).
LATTICE_SHAPE = (10, 6, 10)


def _source(name: str):
    from rooms.sources import lattice_source, phantom_source

    return lattice_source(LATTICE_SHAPE) if name == "lattice" else phantom_source(name)


def _free_surface_nodes(source, count: int, seed: int) -> np.ndarray:
    model = source.model
    surface = np.unique(np.asarray(source.triangles).ravel())
    free = surface[~model.node_fixed[surface]]
    rng = np.random.default_rng(seed)
    return np.sort(rng.choice(free, size=min(count, free.size), replace=False))


def _direction(source, node: int, kind: str) -> np.ndarray:
    if kind == "up":
        return np.array([0.0, 1.0, 0.0])
    rest = source.model.node_rest_position
    fixed = rest[source.model.node_fixed]
    away = rest[node] - fixed[np.argmin(np.linalg.norm(fixed - rest[node], axis=1))]
    return away / np.linalg.norm(away)


def pull(source, node: int, direction: np.ndarray, distance: float) -> tuple[float, float]:
    """(peak, end of hold) |reaction force|, N, of one pull (module docstring)."""
    import wire
    from rooms.config import RoomConfig
    from rooms.core import RoomCore
    from rooms.inputs import Joined, Requested

    core = RoomCore(source, RoomConfig())
    core.apply(Joined(0, 1, "puller", "trainee"))
    core.apply(Requested(0, 1, wire.Grab(seq=1, node=int(node))))
    contact = core.users[1].grab.contact
    start = source.model.node_rest_position[node].copy()
    peak = 0.0
    force = 0.0
    for move in range(1, 51):
        if move <= 25:
            target = start + direction * distance * move / 25
            core.apply(Requested(core.tick, 1, wire.Drag(seq=1 + move, target_m=target.tolist())))
        for _ in range(4):
            core.advance(10)
            force = float(np.linalg.norm(core.sim.reaction_force(contact)))
            peak = max(peak, force)
    return peak, force


def _figures(values: list[float]) -> dict:
    return {"median": float(np.median(values)), "min": float(min(values)),
            "max": float(max(values))}  # fmt: skip


def run_pulls_benchmark(out: Path, *, nodes: int = 8, seed: int = 19) -> dict:
    results: dict = {}
    for organ in ORGANS:
        source = _source(organ)
        chosen = _free_surface_nodes(source, nodes, seed)
        rows = []
        for kind in ("up", "away"):
            for distance in DISTANCES_M:
                pulls = [pull(source, n, _direction(source, n, kind), distance) for n in chosen]
                rows.append({
                    "direction": kind, "distance_m": distance,
                    "peak_n": _figures([p for p, _ in pulls]),
                    "hold_n": _figures([h for _, h in pulls]),
                })  # fmt: skip
                print(organ, kind, distance, rows[-1]["peak_n"], rows[-1]["hold_n"], flush=True)
        results[organ] = {"nodes": chosen.tolist(), "pulls": rows}
    out.mkdir(parents=True, exist_ok=True)
    (out / "pulls.json").write_text(json.dumps(results, indent=1) + "\n")
    return results
