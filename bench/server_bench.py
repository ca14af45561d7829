"""``softroom bench server``: the room server under load, the server in its own process.

For 1, 10 and 50 users in one room on the paper's 30×15×30 box (1 kHz physics, 30 Hz send),
each user grabs its own top-face node and drags it up and down; measured:
* latency from a drag sent to the first delta that shows its contact node moving towards the
  new target (by more than ``MOVE_M``), p50/p99;
* bytes each client receives per second, against sending a full (quantised) snapshot each time;
* the physics rate achieved: simulated time over wall time (from the room's REST figures).
Writes ``DIR/server.json``. Targets (issue 5): 10 users, p99 ≤ 38 ms, physics rate ≥ 95 %.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import platform
import secrets
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
import numpy as np
import websockets

import wire

SHAPE = (30, 15, 30)
MOVE_M = 3e-6  # a contact node moved by more than two quanta: the drag shows
DRAG_M = 0.004
TARGET_P99_S = 1 / 30 + 0.005
TARGET_RATE = 0.95


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _grab_nodes(count: int) -> list[int]:
    """``count`` top-face nodes spread over a grid, away from each other."""
    nx, ny, nz = SHAPE
    side = int(np.ceil(np.sqrt(count)))
    xs = np.linspace(2, nx - 3, side).round().astype(int)
    zs = np.linspace(2, nz - 3, side).round().astype(int)
    nodes = [int((ix * ny + ny - 1) * nz + iz) for ix in xs for iz in zs]
    return nodes[:count]


class BenchUser:
    def __init__(self, url: str, room: dict, name: str, token: str, node: int,
                 period_s: float) -> None:  # fmt: skip
        self.url, self.room, self.name, self.node, self.period = url, room, name, node, period_s
        self.token = token  # this user's own invitation
        self.latencies: list[float] = []
        self.bytes = 0
        self.pending: tuple[float, float, float] | None = None  # (sent at, y before, direction)
        self.y = None
        self.measuring = False

    async def run(self, stop: asyncio.Event, ready: asyncio.Event) -> None:
        async with websockets.connect(self.url, max_size=None, ping_interval=None) as ws:
            join = {"type": "join", "seq": 1, "room": self.room["room"], "role": "trainee",
                    "protocol": wire.PROTOCOL_VERSION, "client": self.name,
                    "credentials": self.token}  # fmt: skip
            await ws.send(json.dumps(join))
            welcome = wire.decode_binary(await ws.recv())
            rest = welcome.rest_position.astype(np.float64)
            self.y = rest[self.node, 1]
            await ws.send(json.dumps({"type": "grab", "seq": 2, "node": self.node}))
            reader = asyncio.create_task(self._read(ws, rest))
            ready.set()
            seq, up = 3, True
            await asyncio.sleep(self.period * np.random.default_rng(self.node).random())
            while not stop.is_set():
                target = rest[self.node] + [0.0, DRAG_M if up else 0.0, 0.0]
                self.pending = (time.monotonic(), self.y, 1.0 if up else -1.0)
                await ws.send(json.dumps({"type": "drag", "seq": seq, "target_m": target.tolist()}))
                seq, up = seq + 1, not up
                with contextlib.suppress(TimeoutError):
                    await asyncio.wait_for(stop.wait(), self.period)
            reader.cancel()

    async def _read(self, ws, rest) -> None:
        seq = 10_000_000
        async for data in ws:
            if self.measuring:
                self.bytes += len(data)
            if not isinstance(data, bytes):
                continue
            header = wire.read_frame_header(data)
            if not isinstance(header, wire.StateHeader):
                continue
            # Only this user's node: decoding every node of every user's stream in one process
            # would charge the latency figures with that work (docs/performance/wire.md).
            value = wire.read_node(data, self.node)
            if value is not None:  # displacement frames (the server's only kind)
                self.y = rest[self.node, 1] + float(value[1])
            if self.pending is not None:
                sent, y0, direction = self.pending
                if (self.y - y0) * direction > MOVE_M:
                    if self.measuring:
                        self.latencies.append(time.monotonic() - sent)
                    self.pending = None
            # The ack after the reading: the latency ends when the client holds the frame.
            seq += 1
            await ws.send(json.dumps({"type": "ack", "seq": seq, "frame": header.frame_seq}))


async def _measure(base: str, admin_token: str, users: int, seconds: float, warmup_s: float,
                   depth: int) -> dict:  # fmt: skip
    headers = {"Authorization": f"Bearer {admin_token}"}
    async with httpx.AsyncClient(base_url=base, timeout=60, headers=headers) as http:
        body = {"lattice": {"shape": list(SHAPE)}, "physics_hz": 1000, "send_hz": 30,
                "depth": depth}  # fmt: skip
        room = (await http.post("/api/rooms", json=body)).json()
        names = [f"user{k}" for k in range(users)]
        invited = await http.post(f"/api/rooms/{room['room']}/invitations/batch",
                                  json={"names": names})  # fmt: skip
        tokens = {made["name"]: made["token"] for made in invited.json()}
        url = base.replace("http", "ws") + "/ws"
        stop = asyncio.Event()
        bench_users = [BenchUser(url, room, name, tokens[name], node, 0.25)
                       for name, node in zip(names, _grab_nodes(users), strict=True)]  # fmt: skip
        readies = [asyncio.Event() for _ in bench_users]
        tasks = [
            asyncio.create_task(u.run(stop, r)) for u, r in zip(bench_users, readies, strict=True)
        ]
        for ready in readies:
            await asyncio.wait_for(ready.wait(), 120)
        await asyncio.sleep(warmup_s)
        first = (await http.get(f"/api/rooms/{room['room']}/stats")).json()
        t0 = time.monotonic()
        for user in bench_users:
            user.measuring = True
        await asyncio.sleep(seconds)
        for user in bench_users:
            user.measuring = False
        wall = time.monotonic() - t0
        last = (await http.get(f"/api/rooms/{room['room']}/stats")).json()
        stop.set()
        await asyncio.gather(*tasks, return_exceptions=True)
        await http.delete(f"/api/rooms/{room['room']}")
    latencies = np.concatenate([u.latencies for u in bench_users] or [[]])
    node_count = int(np.prod(SHAPE))
    full = (64 + 6 * node_count) * 30.0  # a quantised snapshot every send
    return {
        "users": users,
        "latency_p50_s": float(np.percentile(latencies, 50)) if latencies.size else None,
        "latency_p99_s": float(np.percentile(latencies, 99)) if latencies.size else None,
        "latency_samples": int(latencies.size),
        "physics_rate_ratio": (last["time_s"] - first["time_s"]) / wall,
        "bytes_per_client_per_s": float(np.mean([u.bytes / wall for u in bench_users])),
        "full_snapshot_bytes_per_client_per_s": full,
        "tick_ms_p50": last["tick_ms_p50"],
        "tick_ms_p99": last["tick_ms_p99"],
        "active_nodes": last["active_nodes"],
        "seconds": wall,
    }


def run_server_benchmark(
    out: str | Path, *, quick: bool = False, users=None, seconds: float | None = None,
    depth: int = 5,
) -> dict:  # fmt: skip
    """Start ``softroom serve`` in its own process, measure each user count, write server.json."""
    users = users or ((1, 10) if quick else (1, 10, 50))
    seconds = seconds or (3.0 if quick else 10.0)
    port = _free_port()
    # The operator's token: SOFTROOM_ADMIN_TOKEN if set, else one for this server alone.
    admin_token = os.environ.get("SOFTROOM_ADMIN_TOKEN") or secrets.token_urlsafe(24)
    env = {**os.environ, "SOFTROOM_RATE_LIMIT_PER_S": "1000", "SOFTROOM_ADMIN_TOKEN": admin_token}
    data = tempfile.TemporaryDirectory(prefix="softroom-bench-")  # its rooms are this run's
    server = subprocess.Popen(
        [sys.executable, "-m", "cli", "serve", "--no-demo", "--workers", "1", "--port", str(port),
         "--data", data.name],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                if httpx.get(base + "/api/health", timeout=1).status_code == 200:
                    break
            except httpx.HTTPError:
                pass
            if time.monotonic() > deadline or server.poll() is not None:
                raise RuntimeError("the server did not start")
            time.sleep(0.2)
        results = [asyncio.run(_measure(base, admin_token, n, seconds, 2.0, depth)) for n in users]
    finally:
        server.terminate()
        server.wait(10)
        data.cleanup()
    report = {
        "benchmark": "server",
        "model": {
            "lattice": list(SHAPE),
            "neighbours": 18,
            "depth": depth,
            "physics_hz": 1000,
            "send_hz": 30,
        },
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform()},
        "targets": {"users": 10, "latency_p99_s": TARGET_P99_S, "physics_rate_ratio": TARGET_RATE},
        "results": results,
    }
    path = Path(out)
    path.mkdir(parents=True, exist_ok=True)
    (path / "server.json").write_text(json.dumps(report, indent=2))
    for row in results:
        print(f"{row['users']:3d} users: latency p50 {_ms(row['latency_p50_s'])} "
              f"p99 {_ms(row['latency_p99_s'])}, physics {row['physics_rate_ratio']:.1%}, "
              f"{row['bytes_per_client_per_s'] / 1e3:.1f} kB/s per client "
              f"(full {row['full_snapshot_bytes_per_client_per_s'] / 1e3:.0f} kB/s)")  # fmt: skip
    return report


def _ms(value) -> str:
    return "n/a" if value is None else f"{value * 1e3:.1f} ms"
