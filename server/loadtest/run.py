"""One load run: rooms, scripted clients, a progress line, the server's figures, the report.

Rooms. By default the tool creates ``rooms`` rooms with ``POST /api/rooms`` (body
:attr:`LoadConfig.room_body`) and closes them at the end (``DELETE /api/rooms/{id}``), both with
the operator's token (:attr:`LoadConfig.admin_token`, default ``SOFTROOM_ADMIN_TOKEN``). Given
``existing`` (the JSON ``POST /api/rooms`` answered, one per room) it joins those instead and
leaves them open. Either way each simulated user gets its own personal invitation
(``POST /api/rooms/{id}/invitations/batch``), as a class's people would.

Clock. All clients connect and join first; the run clock starts when the last has its welcome.
Then ``warmup_s`` (not measured), then the measured window of ``duration_s``. Counts (drags sent,
deltas received, refusals, errors, disconnects) cover the whole run; latency percentiles cover the
drags sent in the window; rates (deltas/s, bytes/s) are window counts over window wall time. The
server's figures (``GET /api/rooms/{id}/stats``) are read at both ends of the window while every
client is still connected, and its bytes counter (``/metrics``) once every client has left.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import httpx
import numpy as np

from .client import Counters, ScriptedClient, Trainee
from .figures import ms
from .observers import ObserverProcesses, ObserverSpec
from .own_delays import CollectorPauses, QuietCollector, runqueue_wait_s
from .report import Measures, build_report
from .script import Script
from .target import Target

DEFAULT_ROOM = {"lattice": {"shape": [30, 15, 30]}}  # the paper's box, 13 500 nodes
JOIN_CONCURRENCY = 16
JOIN_TIMEOUT_S = 120.0
GRACE_S = 5.0  # clients stop by themselves this long after the window even if not told
#: Where the operator's token is read from by default (the server's own variable).
ADMIN_TOKEN_VARIABLE = "SOFTROOM_ADMIN_TOKEN"


def admin_token_from_env() -> str | None:
    return os.environ.get(ADMIN_TOKEN_VARIABLE) or None


@dataclass
class LoadConfig:
    """A run. ``users`` trainees and ``observers`` observers in each of ``rooms`` rooms."""

    target: Target
    rooms: int = 1
    users: int = 5
    observers: int = 0
    duration_s: float = 10.0
    warmup_s: float = 2.0
    seed: int = 0
    script: Script = field(default_factory=Script)
    room_body: dict = field(default_factory=lambda: dict(DEFAULT_ROOM))
    existing: list[dict] | None = None
    progress: bool = True
    compression: str | None = "deflate"
    sample_s: float = 5.0  # how often ``sampler`` is called
    #: Processes the observers run in (loadtest.observers); 0: in this one, beside the trainees.
    observer_processes: int = 1
    #: Hold the load generator's garbage collector off while it measures (loadtest.own_delays);
    #: False only to measure what that changes.
    quiet_collector: bool = True
    sampler: Callable[[float], dict] | None = None  # extra figures over time (the soak)
    #: The operator's (or an instructor's) token: creates, invites, reads figures, closes.
    admin_token: str | None = field(default_factory=admin_token_from_env, repr=False)
    #: The WebSocket URLs the trainees start at, in turn, as a proxy spreads them over the
    #: workers of several machines (they follow ``moved``, SPEC §1.7); () the target's.
    entry_urls: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name, low in (("rooms", 1), ("users", 0), ("observers", 0)):
            value = getattr(self, name)
            if int(value) != value or value < low or value > 10_000:
                raise ValueError(f"--{name}: expected an integer ≥ {low}, got {value!r}")
        if not 0 < self.duration_s <= 24 * 3600:
            raise ValueError(f"--duration: expected (0, 86400] s, got {self.duration_s!r}")
        if not 0 <= self.warmup_s <= 600:
            raise ValueError(f"--warmup: expected [0, 600] s, got {self.warmup_s!r}")
        if not 0 <= self.observer_processes <= 64:
            raise ValueError(
                f"--observer-processes: expected 0..64, got {self.observer_processes!r}"
            )
        if self.existing is not None and len(self.existing) < self.rooms:
            raise ValueError(f"--rooms {self.rooms}, but only {len(self.existing)} rooms given")


class LoadTestError(RuntimeError):
    """The run could not start (server unreachable, room refused)."""


async def _create_rooms(http: httpx.AsyncClient, config: LoadConfig) -> list[dict]:
    rooms = []
    for _ in range(config.rooms):
        response = await http.post("/api/rooms", json=config.room_body)
        if response.status_code != 201:
            for room in rooms:
                await _close_room(http, room)
            hint = f" (set {ADMIN_TOKEN_VARIABLE})" if response.status_code == 401 else ""
            raise LoadTestError(
                f"POST /api/rooms: {response.status_code} {response.text[:300]}{hint}"
            )
        rooms.append(response.json())
    return rooms


async def _close_room(http: httpx.AsyncClient, room: dict) -> None:
    with contextlib.suppress(httpx.HTTPError):
        await http.delete(f"/api/rooms/{room['room']}")


def _names(config: LoadConfig, r: int) -> dict[str, list[str]]:
    """The simulated people of room number ``r``, by role."""
    return {
        "trainee": [f"lt-r{r}-t{k}" for k in range(config.users)],
        "observer": [f"lt-r{r}-o{k}" for k in range(config.observers)],
    }


async def _invite(http: httpx.AsyncClient, config: LoadConfig, rooms: list[dict]) -> dict:
    """A personal invitation per simulated user: their tokens by name."""
    tokens = {}
    for r, room in enumerate(rooms[: config.rooms]):
        for role, names in _names(config, r).items():
            if not names:
                continue
            response = await http.post(f"/api/rooms/{room['room']}/invitations/batch",
                                       json={"names": names, "role": role})  # fmt: skip
            if response.status_code != 201:
                raise LoadTestError(
                    f"POST /api/rooms/{room['room']}/invitations/batch: {response.status_code} "
                    f"{response.text[:300]}"
                )
            tokens.update({made["name"]: made["token"] for made in response.json()})
    return tokens


async def _room_stats(http: httpx.AsyncClient, rooms: list[dict]) -> list[dict | None]:
    async def one(room):
        try:
            response = await http.get(f"/api/rooms/{room['room']}/stats")
            return response.json() if response.status_code == 200 else None
        except httpx.HTTPError:
            return None

    return list(await asyncio.gather(*(one(r) for r in rooms)))


async def _bytes_sent(http: httpx.AsyncClient) -> dict[str, float]:
    """``softroom_room_bytes_sent_total`` per room from ``/metrics`` (Prometheus text)."""
    try:
        text = (await http.get("/metrics")).text
    except httpx.HTTPError:
        return {}
    out = {}
    for line in text.splitlines():
        if line.startswith("softroom_room_bytes_sent") and 'room="' in line:
            room = line.split('room="', 1)[1].split('"', 1)[0]
            out[room] = float(line.rsplit(" ", 1)[1])
    return out


def _recent(samples, since: float) -> list[float]:
    """Latencies of the samples sent after ``since`` (run clock), newest first."""
    out = []
    for sample in reversed(samples):
        if sample.t_s < since:
            break
        out.append(sample.latency_s)
    return out


class Progress:
    """The live line: on a terminal rewritten in place each second, else a line every 5 s."""

    def __init__(self, enabled: bool, offset: float = 0.0) -> None:
        self.offset = offset  # run clock at t = 0 of the line
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self.seen = 0
        self.last_print = -1e9

    def clock(self, t: float) -> float:
        return t + self.offset

    def show(self, t: float, total: float, clients: list[ScriptedClient], trainees, window) -> None:
        if not self.enabled or (not self.tty and t - self.last_print < 5.0):
            return
        self.last_print = t
        samples = [x for tr in trainees for x in _recent(tr.samples, self.clock(t) - 2.0)]
        live = sum(c.connected for c in clients)
        drags = sum(c.counters.drags_sent for c in clients)
        deltas = sum(c.counters.deltas for c in clients)
        rate = (deltas - self.seen) / max(t - window, 1e-9) if window is not None else 0.0
        self.seen, window = deltas, t
        refused = sum(c.counters.grabs_refused for c in clients)
        errors = sum(sum(c.counters.errors.values()) for c in clients)
        gone = sum(c.disconnected is not None for c in clients)
        p50 = ms(float(np.percentile(samples, 50))) if samples else "n/a"
        p99 = ms(float(np.percentile(samples, 99))) if samples else "n/a"
        line = (f"{t:6.1f}/{total:.0f} s  clients {live}/{len(clients)}  drags {drags}  "
                f"deltas/s {rate:7.0f}  latency(2 s) p50 {p50} p99 {p99}  refused {refused}  "
                f"errors {errors}  disconnects {gone}")  # fmt: skip
        end = "\r" if self.tty else "\n"
        print(line.ljust(120)[:160], end=end, file=sys.stderr, flush=True)

    def done(self) -> None:
        if self.enabled and self.tty:
            print(file=sys.stderr)


async def _loop_lag(stop: asyncio.Event, lags: list[float]) -> None:
    """How late this process's event loop wakes up (a busy load generator inflates latency)."""
    period = 0.05
    while not stop.is_set():
        start = time.perf_counter()
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(stop.wait(), period)
        lags.append(max(time.perf_counter() - start - period, 0.0))


