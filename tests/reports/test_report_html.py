from html.parser import HTMLParser

import pytest

from reports import ReportError, report_html

VOID = {"meta", "br", "img", "input", "link", "hr"}


class Outline(HTMLParser):
    """The page's elements as they open and close: the text of each, and nesting mistakes."""

    def __init__(self) -> None:
        super().__init__()
        self.open: list[str] = []
        self.mistakes: list[str] = []
        self.texts: dict[str, list[str]] = {}
        self.classes: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.classes.extend(v for k, v in attrs if k == "class")
        if tag not in VOID:
            self.open.append(tag)

    def handle_startendtag(self, tag, attrs):
        self.classes.extend(v for k, v in attrs if k == "class")

    def handle_endtag(self, tag):
        if not self.open or self.open.pop() != tag:
            self.mistakes.append(tag)

    def handle_data(self, data):
        if self.open:
            self.texts.setdefault(self.open[-1], []).append(data)


def outline(page: str) -> Outline:
    parsed = Outline()
    parsed.feed(page)
    parsed.close()
    assert parsed.mistakes == [] and parsed.open == []
    return parsed


def test_the_report_shows_every_trainee_with_a_plot_grasps_and_attempts(assessment):
    page = outline(report_html(assessment))
    names = [t["name"] for t in assessment["trainees"]]
    assert page.texts["h2"][:2] == ["Task: Retract the liver lobe", "Summary"]
    assert [h for h in page.texts["h2"] if h in names] == names
    assert page.texts["title"][0] == "softroom session report s-Abc123_def-45"
    assert page.classes.count("plot") == 3
    assert page.classes.count("limit warning") == 3 and page.classes.count("limit damage") == 3
    assert page.classes.count("grasps") == 2  # the third trainee never grasped
    # Ana fails her first attempt and passes her second; Bo fails; Chidi's is unfinished.
    verdicts = [t for t in page.texts["span"] if t in ("pass", "fail", "unfinished")]
    assert verdicts[:2] == ["fail", "fail"]  # attempt 1: the verdict, then its failed criterion
    assert page.texts["span"].count("unfinished") == 1
    assert page.classes.count("breach warning") == 2 and page.classes.count("breach damage") == 1


def test_someone_not_a_trainee_who_pulled_is_named_with_their_role(assessment):
    assessment["trainees"][2]["role"] = "instructor"
    assert "Chidi Okafor (instructor)" in outline(report_html(assessment)).texts["h2"]


def test_the_limits_and_their_source_are_printed(assessment):
    page = report_html(assessment)
    assert "warning 2 N, damage 5 N" in page
    assert assessment["limits"]["source"] in page


def test_limits_changed_during_the_session_are_listed(assessment):
    assert "Limits over the session" not in report_html(assessment)
    assessment["limit_changes"].append({"time_s": 8.0, "warning_n": 3.0, "damage_n": 6.0})
    page = report_html(assessment)
    assert "from 0.0 s: 2 N, 5 N; from 8.0 s: 3 N, 6 N" in page
    assert page.count("warning 3 N") == 3  # each plot's line ends at the last warning limit


def test_a_rescored_session_says_so_and_a_replay_that_did_not_match_is_not_hidden(assessment):
    assessment["replay"] = {"by": "replay", "checked_tick": 20000, "mismatch_tick": None,
                            "truncated": True}  # fmt: skip
    page = report_html(assessment)
    assert "by replaying its recording (cut off; hashes checked to tick 20000)" in page
    assert "no longer matched" not in page
    assessment["replay"].update(mismatch_tick=3000, checked_tick=2000)
    assert "no longer matched the recording from tick 3000" in report_html(assessment)


def test_names_are_text_not_markup(assessment):
    assessment["trainees"][0]["name"] = '<script>alert("x")</script> & Ana'
    assessment["task"]["description"] = "<img src=x onerror=alert(1)>"
    page = report_html(assessment)
    assert "<script>" not in page and "<img" not in page
    assert "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt; &amp; Ana" in page
    outline(page)


def test_a_session_without_trainees_or_task_still_reports(assessment):
    assessment.update(trainees=[], breaches=[], task=None)
    page = outline(report_html(assessment))
    assert "No trainee took part in this session." in page.texts["p"]
    assert "No limit was crossed." in page.texts["p"]


def test_a_broken_assessment_gets_a_clear_error(assessment):
    del assessment["trainees"][0]["metrics"]
    with pytest.raises(ReportError, match=r"trainees\[0\]: the field 'metrics' is missing"):
        report_html(assessment)
