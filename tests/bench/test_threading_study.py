"""bench.threading_study: the recommendation from the runs' figures."""

from __future__ import annotations

from bench.threading_study import recommend


def test_recommend_picks_the_best_worst_case():
    row = {"lattice": [2, 2, 2], "nodes": 8}
    runs = [
        {"layer": "omp", "other_core": "idle", "rows": [{**row, "serial_s": 2, "parallel_s": 1}]},
        {"layer": "omp", "other_core": "busy", "rows": [{**row, "serial_s": 2, "parallel_s": 9}]},
    ]
    (choice,) = recommend(runs)["per_size"]
    assert choice["best"] == "serial" and choice["worst_case_s"]["parallel omp"] == 9
