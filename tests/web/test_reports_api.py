"""The report downloads of a recorded session (issue 19 item 5): who may, what comes, and the
errors; the sessions are kept in the server's store as the recorder keeps them."""

import csv
import io
import json
import os
import shutil
import subprocess
from pathlib import Path

import httpx
import numpy as np
import pytest
from wsclient import Server, User, top_node

import reports
from store import recordings as stored
from web.reports_api import xapi_iris
from web.settings import Settings

SESSION = "s-Ab12_cd.ef-34"
ROUTES = ("report", "report.csv", "report.json", "xapi.json")
STARTED = 1797516000.0
ROOT = Path(__file__).resolve().parents[2]
VALIDATOR_PACKAGE = ROOT / "client" / "node_modules" / "@learninglocker" / "xapi-validation"


def _assessment() -> dict:
    """rooms.assessment's result for a 3-second session with one trainee."""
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
        "limit_changes": [{"time_s": 0.0, "warning_n": 2.0, "damage_n": 5.0}], "task": None,
        "trainees": [{"user": 2, "name": "Ana", "role": "trainee", "metrics": metrics,
                      "grasps": [grasp], "attempts": [],
                      "force_series": {"t_s": t_s, "force_n": force}}],
        "breaches": [{"user": 2, "tick": 670, "time_s": 0.67, "level": "warning",
                      "force_n": 2.01}],
    }  # fmt: skip


def _record(server: Server, room: str, owner: str, assessment: dict | None) -> None:
    """A session of ``room`` kept in the server's store as the recorder keeps one: started,
    a chunk with its users, and ended with ``assessment`` (None: cut off, none kept)."""
    record = stored.SessionRecord(
        id=SESSION, room_id=room, owner_id=owner,
        source={"kind": "lattice", "shape": [4, 4, 4], "neighbours": 18, "spacing_m": 0.004,
                "fixed": "bottom"},
        material=None, options={}, engine="test", started_at=STARTED, start_tick=0, end_tick=0,
    )  # fmt: skip
    users = [stored.SessionUser(2, "Ana", "trainee", "inv_x")]
    chunk = stored.ChunkRecord(SESSION, 0, 0, 1, 3000, b"", users=users)

    def write(connection) -> None:
        stored.start_session(connection, record)
        stored.add_chunk(connection, chunk)
        if assessment is not None:
            stored.finish_session(connection, SESSION, STARTED + 3.0, assessment)

    server.app.state.store.writer.submit(write).result()


def _as(server: Server, token: str) -> httpx.AsyncClient:
    return httpx.AsyncClient(base_url=server.base, headers={"Authorization": f"Bearer {token}"})


async def _owned_room(server: Server, name: str) -> tuple[str, str, str]:
    """A room of a new instructor ``name``: the room, the instructor's id and token."""
    made = (await server.admin.post("/api/instructors", json={"name": name})).json()
    async with _as(server, made["token"]) as client:
        created = await client.post("/api/rooms", json={"lattice": {"shape": [4, 4, 4]}})
    assert created.status_code == 201, created.text
    return created.json()["room"], made["id"], made["token"]


async def test_the_rooms_owner_downloads_the_report_csv_json_and_xapi(server):
    room, owner, token = await _owned_room(server, "Alice")
    _record(server, room, owner, _assessment())
    async with _as(server, token) as as_owner:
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
    assert (
        "<svg" in page.text
        and "Ana" in page.text
        and "lattice 4\N{MULTIPLICATION SIGN}4\N{MULTIPLICATION SIGN}4" in page.text
    )
    assert table.headers["content-disposition"] == f'attachment; filename="softroom-{SESSION}.csv"'
    rows = list(csv.DictReader(io.StringIO(table.text, newline="")))
    assert [(r["row"], r["session"], r["room"]) for r in rows] == [
        ("grasp", SESSION, room), ("summary", SESSION, room)]  # fmt: skip
    assert data.headers["content-disposition"] == f'attachment; filename="softroom-{SESSION}.json"'
    kept = data.json()
    assert {k: kept[k] for k in ("session", "room", "started_at", "ended_at")} == {
        "session": SESSION,
        "room": room,
        "started_at": STARTED,
        "ended_at": STARTED + 3.0,
    }
    assert kept["trainees"][0]["person"] == "inv_x"  # from the session's users
    assert {k: kept[k] for k in _assessment() if k != "trainees"} == {
        k: v for k, v in _assessment().items() if k != "trainees"}  # fmt: skip
    statements = xapi.json()
    assert xapi.headers["content-disposition"].endswith(f'filename="softroom-{SESSION}-xapi.json"')
    base, homepage = xapi_iris(server.settings)
    assert statements[0]["object"]["id"] == f"{base}/sessions/{SESSION}"
    assert statements[0]["actor"]["account"] == {"homePage": homepage, "name": "inv_x"}
    assert statements[0]["timestamp"] == "2026-12-17T14:00:00.000Z"


