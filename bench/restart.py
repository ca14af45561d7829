"""``softroom bench restart``: what a crash loses and how fast a server serves again (issue 18).

A ``softroom serve`` process on a fresh data directory gets ``rooms`` rooms (12×6×12 lattices
and liver phantoms, alternating), one trainee in each pulling a node; after a few checkpoint
intervals the process is killed with SIGKILL and started again on the same directory, ``repeats``
times. Measured per restart:
* the time from the new process's start until every room is listed open (the kernels are warm:
  numba's cache is filled by the first start), beside the same for a server on an empty data
  directory started just before it (what a process start costs with no room to restore), and
  their difference, what restoring the rooms costs;
* the time until each trainee's link is welcomed again (a join per room, in turn);
* what the crash lost: the room's tick in the last frame its trainee saw before the kill, less
  the tick of the newest checkpoint in the database (what the restart restores), in simulated
  seconds: at most the checkpoint interval, plus the frames in flight.
Writes ``DIR/restart.json``. Checkpoint costs on the physics thread: docs/performance/checkpoint.md.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import secrets
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
import numpy as np
import websockets

import wire
from store import Database
from store import checkpoints as stored

from .machine import machine_info

CHECKPOINT_INTERVAL_S = 1.0
PULL_S = 3.0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Served:
    """One ``softroom serve`` process on ``data``."""

    def __init__(self, data: str, admin: str) -> None:
        self.port = _free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        env = {**os.environ, "SOFTROOM_ADMIN_TOKEN": admin, "SOFTROOM_LOG_LEVEL": "warning",
               "SOFTROOM_CHECKPOINT_INTERVAL_S": str(CHECKPOINT_INTERVAL_S),
               "SOFTROOM_MAX_ROOMS": "64"}  # fmt: skip
        self.started = time.monotonic()
        self.process = subprocess.Popen(
            [sys.executable, "-m", "cli", "serve", "--no-demo", "--workers", "1",
             "--host", "127.0.0.1", "--port", str(self.port), "--data", data],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        self.http = httpx.AsyncClient(base_url=self.base, timeout=60,
                                      headers={"Authorization": f"Bearer {admin}"})  # fmt: skip

    async def serving(self, rooms: int, timeout_s: float = 300.0) -> float:
        """Seconds from the process's start until every one of ``rooms`` is listed open."""
        deadline = self.started + timeout_s
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"the server exited with {self.process.returncode}")
            with contextlib.suppress(httpx.HTTPError):
                listed = (await self.http.get("/api/rooms")).json()
                if isinstance(listed, list) and sum(r["state"] == "open" for r in listed) >= rooms:
                    return time.monotonic() - self.started
            await asyncio.sleep(0.05)
        raise RuntimeError("the server did not serve its rooms in time")

    def kill(self) -> None:
        self.process.send_signal(signal.SIGKILL)
        self.process.wait()

    async def close(self) -> None:
        await self.http.aclose()
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(30)
            except subprocess.TimeoutExpired:
                self.process.kill()


async def _join(base: str, room: str, token: str, name: str):
    ws = await websockets.connect(base.replace("http", "ws") + "/ws", max_size=None,
                                  ping_interval=None)  # fmt: skip
    await ws.send(json.dumps({"type": "join", "seq": 1, "room": room, "role": "trainee",
                              "protocol": wire.PROTOCOL_VERSION, "client": name,
                              "credentials": token}))  # fmt: skip
    welcome = wire.decode_binary(await ws.recv())
    return ws, welcome


async def _pull_and_watch(ws, welcome, last_tick: dict, room: str, stop: asyncio.Event) -> None:
    rest = welcome.rest_position
    node = int(np.argmax(rest[:, 1]))
    await ws.send(json.dumps({"type": "grab", "seq": 2, "node": node}))
    target = (rest[node].astype(float) + np.array([0.0, 0.01, 0.0])).tolist()
    await ws.send(json.dumps({"type": "drag", "seq": 3, "target_m": target}))
    with contextlib.suppress(websockets.ConnectionClosed):
        async for data in ws:
            if isinstance(data, bytes):
                header = wire.read_frame_header(data)
                if isinstance(header, wire.StateHeader):
                    last_tick[room] = header.tick
            if stop.is_set():
                break


