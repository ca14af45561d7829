"""The report downloads of a session (issue 19 item 5): who may, what comes, and the errors."""

import csv
import io
import json

import httpx
import pytest
from wsclient import Server

import reports
from web.reports_api import xapi_iris
from web.settings import Settings

SESSION = "s-Ab12_cd.ef-34"
ROUTES = ("report", "report.csv", "report.json", "xapi.json")


def _assessment(room: str) -> dict:
    t_s = [i / 100 for i in range(300)]
    force = [round(3.0 * min(t, 3.0 - t), 4) for t in t_s]
    metrics = {"peak_force_n": max(force), "mean_force_n": 2.0, "impulse_n_s": 6.7,
               "time_over_warning_s": 1.0, "time_over_damage_s": 0.0, "breaches": 1,
               "grasps": 1, "grasp_time_s": 3.0, "path_length_m": 0.02,
               "max_displacement_m": 0.006, "peak_strain": 0.04}  # fmt: skip
    grasp = {"number": 1, "start_s": 0.0, "end_s": 3.0, "node": 12,
             **{k: v for k, v in metrics.items() if k != "grasps"}}  # fmt: skip
    return {
        "physics_hz": 1000.0, "sample_hz": 100.0, "start_tick": 0, "end_tick": 3000,
        "duration_s": 3.0, "limits": {"warning_n": 2.0, "damage_n": 5.0, "source": "lattice"},
        "task": None,
        "trainees": [{"user": 2, "name": "Ana", "person": "inv_x", "metrics": metrics,
                      "grasps": [grasp], "attempts": [],
                      "force_series": {"t_s": t_s, "force_n": force}}],
        "breaches": [{"user": 2, "tick": 670, "time_s": 0.67, "level": "warning",
                      "force_n": 2.01}],
        "room": room, "organ": "lattice", "started_at": 1797516000.0, "ended_at": 1797516003.0,
    }  # fmt: skip


class Sessions:
    """A session source of fixed sessions: id → (room id, assessment or None)."""

    def __init__(self, sessions: dict[str, tuple[str, dict | None]]) -> None:
        self.sessions = sessions
        self.loaded: list[str] = []

    def room_of(self, session_id: str) -> str | None:
        return self.sessions[session_id][0] if session_id in self.sessions else None

    def load_assessment(self, session_id: str) -> dict | None:
        self.loaded.append(session_id)
        return self.sessions[session_id][1]


def _as(server: Server, token: str) -> httpx.AsyncClient:
    return httpx.AsyncClient(base_url=server.base, headers={"Authorization": f"Bearer {token}"})


async def _owned_room(server: Server, name: str) -> tuple[str, str]:
    """A room of a new instructor ``name``, and that instructor's token."""
    token = (await server.admin.post("/api/instructors", json={"name": name})).json()["token"]
    async with _as(server, token) as client:
        created = await client.post("/api/rooms", json={"lattice": {"shape": [4, 4, 4]}})
    assert created.status_code == 201, created.text
    return created.json()["room"], token


async def test_the_rooms_owner_downloads_the_report_csv_json_and_xapi(server):
    room, owner = await _owned_room(server, "Alice")
    assessment = _assessment(room)
    server.app.state.session_source = Sessions({SESSION: (room, assessment)})
    async with _as(server, owner) as as_owner:
        page = await as_owner.get(f"/api/sessions/{SESSION}/report")
        table = await as_owner.get(f"/api/sessions/{SESSION}/report.csv")
        data = await as_owner.get(f"/api/sessions/{SESSION}/report.json")
        xapi = await as_owner.get(f"/api/sessions/{SESSION}/xapi.json")
        saved = await as_owner.get(f"/api/sessions/{SESSION}/report", params={"download": "true"})
    assert page.status_code == 200 and page.headers["content-type"] == "text/html; charset=utf-8"
    assert (
        page.headers["content-disposition"] == f'inline; filename="softroom-{SESSION}-report.html"'
    )
    assert saved.headers["content-disposition"].startswith("attachment;")
    assert "<svg" in page.text and "Ana" in page.text
    assert table.headers["content-disposition"] == f'attachment; filename="softroom-{SESSION}.csv"'
    rows = list(csv.DictReader(io.StringIO(table.text, newline="")))
    assert [(r["row"], r["session"]) for r in rows] == [("grasp", SESSION), ("summary", SESSION)]
    assert data.json() == {"session": SESSION, **assessment}
    assert data.headers["content-disposition"] == f'attachment; filename="softroom-{SESSION}.json"'
    statements = xapi.json()
    assert xapi.headers["content-disposition"].endswith(f'filename="softroom-{SESSION}-xapi.json"')
    base, homepage = xapi_iris(server.settings)
    assert statements[0]["object"]["id"] == f"{base}/sessions/{SESSION}"
    assert statements[0]["actor"]["account"] == {"homePage": homepage, "name": "inv_x"}


