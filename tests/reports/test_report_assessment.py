import json
import math
from datetime import UTC, datetime

import pytest

from reports import METRICS, ReportError, check_assessment, json_text
from reports.assessment import finished, format_value, instant, limit_steps, metrics_of


def test_the_sample_is_a_report_and_its_json_is_itself(assessment):
    assert check_assessment(assessment) is assessment
    assert json.loads(json_text(assessment)) == assessment


def _broken(assessment, change):
    change(assessment)
    return assessment


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (lambda a: a.pop("limits"), "'limits' is missing"),
        (lambda a: a["limits"].update(warning_n=6.0), "0 < warning_n <= damage_n"),
        (lambda a: a["limits"].update(damage_n=True), "limits.damage_n"),
        (lambda a: a.update(duration_s=math.nan), "duration_s"),
        (lambda a: a["trainees"][0].pop("name"), "trainees[0]: the field 'name'"),
        (lambda a: a["trainees"][1]["metrics"].update(peak_force_n="high"), "metrics.peak_force_n"),
        (lambda a: a["trainees"][1]["metrics"].update(peak_force_n=math.inf), "peak_force_n"),
        (lambda a: a["trainees"][0]["grasps"][1].pop("number"), "grasps[1]"),
        (lambda a: a["trainees"][0]["force_series"]["t_s"].pop(), "t_s and force_n of one length"),
        (lambda a: a["trainees"][0]["attempts"][0].update(passed="yes"), "attempts[0].passed"),
        (lambda a: a["breaches"][0].update(level="severe"), "breaches[0]"),
        (lambda a: a.update(task={"title": "no name"}), "task"),
        (lambda a: a.update(started_at="17/12/2026 14:00"), "started_at"),
        (lambda a: a.update(started_at="2026-12-17T14:00:00"), "with a time zone"),
        (lambda a: a.update(trainees={}), "trainees"),
        (
            lambda a: a["limit_changes"].append({"time_s": 3.0, "warning_n": 0.0, "damage_n": 1.0}),
            "limit_changes[1]",
        ),
        (
            lambda a: a["limit_changes"].append({"warning_n": 1.0, "damage_n": 1.0}),
            "limit_changes[1]: the field 'time_s' is missing",
        ),
    ],
)
def test_a_broken_assessment_is_refused_naming_the_field(assessment, change, named):
    with pytest.raises(ReportError) as refused:
        check_assessment(_broken(assessment, change))
    assert named in str(refused.value)


def test_not_a_dict_is_refused():
    with pytest.raises(ReportError, match="expected an object"):
        check_assessment([1, 2])


def test_the_json_download_refuses_what_json_cannot_say(assessment):
    assessment["trainees"][0]["grasps"][0]["peak_strain"] = math.nan
    with pytest.raises(ReportError, match="peak_strain"):
        json_text(assessment)


def test_times_are_epoch_seconds_or_zoned_iso():
    moment = datetime(2026, 12, 17, 14, 0, tzinfo=UTC)
    assert instant(moment.timestamp()) == moment
    assert instant("2026-12-17T14:00:00Z") == moment
    assert instant("2026-12-17T15:00:00+01:00") == moment


def test_metrics_keep_their_order_and_a_newer_number_is_shown_not_dropped():
    values = {"grasps": 2, "peak_force_n": 1.0, "jerk_m_s3": 4.5, "node": 7, "note": "x"}
    assert [m.key for m in metrics_of(values)] == ["peak_force_n", "grasps", "jerk_m_s3"]
    assert [m.key for m in METRICS][:2] == ["peak_force_n", "mean_force_n"]


def test_values_are_shown_to_their_metrics_decimals():
    peak, breaches = METRICS[0], next(m for m in METRICS if m.key == "breaches")
    assert format_value(2.345, peak) == "2.35"
    assert format_value(3, breaches) == "3"
    assert format_value(None, peak) == "—"


def test_an_attempt_still_going_at_the_end_is_not_finished():
    ended = {"number": 1, "start_s": 1.0, "end_s": 4.0, "passed": False, "open": False}
    assert finished(ended)
    assert not finished({**ended, "open": True})  # rooms.assessment's: evaluated as if ended
    assert not finished({**ended, "end_s": None, "passed": None})


def test_the_limits_over_time_are_the_changes_else_the_limits(assessment):
    assert limit_steps(assessment) == [(0.0, 2.0, 5.0)]
    del assessment["limit_changes"]
    assessment["limits"].update(warning_n=1.5)
    assert limit_steps(assessment) == [(0.0, 1.5, 5.0)]
