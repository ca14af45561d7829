"""The abuses of ``softroom bench abuse``: issue 16's findings 1–5, each run in a process of its
own (so its work is not charged to the measured room's clients) against a served process.

Each abuse sets up what it needs (an instructor, a room, invitations), says it is ready, then
abuses until told to stop, cleans up and reports a tally of what it saw (status codes, close
codes, welcomes). The tally tells a failed abuse (one refused at the door) from one that ran.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import multiprocessing.synchronize
import os
import time
from collections import Counter
from collections.abc import Awaitable, Callable
from urllib.parse import urlsplit

import httpx
import numpy as np
import websockets

import wire

from .client import ScriptedClient
from .script import grabbable_nodes

#: Loopback sources besides 127.0.0.1, so that many connections stay under the server's
#: per-address cap (max_connections_per_ip): the abuser could be a class behind a NAT, or many.
SOURCES = tuple(f"127.0.0.{k}" for k in range(2, 10))
BIG_SHAPE = [64, 64, 64]  # the largest lattice (max_lattice_nodes 262 144)
BIG_BURST = 4  # creations at once: the node budget (max_server_nodes) takes 3 of them
SLOW_HEADS = 2000
JOINERS = 300
JOIN_HOLD_S = 2.0
SMALL_ROOM = {"lattice": {"shape": [12, 6, 12]}}


class Abuse:
    """What one abuse is given: the server, the operator's token, the stop flag, a tally."""

    def __init__(self, base: str, admin: str, stop: multiprocessing.synchronize.Event,
                 ready: Callable[[], None], finished: Callable[[], None] = lambda: None,
                 ) -> None:  # fmt: skip
        self.base, self.admin = base, admin
        #: Said by an abuse whose phase must last until it has done its work once (``rooms``:
        #: a burst whose builds outlast the phase would land in the quiet phase after it).
        self.finished = finished
        self.ws_url = base.replace("http", "ws") + "/ws"
        parts = urlsplit(base)
        self.host, self.port = parts.hostname or "127.0.0.1", parts.port or 80
        self._stop, self.ready = stop, ready
        self.tally: Counter = Counter()
        self.http = httpx.AsyncClient(base_url=base, timeout=120, headers=_bearer(admin))

    def stopped(self) -> bool:
        return self._stop.is_set()

    async def until_stopped(self) -> None:
        while not self.stopped():
            await asyncio.sleep(0.05)

    async def room(self, invite: dict[str, list[str]]) -> tuple[str, dict[str, str]]:
        """A small room and personal invitations, by role: its id and the tokens by name."""
        room = (await self.http.post("/api/rooms", json=SMALL_ROOM)).json()["room"]
        tokens = {}
        for role, names in invite.items():
            made = await self.http.post(f"/api/rooms/{room}/invitations/batch",
                                        json={"names": names, "role": role})  # fmt: skip
            tokens.update({one["name"]: one["token"] for one in made.json()})
        return room, tokens

    async def delete(self, room: str) -> None:
        with contextlib.suppress(httpx.HTTPError):
            await self.http.delete(f"/api/rooms/{room}")


def _bearer(token: str) -> dict[str, str]:
    return {"Authorization": f"Bearer {token}"}


async def _join(url: str, room: str, token: str, role: str, name: str, source: str | None = None):
    """Open and join; the socket and the welcome frame (ProtocolError with the error's code)."""
    extra = {"local_addr": (source, 0)} if source else {}
    ws = await websockets.connect(url, max_size=None, ping_interval=None, compression=None,
                                  open_timeout=60, **extra)  # fmt: skip
    await ws.send(json.dumps({"type": "join", "seq": 1, "room": room, "role": role,
                              "protocol": wire.PROTOCOL_VERSION, "client": name,
                              "credentials": token}))  # fmt: skip
    while True:
        data = await asyncio.wait_for(ws.recv(), 60)
        if isinstance(data, bytes):
            return ws, wire.decode_binary(data)
        message = json.loads(data)
        if message.get("type") == "error":
            await ws.close()
            raise wire.ProtocolError(message.get("code", "error"), message.get("message", ""))


