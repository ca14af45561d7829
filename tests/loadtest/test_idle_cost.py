"""loadtest.idle_cost: idle rooms measured once every one of them has come to rest."""

import asyncio

from loadtest.idle_cost import measure


def test_idle_rooms_are_measured_after_they_come_to_rest():
    figures = asyncio.run(measure(1.0, 2))
    assert figures["rooms"] == 2 and figures["users_per_room"] == 5
    assert 0 < figures["loop_cores_per_room"] <= figures["process_cores_per_room"]
    # every trainee's pings are answered, and an idle room answers them without a cycle
    assert figures["pongs_per_room_per_s"] > 0 and figures["cycles_per_room_per_s"] == 0
