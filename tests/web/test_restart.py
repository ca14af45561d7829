"""Rooms, links and users survive a server killed with SIGKILL (issue 18, "done when"): a real
``softroom serve`` process on a data directory, real sockets, the same directory after."""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
import socket
import subprocess
import sys

import httpx
import numpy as np
import trimesh
from wsclient import TIMEOUT, User, top_node

from wire import CLOSE_CODES

ADMIN = "restart-test-operator-token"
#: How long a server process may take to serve (it compiles or loads its kernels first).
START_TIMEOUT_S = 180.0
SHAPE = [10, 6, 10]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _command(data, port: int) -> list[str]:
    return [sys.executable, "-m", "cli", "serve", "--no-demo", "--workers", "1",
            "--host", "127.0.0.1", "--port", str(port), "--data", str(data)]  # fmt: skip


ENV = {**os.environ, "SOFTROOM_ADMIN_TOKEN": ADMIN, "SOFTROOM_CHECKPOINT_INTERVAL_S": "0.5",
       "SOFTROOM_LOG_LEVEL": "warning"}  # fmt: skip


class ProcessServer:
    """``softroom serve`` in its own process; what tests/web/wsclient.User needs of a server."""

    def __init__(self, data, database_url: str = "") -> None:
        self.data, self.port = data, _free_port()
        self.env = {**ENV, "SOFTROOM_DATABASE_URL": database_url}
        self.base = f"http://127.0.0.1:{self.port}"
        self.ws_url = f"ws://127.0.0.1:{self.port}/ws"
        self.tokens: dict[tuple[str, str, str], str] = {}

    async def __aenter__(self) -> ProcessServer:
        self.process = subprocess.Popen(
            _command(self.data, self.port), env=self.env, stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        self.admin = httpx.AsyncClient(base_url=self.base, timeout=TIMEOUT,
                                       headers={"Authorization": f"Bearer {ADMIN}"})  # fmt: skip
        loop = asyncio.get_running_loop()
        deadline = loop.time() + START_TIMEOUT_S
        while True:
            assert self.process.poll() is None, self.process.stderr.read()
            with contextlib.suppress(httpx.TransportError):
                if (await self.admin.get("/api/health")).status_code == 200:
                    return self
            assert loop.time() < deadline, "the server did not start"
            await asyncio.sleep(0.1)

    async def __aexit__(self, *exc) -> None:
        await self.admin.aclose()
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.process.wait(30)
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()
        self.process.stderr.close()

    def kill(self) -> None:
        self.process.send_signal(signal.SIGKILL)
        self.process.wait()

    async def token(self, room: str, role: str, name: str) -> str:
        key = (room, role, name)
        if key not in self.tokens:
            body = {"role": role, "name": name}
            created = await self.admin.post(f"/api/rooms/{room}/invitations", json=body)
            assert created.status_code == 201, created.text
            self.tokens[key] = created.json()["token"]
            self.tokens[(room, "id", name)] = created.json()["id"]
        return self.tokens[key]


def _organ_obj() -> bytes:
    return trimesh.creation.icosphere(subdivisions=2, radius=0.04).export(file_type="obj").encode()


def _displaced(user: User) -> float:
    return float(np.abs(user.position - user.rest).max())


async def _pull(user: User, node: int) -> None:
    await user.request("grab", node=node)
    await user.wait_message("grab_granted")
    await user.request("drag", target_m=[float(x) for x in user.rest[node] + [0, 0.01, 0]])


async def test_rooms_links_and_users_survive_sigkill(tmp_path):
    data = tmp_path / "data"
    names = ("Ana", "Ben", "Cleo")
    async with ProcessServer(data) as first:
        second = subprocess.run(_command(data, _free_port()), env=ENV, capture_output=True,
                                text=True, timeout=START_TIMEOUT_S)  # fmt: skip
        assert second.returncode == 2 and "another softroom server" in second.stderr
        assert "Traceback" not in second.stderr

        box = (await first.admin.post("/api/rooms", json={"lattice": {"shape": SHAPE},
                                                          "room": "ward"})).json()  # fmt: skip
        upload = await first.admin.post(
            "/api/rooms/upload", files={"file": ("organ.obj", _organ_obj())},
            data={"units": "m", "options": '{"room": "organ"}'},
        )  # fmt: skip
        assert upload.status_code == 201, upload.text
        users = [await User(first, box, name=name).connect() for name in names]
        ids = {user.name: user.welcome.client_id for user in users}
        for k, user in enumerate(users):
            await _pull(user, top_node(tuple(SHAPE), ix=2 + 3 * k))
        await users[0].wait(lambda: _displaced(users[0]) > 2e-3, timeout=30)
        cleo = first.tokens[("ward", "id", "Cleo")]
        assert (await first.admin.delete(f"/api/rooms/ward/invitations/{cleo}")).status_code == 204
        assert await users[2].wait_closed() == CLOSE_CODES["removed"]
        await users[0].wait_frames(60)  # two seconds: checkpoints every 0.5 s
        seen = users[0].frames[-1].tick
        first.kill()
        for user in users[:2]:
            await user.wait_closed()

    async with ProcessServer(data) as again:
        again.tokens = first.tokens  # the links handed out before the crash
        listed = {r["room"]: r for r in (await again.admin.get("/api/rooms")).json()}
        assert {room: r["state"] for room, r in listed.items()} == {"ward": "open", "organ": "open"}
        # At its last checkpoint: at most an interval (0.5 s, 500 ticks) and the frames in
        # flight before the tick the trainee last saw, not back at rest at tick 0.
        restored = listed["ward"]["info"]["figures"]["tick"]
        assert seen - 1000 <= restored
        back = [await User(again, box, name=name).connect() for name in names[:2]]
        for user in back:
            assert user.welcome.client_id == ids[user.name]  # the same users, by their links
        assert {u.name for u in back[0].welcome.users} >= {"Ben"}
        cleo_link = again.tokens[("ward", "trainee", "Cleo")]
        refused = await User(again, box, name="Cleo").connect(credentials=cleo_link)
        assert await refused.wait_closed() == CLOSE_CODES["unauthorised"]
        assert "revoked" in next(e.message for e in refused.errors())
        for user in back:
            await user.close()


async def test_rooms_on_postgresql_survive_sigkill(tmp_path, postgres):
    url = postgres.new_database()
    async with ProcessServer(tmp_path / "data", url) as first:
        box = (await first.admin.post("/api/rooms", json={"lattice": {"shape": SHAPE},
                                                          "room": "ward"})).json()  # fmt: skip
        ana = await User(first, box, name="Ana").connect()
        await _pull(ana, top_node(tuple(SHAPE)))
        await ana.wait(lambda: _displaced(ana) > 2e-3, timeout=30)
        await ana.wait_frames(45)  # 1.5 s: checkpoints every 0.5 s
        seen = ana.frames[-1].tick
        first.kill()
        await ana.wait_closed()
    assert not (tmp_path / "data" / "softroom.db").exists()  # the rooms live in PostgreSQL

    async with ProcessServer(tmp_path / "data", url) as again:
        again.tokens = first.tokens
        (ward,) = (await again.admin.get("/api/rooms")).json()
        assert ward["state"] == "open" and seen - 1000 <= ward["info"]["figures"]["tick"]
        back = await User(again, box, name="Ana").connect()
        assert back.welcome.client_id == ana.welcome.client_id
        await back.close()


def test_a_damaged_database_stops_the_server_with_what_to_do(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    (data / "softroom.db").write_bytes(b"not a database, a text file someone saved here\n" * 100)
    result = subprocess.run(_command(data, _free_port()), env=ENV, capture_output=True, text=True,
                            timeout=START_TIMEOUT_S)  # fmt: skip
    assert result.returncode == 2
    assert "cannot be read" in result.stderr and "backup" in result.stderr
    assert "Traceback" not in result.stderr
