"""Test helpers for ``softroom serve --workers N`` (issue 21): the supervisor in its own process
on loopback, its workers' clients, and a client that joins as a browser does, following
``moved`` (SPEC §1.7). Waits poll with a deadline that only bounds a failing test."""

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
from wsclient import TIMEOUT, User

import wire
from directory import Directory, open_directory
from store import Database
from store.datadir import DATABASE_FILE

ADMIN = "workers-test-operator-token"
START_TIMEOUT_S = 180.0
ENV = {**os.environ, "SOFTROOM_ADMIN_TOKEN": ADMIN, "SOFTROOM_LOG_LEVEL": "warning",
       "SOFTROOM_CHECKPOINT_INTERVAL_S": "0.5", "SOFTROOM_LEASE_TTL_S": "2.0",
       "SOFTROOM_LEASE_RENEW_S": "0.25", "SOFTROOM_WORKER_PRESENCE_TTL_S": "2.0",
       # a killed worker stays down for the test: its rooms must come back on another
       "SOFTROOM_WORKER_RESTART_S": "600"}  # fmt: skip


def free_ports(count: int) -> int:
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
    """One supervisor (a "machine") and its ``workers``; ``http[k]`` the operator's client of
    worker k. ``database_url``, ``redis_url``: shared with other machines (the directory is
    then Redis'), else the data directory's SQLite file and its own directory."""

    def __init__(self, data, workers: int = 2, database_url: str = "", redis_url: str = "",
                 env: dict[str, str] | None = None) -> None:  # fmt: skip
        self.data, self.workers, self.port = data, workers, free_ports(workers)
        self.env = env or {}
        self.database_url, self.redis_url = database_url, redis_url
        self.bases = [f"http://127.0.0.1:{self.port + k}" for k in range(workers)]
        self.ws_urls = [f"ws://127.0.0.1:{self.port + k}/ws" for k in range(workers)]
        self.ws_url = self.ws_urls[0]  # where clients start (tests/web/wsclient.User)
        self.tokens: dict[tuple[str, str, str], str] = {}

    def start(self) -> Cluster:
        command = [sys.executable, "-m", "cli", "serve", "--no-demo",
                   "--workers", str(self.workers), "--host", "127.0.0.1",
                   "--port", str(self.port), "--data", str(self.data)]  # fmt: skip
        env = {**ENV, "SOFTROOM_DATABASE_URL": self.database_url,
               "SOFTROOM_REDIS_URL": self.redis_url, **self.env}  # fmt: skip
        self.process = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.PIPE, text=True)  # fmt: skip
        auth = {"Authorization": f"Bearer {ADMIN}"}
        self.http = [httpx.Client(base_url=b, timeout=TIMEOUT, headers=auth) for b in self.bases]
        deadline = time.monotonic() + START_TIMEOUT_S
        while not all(self._healthy(k) for k in range(self.workers)):
            assert self.process.poll() is None, self.process.stderr.read()
            assert time.monotonic() < deadline, "the workers did not start"
            time.sleep(0.1)
        self.database = (Database(self.database_url) if self.database_url
                         else Database.sqlite(self.data / DATABASE_FILE))  # fmt: skip
        self.directory: Directory = open_directory(self.redis_url or None, self.database)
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


def until(condition, timeout_s: float = 30.0, what: str = "the condition"):
    """Poll ``condition`` until it is true (a bound on how long a failing test hangs)."""
    deadline = time.monotonic() + timeout_s
    while not (value := condition()):
        assert time.monotonic() < deadline, f"{what} did not happen in {timeout_s} s"
        time.sleep(0.05)
    return value


async def join(cluster: Cluster, room: str, name: str, resume_token: str | None = None) -> User:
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
