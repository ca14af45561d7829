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


def _numpy_share(quantiser, position, previous_held):
    """The numpy form Quantiser.shared replaced: (value, held, quantised or None, changed)."""
    value = (position - quantiser.rest).astype(np.float32)
    q = np.floor((value.astype(np.float64) - quantiser._min) / quantiser._step + 0.5)
    if q.min(initial=0) < 0 or q.max(initial=0) > 65535:
        value_hat, quantised = value, None
    else:
        value_hat = (quantiser._min + q * quantiser._step).astype(np.float32)
        quantised = q.astype(np.uint16)
    held = quantiser.rest32 + value_hat
    changed = None
    if previous_held is not None:
        changed = np.flatnonzero(np.any(held != previous_held, axis=1))
    return value, held, quantised, changed


def test_shares_are_the_numpy_forms_bytes_inside_and_outside_the_box():
    rng = np.random.default_rng(3)
    rest = rng.random((500, 3)) * 0.03
    quantiser = Quantiser(rest, 0.01)
    previous = None
    for scale in (1e-4, 1e-3, 0.02, 1e-4):  # the third leaves the ±1 cm box
        position = rest + rng.normal(0.0, scale, rest.shape)
        position[::7] = rest[::7]  # some nodes at rest: unchanged between shares
        expected = _numpy_share(quantiser, position, previous)
        shared = quantiser.shared(1, 0.001, position)
        np.testing.assert_array_equal(shared.value, expected[0])
        np.testing.assert_array_equal(shared.held, expected[1])
        assert (shared.box is None) == (expected[2] is None) == (scale == 0.02)
        if expected[2] is not None:
            np.testing.assert_array_equal(shared.quantised, expected[2])
        if previous is None:
            assert quantiser._changes[-1][1] is None  # nothing to compare the first with
        else:
            np.testing.assert_array_equal(quantiser._changes[-1][1], expected[3])
        previous = expected[1]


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


def test_the_kernels_of_a_reused_delta_are_numpys_forms():
    rng = np.random.default_rng(8)
    source = rng.normal(0, 1, (40, 3)).astype(np.float32)
    for rows in (np.array([], np.uint32), np.array([0, 7, 39], np.uint32), np.arange(40)):
        target, expected = (rng.normal(0, 1, (40, 3)).astype(np.float32),) * 2
        target, expected = target.copy(), target.copy()
        delta_module._copy_rows(target, source, rows)
        expected[rows] = source[rows]
        assert target.tobytes() == expected.tobytes()
    same = source.copy()
    cases = [same, source + 1e-7, np.where(source > 0, source, np.float32(np.nan))]
    signed = source.copy()
    signed[3, 1], same[3, 1] = np.float32(-0.0), np.float32(0.0)
    cases += [signed, source[:39]]
    for other in cases:
        assert delta_module._same_values(same, other) == np.array_equal(same, other)
    nan = np.full((4, 3), np.nan, np.float32)
    assert not delta_module._same_values(nan, nan.copy())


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
