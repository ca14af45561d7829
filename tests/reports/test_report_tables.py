import csv
import io

import pytest

from reports import ReportError, report_csv
from reports.tables import columns


def _read(text: str) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(text, newline="")))


def test_a_row_per_grasp_then_a_summary_row_per_trainee(assessment):
    text = report_csv(assessment)
    assert text.startswith(",".join(columns()) + "\r\n")
    rows = _read(text)
    assert [(r["user"], r["row"], r["grasp"]) for r in rows] == [
        ("2", "grasp", "1"), ("2", "grasp", "2"), ("2", "summary", ""),
        ("3", "grasp", "1"), ("3", "summary", ""), ("4", "summary", ""),
    ]  # fmt: skip
    assert {r["session"] for r in rows} == {"s-Abc123_def-45"}
    assert {(r["task"], r["warning_n"], r["damage_n"]) for r in rows} == {
        ("retraction", "2.0", "5.0")
    }


def test_the_figures_are_the_assessments_exactly(assessment):
    rows = _read(report_csv(assessment))
    ana = assessment["trainees"][0]
    assert float(rows[1]["impulse_n_s"]) == ana["grasps"][1]["impulse_n_s"]
    assert float(rows[2]["impulse_n_s"]) == ana["metrics"]["impulse_n_s"]
    assert (rows[2]["attempts"], rows[2]["attempts_passed"]) == ("2", "1")
    assert rows[5]["peak_strain"] == ""  # none: the trainee never grasped
    assert rows[1]["node"] == "311"


@pytest.mark.parametrize("name", ['=HYPERLINK("http://x")', "+1", "-2+3", "@SUM(A1)"])
def test_a_name_is_never_a_spreadsheet_formula(assessment, name):
    assessment["trainees"][0]["name"] = name
    rows = _read(report_csv(assessment))
    assert rows[0]["name"] == "'" + name


def test_a_broken_assessment_gets_a_clear_error(assessment):
    assessment["limits"]["warning_n"] = -1.0
    with pytest.raises(ReportError, match="warning_n"):
        report_csv(assessment)


def test_each_row_says_its_users_role(assessment):
    assessment["trainees"][2]["role"] = "instructor"
    rows = _read(report_csv(assessment))
    assert [(r["user"], r["role"]) for r in rows if r["row"] == "summary"] == [
        ("2", "trainee"), ("3", "trainee"), ("4", "instructor"),
    ]  # fmt: skip
