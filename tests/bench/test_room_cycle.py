"""bench.room_cycle: the room cycle's case and its split into steps and overhead."""

import pytest

from bench.room_cycle import room_cycle_case


def test_the_room_cycle_splits_into_its_steps_and_their_overhead():
    case = room_cycle_case(repeats=5)
    assert case["kind"] == "room_cycle" and case["active_nodes"] == 2919
    assert case["steps_per_cycle"] == 4  # one step per 1 ms tick at this body's stable step
    assert case["median_s"] > 0 and case["step_per_node_s"] > 0
    steps_s = case["steps_per_cycle"] * case["step_per_node_s"] * case["active_nodes"]
    assert case["overhead_s"] == pytest.approx(case["median_s"] - steps_s, rel=1e-9, abs=1e-12)