def _observer_specs(config: LoadConfig, rooms: list[dict], tokens: dict) -> list[ObserverSpec]:
    return [ObserverSpec(room["room"], tokens[name], name)
            for r, room in enumerate(rooms[: config.rooms])
            for name in _names(config, r)["observer"]]  # fmt: skip


def start_clients(clients: list[ScriptedClient], stop: asyncio.Event, go: asyncio.Event):
    """A task per client running it until ``stop`` (acting once ``go`` is set), with at most
    JOIN_CONCURRENCY joins at once (each a welcome of the model); returns the tasks and an
    event per client, set once it has joined or failed to."""
    gate = asyncio.Semaphore(JOIN_CONCURRENCY)
    joined = [asyncio.Event() for _ in clients]

    async def start(client, event):
        async with gate:
            running = asyncio.create_task(client.run(stop, go, event))
            await event.wait()
        await running

    tasks = [asyncio.create_task(start(c, e)) for c, e in zip(clients, joined, strict=True)]
    return tasks, joined


def _make_clients(
    config: LoadConfig, rooms: list[dict], tokens: dict, clock0: float
) -> list[ScriptedClient]:
    """This process's clients: the trainees, and the observers unless they get processes of
    their own (loadtest.observers)."""
    clients: list[ScriptedClient] = []
    url = config.target.ws_url
    entries = config.entry_urls or (url,)
    for r, room in enumerate(rooms[: config.rooms]):
        for k, name in enumerate(_names(config, r)["trainee"]):
            rng = np.random.default_rng([config.seed, r, k])
            entry = entries[(r * config.users + k) % len(entries)]
            clients.append(Trainee(entry, room["room"], tokens[name], name, clock0,
                                   compression=config.compression, script=config.script,
                                   rng=rng))  # fmt: skip
    if not config.observer_processes:
        clients += [ScriptedClient(url, s.room, s.credential, s.name, clock0,
                                   compression=config.compression)
                    for s in _observer_specs(config, rooms, tokens)]  # fmt: skip
    return clients


