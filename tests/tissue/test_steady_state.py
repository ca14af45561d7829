"""A room's steady state allocates nothing of the body's size, and nothing per tick (issue 22).

Drags moved every cycle, advance_ticks of whole cycles on a packed region, and on the whole body
(the banded step, a 12×6×12 room of five): after a warm-up, tracemalloc sees neither growth nor,
at its peak, an array of the active rows; the peak does not grow with the ticks a cycle holds
(docs/performance/engine.md, issue 22).
"""

import tracemalloc

import numpy as np
import pytest

from tissue import box_lattice, lattice_node
from tissue.simulation import Simulation
from tissue.tick_states import TickStates

SHAPE = (20, 8, 20)
GRABS = ((4, 4), (4, 15), (15, 4), (15, 15))
LIFT = np.array([0.0, 0.002, 0.0])
#: Bytes a steady-state cycle may hold above its start at any moment: its small Python objects
#: (a report, a few (3,) vectors, the budget's terms), under a third of one (K, 3) array of
#: the region (before issue 22 a cycle here peaked at 76-101 kB: the guard's copies, numpy's
#: gathers).
PEAK_BYTES = 4096
#: Bytes the cycles may leave held (the drags' new targets, counters): none per cycle.
HELD_BYTES = 1024


#: The whole-body scene: the room of issue 22 (five drags at the default depth on 12×6×12).
WHOLE_SHAPE = (12, 6, 12)
WHOLE_GRABS = ((2, 2), (2, 9), (9, 2), (9, 9), (6, 6))


def _room(shape=SHAPE, grabs=GRABS, depth=3):
    model = box_lattice(shape, neighbours=18)
    sim = Simulation(model, depth=depth)
    nodes = [lattice_node(shape, x, shape[1] - 1, z) for x, z in grabs]
    drags = [sim.add_drag(n, model.node_rest_position[n] + LIFT) for n in nodes]
    rest = model.node_rest_position
    cycle = [0]

    def run_cycle(ticks):
        cycle[0] += 1
        for d, n in zip(drags, nodes, strict=True):
            sim.move_drag(d, rest[n] + LIFT * (1.0 + 0.5 * np.sin(cycle[0] / 10)))
        sim.advance_ticks(ticks, 1e-3)

    return sim, run_cycle


def _traced(run_cycle, ticks, cycles, warm=5):
    """(net bytes held after ``cycles`` cycles, the peak above the start), tracemalloc's, after
    ``warm`` cycles traced first (what replaces untraced objects, e.g. the drags' targets, and
    numba's dispatcher's own: its first ~100 calls in a traced session hold ~30 kB, none after)."""
    tracemalloc.start()
    try:
        for _ in range(warm):
            run_cycle(ticks)
        start, _ = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        for _ in range(cycles):
            run_cycle(ticks)
        end, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return end - start, peak - start


@pytest.fixture(scope="module")
def warm_room():
    sim, run_cycle = _room()
    for ticks in (4, 16) * 10:  # the region built, the kernels compiled, the scratch grown
        run_cycle(ticks)
    assert sim._packed is not None and sim._lingering_count() == 0
    _traced(run_cycle, 4, 100)  # until the interpreter's free lists hold traced objects
    return sim, run_cycle


def test_a_steady_cycle_allocates_nothing_of_the_regions_size(warm_room):
    sim, run_cycle = warm_room
    region_rows = sim._packed.order.size * 3 * 8  # one (K, 3) float64 array, bytes
    held, peak = _traced(run_cycle, 4, 50)
    longer_held, _ = _traced(run_cycle, 4, 150)
    assert region_rows > 3 * PEAK_BYTES  # the bound means something on this scene
    assert held < HELD_BYTES and longer_held < HELD_BYTES
    assert peak < PEAK_BYTES, f"a cycle held {peak} bytes at its peak"


def test_a_cycles_allocations_do_not_grow_with_its_ticks(warm_room):
    _, run_cycle = warm_room
    _, short_peak = _traced(run_cycle, 4, 20)
    _, long_peak = _traced(run_cycle, 16, 20)
    assert long_peak <= short_peak + 512


@pytest.fixture(scope="module")
def warm_whole_body():
    sim, run_cycle = _room(WHOLE_SHAPE, WHOLE_GRABS, depth=10)
    for ticks in (4, 16) * 10:
        run_cycle(ticks)
    assert sim._banded
    _traced(run_cycle, 4, 100)
    return sim, run_cycle


def test_a_steady_whole_body_cycle_allocates_nothing_of_the_bodys_size(warm_whole_body):
    sim, run_cycle = warm_whole_body
    body_rows = sim.model.node_count * 3 * 8  # one (N, 3) float64 array, bytes
    held, peak = _traced(run_cycle, 4, 50, warm=100)
    longer_held, _ = _traced(run_cycle, 4, 150, warm=100)
    assert body_rows > 3 * PEAK_BYTES
    assert held < HELD_BYTES and longer_held < HELD_BYTES
    assert peak < PEAK_BYTES, f"a cycle held {peak} bytes at its peak"
    _, long_peak = _traced(run_cycle, 16, 20, warm=100)
    assert long_peak <= peak + 512


def test_a_whole_body_cycle_that_keeps_a_state_allocates_nothing_of_the_bodys_size(
    warm_whole_body,
):
    sim, run_cycle = warm_whole_body
    keep = TickStates(sim.model)
    keep.want((2,))  # a sample inside the cycle (rooms.core.RoomCore.step_physics)
    advance = sim.advance_ticks
    sim.advance_ticks = lambda ticks, tick_s: advance(ticks, tick_s, keep)
    try:
        body_rows = sim.model.node_count * 3 * 8
        held, peak = _traced(run_cycle, 4, 50, warm=100)
    finally:
        del sim.advance_ticks
    assert body_rows > 3 * PEAK_BYTES
    assert held < HELD_BYTES
    assert peak < PEAK_BYTES, f"a cycle held {peak} bytes at its peak"


def test_a_whole_body_call_with_its_drags_moved_inside_allocates_nothing_per_tick(
    warm_whole_body,
):
    """Simulation.advance_moving (tissue.moving_batch): a room's call of 28 ticks with its
    five drags moved between them holds, at its peak, only small objects (per call, not per
    tick: the same for 8 and 32 ticks), and nothing after."""
    sim, _ = warm_whole_body
    drags = [c.id for c in sim.contacts]
    rest = {c.id: c.target.copy() for c in sim.contacts}
    keep = TickStates(sim.model)
    count = [0]

    def run_call(ticks):
        count[0] += 1
        lift = LIFT * 0.5 * np.sin(count[0] / 10)
        moves = [(1 + (i * ticks) // 6, d, tuple((rest[d] + lift).tolist()))
                 for i, d in enumerate(drags)]  # fmt: skip
        keep.want((ticks // 2,))
        assert sim.advance_moving(ticks, 1e-3, moves, keep) is not None

    for ticks in (8, 32) * 10:
        run_call(ticks)
    body_rows = sim.model.node_count * 3 * 8
    held, peak = _traced(run_call, 8, 50, warm=100)
    _, long_peak = _traced(run_call, 32, 50, warm=100)
    assert body_rows > 3 * PEAK_BYTES
    assert held < HELD_BYTES
    assert peak < PEAK_BYTES, f"a call held {peak} bytes at its peak"
    assert long_peak <= peak + 512