async def test_only_the_rooms_owner_and_the_operator_may(server):
    room, owner, token = await _owned_room(server, "Alice")
    _, _, other = await _owned_room(server, "Bob")
    _record(server, room, owner, _assessment())
    trainee = (await server.invite(room, "trainee", "Ana"))["token"]
    async with (
        _as(server, token) as as_owner,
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
        # The room deleted: its sessions stay its owner's.
        assert (await as_owner.delete(f"/api/rooms/{room}")).status_code in (200, 204)
        assert (await as_owner.get(f"/api/sessions/{SESSION}/report")).status_code == 200


async def test_unknown_sessions_and_sessions_without_an_assessment_are_404(server):
    room, owner, _ = await _owned_room(server, "Alice")
    _record(server, room, owner, None)  # cut off: no assessment kept
    for session, code in (("s-none", "no_such_session"), ("bad id!", "no_such_session"),
                          (SESSION, "no_assessment")):  # fmt: skip
        answer = await server.admin.get(f"/api/sessions/{session}/report.csv")
        assert answer.status_code == 404 and answer.json()["detail"]["code"] == code


async def test_an_assessment_that_cannot_be_reported_says_why(server):
    room, owner, _ = await _owned_room(server, "Alice")
    broken = _assessment()
    broken["limits"]["warning_n"] = 9.0
    _record(server, room, owner, broken)
    answer = await server.admin.get(f"/api/sessions/{SESSION}/report")
    assert answer.status_code == 500
    assert answer.json()["detail"]["code"] == "bad_assessment"
    assert "warning_n <= damage_n" in answer.json()["detail"]["message"]


async def test_the_loader_is_the_apps_to_choose(server):
    room, owner, _ = await _owned_room(server, "Alice")
    _record(server, room, owner, None)
    rescored = {**_assessment(), "session": SESSION, "room": room}
    server.app.state.load_assessment = {SESSION: rescored}.get  # e.g. a re-scoring by replay
    answer = await server.admin.get(f"/api/sessions/{SESSION}/report.json")
    assert answer.status_code == 200 and answer.json() == rescored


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
    made = reports.statements_json(_assessment() | {"session": SESSION}, base="https://a.example",
                                   homepage="https://a.example")  # fmt: skip
    assert [s["verb"]["id"] for s in json.loads(made)] == [
        "http://adlnet.gov/expapi/verbs/attempted"
    ]


def _validate_xapi(statements: list) -> subprocess.CompletedProcess:
    """Learning Locker's validator on ``statements`` (server/reports/validate_xapi.mjs)."""
    if shutil.which("node") is None or not VALIDATOR_PACKAGE.is_dir():
        message = "the xAPI validator needs node and client/node_modules (cd client && npm ci)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return subprocess.run(["node", str(ROOT / "server" / "reports" / "validate_xapi.mjs")],
                          input=json.dumps(statements), capture_output=True, text=True,
                          timeout=60, check=False)  # fmt: skip


async def test_a_recorded_session_closed_reports_what_the_trainee_did(server):
    created = await server.create_room(
        {"lattice": {"shape": [10, 6, 10]}, "room": "ward-9", "task": "retraction"})  # fmt: skip
    room = server.registry.get("ward-9")
    node = top_node()
    rest = room.source.model.node_rest_position[node]
    ana = await User(server, created, name="Ana").connect()
    await ana.request("grab", node=node)
    for step in range(1, 11):
        await ana.request("drag", target_m=(rest + np.array([0.0, 0.001 * step, 0.0])).tolist())
        await ana.wait_frames(4)
    await ana.request("release")
    await ana.wait_frames(4)
    await ana.close()
    assert (await server.admin.post("/api/rooms/ward-9/close")).status_code == 200
    server.app.state.store.writer.flush()
    (session,) = (await server.admin.get("/api/rooms/ward-9/sessions")).json()
    assert session["complete"] and session["assessed"]
    base = f"/api/sessions/{session['session']}"
    kept = (await server.admin.get(f"{base}/report.json")).json()
    (trainee,) = kept["trainees"]
    assert trainee["name"] == "Ana" and trainee["person"].startswith("inv_")
    assert trainee["metrics"]["grasps"] == 1 and trainee["metrics"]["peak_force_n"] > 0
    assert (
        kept["task"]["name"] == "retraction"
        and kept["organ"] == "lattice 10\N{MULTIPLICATION SIGN}6\N{MULTIPLICATION SIGN}10"
    )
    page = await server.admin.get(f"{base}/report")
    assert page.status_code == 200 and page.text.count('<svg class="plot"') == 1
    rows = (await server.admin.get(f"{base}/report.csv")).text.splitlines()
    assert len(rows) == 1 + 2  # the header, Ana's grasp, Ana's summary
    statements = (await server.admin.get(f"{base}/xapi.json")).json()
    checked = _validate_xapi(statements)
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert [s["verb"]["id"].rsplit("/", 1)[1] for s in statements][:2] == ["attempted"] * 2
