"""The reports of a session the real assessor scored (rooms.assessment): three trainees on a
lattice with the retraction task, the limits changed half-way; every file is made and the xAPI
statements pass Learning Locker's validator."""

import csv
import io
import json

import numpy as np
import pytest
from xapi_validator import validate

import reports
import wire
from rooms import RoomConfig, lattice_source
from rooms.assessment import Assessor
from rooms.core import RoomCore
from rooms.inputs import Joined, Requested
from rooms.limits import Limits

SHAPE = (8, 5, 8)
SECONDS = 6.0
TRAINEES = {1: ("Ana", 2, 2, 0.004), 2: ("Bo", 5, 5, 0.02), 3: ("Cy", 2, 5, 0.0)}


def _top(ix: int, iz: int) -> int:
    return int(np.ravel_multi_index((ix, SHAPE[1] - 1, iz), SHAPE))


def _session() -> dict:
    """The assessment of the scripted session, with what the web layer adds."""
    core = RoomCore(lattice_source(SHAPE), RoomConfig())
    core.assessor = Assessor(core)
    core.task = "retraction"
    rest = core.source.model.node_rest_position
    for user, (name, *_) in TRAINEES.items():
        core.apply(Joined(core.tick, user, name, "trainee"))
    ticks = int(SECONDS * core.config.physics_hz)
    for step in range(ticks // 50):
        tick = core.tick
        if step == 20:  # 1 s: Ana and Bo grasp; Cy never does
            for user, (_, ix, iz, _) in TRAINEES.items():
                if user != 3:
                    core.apply(Requested(tick, user, wire.Grab(seq=1, node=_top(ix, iz))))
        if step == 60:
            core.force_limits = Limits(0.3, 0.9, "set for this room by its instructor")
        for user, (_, ix, iz, pull) in TRAINEES.items():
            if user != 3 and 20 <= step < 90:
                target = rest[_top(ix, iz)] + [0.0, pull * min(1.0, (step - 20) / 30), 0.0]
                core.apply(Requested(tick, user, wire.Drag(seq=2 + step, target_m=target.tolist())))
        if step == 90:  # 4.5 s: both let go
            for user in (1, 2):
                core.apply(Requested(tick, user, wire.Release(seq=1000)))
        core.advance(50)
    result = core.assessor.result()
    persons = {1: "inv_ana", 2: "inv_bo", 3: None}
    for trainee in result["trainees"]:
        if persons[trainee["user"]]:
            trainee["person"] = persons[trainee["user"]]
    return {**result, "session": "s-scripted0001", "room": "lab", "organ": "lattice 8x5x8",
            "started_at": 1797516000.0, "ended_at": 1797516000.0 + SECONDS}  # fmt: skip


@pytest.fixture(scope="module")
def scored() -> dict:
    return _session()


def test_the_assessors_result_is_reportable(scored):
    assert reports.check_assessment(scored) is scored
    assert [t["name"] for t in scored["trainees"]] == ["Ana", "Bo", "Cy"]
    assert len(scored["limit_changes"]) == 2
    assert json.loads(reports.json_text(scored)) == scored


def test_the_report_has_each_trainees_plot_with_the_changed_limits(scored):
    page = reports.report_html(scored)
    assert page.count('<svg class="plot"') == 3
    assert "Limits over the session" in page and "warning 0.3 N" in page
    assert "time_s — (limit 20)" in page  # a criterion without a value (never reached)


def test_the_csv_carries_the_assessors_figures(scored):
    rows = list(csv.DictReader(io.StringIO(reports.report_csv(scored), newline="")))
    summaries = {r["name"]: r for r in rows if r["row"] == "summary"}
    for trainee in scored["trainees"]:
        peak = trainee["metrics"]["peak_force_n"]
        assert float(summaries[trainee["name"]]["peak_force_n"]) == peak
    assert [r["name"] for r in rows if r["row"] == "grasp"] == ["Ana", "Bo"]


def test_the_xapi_statements_validate(scored):
    made = reports.statements(scored, base="https://sim.example.org/xapi",
                              homepage="https://sim.example.org")  # fmt: skip
    assert validate(made) == (0, [])
    verbs = [s["verb"]["id"].rsplit("/", 1)[1] for s in made]
    # Each trainee attempted the session; Ana's and Bo's grasps were attempts that fell short.
    assert verbs.count("attempted") == 3 + 2 and verbs.count("failed") == 2
    assert {s["actor"]["name"] for s in made} == {"Ana", "Bo", "Cy"}
