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


def test_a_filling_class_costs_no_frame_to_watchers_in_step_and_all_end_on_the_last_tick():
    clock = FakeClock()
    room = make_room(clock)
    ana = join(room, "ana")
    run(room, clock, 0.5)  # the box at rest, the room idle
    frames: dict[str, list[wire.StateFrame]] = {}
    clients = {"ana": ana}

    def written(_room) -> None:
        for name, client in clients.items():
            got = [m for m in drain(client) if isinstance(m, wire.StateFrame)]
            frames.setdefault(name, []).extend(got)

    # A class joins one by one, a join every 20 ms, more often than the room sends (each one
    # a change: the room runs).
    for k in range(20):
        clients[f"obs{k}"] = join(room, f"obs{k}", role="observer")
        run(room, clock, 0.02, each_cycle=written)
    sends_while_filling = len(frames["ana"])
    while_filling = [f.kind for f in frames["obs0"]]
    for _ in range(1000):  # until it idles, as its runner (web.room_loop) would stop there
        if room.idle:
            break
        clock.now += room.run_cycle()
        written(room)
    assert room.idle
    # The first observer: its snapshot and its two frames after it, then none while it held
    # the state (a frame every send before); the sends once the room could idle reach it.
    assert sends_while_filling >= 12
    assert while_filling == ["snapshot", "delta", "delta"]
    last_tick = frames["ana"][-1].tick
    assert last_tick == room.latest.tick
    assert all(frames[name][-1].tick == last_tick for name in clients)