async def _drain(ws) -> None:
    with contextlib.suppress(websockets.ConnectionClosed):
        async for _ in ws:
            pass


# --- 1: a burst of the largest rooms the budgets allow --------------------------------------------


async def big_rooms(abuse: Abuse) -> None:
    made = await abuse.http.post("/api/instructors", json={"name": "abuser"})
    headers = _bearer(made.json()["token"])
    async with httpx.AsyncClient(base_url=abuse.base, timeout=300, headers=headers) as mine:
        abuse.ready()
        # One burst a phase, and the phase lasts until it is done (loadtest.abuse): at load a
        # 64³ build takes longer than a phase.
        started = time.monotonic()
        answers = await asyncio.gather(
            *(mine.post("/api/rooms", json={"lattice": {"shape": BIG_SHAPE}})
              for _ in range(BIG_BURST))
        )  # fmt: skip
        abuse.tally["burst_s"] = round(time.monotonic() - started, 2)
        for answer in answers:
            abuse.tally[f"create {answer.status_code}"] += 1
            if answer.status_code == 201:
                await mine.delete(f"/api/rooms/{answer.json()['room']}")
        abuse.finished()
        await abuse.until_stopped()


# --- 2: thousands of slow partial request heads ---------------------------------------------------


async def _slow_head(abuse: Abuse, k: int) -> None:
    await asyncio.sleep(k * 0.002)  # opened over 4 s, as a botnet's would not all land at once
    source = SOURCES[k % len(SOURCES)]
    while not abuse.stopped():
        try:
            reader, writer = await asyncio.open_connection(abuse.host, abuse.port,
                                                           local_addr=(source, 0))  # fmt: skip
        except OSError:
            abuse.tally["connect failed"] += 1
            await asyncio.sleep(1.0)
            continue
        abuse.tally["opened"] += 1
        writer.write(b"GET /api/health HTTP/1.1\r\nHost: x\r\nX-Slow: ")
        try:
            while not abuse.stopped():
                try:
                    data = await asyncio.wait_for(reader.read(256), 1.0)
                except TimeoutError:
                    writer.write(b"x")  # a byte a second: never a whole head
                    await writer.drain()
                    continue
                status = data.split(b" ", 2)[1].decode() if data.startswith(b"HTTP/") else "-"
                abuse.tally[f"closed by server ({status})"] += 1
                break
        except OSError:
            abuse.tally["reset"] += 1
        finally:
            writer.close()


async def slow_heads(abuse: Abuse) -> None:
    tasks = [asyncio.create_task(_slow_head(abuse, k)) for k in range(SLOW_HEADS)]
    abuse.ready()
    await asyncio.gather(*tasks, return_exceptions=True)


# --- 3: a grab/release storm in a room with observers ---------------------------------------------


async def _watchers(abuse: Abuse, room: str, tokens: dict[str, str], names: list[str]):
    stop, go = asyncio.Event(), asyncio.Event()
    go.set()
    clock0 = time.perf_counter()
    watchers = [ScriptedClient(abuse.ws_url, room, tokens[n], n, clock0, compression=None)
                for n in names]  # fmt: skip
    for watcher in watchers:
        watcher.deadline = float("inf")
    joined = [asyncio.Event() for _ in watchers]
    tasks = [asyncio.create_task(w.run(stop, go, e)) for w, e in zip(watchers, joined, strict=True)]
    await asyncio.gather(*(e.wait() for e in joined))
    return watchers, stop, tasks


