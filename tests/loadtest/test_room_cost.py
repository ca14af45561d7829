"""loadtest.room_cost: a room of 5 dragging trainees measured in one process."""

import asyncio

from loadtest.room_cost import measure


def test_a_dragging_room_is_measured_with_its_frames_and_cpu():
    figures = asyncio.run(measure(1.0, warm_s=1.0))
    assert figures["ticks"] > 0 and figures["frames_per_s"] > 0  # each frame acked
    assert 0 < figures["loop_cores"] <= figures["process_cores"]
    assert set(figures) >= {"dropped_debt", "load_average_1min"}
