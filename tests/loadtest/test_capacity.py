"""loadtest.capacity: the pass rule, /proc sampling and slopes (the ladders themselves are a
benchmark, run by ``softroom bench capacity``, not a test)."""

from __future__ import annotations

import os

import pytest

from loadtest.capacity import (
    LADDERS,
    cpu_seconds,
    holds,
    main_thread_cpu_seconds,
    process_sample,
)
from loadtest.figures import percentiles, slope_per_min

GOOD = {"latency_p99_s": 0.040, "physics_rate_ratio_min": 0.97, "errors": 0, "disconnects": 0}


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({}, True),
        ({"latency_p99_s": 0.051}, False),
        ({"latency_p99_s": None}, False),
        ({"physics_rate_ratio_min": 0.94}, False),
        ({"errors": 1}, False),
        ({"disconnects": 1}, False),
    ],
)
def test_a_step_holds_only_within_every_target(change, expected):
    assert holds({**GOOD, **change}) is expected


def test_ladders_stay_within_a_rooms_users_and_reach_the_targets():
    from rooms.config import RoomConfig

    for steps in LADDERS.values():
        assert all(s["users"] + s["observers"] <= RoomConfig().max_users for s in steps)
    assert any(s["rooms"] == 20 and s["users"] == 5 for s in LADDERS["rooms"])
    assert any(s["users"] == 10 and s["observers"] == 100 for s in LADDERS["class_demo"])


def test_process_sample_reads_this_process():
    sample = process_sample(os.getpid())
    assert sample["rss_bytes"] > 1 << 20
    assert sample["fds"] >= 3 and sample["threads"] >= 1
    assert cpu_seconds(os.getpid()) > 0


def test_main_thread_cpu_leaves_out_the_other_threads_even_ended_ones():
    import threading
    import time

    def burn(seconds: float) -> None:
        end = time.thread_time() + seconds
        while time.thread_time() < end:
            pass

    pid = os.getpid()
    process, main = cpu_seconds(pid), main_thread_cpu_seconds(pid)
    thread = threading.Thread(target=burn, args=(0.3,))
    thread.start()
    thread.join()  # ended: its time stays in the process's total
    assert main_thread_cpu_seconds(pid) - main < 0.15
    assert cpu_seconds(pid) - process >= 0.25
    burn(0.3)
    assert main_thread_cpu_seconds(pid) - main >= 0.25


def test_slope_and_percentiles():
    assert slope_per_min([0, 60, 120], [10, 11, 12]) == pytest.approx(1.0)
    assert slope_per_min([0, 1], [0, 1]) is None
    figures = percentiles([0.01, 0.02, 0.03, 0.04], "latency")
    assert figures["latency_samples"] == 4 and figures["latency_max_s"] == 0.04
    assert figures["latency_p50_s"] == pytest.approx(0.025)
    assert percentiles([], "x")["x_p99_s"] is None


def test_a_soak_runs_the_step_it_is_given_observers_included():
    from types import SimpleNamespace

    from loadtest.capacity import _soak

    asked = []

    def load(step, seconds, *, sampler, sample_s):
        asked.append((step, seconds))
        samples = [{"t_s": t, **sampler(t)} for t in (0.0, 20.0, 40.0)]
        return {"samples": samples, "window_s": seconds, "latency_p50_s": 0.02,
                "latency_p99_s": 0.04, "latency_max_s": 0.05, "physics_rate_ratio_min": 1.0,
                "errors": 0, "disconnects": 0, "drags_sent": 10, "deltas_received": 20}  # fmt: skip

    server = SimpleNamespace(process=SimpleNamespace(pid=os.getpid()))
    soak = _soak(load, server, 1, 10, 100, 60.0)
    assert asked == [({"rooms": 1, "users": 10, "observers": 100}, 60.0)]
    assert (soak["rooms"], soak["users_per_room"], soak["observers_per_room"]) == (1, 10, 100)
    assert soak["fds_start"] >= 3 and soak["rss_start_mb"] > 1