async def _storm(abuse: Abuse, room: str, token: str, requests: Callable[[int, list], list]):
    """Join as a trainee and send ``requests(node, rest)`` over and over as fast as this
    process can; rejoin when closed (for rate, 4000): an abuser would."""
    while not abuse.stopped():
        try:
            ws, welcome = await _join(abuse.ws_url, room, token, "trainee", "storm")
        except (OSError, wire.ProtocolError, websockets.WebSocketException) as error:
            abuse.tally[f"storm join failed: {error}"[:60]] += 1
            await asyncio.sleep(0.5)
            continue
        rest = welcome.rest_position.astype(float)
        node = int(grabbable_nodes(rest, welcome.triangle)[0])
        drain = asyncio.create_task(_drain(ws))
        try:
            while not abuse.stopped():
                for message in requests(node, rest[node].tolist()):
                    await ws.send(json.dumps(message))
                    abuse.tally["storm requests"] += 1
                await asyncio.sleep(0)
        except websockets.ConnectionClosed:
            abuse.tally[f"storm closed {ws.close_code}"] += 1
        except AttributeError:
            # CPython's selector transport aborted after a close whose held-back writes then
            # drained (its loop is gone: anyio issue 1250): the server cut the stormer.
            abuse.tally["storm cut"] += 1
        finally:
            with contextlib.suppress(AttributeError):
                await ws.close()
            drain.cancel()


async def _storm_with_watchers(abuse: Abuse, requests, observers: int) -> None:
    names = [f"watcher{k}" for k in range(observers)]
    invite = {"trainee": ["storm"], **({"observer": names} if names else {})}
    room, tokens = await abuse.room(invite)
    watchers, stop, tasks = await _watchers(abuse, room, tokens, names)
    abuse.ready()
    await asyncio.gather(_storm(abuse, room, tokens["storm"], requests), abuse.until_stopped())
    for watcher in watchers:
        code = watcher.disconnected[0] if watcher.disconnected else "none"
        abuse.tally[f"watcher closed {code}"] += 1
    stop.set()
    await asyncio.gather(*tasks, return_exceptions=True)
    await abuse.delete(room)


def _grab_release(node: int, rest: list) -> list:
    return [{"type": "grab", "seq": 1, "node": node}, {"type": "release", "seq": 2}]


def _ping_drag(node: int, rest: list) -> list:
    target = [rest[0], rest[1] + 0.002, rest[2]]
    return [{"type": "ping", "seq": 3, "time_s": 0.0},
            {"type": "drag", "seq": 4, "target_m": target}]  # fmt: skip


async def grab_storm(abuse: Abuse) -> None:
    await _storm_with_watchers(abuse, _grab_release, observers=3)


async def ping_drag_flood(abuse: Abuse) -> None:
    await _storm_with_watchers(abuse, _ping_drag, observers=0)


# --- 4: bad uploads -----------------------------------------------------------------------------


def _cube_obj(scale: float) -> bytes:
    corners = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    faces = [(1, 2, 4, 3), (5, 7, 8, 6), (1, 5, 6, 2), (3, 4, 8, 7), (1, 3, 7, 5), (2, 6, 8, 4)]
    lines = [f"v {x * scale} {y * scale} {z * scale}" for x, y, z in corners]
    lines += [f"f {a} {b} {c}\nf {a} {c} {d}" for a, b, c, d in faces]
    return "\n".join(lines).encode()


def _many_triangles_obj(count: int) -> bytes:
    """A flat grid of ``count`` triangles or more, 10 cm wide. Past the protocol's
    max_triangles it is also past max_upload_bytes (23 MB): refused at the door, 413, by its
    Content-Length before the server reads it (web.body_limit)."""
    side = int(np.ceil(np.sqrt(count / 2))) + 1
    lines = [f"v {i * 0.1 / side} 0 {j * 0.1 / side}" for i in range(side + 1)
             for j in range(side + 1)]  # fmt: skip
    for i in range(side):
        for j in range(side):
            a = i * (side + 1) + j + 1
            lines.append(f"f {a} {a + 1} {a + side + 2}\nf {a} {a + side + 2} {a + side + 1}")
    return "\n".join(lines).encode()


