"""rooms.delta: the held state equals what the decoder gives; skipped frames stay exact."""

import numpy as np
from held import apply_frames

import rooms.delta as delta_module
import wire
from rooms.delta import Quantiser, SendState


def test_held_is_exactly_what_the_decoder_gives():
    rng = np.random.default_rng(1)
    rest = rng.uniform(0, 0.1, (50, 3))
    quantiser = Quantiser(rest, 0.05)
    state = SendState(50, quantiser.half_step_m)
    position = rest.copy()
    frames = [state.snapshot(quantiser.shared(0, 0.0, position))]
    for tick in range(1, 20):
        moved = rng.choice(50, 7, replace=False)
        position[moved] += rng.normal(0, 1e-3, (7, 3))
        frames.append(state.delta(quantiser.shared(tick, tick * 1e-3, position)))
        state.ack(state.frame_seq - 1)  # acks lag one frame behind
    assert np.array_equal(apply_frames(frames, quantiser.rest32), state.held)
    bound = state.threshold + quantiser.half_step_m + 1e-8
    assert np.abs(state.held - position).max() <= bound


def test_a_client_that_holds_only_the_base_is_exact_too():
    rest = np.zeros((10, 3))
    quantiser = Quantiser(rest, 0.05)
    state = SendState(10, 0.0)
    position = rest.copy()
    frames = [state.snapshot(quantiser.shared(0, 0.0, position))]
    position[3] = 0.01
    frames.append(state.delta(quantiser.shared(1, 0.001, position)))  # node 3 moves away
    position[3] = 0.0
    last = state.delta(quantiser.shared(2, 0.002, position))  # and back: still carried
    assert 3 in wire.decode_binary(last).node_index
    assert np.array_equal(apply_frames([frames[0], last], quantiser.rest32), state.held)


def test_outside_the_box_goes_out_in_full_form():
    rest = np.zeros((4, 3))
    quantiser = Quantiser(rest, 0.01)
    shared = quantiser.shared(0, 0.0, rest + 0.5)
    assert shared.box is None
    state = SendState(4, 0.0)
    frame = wire.decode_binary(state.snapshot(shared))
    assert frame.box is None and np.allclose(frame.node_position, 0.5)


def test_ack_gives_a_round_trip_and_ignores_unknown_frames():
    quantiser = Quantiser(np.zeros((3, 3)), 0.05)
    now = [10.0]
    state = SendState(3, 0.0, clock=lambda: now[0])
    state.snapshot(quantiser.shared(0, 0.0, np.zeros((3, 3))))
    now[0] = 10.25
    assert state.ack(5) is None and state.acked == 0
    assert state.ack(1) == 0.25 and state.frame_lag == 0 and state.last_rtt_s == 0.25


def test_without_a_clock_acks_are_not_timed():
    quantiser = Quantiser(np.zeros((3, 3)), 0.05)
    state = SendState(3, 0.0)
    state.snapshot(quantiser.shared(0, 0.0, np.zeros((3, 3))))
    assert state.ack(1) is None and state.acked == 1 and state.last_rtt_s is None


def test_comparing_only_changed_nodes_sends_the_same_deltas_as_comparing_all():
    rng = np.random.default_rng(11)
    rest = rng.uniform(0, 0.1, (300, 3))
    quantiser = Quantiser(rest, 0.05)
    full, partial = SendState(300, 1e-5), SendState(300, 1e-5)
    position = rest.copy()
    shared = quantiser.shared(0, 0.0, position)
    full.snapshot(shared)
    partial.snapshot(shared)
    for tick in range(1, 40):
        moving = rng.choice(300, 20, replace=False)
        position[moving] += rng.normal(0, 2e-5, (20, 3))  # some below the threshold
        shared = quantiser.shared(tick, tick * 1e-3, position)
        if tick % 3 == 0:
            continue  # both clients skip this send: partial must still catch up
        a = wire.decode_binary(full.delta(shared))
        b = wire.decode_binary(partial.delta(shared, quantiser.changed_since(partial.last_serial)))
        np.testing.assert_array_equal(a.node_index, b.node_index)
        np.testing.assert_array_equal(a.node_position, b.node_position)
    assert quantiser.changed_since(0) is None  # the first share has no previous one to diff
    assert quantiser.changed_since(shared.serial).size == 0


def _nodes(frame: bytes) -> list[int]:
    return wire.decode_binary(frame).node_index.tolist()


