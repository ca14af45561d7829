"""rooms.watch: a view's frames bring every watcher to the view exactly; a coarse view stays
within its threshold while nodes move and is exact once they stop."""

import numpy as np
import pytest
from held import apply_frames

import wire
from rooms.clients import Client
from rooms.config import RoomConfig
from rooms.delta import Quantiser
from rooms.watch import WatchView

N = 60


def _watcher(node_count: int = N) -> Client:
    return Client(1, "o", "observer", RoomConfig(), node_count, 0.0, clock=lambda: 0.0)


def _written(client: Client) -> list[bytes]:
    """Every frame queued for ``client``, written out."""
    frames = []
    for item in list(client.outbox):
        client.written(item)
        frames.append(item)
    return frames


def _scene(seed=7):
    rng = np.random.default_rng(seed)
    rest = rng.uniform(0, 0.1, (N, 3))
    return rng, rest, Quantiser(rest, 0.05)


def test_an_exact_view_brings_every_member_to_the_share_in_one_encoding():
    rng, rest, quantiser = _scene()
    position = rest.copy()
    view = WatchView(quantiser, quantiser.half_step_m, quantiser.shared(0, 0.0, position))
    members = [_watcher() for _ in range(2)]
    members[1].send_state.frame_seq = 3  # another connection history: its numbers differ
    held = [apply_frames([view.snapshot(m)], quantiser.rest32) for m in members]
    for tick in range(1, 15):
        moved = rng.choice(N, 9, replace=False)
        position[moved] += rng.normal(0, 1e-3, (9, 3))
        shared = quantiser.shared(tick, tick * 1e-3, position)
        before = [m.send_state.frame_seq for m in members]
        view.advance(shared)
        view.send(members)
        frames = [_written(m) for m in members]
        decoded = [wire.decode_binary(f[0]) for f in frames]
        for frame, seq in zip(decoded, before, strict=True):
            assert (frame.frame_seq, frame.base_seq) == (seq + 1, seq)
        assert np.array_equal(decoded[0].node_index, decoded[1].node_index)
        for k, member_frames in enumerate(frames):
            held[k] = apply_frames(member_frames, quantiser.rest32, held[k])
            assert np.array_equal(held[k], shared.held)
    assert np.array_equal(view.held, shared.held)
    assert all(m.send_state.held is None for m in members)  # the view holds it


def test_a_coarse_view_is_within_its_threshold_while_moving_and_exact_once_still():
    rng, rest, quantiser = _scene()
    threshold = 50e-6
    position = rest.copy()
    view = WatchView(quantiser, threshold, quantiser.shared(0, 0.0, position))
    coarse = _watcher()
    held = apply_frames([view.snapshot(coarse)], quantiser.rest32)
    sent_coarse, sent_exact = 0, 0
    previous = quantiser.shared(0, 0.0, position)
    for tick in range(1, 40):
        position += rng.normal(0, 2e-5, position.shape)  # every node creeps, mostly below 50 µm
        shared = quantiser.shared(tick, tick * 1e-3, position)
        view.advance(shared)
        view.send([coarse])
        frame = _written(coarse)
        sent_coarse += len(wire.decode_binary(frame[0]).node_index)
        sent_exact += int(np.any(shared.held != previous.held, axis=1).sum())
        previous = shared
        held = apply_frames(frame, quantiser.rest32, held)
        assert np.array_equal(held, view.held)
        bound = threshold + quantiser.half_step_m + 1e-7
        assert np.abs(held - shared.held).max() <= bound
    assert sent_coarse < sent_exact / 3
    assert not np.array_equal(held, shared.held)  # some nodes were left within the threshold
    # The nodes stop: the next share equals the last one, and what is left goes out.
    for tick in (40, 41):
        view.advance(quantiser.shared(tick, tick * 1e-3, position))
        view.send([coarse])
        held = apply_frames(_written(coarse), quantiser.rest32, held)
    assert np.array_equal(held, quantiser.shared(42, 0.042, position).held)


def test_a_watcher_that_missed_sends_gets_every_node_since_or_a_snapshot():
    rng, rest, quantiser = _scene()
    position = rest.copy()
    view = WatchView(quantiser, 20e-6, quantiser.shared(0, 0.0, position))
    steady, late = _watcher(), _watcher()
    held = {c: apply_frames([view.snapshot(c)], quantiser.rest32) for c in (steady, late)}
    for tick in range(1, 13 + view.HISTORY):
        position[rng.choice(N, 5, replace=False)] += rng.normal(0, 1e-4, (5, 3))
        view.advance(quantiser.shared(tick, tick * 1e-3, position))
        clients = [steady, late] if tick in (3, 9) or tick > 9 + view.HISTORY else [steady]
        view.send(clients)
        for client in clients:
            frames = _written(client)
            kinds = [wire.decode_binary(f).kind for f in frames]
            # At tick 9 the late one is 6 states behind: a delta; at 10 + HISTORY, further back
            # than the history: a snapshot; in step again after it.
            first_back = client is late and tick == 10 + view.HISTORY
            assert kinds == (["snapshot"] if first_back else ["delta"])
            held[client] = apply_frames(frames, quantiser.rest32, held[client])
            assert np.array_equal(held[client], view.held)


