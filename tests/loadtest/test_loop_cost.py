"""loadtest.loop_cost: its figures' summary, its arguments and the baseline tree it serves."""

from __future__ import annotations

import subprocess

import pytest

from loadtest.loop_cost import REPO, baseline_tree, ratios, run_loop_benchmark, steady, summary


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


def test_the_baseline_tree_holds_the_server_and_the_codec_of_its_revision():
    if subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"],
                      capture_output=True).returncode:  # fmt: skip
        pytest.skip("not a git checkout")
    with baseline_tree("HEAD") as tree:
        assert (tree / "server" / "web" / "socket.py").is_file()
        assert (tree / "protocol" / "python" / "wire" / "control.py").is_file()
        assert (tree / "protocol" / "python" / "wire" / "codes.json").read_text().startswith("{")
    assert not tree.exists()
