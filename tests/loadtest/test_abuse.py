"""The abuse bench's arithmetic and its bad files (the run itself is a benchmark, not a test)."""

from __future__ import annotations

import pytest

import wire
from loadtest.abuse import LATE_GAP_S, frame_gaps, summarise
from loadtest.abusers import bad_files


def _quiet(rate: float, p99: float) -> dict:
    return {"phase": "quiet", "frames_per_s": rate, "p99_s": p99}


def _abused(rate: float, p99: float | None) -> dict:
    return {"phase": "storm", "frames_per_s": rate, "p99_s": p99}


def test_each_abuse_is_compared_with_the_quiet_phases_either_side() -> None:
    phases = [_quiet(30, 0.040), _abused(27, 0.060), _quiet(30, 0.040),
              _abused(24, 0.050), _quiet(30, 0.060)]  # fmt: skip
    row = summarise(phases, ["storm"])["storm"]
    assert row["frame_rate_ratio"] == {"median": pytest.approx(0.85), "min": pytest.approx(0.8),
                                       "max": pytest.approx(0.9)}  # fmt: skip
    assert row["p99_ratio"]["min"] == pytest.approx(1.0)
    assert row["p99_ratio"]["max"] == pytest.approx(1.5)
    assert row["meets_target"] is False  # a median frame rate of 85 % is under 90 %


def test_an_abuse_within_the_targets_meets_them() -> None:
    phases = [_quiet(30, 0.040), _abused(29, 0.050), _quiet(30, 0.040)]
    assert summarise(phases, ["storm"])["storm"]["meets_target"] is True


def test_a_phase_without_drags_has_no_p99_and_misses_the_target() -> None:
    phases = [_quiet(30, 0.040), _abused(29, None), _quiet(30, 0.040)]
    row = summarise(phases, ["storm"])["storm"]
    assert row["p99_ratio"] is None
    assert row["meets_target"] is False


def test_the_bad_files_are_what_their_names_say() -> None:
    files = dict(bad_files())
    faces = files["huge.obj"].count(b"\nf ")
    assert faces > int(wire.LIMITS["max_triangles"])
    assert b"1e+30" in files["absurd.obj"]
    assert not files["garbage.stl"].startswith(b"solid")


def test_frame_gaps_are_the_longest_and_the_late_ones_inside_the_phase() -> None:
    period = 1 / 30
    times = [k * period for k in range(10)]  # on time: 0 .. 0.3 s
    times += [times[-1] + 0.120, times[-1] + 0.120 + period]  # one send 120 ms after the last
    times += [times[-1] + LATE_GAP_S * 1.01, 10.0]  # just late; then one after the phase
    longest, late = frame_gaps(times, 0.0, 1.0)
    assert longest == pytest.approx(0.120)
    assert late == 2  # the 120 ms one and the one just over LATE_GAP_S; not the one at 10 s


def test_a_phase_with_one_frame_has_no_gap() -> None:
    assert frame_gaps([0.5, 2.0], 0.0, 1.0) == (0.0, 0)