async def test_only_the_rooms_owner_and_the_operator_may(server):
    room, owner = await _owned_room(server, "Alice")
    _, other = await _owned_room(server, "Bob")
    sessions = Sessions({SESSION: (room, _assessment(room)), "s-gone": ("deleted", None)})
    server.app.state.session_source = sessions
    trainee = (await server.invite(room, "trainee", "Ana"))["token"]
    async with (
        _as(server, owner) as as_owner,
        _as(server, other) as as_other,
        _as(server, trainee) as as_trainee,
    ):
        for route in ROUTES:
            path = f"/api/sessions/{SESSION}/{route}"
            assert (await server.http.get(path)).status_code == 401
            assert (await as_trainee.get(path)).status_code == 401
            refused = await as_other.get(path)
            assert refused.status_code == 403 and refused.json()["detail"]["code"] == "forbidden"
            assert (await server.admin.get(path)).status_code == 200
        # A session of a room deleted since: only the operator's.
        assert (await as_owner.get("/api/sessions/s-gone/report")).status_code == 403
    assert sessions.loaded == [SESSION] * len(ROUTES)  # nothing loaded for a refused caller


async def test_unknown_sessions_and_sessions_without_an_assessment_are_404(server):
    room = (await server.create_room())["room"]
    for path in ("/api/sessions/s-none/report", "/api/sessions/s-none/xapi.json"):
        missing = await server.admin.get(path)  # no source wired: no session is known
        assert missing.status_code == 404 and missing.json()["detail"]["code"] == "no_such_session"
    server.app.state.session_source = Sessions({SESSION: (room, None)})
    for session, code in (("s-none", "no_such_session"), ("bad id!", "no_such_session"),
                          (SESSION, "no_assessment")):  # fmt: skip
        answer = await server.admin.get(f"/api/sessions/{session}/report.csv")
        assert answer.status_code == 404 and answer.json()["detail"]["code"] == code


async def test_an_assessment_that_cannot_be_reported_says_why(server):
    room = (await server.create_room())["room"]
    broken = _assessment(room)
    broken["limits"]["warning_n"] = 9.0
    server.app.state.session_source = Sessions({SESSION: (room, broken)})
    answer = await server.admin.get(f"/api/sessions/{SESSION}/report")
    assert answer.status_code == 500
    assert answer.json()["detail"]["code"] == "bad_assessment"
    assert "warning_n <= damage_n" in answer.json()["detail"]["message"]


@pytest.mark.parametrize(
    ("changes", "iris"),
    [
        ({}, ("http://127.0.0.1:8000/xapi", "http://127.0.0.1:8000")),
        ({"public_url": "https://sim.example.org/"},
         ("https://sim.example.org/xapi", "https://sim.example.org")),
        ({"public_url": "https://sim.example.org", "xapi_base": "https://lrs.example/v/sim",
          "xapi_homepage": "https://id.example"}, ("https://lrs.example/v/sim", "https://id.example")),
    ],
)  # fmt: skip
def test_xapi_iris_follow_the_settings(changes, iris):
    assert xapi_iris(Settings(**changes)) == iris


def test_the_xapi_download_is_the_statements_as_json():
    made = reports.statements_json(_assessment("r") | {"session": SESSION}, base="https://a.example",
                                   homepage="https://a.example")  # fmt: skip
    assert [s["verb"]["id"] for s in json.loads(made)] == [
        "http://adlnet.gov/expapi/verbs/attempted"
    ]
