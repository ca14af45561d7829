"""Drags moved inside one compiled call (tissue.moving_batch, Simulation.advance_moving): bit
for bit the advance split at each move, the states it keeps included; a rejected step or a
scene it does not cover leaves everything as it was."""

import numpy as np
import pytest

from tissue import box_lattice, lattice_node
from tissue.simulation import Simulation
from tissue.tick_states import TickStates

SHAPE = (12, 6, 12)
GRABS = ((2, 2), (2, 9), (9, 2), (9, 9), (6, 6))
TICK_S = 1e-3


def _room(depth=5):
    model = box_lattice(SHAPE, neighbours=18)
    sim = Simulation(model, depth=depth)
    nodes = [lattice_node(SHAPE, x, SHAPE[1] - 1, z) for x, z in GRABS]
    rest = model.node_rest_position
    drags = [sim.add_drag(n, rest[n] + [0.0, 0.002, 0.0]) for n in nodes]
    for _ in range(30):
        sim.advance_ticks(4, TICK_S)
    return sim, drags, [rest[n] for n in nodes]


def _moves(call, drags, rests, ticks):
    """Five drags at ticks spread over the call (two at one tick), in tick order."""
    at = sorted({1 + (7 * i + call) % (ticks - 1) for i in range(4)})
    moves = []
    for i, (drag, rest) in enumerate(zip(drags, rests, strict=True)):
        lift = 0.002 * (1.0 + 0.5 * np.sin(call / 3 + i))
        target = rest + np.array([0.0, lift, 0.0])
        moves.append((at[min(i, len(at) - 1)], drag, tuple(target.tolist())))
    return sorted(moves, key=lambda m: m[0])


def _split(sim, ticks, moves, marks):
    """The same call as advance_ticks split at each move; the live states at ``marks``."""
    kept, tick = {}, 0
    stops = sorted({m[0] for m in moves} | set(marks) | {ticks})
    for stop in stops:
        sim.advance_ticks(stop - tick, TICK_S)
        tick = stop
        if stop in marks:
            kept[stop] = (sim.state.node_position.copy(), sim.state.node_velocity.copy())
        for at, drag, target in moves:
            if at == stop:
                sim.move_drag(drag, target)
    return kept


@pytest.mark.parametrize("ticks", [5, 28])
def test_one_call_is_the_split_advance_bit_for_bit(ticks):
    one, drags, rests = _room()
    split, _, _ = _room()
    assert one.state_hash() == split.state_hash() and one._banded
    keep = TickStates(one.model)
    for call in range(12):
        moves = _moves(call, drags, rests, ticks)
        marks = [m for m in (3, 10, 20) if m < ticks]
        keep.want(marks)
        report = one.advance_moving(ticks, TICK_S, moves, keep)
        assert report is not None  # the one call took it
        live = _split(split, ticks, moves, marks)
        assert one.state_hash() == split.state_hash()
        for index, mark in enumerate(marks):
            position, velocity = live[mark]
            assert np.array_equal(keep.states[index].node_position, position)
            assert np.array_equal(keep.states[index].node_velocity, velocity)
            assert keep.states[index].time == one._tick_time(one._ticks - ticks + mark)
        assert report.steps == ticks and report.active_nodes == one.active_node_count
        for drag, target in {m[1]: m[2] for m in moves}.items():
            assert one.contacts.get(drag).target.tolist() == list(target)


def test_a_rejected_step_leaves_the_call_undone():
    sim, drags, rests = _room()
    before = sim.state_hash()
    targets = sim.contacts.kernel().contact_target.copy()
    sim._budget.growth = -1e12  # every new budget's limit below any energy
    assert sim.advance_moving(10, TICK_S, _moves(0, drags, rests, 10)) is None
    sim._budget.growth = type(sim._budget)().growth
    assert sim.state_hash() == before
    assert np.array_equal(sim.contacts.kernel().contact_target, targets)


def test_a_region_is_not_its_path():
    sim, drags, rests = _room(depth=2)  # five small regions, packed
    assert not sim._banded
    before = sim.state_hash()
    assert sim.advance_moving(10, TICK_S, _moves(0, drags, rests, 10)) is None
    assert sim.state_hash() == before


def test_moves_outside_the_call_are_refused():
    sim, drags, rests = _room()
    with pytest.raises(ValueError, match="moves"):
        sim.advance_moving(10, TICK_S, [(10, drags[0], tuple(rests[0].tolist()))])
