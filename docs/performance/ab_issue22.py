"""Issue 22's engine figures, A/B; run with either tree's venv, alternating (engine.md, #22).

The paper box (30×15×30, 18 neighbours) with a room's physics: five drags at depth 5 moved every
cycle, cycles of 4 ticks of 1 ms (``advance_ticks(4, 1e-3)``). Prints one JSON line of medians:

* ``cycle_us``: one cycle, the drags' moves included (CPU time of this thread: the machine is
  shared, and descheduled time is not the code's);
* ``step_ns_per_node``: the bare packed step kernel (tissue.region._packed_steps on the room's
  region, 20 steps a call), per active node-step;
* ``overhead_us``: the cycle less its steps in the bare kernel: the Python and numpy around it.
"""

import inspect
import json
import math
import sys
import time

import numpy as np

from tissue import box_lattice, lattice_node
from tissue.region import _packed_steps
from tissue.simulation import Simulation

SHAPE = (30, 15, 30)
ROUNDS = int(sys.argv[1]) if len(sys.argv) > 1 else 200
model = box_lattice(SHAPE, neighbours=18)
lift = np.array([0.0, 0.003, 0.0])
sim = Simulation(model, depth=5)
nodes = [lattice_node(SHAPE, x, 14, z) for x, z in ((5, 5), (5, 24), (24, 5), (24, 24), (15, 15))]
drags = [sim.add_drag(n, model.node_rest_position[n] + lift) for n in nodes]
cycle_count = [0]


def cycle():
    k = cycle_count[0]
    cycle_count[0] += 1
    for d, n in zip(drags, nodes, strict=True):
        sim.move_drag(d, model.node_rest_position[n] + lift * (1 + 0.5 * np.sin(k / 10)))
    sim.advance_ticks(4, 1e-3)


def cpu(fn, repeats):
    samples = []
    for _ in range(repeats):
        t = time.thread_time()
        fn()
        samples.append(time.thread_time() - t)
    return float(np.median(samples))


for _ in range(50):
    cycle()
cycle_s = cpu(cycle, ROUNDS)
region = sim._packed
contacts = sim.contacts.kernel()
steps = 20
energies = np.empty(steps)
plan = type(
    "P", (), {"t": np.zeros((0, 3), np.int32), "s": np.zeros(0, bool), "f": np.zeros((0, 3))}
)
active = region.order.size
# This tree's kernel may take the guard's budget reset (issue 22): none here.
takes_budget = "budget_terms" in inspect.signature(_packed_steps.py_func).parameters
budget = (np.empty(2), False, False, 0.0, np.zeros(0), 0.0, 0.0) if takes_budget else ()
# And the volume term's arrays (tissue.volume), empty for this model.
takes_volume = "volume_rest" in inspect.signature(_packed_steps.py_func).parameters
volume = (*region.volume, region.volume_force) if takes_volume else ()
region.position[...] = sim.state.node_position[region.nodes]
region.velocity[:active] = sim.state.node_velocity[region.order]
position, velocity = region.position.copy(), region.velocity.copy()


def bare():
    region.position[...] = position
    region.velocity[...] = velocity
    _packed_steps(
        region.offset, region.neighbour, region.stiffness, region.rest_length,
        region.inverse_mass, region.mass, region.damping, region.rest_position,
        region.contact_slot, region.load, contacts.contact_force, contacts.contact_target,
        contacts.contact_stiffness, contacts.contact_damping, region.position, region.velocity,
        region.force, 1e-3, steps, math.inf, energies, plan.t, 0.0, 1.0, 0.0, plan.s, plan.f,
        *budget, *volume,
    )  # fmt: skip


bare()
step_s = cpu(bare, max(20, ROUNDS // 5)) / steps
print(json.dumps({
    "tree": sys.prefix, "active": int(active), "cycle_us": cycle_s * 1e6,
    "step_ns_per_node": step_s / active * 1e9, "overhead_us": (cycle_s - 4 * step_s) * 1e6,
}))  # fmt: skip
