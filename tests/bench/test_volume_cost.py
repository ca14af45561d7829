"""bench.volume_cost: it times both paths with the term on and off and reports their ratios."""

from bench.volume_cost import measure


def test_it_reports_a_ratio_per_path_from_every_round():
    report = measure(shape=(8, 5, 8), depth=2, steps=2, rounds=2)
    for path in ("banded", "packed"):
        median, low, high = report["ratio_on_off"][path]
        assert 0 < low <= median <= high
        assert report["ms_per_step_median"][f"on {path}"] > 0
