"""A kept session's assessment with the facts the reports name it by (web.assessments)."""

import pytest

from store import recordings as stored
from web.assessments import body_name, with_session_facts


@pytest.mark.parametrize(
    ("source", "name"),
    [
        ({"kind": "phantom", "name": "liver"}, "liver"),
        (
            {"kind": "lattice", "shape": [10, 6, 10]},
            "lattice 10\N{MULTIPLICATION SIGN}6\N{MULTIPLICATION SIGN}10",
        ),
        ({"kind": "upload", "filename": "kidney.stl"}, "uploaded kidney.stl"),
        ({}, "unknown body"),
    ],
)
def test_the_body_is_named_as_a_person_would(source, name):
    assert body_name(source) == name


def test_the_facts_are_the_sessions_and_each_trainee_gets_their_person():
    record = stored.SessionRecord(
        id="s-1", room_id="ward", owner_id="ins_1", source={"kind": "phantom", "name": "liver"},
        material=None, options={}, engine="e", started_at=100.0, start_tick=0, end_tick=10,
        ended_at=110.0, complete=True,
    )  # fmt: skip
    users = [
        stored.SessionUser(2, "Ana", "trainee", "inv_a"),
        stored.SessionUser(3, "Bo", "trainee"),
    ]
    assessment = {
        "duration_s": 10.0,
        "trainees": [{"user": 2, "name": "Ana"}, {"user": 3, "name": "Bo"}],
    }
    shown = with_session_facts(assessment, record, users)
    assert {k: shown[k] for k in ("session", "room", "organ", "started_at", "ended_at")} == {
        "session": "s-1",
        "room": "ward",
        "organ": "liver",
        "started_at": 100.0,
        "ended_at": 110.0,
    }
    assert [t.get("person") for t in shown["trainees"]] == ["inv_a", None]
    assert "person" not in assessment["trainees"][0]  # the kept dict is left as it was