def test_a_delta_carries_every_node_of_the_unacked_frames_until_their_acks():
    quantiser = Quantiser(np.zeros((10, 3)), 0.05)
    state = SendState(10, 0.0, max_history=3)
    position = np.zeros((10, 3))
    state.snapshot(quantiser.shared(0, 0.0, position))  # frame 1
    position[2] = 0.001
    assert _nodes(state.delta(quantiser.shared(1, 0.001, position))) == [2]  # frame 2
    position[5] = 0.001
    assert _nodes(state.delta(quantiser.shared(2, 0.002, position))) == [2, 5]  # frame 3
    state.ack(2)
    assert _nodes(state.delta(quantiser.shared(3, 0.003, position))) == [2, 5]  # 3 unacked
    state.ack(4)
    assert _nodes(state.delta(quantiser.shared(4, 0.004, position))) == []  # frame 5
    # A client that stops acking: every delta carries what the frames since its ack carried.
    for tick, node in ((5, 1), (6, 3), (7, 7), (8, 8)):
        position[node] = 0.002
        state.delta(quantiser.shared(tick, tick * 1e-3, position))  # frames 6..9
    assert _nodes(state.delta(quantiser.shared(9, 0.009, position))) == [1, 3, 7, 8]
    state.ack(8)  # frames 9 and 10 (past the history's 3) still owe all four
    assert _nodes(state.delta(quantiser.shared(10, 0.010, position))) == [1, 3, 7, 8]
    state.ack(state.frame_seq)
    assert _nodes(state.delta(quantiser.shared(11, 0.011, position))) == []


def _lockstep_frames(monkeypatch, reuse: bool) -> tuple[list[list[bytes]], list[bytes]]:
    """Three clients' frames over 30 shares, and what each holds at the end (its bytes): two
    ack every frame (in step), the third only every third; with ``reuse`` off, each delta is
    made on its own."""
    find, found = delta_module._MadeDeltas.find, []

    def counted(*args):
        made = find(*args) if reuse else None
        found.append(made is not None)
        return made

    monkeypatch.setattr(delta_module._MadeDeltas, "find", counted)
    rng = np.random.default_rng(5)
    rest = rng.uniform(0, 0.1, (300, 3))
    quantiser = Quantiser(rest, 0.05)
    states = [SendState(300, 1e-5) for _ in range(3)]
    states[1].frame_seq = 7  # its numbers are its own
    position = rest.copy()
    shared = quantiser.shared(0, 0.0, position)
    frames: list[list[bytes]] = [[state.snapshot(shared)] for state in states]
    for tick in range(1, 30):
        moving = rng.choice(300, 25, replace=False)
        position[moving] += rng.normal(0, 3e-5, (25, 3))
        shared = quantiser.shared(tick, tick * 1e-3, position)
        for k, state in enumerate(states):
            frames[k].append(state.delta(shared, quantiser.changed_since(state.last_serial)))
            if k < 2 or tick % 3 == 0:
                state.ack(state.frame_seq)
    assert (sum(found) >= 29) if reuse else not any(found)  # the second client: every share
    return frames, [state.held.tobytes() for state in states]


def test_clients_in_step_get_the_bytes_of_deltas_made_each_on_its_own(monkeypatch):
    reused, reused_held = _lockstep_frames(monkeypatch, reuse=True)
    made, made_held = _lockstep_frames(monkeypatch, reuse=False)
    assert reused == made
    assert reused_held == made_held  # bit for bit
    first, second = (wire.decode_binary(f) for f in (reused[0][-1], reused[1][-1]))
    assert second.frame_seq == first.frame_seq + 7 and len(first.node_index) > 20
    np.testing.assert_array_equal(first.node_position, second.node_position)


def test_changed_since_answers_as_before_when_asked_again():
    rng = np.random.default_rng(9)
    rest = rng.uniform(0, 0.1, (60, 3))
    quantiser, fresh = Quantiser(rest, 0.05), Quantiser(rest, 0.05)
    position = rest.copy()
    for tick in range(12):
        moving = rng.choice(60, 9, replace=False)
        position[moving] += rng.normal(0, 2e-4, (9, 3))
        quantiser.shared(tick, tick * 1e-3, position)
        fresh.shared(tick, tick * 1e-3, position)
        for serial in rng.integers(0, tick + 2, 6):  # asked again, and after a new share
            got, expected = quantiser.changed_since(int(serial)), fresh._changes_after(int(serial))
            if int(serial) + 1 < fresh._changes[0][0]:
                expected = None
            assert (got is None) == (expected is None)
            if got is not None:
                np.testing.assert_array_equal(got, expected)