def test_a_view_outside_the_box_sends_the_full_form_that_holds_the_same():
    _, rest, quantiser = _scene()
    position = rest.copy()
    view = WatchView(quantiser, quantiser.half_step_m, quantiser.shared(0, 0.0, position))
    watcher = _watcher()
    held = apply_frames([view.snapshot(watcher)], quantiser.rest32)
    position[4] += 0.2  # outside the ±5 cm box: this share has no quantised form
    for tick, move in ((1, None), (2, 7), (3, None)):
        if move is not None:
            position[move] += 1e-3  # a node from an in-box share beside one that is not
            position[4] -= 0.2
        view.advance(quantiser.shared(tick, tick * 1e-3, position))
        view.send([watcher])
        frames = _written(watcher)
        held = apply_frames(frames, quantiser.rest32, held)
        assert np.array_equal(held, view.held)
    late = _watcher()
    assert np.array_equal(apply_frames([view.snapshot(late)], quantiser.rest32), view.held)


def test_advancing_to_the_same_share_twice_changes_nothing():
    _, rest, quantiser = _scene()
    shared = quantiser.shared(1, 0.001, rest + 1e-3)
    view = WatchView(quantiser, 0.0, quantiser.shared(0, 0.0, rest))
    view.advance(shared)
    serial = view.serial
    view.advance(shared)
    assert view.serial == serial
    assert view.changed_since(serial).size == 0


@pytest.mark.parametrize("threshold", [-1e-6, float("nan")])
def test_a_bad_threshold_is_refused_by_name(threshold):
    _, rest, quantiser = _scene()
    with pytest.raises(ValueError, match="threshold_m"):
        WatchView(quantiser, threshold, quantiser.shared(0, 0.0, rest))


def test_a_views_delta_renumbered_keeps_its_nodes_and_tick():
    quantiser = Quantiser(np.zeros((5, 3)), 0.05)
    view = WatchView(quantiser, 0.0, quantiser.shared(0, 0.0, np.zeros((5, 3))))
    view.advance(quantiser.shared(9, 0.009, np.full((5, 3), 1e-3)))
    frame = view.delta(np.array([1, 3]))
    again = wire.decode_binary(wire.renumber_frame(frame, 41, 40))
    first = wire.decode_binary(frame)
    assert (again.frame_seq, again.base_seq, again.tick) == (41, 40, 9)
    assert again.node_index.tolist() == first.node_index.tolist() == [1, 3]
    assert np.array_equal(again.node_position, first.node_position)


def test_watchers_joining_at_one_view_state_share_its_snapshot_numbered_each():
    _rng, rest, quantiser = _scene()
    position = rest.copy()
    view = WatchView(quantiser, 5e-5, quantiser.shared(0, 0.0, position))
    first, second = _watcher(), _watcher()
    second.send_state.frame_seq = 4  # another connection history
    frames = [wire.decode_binary(view.snapshot(w)) for w in (first, second)]
    assert [f.frame_seq for f in frames] == [1, 5]
    assert np.array_equal(frames[0].node_position, frames[1].node_position)
    position[3] += 2e-3
    view.advance(quantiser.shared(1, 1e-3, position))
    later = wire.decode_binary(view.snapshot(_watcher()))
    assert later.tick == 1  # the next state's snapshot is its own, not the one kept
    held = apply_frames([view.snapshot(_watcher())], quantiser.rest32)
    assert np.array_equal(held, view.held)


def test_a_watcher_in_step_gets_no_frame_while_nothing_changes_and_a_delta_after_any_wait():
    rng, rest, quantiser = _scene()
    position = rest.copy()
    view = WatchView(quantiser, 5e-5, quantiser.shared(0, 0.0, position))
    watcher = _watcher()
    held = apply_frames([view.snapshot(watcher)], quantiser.rest32)
    kinds = []
    # Shares that move nothing (a room filling with a class steps and sends while at rest),
    # for longer than the history, then one that moves a node.
    for tick in range(1, view.HISTORY + 10):
        if tick == view.HISTORY + 9:
            position[rng.choice(N, 3, replace=False)] += 1e-3
        view.advance(quantiser.shared(tick, tick * 1e-3, position))
        view.send([watcher])
        frames = _written(watcher)
        kinds.append([wire.decode_binary(f).kind for f in frames])
        held = apply_frames(frames, quantiser.rest32, held)
    # Its two frames after the snapshot (FRAMES_AFTER_SNAPSHOT), none while it holds the
    # state, then a delta on the frame it holds, not a snapshot.
    assert kinds == [["delta"]] * 2 + [[]] * (view.HISTORY + 6) + [["delta"]]
    assert np.array_equal(held, view.held)
    assert not np.array_equal(held, quantiser.rest32)
