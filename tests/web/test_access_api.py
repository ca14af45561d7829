"""Access over REST and the socket: who creates, sees and manages rooms, and which tokens join
(issue 18 items 3, 5 and 6)."""

import csv
import io
from pathlib import Path

import httpx
import pytest
from wsclient import ADMIN, Server, User

UNAUTHORISED, REMOVED = 4003, 4004


def _as(server: Server, token: str) -> httpx.AsyncClient:
    return httpx.AsyncClient(base_url=server.base, headers={"Authorization": f"Bearer {token}"})


async def _instructor(server: Server, name: str) -> tuple[dict, httpx.AsyncClient]:
    response = await server.admin.post("/api/instructors", json={"name": name})
    assert response.status_code == 201, response.text
    made = response.json()
    return made, _as(server, made["token"])


async def _refused(server: Server, room: dict, token: str, role: str = "trainee") -> str:
    user = await User(server, room, role=role).connect(credentials=token)
    assert await user.wait_closed() == UNAUTHORISED
    return user.errors()[0].message


async def test_only_principals_create_and_each_sees_only_what_it_manages(server):
    assert (await server.http.post("/api/rooms", json={"phantom": "paper-box"})).status_code == 401
    alice, as_alice = await _instructor(server, "Alice")
    _, as_bob = await _instructor(server, "Bob")
    async with as_alice, as_bob:
        mine = await as_alice.post("/api/rooms", json={"lattice": {"shape": [4, 4, 4]}})
        assert mine.status_code == 201 and mine.json()["owner"] == alice["id"]
        theirs = (await as_bob.post("/api/rooms", json={"lattice": {"shape": [4, 4, 4]}})).json()
        room = mine.json()["room"]
        assert [r["room"] for r in (await as_alice.get("/api/rooms")).json()] == [room]
        everything = {r["room"] for r in (await server.admin.get("/api/rooms")).json()}
        assert everything == {room, theirs["room"]}
        assert (await server.http.get("/api/rooms")).status_code == 401
        trainee = (await server.invite(room, "trainee", "Ana"))["token"]
        async with _as(server, trainee) as as_trainee:
            assert (await as_trainee.get("/api/rooms")).status_code == 401
        # Bob cannot manage Alice's room; Alice can.
        for attempt in (
            as_bob.get(f"/api/rooms/{room}"),
            as_bob.post(f"/api/rooms/{room}/invitations", json={"name": "x"}),
            as_bob.get(f"/api/rooms/{room}/invitations"),
            as_bob.delete(f"/api/rooms/{room}"),
        ):
            response = await attempt
            assert response.status_code == 403 and response.json()["detail"]["code"] == "forbidden"
        assert (await as_alice.get(f"/api/rooms/{room}/invitations")).status_code == 200
        assert (await as_alice.get("/api/me")).json() == {
            "id": alice["id"], "kind": "instructor", "name": "Alice"}  # fmt: skip
        assert (await as_alice.get("/api/instructors")).status_code == 403  # the operator's


async def test_a_room_shows_to_its_instructors_and_observers_not_its_trainees(server):
    room = (await server.create_room())["room"]
    observer = (await server.invite(room, "observer", "Obs"))["token"]
    trainee = (await server.invite(room, "trainee", "Ana"))["token"]
    async with _as(server, observer) as as_observer, _as(server, trainee) as as_trainee:
        assert (await as_observer.get(f"/api/rooms/{room}")).status_code == 200
        assert (await as_observer.get(f"/api/rooms/{room}/stats")).status_code == 200
        assert (await as_trainee.get(f"/api/rooms/{room}")).status_code == 403
        assert (await as_observer.get(f"/api/rooms/{room}/invitations")).status_code == 401
    assert (await server.http.get(f"/api/rooms/{room}")).status_code == 401


async def test_names_come_from_the_invitation_and_links_carry_the_token(server):
    room = (await server.create_room())["room"]
    made = await server.invite(room, "trainee", "  Ana   Lima ")
    assert made["name"] == "Ana Lima" and made["link"].endswith(
        f"/#room={room}&credentials={made['token']}&name=Ana%20Lima")  # fmt: skip
    watch = await server.invite(room, "observer", "Obs")
    assert "/dashboard/#" in watch["link"] and watch["link"].endswith("&role=observer&name=Obs")
    user = await User(
        server, {"room": room}, name="I am the teacher", token=made["token"]
    ).connect()
    listed = (await server.admin.get(f"/api/rooms/{room}")).json()["users"]
    assert [u["name"] for u in listed] == ["Ana Lima"]
    assert "token" not in (await server.admin.get(f"/api/rooms/{room}/invitations")).json()[0]
    await user.close()


async def test_a_revoked_invitation_closes_its_person_and_never_joins_again(server):
    created = await server.create_room()
    room = created["room"]
    made = await server.invite(room, "trainee", "Ana")
    ana = await User(server, created, name="Ana", token=made["token"]).connect()
    done = await server.admin.delete(f"/api/rooms/{room}/invitations/{made['id']}")
    assert done.status_code == 204
    assert await ana.wait_closed() == REMOVED
    assert "revoked" in await _refused(server, created, made["token"])
    again = await server.admin.delete(f"/api/rooms/{room}/invitations/inv_nope")
    assert again.status_code == 404


async def test_remove_revokes_so_the_removed_trainees_reload_is_refused(server):
    created = await server.create_room()
    teacher = await User(server, created, role="instructor", name="T").connect()
    ana = await User(server, created, name="Ana").connect()
    await teacher.request("remove_user", user=ana.welcome.client_id, reason="out")
    assert await ana.wait_closed() == REMOVED
    token = server.tokens[(created["room"], "trainee", "Ana")]
    assert "revoked by the instructor" in await _refused(server, created, token)


