"""Session 30's room figure for the physics thread (engine.md, #22 items 2-3), A/B.

A 12×6×12 lattice room (864 nodes, 18 neighbours, the room's defaults: depth 10, 1 kHz
physics, 250 Hz cycles, 30 Hz sends) of 5 trainees, each grabbing a top-face node and dragging
it at 125 Hz (every other 4 ms cycle), driven in line by Room.run_cycle with a fake clock.
Prints one JSON line of medians of thread CPU time: ``physics_us`` per cycle (Room.physics,
what the room loop's worker thread runs: the ticks, the reaction forces, the share on send
cycles), ``hash_us`` (RoomCore.state_hash, once per cycle after the run), ``cycle_us``
(the whole cycle in line), and ``sample_us`` (the assessor's sample, Assessor.sample, per
call: a sample of the five drags every 10 ticks, inside ``physics_us``). Run with either
tree's venv, or with PYTHONPATH set to a baseline worktree (helper-common.md), alternating
(this script, from the baseline's directory, times either tree); ``--profile N`` prints
cProfile's top N of the physics calls instead.
"""

import cProfile
import json
import pstats
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path.cwd() / "tests" / "rooms"))
from driver import FakeClock, drain, join, request

from rooms import Room, RoomConfig, lattice_source

SHAPE = (12, 6, 12)
GRABS = ((2, 2), (2, 9), (9, 2), (9, 9), (6, 6))
args = sys.argv[1:]
PROFILE = 0
if "--profile" in args:
    at = args.index("--profile")
    PROFILE = int(args[at + 1])
    del args[at : at + 2]
CYCLES = int(args[0]) if args else 1000

clock = FakeClock()
room = Room("r1", lattice_source(SHAPE), RoomConfig(), clock=clock)
rest = room.source.model.node_rest_position
nodes = [int(np.ravel_multi_index((x, SHAPE[1] - 1, z), SHAPE)) for x, z in GRABS]
clients = [join(room, f"u{i}") for i in range(5)]
for client, node in zip(clients, nodes, strict=True):
    request(room, client, "grab", node=node)
physics_s: list[float] = []
bare_physics = room.physics
profiler = cProfile.Profile(time.thread_time) if PROFILE else None


def timed_physics(plan):
    start = time.thread_time()
    if profiler is not None and measuring[0]:
        result = profiler.runcall(bare_physics, plan)
    else:
        result = bare_physics(plan)
    physics_s.append(time.thread_time() - start)
    return result


room.physics = timed_physics
sample_s: list[float] = []
assessor = room.core.assessor
bare_sample = assessor.sample


def timed_sample(*args):
    start = time.thread_time()
    bare_sample(*args)
    sample_s.append(time.thread_time() - start)


assessor.sample = timed_sample
count = [0]
measuring = [False]


def cycle():
    k = count[0] = count[0] + 1
    for i, (client, node) in enumerate(zip(clients, nodes, strict=True)):
        if (k + i) % 2 == 0:
            target = rest[node] + [0.0, 0.003 * (1 + 0.5 * np.sin(k / 10)), 0.0]
            request(room, client, "drag", seq=k, target_m=target.tolist())
    clock.now += room.run_cycle()
    for client in clients:
        drain(client)


for _ in range(200):
    cycle()
physics_s.clear()
sample_s.clear()
measuring[0] = True
cycle_s, hash_s = [], []
for _ in range(CYCLES):
    start = time.thread_time()
    cycle()
    cycle_s.append(time.thread_time() - start)
    start = time.thread_time()
    room.core.state_hash()
    hash_s.append(time.thread_time() - start)
if profiler is not None:
    pstats.Stats(profiler).sort_stats("tottime").print_stats(PROFILE)
    pstats.Stats(profiler).sort_stats("cumulative").print_stats(PROFILE)
print(json.dumps({
    "tree": str(Path(sys.modules["tissue"].__file__).parents[2]),
    "active": int(room.core.active_nodes),
    "physics_us": float(np.median(physics_s)) * 1e6,
    "physics_mean_us": float(np.mean(physics_s)) * 1e6,
    "hash_us": float(np.median(hash_s)) * 1e6,
    "cycle_us": float(np.median(cycle_s)) * 1e6,
    "physics_cores": float(np.mean(physics_s)) * 250,
    "sample_us": float(np.median(sample_s)) * 1e6,
    "samples": len(sample_s),
}))  # fmt: skip
