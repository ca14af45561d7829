"""loadtest.loop_cost: its figures' summary, its arguments and the baseline tree it serves."""

from __future__ import annotations

import contextlib
import json
import subprocess
import sys

import pytest

import loadtest.loop_cost as loop_cost
from loadtest.loop_cost import (
    REPO,
    baseline_tree,
    check_rounds,
    load_command,
    ratios,
    run_loop_benchmark,
    steady,
    summary,
    tree_environment,
)
from loadtest.loop_load import config_arguments


def _row(ms: float, cores: float, load: float, rate: float = 1.0) -> dict:
    return {"loop_ms_per_message": ms, "server_cores_per_room": cores,
            "loop_cores_per_room": cores / 2, "load_average_1min": load,
            "physics_rate_ratio_min": rate, "errors": 0, "disconnects": 0}  # fmt: skip


def test_summary_gives_median_and_range_of_each_figure():
    rows = [_row(0.3, 0.2, 1.0), _row(0.1, 0.4, 2.0), _row(0.2, 0.3, 3.0)]
    figures = summary(rows)
    assert figures["loop_ms_per_message"] == {"median": 0.2, "min": 0.1, "max": 0.3}
    assert figures["server_cores_per_room"] == {"median": 0.3, "min": 0.2, "max": 0.4}
    assert figures["loop_cores_per_room"]["median"] == 0.15
    assert figures["load_average_1min"] == [1.0, 2.0, 3.0]
    assert figures["steady_runs"] == 3


def test_ratios_are_ours_over_the_baseline_round_by_round_and_steady_runs_are_told():
    ours, base = [_row(0.1, 0.2, 1.0), _row(0.2, 0.2, 1.0)], [_row(0.2, 0.4, 1.0)] * 2
    assert ratios(list(zip(ours, base, strict=True)))["loop_ms_per_message"] == [0.5, 1.0]
    assert steady(_row(0.1, 0.1, 1.0, rate=0.95))
    assert not steady(_row(0.1, 0.1, 1.0, rate=0.5))
    assert not steady({**_row(0.1, 0.1, 1.0), "disconnects": 1})


@pytest.mark.parametrize("arguments", [{"rounds": 0}, {"rooms": 0}, {"seconds": 0.0}])
def test_bad_arguments_are_refused_before_any_server_starts(tmp_path, arguments):
    with pytest.raises(ValueError, match="at least 1"):
        run_loop_benchmark(tmp_path, **arguments)
    assert not (tmp_path / "loop.json").exists()


def test_with_a_baseline_the_rounds_are_even_so_each_tree_is_first_as_often(tmp_path):
    check_rounds(4, 1, 1.0, "HEAD")
    check_rounds(3, 1, 1.0, None)  # one tree alone: no order to balance
    with pytest.raises(ValueError, match="even number with --baseline"):
        run_loop_benchmark(tmp_path, baseline="HEAD", rounds=3)
    assert not (tmp_path / "loop.json").exists()


def test_every_tree_is_prepared_before_the_first_measured_run(tmp_path, monkeypatch):
    """No measured server is the one that compiled its tree's kernels: each tree's server has
    started once (prepare) before the first round, and the rounds alternate which goes first."""
    calls = []
    baseline = tmp_path / "baseline"

    @contextlib.contextmanager
    def archived(ref):
        yield baseline

    monkeypatch.setattr(loop_cost, "baseline_tree", archived)
    monkeypatch.setattr(loop_cost, "prepare", lambda tree: calls.append(("prepare", tree)))
    monkeypatch.setattr(loop_cost, "codec_costs_of", lambda tree: {"decode_us": 1.0})

    def measure(tree, rooms, seconds):
        calls.append(("measure", tree))
        return {**_row(0.1, 0.2, 1.0), "messages_per_s": 100.0, "latency_p99_s": 0.04}

    monkeypatch.setattr(loop_cost, "measure", measure)
    report = run_loop_benchmark(tmp_path / "out", baseline="HEAD", rounds=2, seconds=1.0)
    assert [r["position"] for r in report["runs"]["ours"]] == [1, 2]
    assert [r["position"] for r in report["runs"]["baseline"]] == [2, 1]
    assert calls == [("prepare", REPO), ("prepare", baseline),
                     ("measure", REPO), ("measure", baseline),
                     ("measure", baseline), ("measure", REPO)]  # fmt: skip


def test_the_baseline_tree_holds_the_server_and_the_codec_of_its_revision():
    if subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"],
                      capture_output=True).returncode:  # fmt: skip
        pytest.skip("not a git checkout")
    with baseline_tree("HEAD") as tree:
        assert (tree / "server" / "web" / "socket.py").is_file()
        assert (tree / "protocol" / "python" / "wire" / "control.py").is_file()
        assert (tree / "protocol" / "python" / "wire" / "codes.json").read_text().startswith("{")
    assert not tree.exists()


def _git_checkout() -> bool:
    return not subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"],
                              capture_output=True).returncode  # fmt: skip


def test_a_trees_processes_import_that_trees_server_load_generator_and_codec():
    if not _git_checkout():
        pytest.skip("not a git checkout")
    modules = ("cli", "loadtest.run", "web.socket", "wire")
    probe = f"import {', '.join(modules)}; print({', '.join(m + '.__file__' for m in modules)})"
    with baseline_tree("HEAD") as tree:
        done = subprocess.run([sys.executable, "-c", probe], env=tree_environment(tree), cwd=tree,
                              capture_output=True, text=True, check=True)  # fmt: skip
        paths = done.stdout.split()
        assert len(paths) == 4
        assert all(path.startswith(str(tree)) for path in paths), paths


def test_the_load_command_runs_the_load_drivers_source_in_the_trees_environment(tmp_path):
    job = {"url": "ws://127.0.0.1:1/ws", "admin_token": "t", "rooms": 2, "users": 5,
           "seconds": 3.0, "pid": 1}  # fmt: skip
    argv, env, cwd = load_command(tmp_path, job)
    assert argv[:2] == [sys.executable, "-c"]
    assert "def main(argv" in argv[2] and "import loadtest" not in argv[2].split("def main")[0]
    assert json.loads(argv[3]) == job
    assert env["PYTHONPATH"].split(":")[:2] == [str(tmp_path / "server"),
                                                str(tmp_path / "protocol" / "python")]  # fmt: skip
    assert cwd == tmp_path


def test_the_load_driver_imports_the_load_generator_of_the_tree_it_is_given():
    if not _git_checkout():
        pytest.skip("not a git checkout")
    with baseline_tree("HEAD") as tree:
        job = {"url": "not a url", "admin_token": "t", "rooms": 1, "users": 5, "seconds": 1.0,
               "pid": 1}  # fmt: skip
        argv, env, cwd = load_command(tree, job)
        # The driver's first call into the tree's loadtest refuses the URL: the traceback
        # names the file it came from.
        done = subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True)
        assert done.returncode != 0
        assert str(tree / "server" / "loadtest" / "target.py") in done.stderr, done.stderr[-800:]


def test_the_load_driver_passes_only_the_fields_a_revisions_load_config_has():
    wanted = {"rooms": 1, "admin_token": "t", "progress": False}
    assert config_arguments({"rooms", "progress"}, wanted) == {"rooms": 1, "progress": False}
