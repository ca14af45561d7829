"""The engine bench's room cycle (issue 22): a room's physics on the paper's box, and its split.

Five drags at depth 5 on 30×15×30 with 18 neighbours (2,919 active nodes, one packed region
each), moved every cycle, cycles of 4 ticks of 1 ms, as a room of five steps them. Measured in
thread CPU time (the machine is shared: descheduled time is not the code's), medians:

* ``median_s``: one cycle, the drags' moves included;
* ``step_per_node_s``: the bare packed step kernel on the room's region, per active node-step
  ("packed region step per active node-step");
* ``overhead_s``: the cycle less its steps in the bare kernel ("Python overhead per cycle":
  the gather, the guard's budget and the Python around the kernels).

docs/performance/ab_issue22.py measures the same against another tree, alternating.
"""

from __future__ import annotations

import math
import time

import numpy as np

from bench.engine_cases import PAPER_SHAPE

GRABS = ((5, 5), (5, 24), (24, 5), (24, 24), (15, 15))
DEPTH = 5
TICKS = 4
TICK_S = 1e-3
LIFT = np.array([0.0, 0.003, 0.0])
BARE_STEPS = 20


def _thread_median(fn, repeats: int) -> float:
    samples = []
    for _ in range(repeats):
        start = time.thread_time()
        fn()
        samples.append(time.thread_time() - start)
    return float(np.median(samples))


def room_cycle_case(repeats: int) -> dict:
    """The room cycle's case (module docstring), ``repeats`` cycles after 50 of warm-up."""
    import tissue
    from tissue.simulation import Simulation

    model = tissue.box_lattice(PAPER_SHAPE, neighbours=18)
    sim = Simulation(model, depth=DEPTH)
    rest = model.node_rest_position
    nodes = [tissue.lattice_node(PAPER_SHAPE, x, PAPER_SHAPE[1] - 1, z) for x, z in GRABS]
    drags = [sim.add_drag(n, rest[n] + LIFT) for n in nodes]
    count = [0]

    def cycle():
        count[0] += 1
        for drag, node in zip(drags, nodes, strict=True):
            sim.move_drag(drag, rest[node] + LIFT * (1 + 0.5 * np.sin(count[0] / 10)))
        sim.advance_ticks(TICKS, TICK_S)

    for _ in range(50):
        cycle()
    cycle_s = _thread_median(cycle, repeats)
    step_s = _bare_step(sim, max(10, repeats // 5))
    active = sim.active_node_count
    return {
        "name": f"room cycle 30x15x30 n18, {len(GRABS)} drags depth {DEPTH}",
        "kind": "room_cycle",
        "lattice": list(PAPER_SHAPE),
        "neighbours": 18,
        "depth": DEPTH,
        "nodes": model.node_count,
        "active_nodes": active,
        "ticks_per_cycle": TICKS,
        "steps_per_cycle": sim.total_steps // count[0],
        "median_s": cycle_s,
        "step_per_node_s": step_s / active,
        "overhead_s": cycle_s - (sim.total_steps // count[0]) * step_s,
    }


def _bare_step(sim, repeats: int) -> float:
    """One step of the bare packed kernel on ``sim``'s region from its current state, s."""
    from tissue.region import _packed_steps

    region = sim._packed
    contacts = sim.contacts.kernel()
    active = region.order.size
    region.position[...] = sim.state.node_position[region.nodes]
    region.velocity[:active] = sim.state.node_velocity[region.order]
    position, velocity = region.position.copy(), region.velocity.copy()
    energies = np.empty(BARE_STEPS)
    none = (np.zeros((0, 3), np.int32), np.zeros(0, bool), np.zeros((0, 3)))

    def bare():
        region.position[...] = position
        region.velocity[...] = velocity
        _packed_steps(
            region.offset, region.neighbour, region.stiffness, region.rest_length,
            region.inverse_mass, region.mass, region.damping, region.rest_position,
            region.contact_slot, region.load, contacts.contact_force, contacts.contact_target,
            contacts.contact_stiffness, contacts.contact_damping, region.position,
            region.velocity, region.force, TICK_S, BARE_STEPS, math.inf, energies, none[0],
            0.0, 1.0, 0.0, none[1], none[2], np.empty(2), False, False, 0.0, np.zeros(0), 0.0,
            0.0, *region.volume, region.volume_force,
        )  # fmt: skip

    bare()
    return _thread_median(bare, repeats) / BARE_STEPS