async def test_tokens_of_another_room_or_role_and_expired_ones_are_refused(server):
    room_a, room_b = await server.create_room(), await server.create_room()
    made = await server.invite(room_a["room"], "trainee", "Ana")
    assert "another room" in await _refused(server, room_b, made["token"])
    assert "trainee role" in await _refused(server, room_a, made["token"], role="observer")
    soon = await server.invite(room_a["room"], "observer", "Bo", expires_in_s=60)
    access = server.app.state.access
    real = access.clock
    access.clock = lambda: real() + 61
    try:
        assert "expired" in await _refused(server, room_a, soon["token"], role="observer")
        async with _as(server, soon["token"]) as holder:
            gone = await holder.get(f"/api/rooms/{room_a['room']}")
        assert gone.status_code == 410 and gone.json()["detail"]["code"] == "expired"
    finally:
        access.clock = real


async def test_a_class_link_enrols_names_and_each_gets_its_own_identity(server):
    created = await server.create_room()
    room = created["room"]
    link = await server.invite(room, "trainee", name=None, kind="class")
    assert f"&class={link['token']}" in link["link"]
    assert "class link" in await _refused(server, created, link["token"])
    async with _as(server, link["token"]) as holder:
        ana = (await holder.post(f"/api/rooms/{room}/enrol", json={"name": "Ana"})).json()
        bo = (await holder.post(f"/api/rooms/{room}/enrol", json={"name": "Bo"})).json()
        bad = await holder.post(f"/api/rooms/{room}/enrol", json={"name": "\x07"})
        assert bad.status_code == 422
        assert ana["name"] == "Ana" and ana["token"] != bo["token"] and ana["kind"] == "personal"
        users = [await User(server, created, name=n["name"], token=n["token"]).connect()
                 for n in (ana, bo)]  # fmt: skip
        assert users[0].welcome.client_id != users[1].welcome.client_id
        await server.admin.delete(f"/api/rooms/{room}/invitations/{link['id']}")
        refused = await holder.post(f"/api/rooms/{room}/enrol", json={"name": "Cy"})
        assert refused.status_code == 410 and refused.json()["detail"]["code"] == "revoked"
    async with _as(server, ana["token"]) as personal:
        assert (await personal.post(f"/api/rooms/{room}/enrol", json={"name": "x"})).status_code \
            == 403  # fmt: skip
    for user in users:
        await user.close()


async def test_a_batch_of_names_answers_links_as_json_or_csv(server):
    room = (await server.create_room())["room"]
    path = f"/api/rooms/{room}/invitations/batch"
    made = (await server.admin.post(path, json={"names": ["Ana", "Bo", " "]})).json()
    assert [m["name"] for m in made] == ["Ana", "Bo"]
    response = await server.admin.post(path, params={"format": "csv"}, content="Cy\nDee\n",
                                       headers={"Content-Type": "text/plain"})  # fmt: skip
    assert response.status_code == 201 and response.headers["content-type"].startswith("text/csv")
    rows = list(csv.reader(io.StringIO(response.text)))
    assert rows[0] == ["name", "role", "link"] and [r[0] for r in rows[1:]] == ["Cy", "Dee"]
    assert (await server.admin.post(path, json={"names": []})).status_code == 422


async def test_the_operator_adds_lists_and_revokes_instructors(server):
    alice, as_alice = await _instructor(server, "Alice")
    async with as_alice:
        listed = (await server.admin.get("/api/instructors")).json()
        assert [(i["name"], i["revoked"]) for i in listed] == [("Alice", False)]
        done = await server.admin.delete(f"/api/instructors/{alice['id']}")
        assert done.status_code == 204
        assert (await as_alice.get("/api/me")).status_code == 401
        again = await server.admin.delete(f"/api/instructors/{alice['id']}")
        assert again.status_code == 404


async def test_every_guarded_route_shows_its_bearer_scheme_in_openapi(server):
    schema = (await server.http.get("/openapi.json")).json()
    assert schema["components"]["securitySchemes"]["HTTPBearer"]["scheme"] == "bearer"
    guarded = {
        ("/api/rooms", "post"), ("/api/rooms", "get"), ("/api/rooms/{room_id}", "delete"),
        ("/api/rooms/{room_id}/invitations", "post"), ("/api/me", "get"),
        ("/api/instructors", "post"), ("/api/rooms/{room_id}/enrol", "post"),
        ("/api/rooms/{room_id}/invitations/batch", "post"), ("/api/rooms/{room_id}", "get"),
    }  # fmt: skip
    for path, method in guarded:
        assert schema["paths"][path][method].get("security") == [{"HTTPBearer": []}], path


@pytest.fixture
async def on_disk(settings):
    async with Server(settings) as running:
        yield running, Path(settings.data_dir)


async def test_no_token_is_stored_in_clear(on_disk):
    server, data = on_disk
    alice, as_alice = await _instructor(server, "Alice")
    await as_alice.aclose()
    room = (await server.create_room())["room"]
    tokens = [ADMIN, alice["token"], (await server.invite(room, "trainee", "Ana"))["token"],
              (await server.invite(room, "trainee", kind="class", name=None))["token"]]  # fmt: skip
    server.app.state.access.writer.flush()
    stored = b"".join(path.read_bytes() for path in data.glob("softroom.db*"))
    assert b"Alice" in stored  # the bytes are readable: names are there
    for token in tokens:
        assert token.encode() not in stored
