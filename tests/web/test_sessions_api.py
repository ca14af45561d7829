"""Sessions over REST (issue 19): a room's sessions list newest first with their metadata, to
the room's owner and the operator only; a live one says so, a closed one is complete; a deleted
room's sessions still list; unknown ones are 404."""

import httpx
from wsclient import Server, User, top_node


def _as(server: Server, token: str) -> httpx.AsyncClient:
    return httpx.AsyncClient(base_url=server.base, headers={"Authorization": f"Bearer {token}"})


async def _instructor(server: Server, name: str) -> httpx.AsyncClient:
    response = await server.admin.post("/api/instructors", json={"name": name})
    assert response.status_code == 201, response.text
    return _as(server, response.json()["token"])


async def test_a_rooms_sessions_list_with_their_metadata(server):
    created = await server.create_room({"lattice": {"shape": [10, 6, 10]}, "room": "ward-1"})
    ana = await User(server, created, name="Ana").connect()
    await ana.request("grab", node=top_node())
    await ana.wait_frames(45)  # past the room's first second: its join is written
    server.app.state.store.writer.flush()
    (live,) = (await server.admin.get("/api/rooms/ward-1/sessions")).json()
    assert live["live"] and not live["complete"] and not live["truncated"]
    assert live["room"] == "ward-1" and live["session"].startswith("s-")
    assert [t["name"] for t in live["trainees"]] == ["Ana"]
    assert live["trainees"][0]["person"].startswith("inv_")
    await ana.close()
    assert (await server.admin.post("/api/rooms/ward-1/close")).status_code == 200
    await server.admin.post("/api/rooms/ward-1/reopen")
    newest, first = (await server.admin.get("/api/rooms/ward-1/sessions")).json()
    assert newest["live"] and first["session"] == live["session"]
    assert first["complete"] and not first["live"] and first["ended_at"] >= first["started_at"]
    assert first["ticks"] == first["end_tick"] - first["start_tick"] > 0
    assert first["duration_s"] == first["ticks"] / 1000.0
    one = (await server.admin.get(f"/api/sessions/{first['session']}")).json()
    assert one == first
    assert (await server.admin.delete("/api/rooms/ward-1")).status_code == 204
    after = (await server.admin.get("/api/rooms/ward-1/sessions")).json()
    assert [s["session"] for s in after] == [newest["session"], first["session"]]
    assert all(s["complete"] for s in after)


async def test_only_the_owner_and_the_operator_see_a_rooms_sessions(server):
    as_alice = await _instructor(server, "Alice")
    as_bob = await _instructor(server, "Bob")
    async with as_alice, as_bob:
        made = await as_alice.post("/api/rooms", json={"lattice": {"shape": [4, 4, 4]}})
        room = made.json()["room"]
        (session,) = (await as_alice.get(f"/api/rooms/{room}/sessions")).json()
        assert (await server.admin.get(f"/api/sessions/{session['session']}")).status_code == 200
        for path in (f"/api/rooms/{room}/sessions", f"/api/sessions/{session['session']}"):
            refused = await as_bob.get(path)
            assert refused.status_code == 403 and refused.json()["detail"]["code"] == "forbidden"
            assert (await server.http.get(path)).status_code == 401
    missing = await server.admin.get("/api/sessions/s-nothing")
    assert missing.status_code == 404 and missing.json()["detail"]["code"] == "no_such_session"
    nowhere = await server.admin.get("/api/rooms/nowhere/sessions")
    assert nowhere.status_code == 404 and nowhere.json()["detail"]["code"] == "no_such_room"
