"""Observers in processes of their own: counted like this process's clients."""

from __future__ import annotations

import asyncio
import time

from loadtest import LoadConfig, Target, run_load
from loadtest.observers import ObserverProcesses, ObserverSpec


async def test_observers_in_two_processes_are_counted_with_the_trainees(server):
    config = LoadConfig(
        Target.parse(server.ws_url), rooms=1, users=1, observers=3, observer_processes=2,
        duration_s=2.0, warmup_s=0.5, room_body={"lattice": {"shape": [8, 5, 8]}},
        progress=False,
    )  # fmt: skip
    report = await run_load(config)
    assert report["observer_processes"] == 2
    assert report["errors"] == 0 and report["disconnects"] == 0, report["errors_by_code"]
    assert report["clients"] == report["connected_at_end"] == 4
    assert report["bytes_per_s_per_client"]["observer_mean"] > 0
    assert report["observer_loop_lag_p99_s"] is not None
    room = report["rooms_detail"][0]
    # The observers' bytes are in both counts, read once everyone left (frame counts read while
    # frames are in flight differ by how loaded the machine is).
    sent, got = room["server_bytes_sent"], room["bytes_received"]
    assert sent is not None and abs(sent - got) <= 0.02 * sent + 20_000, (sent, got)


async def test_a_lost_observer_process_counts_its_observers_as_errors_and_disconnects():
    specs = [ObserverSpec("r", "c", f"o{k}") for k in range(2)]
    remote = ObserverProcesses(specs, 1, "ws://127.0.0.1:9/ws", None, time.perf_counter())
    remote.children[0].kill()
    observers = await asyncio.wait_for(remote.finish(), 30)
    assert [o.name for o in observers] == ["o0", "o1"]
    assert all(o.disconnected == (None, "observer process lost") for o in observers)
    assert all(o.counters.errors["observer_process_lost"] == 1 for o in observers)
    assert remote.end_connected == [False, False]
