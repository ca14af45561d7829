"""Test helpers for replays: a session recorded by a real server (a trainee grabs and drags,
then the room closes), opened as a replay over REST and joined with its pass."""

from __future__ import annotations

import asyncio

import httpx
from wsclient import SMALL, Server, User, top_node

from store import recordings as stored


def as_principal(server: Server, token: str) -> httpx.AsyncClient:
    return httpx.AsyncClient(base_url=server.base, headers={"Authorization": f"Bearer {token}"})


async def instructor(server: Server, name: str) -> tuple[dict, httpx.AsyncClient]:
    response = await server.admin.post("/api/instructors", json={"name": name})
    assert response.status_code == 201, response.text
    made = response.json()
    return made, as_principal(server, made["token"])


def sessions(server: Server, room_id: str) -> list[stored.SessionRecord]:
    with server.app.state.store.database.engine.connect() as connection:
        return stored.list_sessions(connection, room_id)


async def record_session(server: Server, owner: httpx.AsyncClient | None = None,
                         frames: int = 45, close: bool = True, body: dict | None = None,
                         seen: list | None = None) -> tuple[dict, str]:  # fmt: skip
    """A room of ``owner`` (default the operator; ``body``: its request, default a small box)
    where a trainee grabs and drags for about ``frames`` frames, then closed (its session
    ends); (the room, its session id). ``seen``: gets the messages the trainee got."""
    owner = owner or server.admin
    response = await owner.post("/api/rooms", json=body or SMALL)
    assert response.status_code == 201, response.text
    room = response.json()
    trainee = await User(server, room, name="ana").connect()
    node = top_node()
    await trainee.request("grab", node=node)
    await trainee.wait_message("grab_granted")
    for step in range(frames // 3):
        target = trainee.rest[node] + [0.0, 0.0003 * step, 0.0]
        await trainee.request("drag", target_m=target.tolist())
        await trainee.wait_frames(3)
    await trainee.close()
    if seen is not None:
        seen.extend(trainee.messages)
    if close:
        assert (await owner.post(f"/api/rooms/{room['room']}/close")).status_code == 200
    await asyncio.to_thread(server.app.state.store.writer.flush)
    (session,) = await asyncio.to_thread(sessions, server, room["room"])
    return room, session.id


async def open_replay(server: Server, session_id: str, client: httpx.AsyncClient | None = None):
    return await (client or server.admin).post(f"/api/sessions/{session_id}/replay")


async def watcher(server: Server, opened: dict, name: str = "teacher") -> User:
    """A watcher joined to the replay room ``opened`` (the REST answer) with its pass."""
    room = {"room": opened["room"]}
    user = User(server, room, role="instructor", name=name, token=opened["credentials"])
    return await user.connect()


async def replay_event(user: User, **match):
    """The first ``replay`` event with ``match`` from now on."""
    start = len(user.messages)

    def found():
        return next((m for m in user.messages[start:] if m.type == "replay" and
                     all(getattr(m, k) == v for k, v in match.items())), None)  # fmt: skip

    await user.wait(lambda: found() is not None)
    return found()
