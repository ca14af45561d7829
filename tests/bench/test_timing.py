"""bench.timing: medians over repeats, the first call reported apart."""

from __future__ import annotations

from bench.timing import median_p90, median_time


def test_median_time_reports_the_first_call_apart():
    calls = []
    median, first = median_time(lambda: calls.append(1), repeats=4, warmup=2)
    assert len(calls) == 6 and median >= 0 and first >= 0


def test_median_p90_of_ten_samples():
    assert median_p90([float(n) for n in range(10, 0, -1)]) == (5.5, 10.0)
