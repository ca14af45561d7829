"""Timing helpers of the benches: medians over repeats, the first call apart."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def time_samples(fn: Callable[[], object], repeats: int, warmup: int = 1) -> tuple[list, float]:
    """(samples s, first-call s) of ``fn()``: ``warmup`` calls first (the first one timed)."""
    start = time.perf_counter()
    fn()
    first = time.perf_counter() - start
    for _ in range(warmup - 1):
        fn()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - start)
    return samples, first


def median_time(fn: Callable[[], object], repeats: int, warmup: int = 1) -> tuple[float, float]:
    """(median s, first-call s) of ``fn()``: ``warmup`` calls first (the first one timed)."""
    samples, first = time_samples(fn, repeats, warmup)
    return statistics.median(samples), first


def median_p90(samples: list) -> tuple[float, float]:
    """(median, 90th percentile) of the samples."""
    ordered = sorted(samples)
    return statistics.median(ordered), ordered[min(len(ordered) - 1, int(0.9 * len(ordered)))]


def shape_name(shape) -> str:
    """A box's shape as the charts and case names write it: 30x15x30."""
    return "x".join(str(n) for n in shape)
