"""A room's loop figures (rooms.stats): what a cycle records and what a read makes of it."""

import numpy as np

from rooms.stats import WINDOW, RoomStats
from tissue.simulation import StepReport


def _report(active_nodes: int, regions: int) -> StepReport:
    report = StepReport()
    report.active_nodes, report.regions = active_nodes, regions
    return report


def test_the_last_cycles_figures_are_read_from_it():
    stats = RoomStats(1000.0, now=0.0)
    assert (stats.last_tick_s, stats.active_nodes, stats.regions) == (0.0, 0, 0)
    stats.record_cycle(0.004, 2e-4, 0.004, _report(np.int64(120), np.int64(2)))
    stats.record_cycle(0.008, 3e-4, 0.004, None)  # no report: the last one's figures stay
    assert stats.last_tick_s == 3e-4 and stats.cycles == 2
    assert (stats.active_nodes, stats.regions) == (120, 2)
    assert type(stats.active_nodes) is int and type(stats.regions) is int  # JSON, metrics


def test_the_rate_is_simulated_over_wall_time_and_a_pause_restarts_it():
    stats = RoomStats(1000.0, now=0.0)
    for k in range(1, 11):  # half speed: 4 ms of simulation every 8 ms
        stats.record_cycle(0.008 * k, 1e-4, 0.004, None)
    assert abs(stats.physics_hz_achieved - 500.0) < 1e-9
    assert abs(stats.physics_rate_ratio - 0.5) < 1e-12
    stats.pause()
    assert stats.physics_hz_achieved == 0.0
    stats.record_cycle(10.0, 1e-4, 0.004, None)  # the frozen time is not wall time run
    stats.record_cycle(10.004, 1e-4, 0.004, None)
    assert abs(stats.physics_hz_achieved - 1000.0) < 1e-6
    assert abs(stats.physics_rate_ratio - 0.04 / 0.076) < 1e-12


def test_percentiles_are_numpys_over_the_window_in_ms():
    stats = RoomStats(1000.0, now=0.0)
    assert stats.percentiles_ms(50, 99) == (0.0, 0.0)
    rng = np.random.default_rng(7)
    times = rng.exponential(2e-4, WINDOW + 300)
    for k, compute_s in enumerate(times):
        stats.record_cycle(0.004 * k, float(compute_s), 0.004, None)
    window = times[-WINDOW:]
    p50, p99 = stats.percentiles_ms(50, 99)
    assert p50 == float(np.percentile(window, 50)) * 1e3
    assert p99 == float(np.percentile(window, 99)) * 1e3
    assert stats.percentiles_ms(99) == (p99,)