def bad_files() -> list[tuple[str, bytes]]:
    rng = np.random.default_rng(16)
    return [
        ("absurd.obj", _cube_obj(1e30)),  # finite but absurd coordinates
        ("garbage.stl", rng.bytes(4096)),
        ("huge.obj", _many_triangles_obj(int(wire.LIMITS["max_triangles"]) + 1)),
        ("millimetres.obj", _cube_obj(80.0)),  # 80 mm, no units: accepted, its units guessed
    ]


async def bad_uploads(abuse: Abuse) -> None:
    files = bad_files()
    abuse.ready()
    k = 0
    while not abuse.stopped():
        name, data = files[k % len(files)]
        k += 1
        answer = await abuse.http.post("/api/rooms/upload", files={"file": (name, data)})
        abuse.tally[f"{name} {answer.status_code}"] += 1
        if answer.status_code == 201:
            await abuse.delete(answer.json()["room"])


# --- 5: 300 clients joining one room at once ------------------------------------------------------


async def _one_joiner(abuse: Abuse, room: str, name: str, token: str, k: int):
    try:
        ws, _ = await _join(abuse.ws_url, room, token, "observer", name, SOURCES[k % len(SOURCES)])
    except wire.ProtocolError as error:
        abuse.tally[f"join {error.code}"] += 1
        return None
    except (OSError, TimeoutError, websockets.WebSocketException) as error:
        abuse.tally[f"join {type(error).__name__}"] += 1
        return None
    abuse.tally["welcomed"] += 1
    return ws


async def crowd_joins(abuse: Abuse) -> None:
    names = [f"crowd{k}" for k in range(JOINERS)]
    room, tokens = await abuse.room({"observer": names})
    abuse.ready()
    while not abuse.stopped():
        started = time.monotonic()
        sockets = await asyncio.gather(
            *(_one_joiner(abuse, room, n, tokens[n], k) for k, n in enumerate(names))
        )
        # How long the class took to get in (the join deadline, SPEC §1.5, bounds each one).
        took = round(time.monotonic() - started, 2)
        abuse.tally["burst_s_max"] = max(abuse.tally["burst_s_max"], took)
        open_ = [ws for ws in sockets if ws is not None]
        drains = [asyncio.create_task(_drain(ws)) for ws in open_]
        await asyncio.sleep(JOIN_HOLD_S)
        await asyncio.gather(*(ws.close() for ws in open_), return_exceptions=True)
        for drain in drains:
            drain.cancel()
    await abuse.delete(room)


ABUSES: dict[str, Callable[[Abuse], Awaitable[None]]] = {
    "rooms": big_rooms, "heads": slow_heads, "grabs": grab_storm, "flood": ping_drag_flood,
    "uploads": bad_uploads, "joins": crowd_joins,
}  # fmt: skip


#: The abuser's own priority: on a 2-core machine its process would otherwise take the core the
#: server needs, which an abuser elsewhere on the network would not (docs/performance/abuse.md).
ABUSER_NICE = 10


#: The abuses whose phase lasts until they say they are finished (Abuse.finished).
FINISHING = frozenset({"rooms"})


def run_abuse(name: str, base: str, admin: str, ready, stop, tallies, finished=None) -> None:
    """A child process's body: run abuse ``name`` until ``stop``; its tally into ``tallies``,
    with the seconds it ran and the CPU seconds it took (``abuser_s``, ``abuser_cpu_s``);
    ``finished`` (an Event) set by an abuse of FINISHING once it has done its work."""
    os.nice(ABUSER_NICE)

    async def main() -> dict:
        said = finished.set if finished is not None else (lambda: None)
        abuse = Abuse(base, admin, stop, ready.set, said)
        start, cpu = time.monotonic(), time.process_time()
        try:
            await ABUSES[name](abuse)
        finally:
            ready.set()
            await abuse.http.aclose()
        return {**abuse.tally, "abuser_s": round(time.monotonic() - start, 2),
                "abuser_cpu_s": round(time.process_time() - cpu, 2)}  # fmt: skip

    tallies.put(asyncio.run(main()))
