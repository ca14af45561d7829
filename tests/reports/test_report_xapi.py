import copy
import subprocess
import uuid

import pytest
from xapi_validator import SCRIPT, require_validator, validate

from reports import ReportError, statements
from reports.xapi import duration, timestamp

BASE, HOMEPAGE = "https://sim.example.org/xapi", "https://sim.example.org"
ADL = "http://adlnet.gov/expapi/verbs/"


def _statements(assessment):
    return statements(assessment, base=BASE, homepage=HOMEPAGE)


def test_the_statements_pass_learning_lockers_validator(assessment):
    made = _statements(assessment)
    assert validate(made) == (0, [])


def test_a_broken_statement_is_caught_by_the_validator(assessment):
    made = _statements(assessment)
    broken = copy.deepcopy([made[0], made[2], made[3]])
    broken[0]["verb"]["id"] = "attempted"  # not an IRI
    broken[1]["result"]["duration"] = "12.5 s"  # not ISO 8601
    del broken[2]["actor"]["account"]["homePage"]
    status, found = validate(broken)
    assert status == 1
    paths = {(f["index"], p["path"]) for f in found for p in f["problems"]}
    assert (0, "statement.verb.id") in paths
    assert (1, "statement.result.duration") in paths
    assert any(index == 2 and "actor" in path for index, path in paths)


def test_each_trainee_attempted_the_session_and_each_finished_attempt_passed_or_failed(assessment):
    made = _statements(assessment)
    verbs = [
        (s["actor"]["name"], s["verb"]["id"].removeprefix(ADL), s["object"]["id"]) for s in made
    ]
    session, task = f"{BASE}/sessions/s-Abc123_def-45", f"{BASE}/tasks/retraction"
    assert verbs == [
        ("Ana Ruiz", "attempted", session),
        ("Ana Ruiz", "attempted", task), ("Ana Ruiz", "failed", task),
        ("Ana Ruiz", "attempted", task), ("Ana Ruiz", "passed", task),
        ("Bo Chen", "attempted", session),
        ("Bo Chen", "attempted", task), ("Bo Chen", "failed", task),
        ("Chidi Okafor", "attempted", session),
        ("Chidi Okafor", "attempted", task),  # unfinished when the session ended
    ]  # fmt: skip


def test_the_metrics_are_result_extensions_and_the_limits_context(assessment):
    first = _statements(assessment)[0]
    metrics = assessment["trainees"][0]["metrics"]
    assert first["result"]["extensions"][f"{BASE}/metrics/impulse_n_s"] == metrics["impulse_n_s"]
    assert len(first["result"]["extensions"]) == len(metrics)
    assert first["result"]["duration"] == "PT20S"
    extensions = first["context"]["extensions"]
    assert extensions[f"{BASE}/extensions/session"] == "s-Abc123_def-45"
    assert extensions[f"{BASE}/extensions/room"] == "ward-3"
    assert extensions[f"{BASE}/extensions/force-limits"]["damage_n"] == 5.0
    assert first["actor"]["account"] == {"homePage": HOMEPAGE, "name": "inv_a1"}
    assert first["timestamp"] == "2026-12-17T14:00:00.000Z"


def test_an_attempts_result_is_its_success_score_and_criteria(assessment):
    passed = _statements(assessment)[4]
    result = passed["result"]
    assert result["success"] is True
    assert result["score"] == {"raw": 3, "min": 0, "max": 3, "scaled": 1.0}
    assert result["duration"] == "PT6.5S"
    assert result["extensions"][f"{BASE}/criteria/displacement_mm"] == {
        "value": 9.1, "limit": 8.0, "passed": True}  # fmt: skip
    assert passed["timestamp"] == "2026-12-17T14:00:15.500Z"
    assert passed["context"]["extensions"][f"{BASE}/extensions/attempt"] == 2
    parent = passed["context"]["contextActivities"]["parent"][0]
    assert parent["id"] == f"{BASE}/sessions/s-Abc123_def-45"


def test_a_second_export_is_the_same_statements(assessment):
    first, again = _statements(assessment), _statements(copy.deepcopy(assessment))
    assert first == again
    ids = [s["id"] for s in first]
    assert len(set(ids)) == len(ids)
    assert all(uuid.UUID(i).version == 5 for i in ids)
    other = copy.deepcopy(assessment)
    other["session"] = "s-another"
    assert not set(ids) & {s["id"] for s in _statements(other)}


def test_a_trainee_without_a_person_is_named_within_the_session(assessment):
    del assessment["trainees"][2]["person"]
    actor = _statements(assessment)[-1]["actor"]
    assert actor["account"]["name"] == "s-Abc123_def-45/user-4"


@pytest.mark.parametrize(
    ("seconds", "text"),
    [(0.0, "PT0S"), (6.5, "PT6.5S"), (20.0, "PT20S"), (61.25, "PT1M1.25S"),
     (3600.0, "PT1H"), (3725.004, "PT1H2M5S")],
)  # fmt: skip
def test_durations_are_iso_8601(seconds, text):
    assert duration(seconds) == text


def test_timestamps_are_utc_to_the_millisecond():
    assert timestamp(1797516000.0, 1.2345) == "2026-12-17T14:00:01.234Z"
    assert timestamp("2026-12-17T15:00:00+01:00", 0) == "2026-12-17T14:00:00.000Z"


def test_bad_input_gets_a_clear_error(assessment):
    with pytest.raises(ValueError, match="expected an http"):
        statements(assessment, base="sim.example.org", homepage=HOMEPAGE)
    del assessment["session"]
    with pytest.raises(ValueError, match="no session id"):
        _statements(assessment)
    with pytest.raises(ReportError):
        _statements({"trainees": []})
    with pytest.raises(ValueError, match="duration"):
        duration(-1.0)


def test_the_validator_script_refuses_input_that_is_not_statements():
    require_validator()
    for given in ("{not json", "[]"):
        run = subprocess.run(["node", str(SCRIPT)], input=given, capture_output=True, text=True,
                             timeout=60, check=False)  # fmt: skip
        assert run.returncode == 2 and "validate_xapi:" in run.stderr


def test_an_attempt_at_a_task_changed_since_names_its_own_task(assessment):
    assessment["trainees"][1]["attempts"][0]["task"] = "stretch_and_hold"
    bo = [s for s in _statements(assessment) if s["actor"]["name"] == "Bo Chen"]
    assert [s["object"]["id"] for s in bo[1:]] == [f"{BASE}/tasks/stretch_and_hold"] * 2
    assert bo[1]["object"]["definition"]["name"] == {"en-US": "stretch_and_hold"}


def test_an_instructor_who_grasped_to_demonstrate_gets_no_statement(assessment):
    assessment["trainees"][2]["role"] = "instructor"
    actors = {s["actor"]["name"] for s in _statements(assessment)}
    assert actors == {"Ana Ruiz", "Bo Chen"}
