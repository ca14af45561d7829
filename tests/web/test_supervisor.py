"""``softroom serve --workers 2`` on loopback (issue 21 items 1, 3): real processes, real sockets,
the directory read from the data directory's database. A room made through worker 0 may live
on worker 1; a join at the wrong worker follows ``moved``; a worker killed with SIGKILL has its
rooms served again by the other from their checkpoints, its clients resume, and no room is
ever owned by two leases at once (the lease history)."""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
import socket
import subprocess
import sys
import time

import httpx
import pytest
import websockets
from wsclient import TIMEOUT, User, top_node

import wire
from directory import DatabaseDirectory, owned_twice
from loadtest.client import ScriptedClient
from store import Database
from store.datadir import DATABASE_FILE

ADMIN = "workers-test-operator-token"
START_TIMEOUT_S = 180.0
SHAPE = [10, 6, 10]
ENV = {**os.environ, "SOFTROOM_ADMIN_TOKEN": ADMIN, "SOFTROOM_LOG_LEVEL": "warning",
       "SOFTROOM_CHECKPOINT_INTERVAL_S": "0.5", "SOFTROOM_LEASE_TTL_S": "2.0",
       "SOFTROOM_LEASE_RENEW_S": "0.25", "SOFTROOM_WORKER_PRESENCE_TTL_S": "2.0",
       # the killed worker stays down for the test: its rooms must come back on the other
       "SOFTROOM_WORKER_RESTART_S": "600"}  # fmt: skip


def _free_ports(count: int) -> int:
    """A port P with P .. P+count-1 free now."""
    for _ in range(100):
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            base = probe.getsockname()[1]
        if base + count > 65535:
            continue
        with contextlib.ExitStack() as held:
            try:
                for port in range(base, base + count):
                    held.enter_context(socket.socket()).bind(("127.0.0.1", port))
            except OSError:
                continue
        return base
    raise RuntimeError("no free ports")


class Cluster:
    """The supervisor and its two workers; ``http[k]`` the operator's client of worker k."""

    def __init__(self, data) -> None:
        self.data, self.port = data, _free_ports(2)
        self.bases = [f"http://127.0.0.1:{self.port + k}" for k in range(2)]
        self.ws_urls = [f"ws://127.0.0.1:{self.port + k}/ws" for k in range(2)]
        self.ws_url = self.ws_urls[0]  # where clients start (tests/web/wsclient.User)
        self.tokens: dict[tuple[str, str, str], str] = {}

    def start(self) -> Cluster:
        command = [sys.executable, "-m", "cli", "serve", "--no-demo", "--workers", "2",
                   "--host", "127.0.0.1", "--port", str(self.port),
                   "--data", str(self.data)]  # fmt: skip
        self.process = subprocess.Popen(command, env=ENV, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.PIPE, text=True)  # fmt: skip
        auth = {"Authorization": f"Bearer {ADMIN}"}
        self.http = [httpx.Client(base_url=b, timeout=TIMEOUT, headers=auth) for b in self.bases]
        deadline = time.monotonic() + START_TIMEOUT_S
        while not all(self._healthy(k) for k in range(2)):
            assert self.process.poll() is None, self.process.stderr.read()
            assert time.monotonic() < deadline, "the workers did not start"
            time.sleep(0.1)
        self.database = Database.sqlite(self.data / DATABASE_FILE)
        self.directory = DatabaseDirectory(self.database)
        return self

    def _healthy(self, k: int) -> bool:
        with contextlib.suppress(httpx.TransportError):
            return self.http[k].get("/api/health").status_code == 200
        return False

    def stop(self) -> None:
        for client in self.http:
            client.close()
        self.directory.close()
        self.database.close()
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.process.wait(60)
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()
        self.process.stderr.close()

    def worker_id(self, k: int) -> str:
        return self.http[k].get("/api/health").json()["worker"]

    def owner(self, room: str) -> str | None:
        lease = self.directory.owner(room)
        return None if lease is None else lease.worker_id

    async def token(self, room: str, role: str, name: str) -> str:
        key = (room, role, name)
        if key not in self.tokens:
            body = {"role": role, "name": name}
            created = self.http[0].post(f"/api/rooms/{room}/invitations", json=body)
            assert created.status_code == 201, created.text
            self.tokens[key] = created.json()["token"]
        return self.tokens[key]


def _until(condition, timeout_s: float = 30.0, what: str = "the condition"):
    """Poll ``condition`` until it is true (a bound on how long a failing test hangs)."""
    deadline = time.monotonic() + timeout_s
    while not (value := condition()):
        assert time.monotonic() < deadline, f"{what} did not happen in {timeout_s} s"
        time.sleep(0.05)
    return value


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    running = Cluster(tmp_path_factory.mktemp("workers") / "data").start()
    yield running
    running.stop()


@pytest.fixture(scope="module")
def rooms(cluster):
    """Two rooms made through worker 0, one at a time: the second goes to the other worker
    (the first's worker counts a room more once it announced it, its load no less)."""
    made = []
    for name in ("east", "west"):
        answer = cluster.http[0].post("/api/rooms", json={"lattice": {"shape": SHAPE},
                                                          "room": name})  # fmt: skip
        assert answer.status_code == 201, answer.text
        made.append(name)
        _until(lambda: sum(w.rooms for w in cluster.directory.workers()) == len(made),
               what="the workers announcing their rooms")  # fmt: skip
    return {cluster.owner(name): name for name in made}


