"""The refinement study (studies.refinement): levels, the settling test and the field cache."""

from __future__ import annotations

import numpy as np
import pytest

from studies.common import Progress
from studies.continuum import Elastic
from studies.indentation import Block
from studies.refinement import read_fields, refine, write_fields

TINY = Block((5, 3, 5))


def quiet(total: int) -> Progress:
    import io

    return Progress(total, "test", stream=io.StringIO())


def test_refinement_records_each_level_and_the_change_between_them():
    levels = ((1, 2.0), (2, 1.5))
    case = refine(TINY, Elastic(5000.0, 0.3), 0.01, "linear", levels, quiet(2))
    first, second = case["levels"]
    assert first["profile_change"] is None
    assert 0.0 < second["profile_change"] < 0.5
    assert second["unknowns"] > 2 * first["unknowns"]
    assert case["converged"] == (second["profile_change"] < 0.005)
    assert case["field"].shape == (5 * 3 * 5, 3)


def test_the_field_cache_round_trips_through_the_quarter(tmp_path):
    case = refine(TINY, Elastic(5000.0, 0.45), 0.01, "linear", ((1, 2.0),), quiet(1))
    field = case["field"]
    write_fields(tmp_path / "f.json", TINY, 0.01, {"0.45/linear": field})
    force, fields = read_fields(tmp_path / "f.json", TINY)
    assert force == 0.01
    peak = np.abs(field).max()
    assert np.abs(fields["0.45/linear"] - field).max() < 1e-4 * peak
    with pytest.raises(ValueError, match="shape"):
        read_fields(tmp_path / "f.json", Block((7, 3, 7)))


def test_a_level_started_from_the_coarser_solution_reaches_the_cold_starts_answer():
    levels = ((1, 2.0), (2, 1.5))
    material = Elastic(5000.0, 0.45)
    warm = refine(TINY, material, 0.02, "neo-hookean", levels, quiet(2))
    cold = refine(TINY, material, 0.02, "neo-hookean", levels, quiet(2), prolonged=False)
    assert [level["start"] for level in warm["levels"]] == ["rest", "prolonged"]
    assert [level["start"] for level in cold["levels"]] == ["rest", "rest"]
    profile, reference = np.array(warm["profile_m"]), np.array(cold["profile_m"])
    assert np.abs(profile - reference).max() < 1e-7 * np.abs(reference).max()
    assert warm["levels"][1]["newton_iterations"] < cold["levels"][1]["newton_iterations"]


def test_each_level_is_handed_on_as_it_finishes():
    seen: list[int] = []
    levels = ((1, 2.0), (2, 1.5))
    refine(
        TINY, Elastic(5000.0, 0.3), 0.01, "linear", levels, quiet(2),
        on_level=lambda case: seen.append(len(case["levels"])),
    )  # fmt: skip
    assert seen == [1, 2]
