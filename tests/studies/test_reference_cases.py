"""studies.reference_cases: one case run to a file level by level, merged into a study."""

from __future__ import annotations

import json

import numpy as np
import pytest

from studies.common import Progress
from studies.continuum import Elastic
from studies.indentation import Block
from studies.reference_cases import merge_cases, run_case_to_file, table_rows
from studies.refinement import FIELDS_FILE, read_fields, refine, write_study

TINY = Block((5, 3, 5))
FORCE = 0.01


def quiet() -> Progress:
    import io

    return Progress(1, "test", stream=io.StringIO())


def study(tmp_path):
    """A study directory of two one-level linear cases."""
    cases = [
        {"poisson_ratio": nu, "law": "linear", **refine(TINY, Elastic(5000.0, nu), FORCE,
                                                        "linear", ((1, 2.0),), quiet())}
        for nu in (0.3, 0.45)
    ]  # fmt: skip
    write_study(tmp_path, TINY, FORCE, cases, quick=True)
    return tmp_path


def test_a_case_file_replaces_its_case_and_keeps_the_others(tmp_path):
    directory = study(tmp_path / "study")
    _, before = read_fields(directory / FIELDS_FILE, TINY)
    path = run_case_to_file(
        tmp_path / "cases", 0.45, "linear", block=TINY, force=FORCE, levels=((1, 2.0), (2, 1.5))
    )
    case = json.loads(path.read_text())
    assert [level["cells_on_patch_half"] for level in case["levels"]] == [1, 2]
    rows = table_rows(case)
    assert len(rows) == 2
    assert rows[1].endswith(f"| {100 * case['levels'][1]['profile_change']:.2f} % |")
    merge_cases(directory, [path])
    document = json.loads((directory / "indentation.json").read_text())
    assert [(c["poisson_ratio"], len(c["levels"])) for c in document["cases"]] == [
        (0.3, 1),
        (0.45, 2),
    ]
    _, after = read_fields(directory / FIELDS_FILE, TINY)
    assert np.array_equal(after["0.3/linear"], before["0.3/linear"])
    field = np.asarray(case["field"])
    assert np.abs(after["0.45/linear"] - field).max() < 1e-4 * np.abs(field).max()


def test_a_case_of_another_block_is_refused(tmp_path):
    directory = study(tmp_path / "study")
    path = run_case_to_file(
        tmp_path / "cases", 0.3, "linear", block=Block((7, 3, 7)), force=FORCE, levels=((1, 2.0),)
    )
    with pytest.raises(ValueError, match="block"):
        merge_cases(directory, [path])
