"""Issue 22's room figure, A/B; run with either tree's venv, alternating (engine.md, #22).

A paper-box room (the phantom, 13,500 nodes) of 5 trainees, each grabbing a top-face node and
dragging it at 125 Hz (every other 4 ms cycle), depth 5, the room's defaults otherwise (1 kHz
physics, 250 Hz cycles, 30 Hz sends), driven in line by Room.run_cycle with a fake clock.
Prints one JSON line of medians of thread CPU time: ``physics_us`` per cycle (Room.physics: the
ticks, the reaction forces, the share on send cycles) and ``cycle_us`` (the whole cycle: the
requests applied, the physics, the frames written); ``physics_cores``: physics_us × 250 Hz.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests" / "rooms"))
from driver import FakeClock, drain, join, request

from rooms import Room, RoomConfig
from rooms.sources import phantom_source

CYCLES = int(sys.argv[1]) if len(sys.argv) > 1 else 500
SHAPE = (30, 15, 30)
clock = FakeClock()
room = Room("r1", phantom_source("paper-box"), RoomConfig(depth=5), clock=clock)
rest = room.source.model.node_rest_position
nodes = [
    int(np.ravel_multi_index((x, SHAPE[1] - 1, z), SHAPE))
    for x, z in ((5, 5), (5, 24), (24, 5), (24, 24), (15, 15))
]
clients = [join(room, f"u{i}") for i in range(5)]
for client, node in zip(clients, nodes, strict=True):
    request(room, client, "grab", node=node)
physics_s: list[float] = []
bare_physics = room.physics


def timed_physics(plan):
    start = time.thread_time()
    result = bare_physics(plan)
    physics_s.append(time.thread_time() - start)
    return result


room.physics = timed_physics
count = [0]


def cycle():
    k = count[0] = count[0] + 1
    for i, (client, node) in enumerate(zip(clients, nodes, strict=True)):
        if (k + i) % 2 == 0:
            target = rest[node] + [0.0, 0.003 * (1 + 0.5 * np.sin(k / 10)), 0.0]
            request(room, client, "drag", seq=k, target_m=target.tolist())
    clock.now += room.run_cycle()
    for client in clients:
        drain(client)


for _ in range(100):
    cycle()
physics_s.clear()
cycle_s = []
for _ in range(CYCLES):
    start = time.thread_time()
    cycle()
    cycle_s.append(time.thread_time() - start)
physics, physics_mean = float(np.median(physics_s)), float(np.mean(physics_s))
print(json.dumps({
    "tree": sys.prefix, "active": int(room.core.active_nodes), "physics_us": physics * 1e6,
    "physics_mean_us": physics_mean * 1e6, "cycle_us": float(np.median(cycle_s)) * 1e6,
    "cycle_mean_us": float(np.mean(cycle_s)) * 1e6, "physics_cores": physics_mean * 250,
}))  # fmt: skip
