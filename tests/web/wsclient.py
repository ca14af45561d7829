"""Test helpers: a real uvicorn server on loopback and a real ``websockets`` client that keeps
the state it reconstructs from snapshot + deltas. Waits are on frames and messages, never on
wall-clock sleeps (a timeout only bounds how long a failing test hangs)."""

from __future__ import annotations

import asyncio
import contextlib
import json

import httpx
import numpy as np
import websockets

import wire
from web.app import create_app, server
from web.settings import Settings

TIMEOUT = 10.0
SMALL = {"lattice": {"shape": [10, 6, 10]}}
#: The tests' operator token (create_app's admin_token).
ADMIN = "test-operator-token"


class Server:
    """uvicorn on 127.0.0.1, a free port, in this event loop."""

    def __init__(self, settings: Settings) -> None:
        self.settings = settings
        self.app = create_app(settings, admin_token=ADMIN)
        #: Personal invitations' tokens by (room, role, name): a name is one person.
        self.tokens: dict[tuple[str, str, str], str] = {}
        self.server = server(self.app, settings, port=0, log_level="warning")

    async def __aenter__(self) -> Server:
        self.task = asyncio.create_task(self.server.serve())
        while not self.server.started:
            await asyncio.sleep(0.01)
        port = self.server.servers[0].sockets[0].getsockname()[1]
        self.base = f"http://127.0.0.1:{port}"
        self.ws_url = f"ws://127.0.0.1:{port}/ws"
        self.http = httpx.AsyncClient(base_url=self.base, timeout=TIMEOUT)
        self.admin = httpx.AsyncClient(
            base_url=self.base, timeout=TIMEOUT, headers={"Authorization": f"Bearer {ADMIN}"}
        )
        return self

    async def __aexit__(self, *exc) -> None:
        await self.http.aclose()
        await self.admin.aclose()
        self.server.should_exit = True
        with contextlib.suppress(Exception):
            await asyncio.wait_for(self.task, 10)

    @property
    def registry(self):
        return self.app.state.registry

    async def create_room(self, body: dict | None = None) -> dict:
        response = await self.admin.post("/api/rooms", json=body or SMALL)
        assert response.status_code == 201, response.text
        return response.json()

    async def invite(self, room: str, role: str = "trainee", name: str = "u", **fields) -> dict:
        """A new invitation to ``room`` (by the operator): {id, role, kind, name, token, link}."""
        body = {"role": role, "name": name, **fields}
        response = await self.admin.post(f"/api/rooms/{room}/invitations", json=body)
        assert response.status_code == 201, response.text
        return response.json()

    async def token(self, room: str, role: str, name: str) -> str:
        """The personal token of ``name`` as ``role`` in ``room``, invited on first use."""
        key = (room, role, name)
        if key not in self.tokens:
            self.tokens[key] = (await self.invite(room, role, name))["token"]
        return self.tokens[key]


class User:
    """One WebSocket client: joins, applies every state frame, acks, records control messages."""

    def __init__(self, server: Server, room: dict, role: str = "trainee", name: str = "u",
                 ack: bool = True, token: str | None = None) -> None:  # fmt: skip
        """``token``: the invitation to join with (default: ``name``'s own, as ``role``)."""
        self.server, self.room, self.role, self.name, self.ack = server, room, role, name, ack
        self.token = token
        self.messages: list[wire.Message] = []
        self.frames: list[wire.StateFrame] = []
        self.position: np.ndarray | None = None
        self.rest: np.ndarray | None = None
        self.welcome: wire.Welcome | None = None
        self.changed = asyncio.Condition()
        self.seq = 100
        self.close_code: int | None = None
        self.close_reason = ""
        self.reading = True

    async def connect(self, join: bool = True, credentials: str | None = None, **fields) -> User:
        self.ws = await websockets.connect(self.server.ws_url, max_size=None, ping_interval=None)
        if join:
            creds = credentials or self.token
            if creds is None:
                creds = await self.server.token(self.room["room"], self.role, self.name)
            await self.send_json({"type": "join", "seq": 1, "room": self.room["room"],
                                  "role": self.role, "credentials": creds,
                                  "protocol": wire.PROTOCOL_VERSION, "client": self.name,
                                  **fields})  # fmt: skip
        self.task = asyncio.create_task(self._read())
        if join and credentials is None and set(fields) <= {"resume_token"}:  # a join that works
            await self.wait(lambda: self.position is not None)
        return self

    async def send_json(self, obj) -> None:
        await self.ws.send(json.dumps(obj))

    async def request(self, type_: str, **fields) -> int:
        self.seq += 1
        await self.send_json({"type": type_, "seq": self.seq, **fields})
        return self.seq

    async def _read(self) -> None:
        try:
            async for data in self.ws:
                if isinstance(data, bytes):
                    frame = wire.decode_binary(data)
                    if isinstance(frame, wire.WelcomeFrame):
                        self.welcome = frame.welcome
                        self.rest = frame.rest_position.copy()
                    else:
                        if self.position is None:
                            assert frame.kind == "snapshot"
                            self.position = self.rest.copy()
                        frame.apply_to(self.position, self.rest)
                        self.frames.append(frame)
                        if self.ack:
                            await self.request("ack", frame=frame.frame_seq)
                else:
                    self.messages.append(wire.decode_control(data, sender="server"))
                async with self.changed:
                    self.changed.notify_all()
        except websockets.ConnectionClosed:
            pass
        finally:
            self.close_code = self.ws.close_code
            self.close_reason = self.ws.close_reason or ""
            async with self.changed:
                self.changed.notify_all()

    async def wait(self, predicate, timeout: float = TIMEOUT):
        async with self.changed:
            await asyncio.wait_for(self.changed.wait_for(predicate), timeout)

    async def wait_message(self, type_: str, timeout: float = TIMEOUT, **match) -> wire.Message:
        def found():
            return next((m for m in self.messages if m.type == type_ and
                         all(getattr(m, k) == v for k, v in match.items())), None)  # fmt: skip

        await self.wait(lambda: found() is not None, timeout)
        return found()

    def roster(self, kind: str) -> list:
        """The users the ``roster`` messages so far say ``kind`` ("joined" or "left")."""
        return [change for m in self.messages if m.type == "roster" for change in getattr(m, kind)]

    async def wait_roster(self, kind: str, timeout: float = TIMEOUT, **match):
        """The first user a ``roster`` says ``kind`` whose fields match (SPEC §7.5)."""

        def found():
            return next((c for c in self.roster(kind)
                         if all(getattr(c, k) == v for k, v in match.items())), None)  # fmt: skip

        await self.wait(lambda: found() is not None, timeout)
        return found()

    async def wait_frames(self, count: int, timeout: float = TIMEOUT) -> None:
        start = len(self.frames)
        await self.wait(lambda: len(self.frames) >= start + count, timeout)

    async def wait_closed(self, timeout: float = TIMEOUT) -> int:
        await asyncio.wait_for(asyncio.shield(self.task), timeout)
        return self.close_code

    def errors(self) -> list[wire.Message]:
        return [m for m in self.messages if m.type == "error"]

    async def close(self) -> None:
        await self.ws.close()
        with contextlib.suppress(Exception):
            await asyncio.wait_for(self.task, 5)


def top_node(shape=(10, 6, 10), ix=5, iz=5) -> int:
    _, ny, nz = shape
    return (ix * ny + (ny - 1)) * nz + iz