def _checkpoint_ticks(path: Path, rooms) -> dict[str, int]:
    """Each room's newest checkpoint's tick (read with the server killed)."""
    database = Database.sqlite(path)
    try:
        with database.engine.connect() as connection:
            return {room: stored.room_checkpoints(connection, room)[0].tick for room in rooms}
    finally:
        database.close()


async def _session(rooms: int, repeats: int) -> dict:
    admin = secrets.token_urlsafe(24)
    data = tempfile.TemporaryDirectory(prefix="softroom-restart-")
    first = Served(data.name, admin)
    await first.serving(0)
    tokens: dict[str, str] = {}
    for k in range(rooms):
        body = {"lattice": {"shape": [12, 6, 12]}} if k % 2 == 0 else {"phantom": "liver"}
        room = (await first.http.post("/api/rooms", json={**body, "room": f"r{k:02d}"})).json()
        made = await first.http.post(f"/api/rooms/{room['room']}/invitations",
                                     json={"role": "trainee", "name": f"trainee {k}"})  # fmt: skip
        tokens[room["room"]] = made.json()["token"]
    served, runs = first, []
    for _ in range(repeats):
        last_tick: dict[str, int] = {}
        stop = asyncio.Event()
        sockets = [await _join(served.base, room, token, "t") for room, token in tokens.items()]
        watchers = [asyncio.create_task(_pull_and_watch(ws, welcome, last_tick, room, stop))
                    for (ws, welcome), room in zip(sockets, tokens, strict=True)]  # fmt: skip
        await asyncio.sleep(PULL_S)
        served.kill()
        stop.set()
        await asyncio.gather(*watchers, return_exceptions=True)
        await served.http.aclose()
        saved = _checkpoint_ticks(Path(data.name) / "softroom.db", tokens)
        lost = [(last_tick.get(room, 0) - saved[room]) / 1000.0 for room in tokens]
        with tempfile.TemporaryDirectory(prefix="softroom-empty-") as empty:
            bare = Served(empty, admin)
            bare_s = await bare.serving(0)
            await bare.close()
        served = Served(data.name, admin)
        listed_s = await served.serving(rooms)
        welcomed = []
        for room, token in tokens.items():
            ws, _ = await _join(served.base, room, token, "t")
            welcomed.append(time.monotonic() - served.started)
            await ws.close()
        runs.append({"serving_s": listed_s, "empty_start_s": bare_s,
                     "restore_s": listed_s - bare_s, "all_welcomed_s": max(welcomed),
                     "lost_s_median": statistics.median(lost),
                     "lost_s_max": max(lost)})  # fmt: skip
    await served.close()
    data.cleanup()
    return {"runs": runs}


def run_restart_benchmark(out: str, rooms: int = 20, repeats: int = 3) -> dict:
    result = asyncio.run(_session(rooms, repeats))
    report = {
        "benchmark": "restart", "rooms": rooms, "checkpoint_interval_s": CHECKPOINT_INTERVAL_S,
        "pull_s": PULL_S, "machine": machine_info(), **result,
        "serving_s_median": statistics.median(r["serving_s"] for r in result["runs"]),
        "restore_s_median": statistics.median(r["restore_s"] for r in result["runs"]),
        "lost_s_max": max(r["lost_s_max"] for r in result["runs"]),
    }  # fmt: skip
    Path(out).mkdir(parents=True, exist_ok=True)
    (Path(out) / "restart.json").write_text(json.dumps(report, indent=2))
    for run in result["runs"]:
        print(
            f"restart: {rooms} rooms listed open after {run['serving_s']:.2f} s (an empty "
            f"server: {run['empty_start_s']:.2f} s, so restoring took {run['restore_s']:.2f} s);"
            f" every link welcomed after {run['all_welcomed_s']:.2f} s; the crash lost "
            f"{run['lost_s_median']:.2f} s (max {run['lost_s_max']:.2f} s) of simulated time"
        )
    return report
