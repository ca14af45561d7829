"""wire.frames: binary snapshot and delta, and the decoder of any binary frame (SPEC §8)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from protocol_vectors import load_vectors

import wire


@st.composite
def deltas(draw):
    node_total = draw(st.sampled_from([1, 7, 65536, 65537, 200_000]))
    k = draw(st.integers(0, min(node_total, 40)))
    index = np.array(sorted(draw(st.sets(st.integers(0, node_total - 1), min_size=k, max_size=k))))
    position = draw(hnp.arrays(np.float32, (k, 3), elements=st.floats(-5, 5, width=32)))
    return node_total, index.astype(np.uint32), position


@settings(max_examples=60, deadline=None)
@given(deltas(), st.integers(2, 2**32 - 1), st.booleans())
def test_delta_round_trip_full_form(delta, frame_seq, displacement):
    node_total, index, position = delta
    data = wire.encode_delta(
        frame_seq,
        frame_seq - 1,
        77,
        1.25,
        index,
        position,
        node_total=node_total,
        displacement=displacement,
    )
    frame = wire.decode_binary(data)
    assert (frame.kind, frame.frame_seq, frame.base_seq, frame.tick, frame.time_s) == (
        "delta",
        frame_seq,
        frame_seq - 1,
        77,
        1.25,
    )
    assert frame.node_total == node_total and frame.displacement == displacement
    np.testing.assert_array_equal(frame.node_index, index)
    np.testing.assert_array_equal(frame.node_position, position)
    per_node = 14 if node_total <= 65536 else 16
    assert len(data) <= 40 + 4 + per_node * len(index)


@settings(max_examples=60, deadline=None)
@given(deltas())
def test_quantised_error_is_within_the_stated_bound(delta):
    node_total, index, position = delta
    if len(index) == 0:
        return
    box = wire.Box.around(position, margin_m=0.01)
    frame = wire.decode_binary(
        wire.encode_delta(2, 1, 0, 0.0, index, position, node_total=node_total, box=box)
    )
    error = np.abs(frame.node_position.astype(np.float64) - position)
    bound = np.array(box.step) / 2 + np.spacing(np.abs(frame.node_position)).astype(np.float64) / 2
    assert (error <= bound).all()


@settings(max_examples=60, deadline=None)
@given(deltas())
def test_a_delta_quantised_beforehand_is_the_same_bytes(delta):
    node_total, index, position = delta
    box = wire.Box.around(np.vstack([position, np.zeros((1, 3))]), margin_m=0.01)
    step = np.asarray(box.step, np.float32).astype(np.float64)
    minimum = np.asarray(box.minimum, np.float32).astype(np.float64)
    quantised = np.floor((position.astype(np.float64) - minimum) / step + 0.5).astype(np.uint16)
    expected = wire.encode_delta(3, 1, 9, 0.5, index, position, node_total=node_total, box=box)
    got = wire.encode_quantised_delta(
        3, 1, 9, 0.5, index, quantised, node_total=node_total, box=box
    )
    assert got == expected


def test_snapshot_round_trip_and_views():
    position = np.random.default_rng(1).normal(size=(13500, 3)).astype(np.float32)
    frame = wire.decode_binary(wire.encode_snapshot(1, 10, 0.01, position))
    assert frame.kind == "snapshot" and frame.base_seq == 0
    np.testing.assert_array_equal(frame.node_index, np.arange(13500))
    np.testing.assert_array_equal(frame.node_position, position)
    assert not frame.node_position.flags.writeable  # a view of the bytes, not a copy


def test_size_targets_of_the_issue():
    """Quantised: ≤ 10 bytes per moved node; a depth-10 grab (891 nodes) under 10 kB."""
    rng = np.random.default_rng(2)
    index = np.sort(rng.choice(13500, 891, replace=False)).astype(np.uint32)
    position = rng.uniform(0, 0.3, size=(891, 3)).astype(np.float32)
    box = wire.Box.around(position)
    quantised = wire.encode_delta(5, 4, 0, 0.0, index, position, node_total=13500, box=box)
    assert len(quantised) == 64 + 891 * 2 + 2 + 891 * 6 < 10_000
    big = wire.encode_delta(5, 4, 0, 0.0, index, position, node_total=100_000, box=box)
    assert (len(big) - 64) / 891 == 10


def test_apply_to_writes_positions_and_displacements():
    rest = np.zeros((5, 3), dtype=np.float32)
    state = rest.copy()
    moved = np.array([[1.0, 2.0, 3.0]], dtype=np.float32)
    frame = wire.decode_binary(wire.encode_delta(2, 1, 0, 0.0, [3], moved, node_total=5))
    frame.apply_to(state)
    np.testing.assert_array_equal(state[3], moved[0])
    rest += 1
    disp = wire.decode_binary(
        wire.encode_delta(3, 2, 0, 0.0, [1], moved, node_total=5, displacement=True)
    )
    disp.apply_to(state, rest)
    np.testing.assert_array_equal(state[1], moved[0] + 1)
    with pytest.raises(ValueError):
        disp.apply_to(state)


@pytest.mark.parametrize(
    ("call", "code"),
    [
        (
            lambda: wire.encode_delta(2, 1, 0, 0.0, [3, 1], np.zeros((2, 3)), node_total=5),
            "bad_order",
        ),
        (
            lambda: wire.encode_delta(2, 1, 0, 0.0, [5], np.zeros((1, 3)), node_total=5),
            "index_out_of_range",
        ),
        (lambda: wire.encode_delta(2, 1, 0, 0.0, [1], np.zeros((2, 3)), node_total=5), "bad_count"),
        (
            lambda: wire.encode_delta(2, 2, 0, 0.0, [1], np.zeros((1, 3)), node_total=5),
            "bad_sequence",
        ),
        (
            lambda: wire.encode_delta(2, 1, 0, float("inf"), [1], np.zeros((1, 3)), node_total=5),
            "not_finite",
        ),
        (lambda: wire.encode_snapshot(1, 0, 0.0, np.full((2, 3), np.nan)), "not_finite"),
        (lambda: wire.encode_snapshot(1, 0, 0.0, np.full((2, 3), 1e39)), "not_finite"),
        (lambda: wire.encode_snapshot(1, 0, 0.0, np.zeros((0, 3))), "bad_count"),
        (
            lambda: wire.encode_snapshot(
                1, 0, 0.0, np.ones((2, 3)), box=wire.Box((0, 0, 0), (1e-6,) * 3)
            ),
            "bad_value",
        ),
        (
            lambda: wire.encode_snapshot(
                1, 0, 0.0, np.ones((2, 3)), box=wire.Box((0, 0, 0), (0, 1, 1))
            ),
            "bad_value",
        ),
        (lambda: wire.encode_snapshot(1, 2**32, 0.0, np.ones((2, 3))), "bad_value"),
        (
            lambda: wire.encode_quantised_delta(
                2, 1, 0, 0.0, [1], np.zeros((1, 3)), node_total=5, box=wire.Box((0,) * 3, (1,) * 3)
            ),
            "bad_count",  # float values: not quantised
        ),
        (
            lambda: wire.encode_quantised_delta(
                2,
                1,
                0,
                0.0,
                [1, 2],
                np.zeros((1, 3), np.uint16),
                node_total=5,
                box=wire.Box((0,) * 3, (1,) * 3),
            ),
            "bad_count",
        ),
        (
            lambda: wire.encode_quantised_delta(
                2,
                1,
                0,
                0.0,
                [7],
                np.zeros((1, 3), np.uint16),
                node_total=5,
                box=wire.Box((0,) * 3, (1,) * 3),
            ),
            "index_out_of_range",
        ),
    ],
)
def test_encoders_check_their_input(call, code):
    with pytest.raises(wire.ProtocolError) as caught:
        call()
    assert caught.value.code == code


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=120))
def test_random_bytes_raise_only_protocol_error(data):
    try:
        wire.decode_binary(data)
    except wire.ProtocolError as error:
        assert error.code in wire.ERRORS


VALID = [bytes.fromhex(v["hex"]) for v in load_vectors("binary.json")["valid"]]


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(VALID), st.data())
def test_corrupted_frames_raise_only_protocol_error(frame, data):
    data_ = bytearray(frame)
    for _ in range(data.draw(st.integers(1, 4))):
        at = data.draw(st.integers(0, len(data_) - 1))
        data_[at] = data.draw(st.integers(0, 255))
    cut = data.draw(st.integers(0, len(data_)))
    try:
        wire.decode_binary(bytes(data_[:cut]) if data.draw(st.booleans()) else bytes(data_))
    except wire.ProtocolError as error:
        assert error.code in wire.ERRORS
