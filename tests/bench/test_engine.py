"""bench.engine: the quick benchmark runs in-process and writes the documented JSON and PNG."""

from __future__ import annotations

import json

import pytest

from bench.engine import run_engine_benchmark
from bench.engine_cases import PAPER_SHAPE, QUICK_DEPTHS
from tissue.propagation import half_space_count

CASE_FIELDS = {"name", "kind", "lattice", "neighbours", "depth", "nodes", "median_s"}


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    document = run_engine_benchmark(out, quick=True)
    return out, document


def test_quick_run_writes_json_and_png(quick_run):
    out, document = quick_run
    assert json.loads((out / "engine.json").read_text()) == json.loads(json.dumps(document))
    assert (out / "engine.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_every_case_has_the_schema_fields(quick_run):
    _, document = quick_run
    for case in document["cases"]:
        assert case.keys() >= CASE_FIELDS, case["name"]
        assert case["median_s"] > 0
    for case in (c for c in document["cases"] if c["kind"] == "full"):
        assert case["baseline_median_s"] > 0 and case["depth"] is None
        assert case["kernel_serial_s"] > 0 and case["kernel_parallel_s"] > 0


def test_fig6_cases_cover_each_kind_and_depth(quick_run):
    _, document = quick_run
    for kind in ("init", "queue", "region"):
        for neighbours in (6, 18):
            depths = [
                c["depth"]
                for c in document["cases"]
                if c["kind"] == kind
                and c["neighbours"] == neighbours
                and c["lattice"] == list(PAPER_SHAPE)
            ]
            assert depths == list(QUICK_DEPTHS)
    region = next(
        c
        for c in document["cases"]
        if c["kind"] == "region" and c["neighbours"] == 6 and c["depth"] == 10
    )
    assert region["nodes"] == 891 == region["active_nodes"]
    assert region["step_call_s"] > 0 and region["median_s"] > 0


def test_full_cases_skip_the_large_lattice_when_quick(quick_run):
    _, document = quick_run
    full = [c for c in document["cases"] if c["kind"] == "full"]
    assert {(tuple(c["lattice"]), c["neighbours"]) for c in full} == {
        (PAPER_SHAPE, 6),
        (PAPER_SHAPE, 18),
    }


def test_bfs_counts(quick_run):
    _, document = quick_run
    counts = document["bfs_counts"]
    assert counts["6"] == [(n + 1) * (2 * n * n + 4 * n + 3) // 3 for n in range(16)]
    assert counts["6"] == [half_space_count(n) for n in range(16)]
    assert counts["18"][10] == 3971 and counts["26"][10] == 4851
    for neighbours in ("6", "18", "26"):
        assert len(counts[neighbours]) == 16 and counts[neighbours][0] == 1


def test_machine_threading_and_targets(quick_run):
    _, document = quick_run
    machine = document["machine"]
    for field in ("cpu", "cores", "python", "numpy", "numba", "threading_layer", "numba_threads"):
        assert machine[field] is not None
    runs = document["threading"]["runs"]
    assert {(r["requested_layer"], r["other_core"]) for r in runs} == {
        (layer, core) for layer in ("workqueue", "omp") for core in ("idle", "busy")
    }
    for run in runs:
        assert run["layer"] == run["requested_layer"]
        assert run["rows"][0]["serial_s"] > 0 and run["rows"][0]["parallel_s"] > 0
    assert document["threading"]["recommendation"]["per_size"][0]["best"]
    names = [t["name"] for t in document["targets"]]
    assert any("update step" in n for n in names) and any("queue" in n for n in names)
    assert any("speedup" in n for n in names) and any("cliff" in n for n in names)
    for target in document["targets"]:
        assert isinstance(target["met"], bool) and target["measured"] > 0
