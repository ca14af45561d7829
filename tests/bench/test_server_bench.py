"""bench.server_bench: the load generator's frame reader agrees with the codec."""

import numpy as np
import pytest

import wire
from bench.server_bench import peek_node


def frames():
    rng = np.random.default_rng(0)
    value = rng.uniform(-0.01, 0.01, (200, 3)).astype(np.float32)
    box = wire.Box.around(value, margin_m=0.01)
    index = np.sort(rng.choice(200, 40, replace=False)).astype(np.uint32)
    yield wire.encode_snapshot(1, 0, 0.0, value, displacement=True)
    yield wire.encode_snapshot(1, 0, 0.0, value, box=box, displacement=True)
    for total in (200, 70_000):  # u16 and u32 indices
        for frame_box in (None, box):
            yield wire.encode_delta(
                3, 1, 5, 0.1, index, value[index], node_total=total, box=frame_box,
                displacement=True,
            )  # fmt: skip


@pytest.mark.parametrize("data", list(frames()))
def test_peek_node_reads_what_the_codec_decodes(data):
    frame = wire.decode_binary(data)
    carried = dict(zip(frame.node_index.tolist(), frame.node_position, strict=True))
    for node in (0, 7, 57, 120, 199):
        frame_seq, value = peek_node(data, node)
        assert frame_seq == frame.frame_seq
        if node in carried:
            np.testing.assert_array_equal(value, carried[node])
        else:
            assert value is None
