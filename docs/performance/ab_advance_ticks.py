"""A/B of the engine's hot paths; run with either tree's venv.

Prints one JSON line of medians (µs per step, ms per cycle).
"""

import json
import time

import numpy as np

from tissue import box_lattice, lattice_node, top_centre_node
from tissue.simulation import Simulation

SHAPE = (30, 15, 30)
model = box_lattice(SHAPE, neighbours=18)
top = top_centre_node(SHAPE)
lift = np.array([0.0, 0.003, 0.0])
new = hasattr(Simulation, "advance_ticks")


def timed(fn, repeats):
    samples = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t)
    return float(np.median(samples))


def batch(sim, steps, dt):
    if not new:
        sim._refresh_topology()
    return lambda: sim._run_batch(steps, dt)


out = {}
region = Simulation(model, depth=10, guard=False, whole_body_fraction=None)
region.add_drag(top, model.node_rest_position[top] + lift)
region.step(region.max_dt)
dt = region.max_dt
run = batch(region, 50, dt)
run()
out["region_step_us"] = timed(run, 40) / 50 * 1e6
whole = Simulation(model, depth=10, guard=False)
whole.add_drag(top, model.node_rest_position[top] + lift)
whole.step(whole.max_dt)
run = batch(whole, 10, dt)
run()
out["banded_step_us"] = timed(run, 40) / 10 * 1e6
room = Simulation(model, depth=5)
nodes = [lattice_node(SHAPE, x, 14, z) for x, z in ((5, 5), (5, 24), (24, 5), (24, 24), (15, 15))]
drags = [room.add_drag(n, model.node_rest_position[n] + lift) for n in nodes]
cycle = [0]


def room_cycle():
    k = cycle[0]
    cycle[0] += 1
    for d, n in zip(drags, nodes, strict=True):
        room.move_drag(d, model.node_rest_position[n] + lift * (1 + 0.5 * np.sin(k / 10)))
    if new:
        room.advance_ticks(4, 1e-3)
    else:
        room.advance(0.004)


for _ in range(20):
    room_cycle()
out["room_cycle_ms"] = timed(room_cycle, 150) * 1e3
out["room_active"] = room.active_node_count
print(json.dumps({"tree": "new" if new else "main", **out}))
