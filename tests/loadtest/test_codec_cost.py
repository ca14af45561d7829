"""loadtest.codec_cost: a CPU time per call for each of the codec's hot operations."""

from __future__ import annotations

from loadtest.codec_cost import codec_costs, cpu_us


def test_cpu_us_is_the_median_of_its_rounds_per_call():
    calls = []
    assert cpu_us(lambda: calls.append(1), repeats=20, rounds=3) >= 0.0
    assert len(calls) == 2 + 20 * 3  # a tenth to warm up, then every round


def test_every_hot_operation_is_timed():
    figures = codec_costs(repeats=10)
    assert set(figures) == {"decode_drag_us", "decode_ping_us", "encode_pong_us",
                            "encode_force_us", "encode_delta_700_us"}  # fmt: skip
    assert all(value >= 0.0 for value in figures.values())