def test_a_room_made_through_worker_0_may_live_on_worker_1(cluster, rooms):
    assert set(rooms) == {cluster.worker_id(0), cluster.worker_id(1)}
    on_1 = rooms[cluster.worker_id(1)]
    assert cluster.http[1].get("/api/health").json()["rooms"] == 1
    # Any worker answers for any room: worker 0 forwards the room's routes to its worker.
    stats = cluster.http[0].get(f"/api/rooms/{on_1}/stats")
    assert stats.status_code == 200 and stats.json()["tick"] >= 0
    listed = {r["room"]: r["state"] for r in cluster.http[0].get("/api/rooms").json()}
    assert listed == {"east": "open", "west": "open"}


async def test_a_join_at_the_wrong_worker_is_told_where_the_room_is(cluster, rooms):
    on_1 = rooms[cluster.worker_id(1)]
    token = await cluster.token(on_1, "trainee", "Ana")
    async with websockets.connect(cluster.ws_urls[0]) as ws:
        join = wire.Join(seq=1, room=on_1, role="trainee", credentials=token,
                         protocol=wire.PROTOCOL_VERSION, client="Ana")  # fmt: skip
        await ws.send(wire.encode_control(join))
        answer = wire.decode_control(await ws.recv(), sender="server")
        with pytest.raises(websockets.ConnectionClosed):
            await ws.recv()
    assert (answer.code, answer.location) == ("moved", cluster.ws_urls[1])
    assert ws.close_code == wire.CLOSE_CODES["moved"]
    # The load-test client follows it (SPEC §1.7).
    client = ScriptedClient(cluster.ws_urls[0], on_1, token, "Ana", time.perf_counter())
    client.role = "trainee"
    assert await client.connect(timeout_s=TIMEOUT)
    assert client.counters.moves == 1
    await client.ws.close()


async def test_a_wrong_credential_learns_nothing_of_where_a_room_is(cluster, rooms):
    on_1 = rooms[cluster.worker_id(1)]
    async with websockets.connect(cluster.ws_urls[0]) as ws:
        join = wire.Join(seq=1, room=on_1, role="trainee", credentials="not-a-token",
                         protocol=wire.PROTOCOL_VERSION, client="Eve")  # fmt: skip
        await ws.send(wire.encode_control(join))
        answer = wire.decode_control(await ws.recv(), sender="server")
    assert answer.code == "unauthorised" and answer.location is None


async def _join(cluster: Cluster, room: str, name: str, resume_token: str | None = None) -> User:
    """``name`` joined to ``room`` from worker 0, following moved answers as a client does."""
    url, deadline = cluster.ws_urls[0], time.monotonic() + 60
    token = await cluster.token(room, "trainee", name)
    while time.monotonic() < deadline:
        user = User(_At(url, cluster), {"room": room}, name=name, token=token)
        with contextlib.suppress(OSError):
            await user.connect(join=False)
            fields = {} if resume_token is None else {"resume_token": resume_token}
            await user.send_json({"type": "join", "seq": 1, "room": room, "role": "trainee",
                                  "credentials": token, "protocol": wire.PROTOCOL_VERSION,
                                  "client": name, **fields})  # fmt: skip
            await user.wait(lambda u=user: u.position is not None or u.task.done(), 30)
            if user.position is not None:
                return user
            moved = next(e for e in user.errors() if e.code == "moved")
            if moved.location:
                url = moved.location
                continue
        url = cluster.ws_urls[0]
        await asyncio.sleep(0.1)  # a retry's pause (the room is between workers)
    raise AssertionError(f"{name} could not join {room}")


class _At:
    """What wsclient.User needs of a server: the URL to connect to and the tokens."""

    def __init__(self, ws_url: str, cluster: Cluster) -> None:
        self.ws_url, self.cluster = ws_url, cluster

    async def token(self, room: str, role: str, name: str) -> str:
        return await self.cluster.token(room, role, name)


async def test_a_killed_workers_room_is_served_again_and_its_client_resumes(cluster, rooms):
    dead = cluster.worker_id(1)
    room = rooms[dead]
    user = await _join(cluster, room, "Ben")
    before = user.welcome
    await user.request("grab", node=top_node(tuple(SHAPE)))
    await user.wait_message("grab_granted")
    await user.wait_frames(30)  # a second: checkpoints every 0.5 s
    seen = user.frames[-1].tick
    os.kill(int(dead.rpartition("/")[2]), signal.SIGKILL)
    await user.wait_closed(timeout=30)

    back = await _join(cluster, room, "Ben", resume_token=before.resume_token)
    assert back.welcome.client_id == before.client_id  # the same user, resumed
    assert back.welcome.tick >= seen - 1000  # its last checkpoint, not the rest state
    assert cluster.owner(room) == cluster.worker_id(0)
    assert owned_twice(cluster.directory.history()) == []
    claims = [e for e in cluster.directory.history(room) if e.kind == "claim"]
    assert [e.worker_id for e in claims] == [dead, cluster.worker_id(0)]
    assert claims[1].fence > claims[0].fence
    await back.close()