async def run_load(config: LoadConfig) -> dict:
    """Run ``config`` against its target; the report (see :mod:`loadtest.report`)."""
    target = config.target
    headers = {"Authorization": f"Bearer {config.admin_token}"} if config.admin_token else {}
    async with httpx.AsyncClient(base_url=target.http_base, timeout=30, headers=headers) as http:
        try:
            health = await http.get("/api/health")
        except httpx.HTTPError as error:
            raise LoadTestError(f"{target.http_base}/api/health: {error!r}") from None
        if health.status_code != 200:
            raise LoadTestError(f"{target.http_base}/api/health: {health.status_code}")
        created = config.existing is None
        rooms = await _create_rooms(http, config) if created else config.existing[: config.rooms]
        try:
            tokens = await _invite(http, config, rooms)
            return await _run_clients(config, http, rooms, tokens)
        finally:
            if created:
                for room in rooms:
                    await _close_room(http, room)


async def _run_clients(
    config: LoadConfig, http: httpx.AsyncClient, rooms: list[dict], tokens: dict
) -> dict:
    clock0 = time.perf_counter()
    clients = _make_clients(config, rooms, tokens, clock0)
    trainees = [c for c in clients if isinstance(c, Trainee)]
    specs = _observer_specs(config, rooms, tokens) if config.observer_processes else []
    remote = (ObserverProcesses(specs, config.observer_processes, config.target.ws_url,
                                config.compression, clock0) if specs else None)  # fmt: skip
    stop, go = asyncio.Event(), asyncio.Event()
    tasks, joined = start_clients(clients, stop, go)
    lags: list[float] = []
    lag_task = asyncio.create_task(_loop_lag(stop, lags))
    quiet, pauses = QuietCollector(), CollectorPauses()
    waits: list[float | None] = []  # the loop thread's waits for a CPU at the window's ends
    progress = Progress(config.progress)
    samples_over_time: list[dict] = []
    observers: list = []
    try:
        await asyncio.wait_for(asyncio.gather(*(e.wait() for e in joined)), JOIN_TIMEOUT_S)
        if remote is not None:
            await remote.joined()
        if config.quiet_collector:  # what the joins made lives to the end of the run
            quiet.start()
        pauses.start()
        joined_s = time.perf_counter() - clock0
        t_start = time.perf_counter() - clock0
        t_window = t_start + config.warmup_s
        t_end = t_window + config.duration_s
        for client in clients:
            client.deadline = t_end + GRACE_S
        progress.offset = t_start
        if remote is not None:
            remote.go(t_window, t_end, t_end + GRACE_S)
        go.set()
        first = None
        first_counts: list[Counters] = []
        next_sample = t_start
        last_tick = None
        while True:
            now = time.perf_counter() - clock0
            if first is None and now >= t_window:
                first_counts = [c.counters.copy() for c in clients]
                waits.append(runqueue_wait_s())
                first = (time.perf_counter() - clock0, await _room_stats(http, rooms))
            if config.sampler is not None and now >= next_sample:
                samples_over_time.append({"t_s": now - t_start, **config.sampler(now - t_start)})
                next_sample += config.sample_s
            if now >= t_end:
                break
            progress.show(now - t_start, t_end - t_start, clients, trainees, last_tick)
            last_tick = now - t_start
            await asyncio.sleep(min(1.0, max(t_end - now, 0.0)))
        end_counts = [c.counters.copy() for c in clients]
        waits.append(runqueue_wait_s())
        last = (time.perf_counter() - clock0, await _room_stats(http, rooms))
        end_connected = [c.connected for c in clients]
    finally:
        stop.set()
        progress.done()
        await asyncio.gather(*tasks, return_exceptions=True)
        lag_task.cancel()
        pauses.stop()
        quiet.stop()
        if remote is not None:
            observers = await remote.finish()
    if remote is not None:  # the stand-ins, in the same order in every list
        clients = [*clients, *observers]
        first_counts = [*first_counts, *remote.first] if first_counts else []
        end_counts = [*end_counts, *remote.end]
        end_connected = [*end_connected, *remote.end_connected]
    for trainee in trainees:
        trainee.finish()
    bytes_after, settled = await _settled(http, rooms)
    measures = Measures(rooms, clients, first_counts, end_counts, end_connected, first, last,
                        bytes_after, settled, lags, joined_s, t_window, t_end,
                        samples_over_time)  # fmt: skip
    report = build_report(config, measures)
    report["observer_processes"] = len(remote.children) if remote is not None else 0
    observer_lags = remote.lags if remote is not None else []
    report["observer_loop_lag_p99_s"] = (
        float(np.percentile(observer_lags, 99)) if observer_lags else None
    )
    report["client_collector"] = {"quiet": config.quiet_collector, **pauses.figures()}
    report["client_runqueue_wait_share"] = _wait_share(waits, measures.window_s)
    return report


def _wait_share(waits: list[float | None], window_s: float) -> float | None:
    """The share of the window the load generator's loop waited, ready, for a CPU."""
    if len(waits) != 2 or None in waits or window_s <= 0:
        return None
    return (waits[1] - waits[0]) / window_s  # type: ignore[operator]


async def _settled(http: httpx.AsyncClient, rooms: list[dict]) -> tuple[dict, list]:
    """Bytes the server wrote per room and its figures, once our leaves are applied (≤ 3 s)."""
    ids = {r["room"] for r in rooms}
    deadline = time.monotonic() + 3.0
    while True:
        stats = await _room_stats(http, rooms)
        if all(s is None or not s["clients"] for s in stats) or time.monotonic() > deadline:
            break
        await asyncio.sleep(0.1)
    sent = {k: v for k, v in (await _bytes_sent(http)).items() if k in ids}
    return sent, stats
