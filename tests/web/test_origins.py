"""web.origins: a page on another site may not open sockets or change rooms (issue 16)."""

import dataclasses

import pytest
import websockets
from wsclient import SMALL, Server, User

from web.origins import origin_allowed
from web.settings import Settings


@pytest.mark.parametrize(
    ("origin", "host", "allowed"),
    [
        (None, "sim:8000", True),  # not a browser
        ("http://sim:8000", "sim:8000", True),  # the server's own page
        ("http://SIM:8000", "sim:8000", True),
        ("http://sim", "sim:80", True),  # default ports
        ("https://sim:8000", "sim:8000", False),  # another scheme is another origin
        ("http://evil.example", "sim:8000", False),
        ("null", "sim:8000", False),  # a sandboxed page or a file
        ("https://school.example", "sim:8000", True),  # allowed_origins
        ("https://sim.example", "10.0.0.5:8000", True),  # public_url behind a proxy
    ],
)
def test_which_origins_may_change_rooms(origin, host, allowed):
    settings = Settings(allowed_origins="https://school.example", public_url="https://sim.example/")
    assert origin_allowed(origin, host, "http", settings) is allowed


def test_a_star_allows_every_origin():
    assert origin_allowed("http://evil.example", "sim", "http", Settings(allowed_origins="*"))


async def test_a_cross_site_socket_or_room_is_refused_and_the_servers_own_page_is_not(server):
    room = await server.create_room()
    evil = {"Origin": "http://evil.example"}
    with pytest.raises(websockets.InvalidStatus) as refused:
        await websockets.connect(server.ws_url, additional_headers=evil)
    assert refused.value.response.status_code == 403
    response = await server.admin.post("/api/rooms", json=SMALL, headers=evil)
    assert response.status_code == 403 and response.json()["detail"]["code"] == "forbidden_origin"
    files = {"file": ("x.obj", b"v 0 0 0\n", "text/plain")}
    assert (
        await server.admin.post("/api/rooms/upload", files=files, headers=evil)
    ).status_code == 403
    listed = await server.admin.get("/api/rooms", headers=evil)
    assert listed.status_code == 200  # reads stay open
    own = {"Origin": server.base}
    assert (await server.admin.post("/api/rooms", json=SMALL, headers=own)).status_code == 201
    user = await User(server, room).connect()  # no Origin: a non-browser client
    await user.close()


async def test_an_allowed_origin_may(settings):
    allowed = dataclasses.replace(settings, allowed_origins="http://evil.example")
    async with Server(allowed) as running:
        response = await running.admin.post(
            "/api/rooms", json=SMALL, headers={"Origin": "http://evil.example"}
        )
        assert response.status_code == 201
