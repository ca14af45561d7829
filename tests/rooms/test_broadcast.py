"""rooms.broadcast: the joins of one state share one snapshot, each numbered as its own."""

import numpy as np
from driver import FakeClock, drain, join, make_room, request, run, top_node

import wire


def _snapshot(client) -> wire.StateFrame:
    (frame,) = [m for m in drain(client) if isinstance(m, wire.StateFrame) and m.kind == "snapshot"]
    return frame


def test_clients_joining_at_one_state_get_the_same_snapshot_numbered_for_each():
    clock = FakeClock()
    room = make_room(clock)
    ana = join(room, "ana")
    request(room, ana, "grab", node=top_node())
    request(room, ana, "drag", seq=8, target_m=[0.02, 0.03, 0.02])
    run(room, clock, 0.3)
    first = _snapshot(ana)
    ana.send_state.ack(first.frame_seq)  # ana's numbering moves on; the joiners' starts at 1
    bo, cleo = join(room, "bo"), join(room, "cleo")
    shown, again = _snapshot(bo), _snapshot(cleo)
    assert shown.tick == again.tick == room.latest.tick > first.tick
    np.testing.assert_array_equal(shown.node_position, again.node_position)
    assert np.abs(shown.node_position).max() > 0  # the pulled state, not the rest
    assert (shown.frame_seq, shown.base_seq) == (again.frame_seq, again.base_seq) == (1, 0)
    run(room, clock, 0.2)  # and each goes on with deltas on its own numbering
    assert any(isinstance(m, wire.StateFrame) and m.kind == "delta" for m in drain(cleo))
