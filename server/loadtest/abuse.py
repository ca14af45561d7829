"""``softroom bench abuse``: a normal room's service while someone abuses the server (issue 16).

A ``softroom serve`` process with its default limits holds a normal room: 5 trainees (the load
tool's scripted trainees, loadtest.client.Trainee) grabbing and dragging on a 12x6x12 box. The
bench measures it quiet, then during each abuse of loadtest.abusers (run in a process of its own
against other rooms or none), then quiet again, alternating: Q A1 Q A2 … Q, ``rounds`` times.
Per phase:
* frame rate: state frames (snapshots and deltas) a trainee receives per second, their mean;
* drag→delta p99: from a drag sent until the first state frame reflecting it (the load tool's
  latency, loadtest), over every trainee's drags sent in the phase;
* the gaps between a trainee's state frames: the longest, and how many exceeded
  ``LATE_GAP_S`` (one and a half send periods: a send at least half a period late), which say
  whether the p99 came from stalls or from drags that missed a send;
* the drags over ``SLOW_DRAG_S``: when they were sent (run clock), to find what the server
  did then in a trace of its own.
An abuse that must do its work once in its phase (``rooms``: a burst of builds, which at load
outlast a phase) stretches its phase until it has. Each abuse phase is compared with the mean of
the quiet phases either side of it (the machine
is shared, so only a ratio within a run means anything); over the rounds the ratios' median
and range are reported. Target (issue 16's done-when): frame rate ≥ 90 % and p99 ≤ 1.5x quiet.
Writes ``DIR/abuse.json``; figures: docs/performance/abuse.md.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import multiprocessing
import os
import platform
import statistics
import time
from pathlib import Path

import httpx
import numpy as np

from .abusers import ABUSES, FINISHING, SMALL_ROOM, run_abuse
from .capacity import ServerProcess
from .client import Trainee
from .run import start_clients
from .script import Script

TRAINEES = 5
TARGET_RATE = 0.90
TARGET_P99 = 1.5
SETTLE_S = 2.0  # after an abuse has stopped and cleaned up, before the next quiet phase
READY_TIMEOUT_S = 120.0
MAX_ROOMS = 32  # the server's default (capacity.ServerProcess's is 64)
#: What the p99 measures (loadtest's definition): before session 30 the pong was answered on
#: arrival, and a frame computed before the drag was applied could count
#: (docs/performance/abuse.md, "The tail").
LATENCY = "drag to the first frame computed after it was applied (pong at the applying boundary)"
#: The longest an abuse of FINISHING may stretch its phase: past the builder's own limit
#: (build_timeout_s, 300 s) its requests have been answered.
FINISH_CAP_S = 330.0
#: A gap between two state frames of a trainee past this is a late send (30 Hz sends: 33 ms).
LATE_GAP_S = 0.050
#: Drags slower than this are listed with their times (the target at a quiet p99 of 36 ms).
SLOW_DRAG_S = 0.054
#: At most this many of them a phase are listed, the slowest first.
SLOW_DRAGS_LISTED = 20


class TimedTrainee(Trainee):
    """A trainee that keeps when (run clock) each of its state frames arrived."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.frame_times: list[float] = []

    def _state_frame(self, snapshot: bool, nodes: int) -> None:
        self.frame_times.append(self.now())
        super()._state_frame(snapshot, nodes)


def frame_gaps(times: list[float], t0: float, t1: float) -> tuple[float, int]:
    """The longest gap between consecutive frames arriving in [t0, t1) (``times`` increasing),
    and how many gaps exceeded LATE_GAP_S; (0, 0) with fewer than two frames."""
    inside = [t for t in times if t0 <= t < t1]
    gaps = np.diff(inside) if len(inside) > 1 else np.zeros(0)
    return (float(gaps.max()) if gaps.size else 0.0), int((gaps > LATE_GAP_S).sum())


class Served:
    """The served process and an HTTP client with its operator's token."""

    def __init__(self, server: ServerProcess) -> None:
        self.server, self.base, self.admin = server, server.base, server.admin_token
        headers = {"Authorization": f"Bearer {self.admin}"}
        self.http = httpx.AsyncClient(base_url=self.base, timeout=60, headers=headers)


class NormalRoom:
    """The measured room: its trainees, connected for the whole run, and the run clock."""

    def __init__(self, served: Served) -> None:
        self.served = served
        self.clock0 = time.perf_counter()
        self.clock0_unix = time.time()  # the run clock's zero on the wall clock (for traces)
        self.stop, self.go = asyncio.Event(), asyncio.Event()
        self.trainees: list[TimedTrainee] = []
        self.tasks: list[asyncio.Task] = []

    def now(self) -> float:
        return time.perf_counter() - self.clock0

    async def start(self) -> None:
        http = self.served.http
        room = (await http.post("/api/rooms", json=SMALL_ROOM)).json()["room"]
        names = [f"trainee{k}" for k in range(TRAINEES)]
        made = await http.post(f"/api/rooms/{room}/invitations/batch", json={"names": names})
        tokens = {one["name"]: one["token"] for one in made.json()}
        url = self.served.base.replace("http", "ws") + "/ws"
        self.trainees = [
            TimedTrainee(url, room, tokens[name], name, self.clock0, compression=None,
                         script=Script(), rng=np.random.default_rng([16, k]))
            for k, name in enumerate(names)
        ]  # fmt: skip
        for trainee in self.trainees:
            trainee.deadline = float("inf")
        self.tasks, joined = start_clients(self.trainees, self.stop, self.go)
        await asyncio.wait_for(asyncio.gather(*(e.wait() for e in joined)), READY_TIMEOUT_S)
        if not all(t.connected for t in self.trainees):
            raise RuntimeError("a trainee of the normal room could not join")
        self.go.set()

    def frames(self) -> list[int]:
        return [t.counters.snapshots + t.counters.deltas for t in self.trainees]

    async def measure(self, seconds: float, finished=None, cap_s: float = 0.0) -> dict:
        """This room's figures over the next ``seconds``, and on until ``finished`` (an Event,
        if given) is set or ``cap_s`` have passed."""
        t0, frames0 = self.now(), self.frames()
        await asyncio.sleep(seconds)
        while finished is not None and not finished.is_set() and self.now() - t0 < cap_s:
            await asyncio.sleep(0.1)
        t1, frames1 = self.now(), self.frames()
        latencies = [s.latency_s for t in self.trainees for s in t.samples if t0 <= s.t_s < t1]
        rates = [(b - a) / (t1 - t0) for a, b in zip(frames0, frames1, strict=True)]
        gaps = [frame_gaps(t.frame_times, t0, t1) for t in self.trainees]
        slow = sorted(
            (
                (s.latency_s, s.t_s)
                for t in self.trainees
                for s in t.samples
                if t0 <= s.t_s < t1 and s.latency_s > SLOW_DRAG_S
            ),
            reverse=True,
        )
        return {
            "t0_s": t0,
            "seconds": t1 - t0,
            "frames_per_s": float(np.mean(rates)),
            "frames_per_s_min": float(np.min(rates)),
            "p99_s": float(np.percentile(latencies, 99)) if latencies else None,
            "p50_s": float(np.percentile(latencies, 50)) if latencies else None,
            "drags": len(latencies),
            "trainees_connected": sum(t.connected for t in self.trainees),
            "frame_gap_max_s": max(g[0] for g in gaps),
            "late_gaps": sum(g[1] for g in gaps),
            "slow_drags": len(slow),
            "slowest_drags": [
                {"t_s": round(t, 3), "latency_s": round(latency, 4)}
                for latency, t in slow[:SLOW_DRAGS_LISTED]
            ],
        }

    async def close(self) -> None:
        self.stop.set()
        await asyncio.gather(*self.tasks, return_exceptions=True)


async def _abused(room: NormalRoom, name: str, seconds: float) -> dict:
    """Run abuse ``name`` in a child process; this room's figures while it runs."""
    context = multiprocessing.get_context("spawn")
    ready, stop, tallies = context.Event(), context.Event(), context.Queue()
    finished = context.Event() if name in FINISHING else None
    served = room.served
    args = (name, served.base, served.admin, ready, stop, tallies, finished)
    child = context.Process(target=run_abuse, args=args, daemon=True)
    child.start()
    started = time.monotonic()
    try:
        while not ready.is_set():
            if time.monotonic() - started > READY_TIMEOUT_S or not child.is_alive():
                raise RuntimeError(f"abuse {name!r} did not get ready")
            await asyncio.sleep(0.05)
        figures = await room.measure(seconds, finished, FINISH_CAP_S)
    finally:
        stop.set()
    tally: dict = {}
    with contextlib.suppress(Exception):
        tally = await asyncio.to_thread(tallies.get, True, 120)
    await asyncio.to_thread(child.join, 30)
    if child.is_alive():
        child.kill()
    return {**figures, "tally": tally}


def _ratios(abused: dict, before: dict, after: dict) -> dict:
    rate = statistics.mean([before["frames_per_s"], after["frames_per_s"]])
    p99s = [q["p99_s"] for q in (before, after) if q["p99_s"] is not None]
    p99 = statistics.mean(p99s) if p99s else None
    return {
        "frame_rate_ratio": abused["frames_per_s"] / rate if rate else None,
        "p99_ratio": abused["p99_s"] / p99 if p99 and abused["p99_s"] is not None else None,
    }


def summarise(phases: list[dict], names: list[str]) -> dict:
    """Per abuse: the ratios to quiet of every round, their median and range, and the verdict.

    ``phases``: the run's phases in order (``{"phase": "quiet" | name, ...figures}``), each
    abuse between two quiet ones."""
    out = {}
    for name in names:
        ratios = [_ratios(p, phases[k - 1], phases[k + 1])
                  for k, p in enumerate(phases) if p["phase"] == name]  # fmt: skip
        row: dict = {"rounds": ratios}
        for key in ("frame_rate_ratio", "p99_ratio"):
            values = [r[key] for r in ratios if r[key] is not None]
            row[key] = {"median": statistics.median(values), "min": min(values),
                        "max": max(values)} if values else None  # fmt: skip
        rate, p99 = row["frame_rate_ratio"], row["p99_ratio"]
        row["meets_target"] = bool(rate and p99 and rate["median"] >= TARGET_RATE
                                   and p99["median"] <= TARGET_P99)  # fmt: skip
        out[name] = row
    return out


async def _session(names: list[str], seconds: float, rounds: int, warmup_s: float) -> dict:
    server = ServerProcess(max_rooms=MAX_ROOMS)
    try:
        await asyncio.to_thread(server.wait_ready)
        served = Served(server)
        try:
            room = NormalRoom(served)
            await room.start()
            await room.measure(warmup_s)
            phases = [{"phase": "quiet", **await room.measure(seconds)}]
            for r in range(rounds):
                for name in names:
                    phases.append({"phase": name, "round": r,
                                   **await _abused(room, name, seconds)})  # fmt: skip
                    await asyncio.sleep(SETTLE_S)
                    phases.append({"phase": "quiet", **await room.measure(seconds)})
                    _print_phase(phases[-2], phases[-3], phases[-1])
            await room.close()
        finally:
            await served.http.aclose()
    finally:
        server.close()
    return {"clock0_unix": room.clock0_unix, "phases": phases, "abuses": summarise(phases, names)}


def _print_phase(abused: dict, before: dict, after: dict) -> None:
    ratios = _ratios(abused, before, after)
    p99 = ratios["p99_ratio"]
    print(f"  {abused['phase']:8s} round {abused['round']}: {abused['frames_per_s']:5.1f} "
          f"frames/s ({ratios['frame_rate_ratio']:.0%} of quiet), p50 {_ms(abused['p50_s'])}, "
          f"p99 {_ms(abused['p99_s'])} ({'n/a' if p99 is None else f'{p99:.2f}x'} quiet; "
          f"quiet p99 {_ms(before['p99_s'])}, {_ms(after['p99_s'])}); longest frame gap "
          f"{_ms(abused['frame_gap_max_s'])} (quiet {_ms(before['frame_gap_max_s'])}, "
          f"{_ms(after['frame_gap_max_s'])}), gaps over {_ms(LATE_GAP_S)} {abused['late_gaps']} "
          f"(quiet {before['late_gaps']}, {after['late_gaps']}), drags over "
          f"{_ms(SLOW_DRAG_S)} {abused['slow_drags']} (quiet {before['slow_drags']}, "
          f"{after['slow_drags']})", flush=True)  # fmt: skip


def _ms(value) -> str:
    return "n/a" if value is None else f"{value * 1e3:.0f} ms"


def run_abuse_benchmark(out: str, *, abuses: list[str] | None = None, seconds: float = 10.0,
                        rounds: int = 3, warmup_s: float = 5.0) -> dict:  # fmt: skip
    names = abuses or list(ABUSES)
    unknown = [n for n in names if n not in ABUSES]
    if unknown:
        raise ValueError(f"unknown abuses {unknown}: expected some of {list(ABUSES)}")
    result = asyncio.run(_session(names, seconds, rounds, warmup_s))
    report = {"benchmark": "abuse", "trainees": TRAINEES, "room": SMALL_ROOM, "latency": LATENCY,
              "seconds": seconds, "rounds": rounds, "machine": _machine(),
              "targets": {"frame_rate_ratio": TARGET_RATE, "p99_ratio": TARGET_P99},
              **result}  # fmt: skip
    Path(out).mkdir(parents=True, exist_ok=True)
    (Path(out) / "abuse.json").write_text(json.dumps(report, indent=2))
    for name, row in report["abuses"].items():
        rate, p99 = row["frame_rate_ratio"], row["p99_ratio"]
        print(f"abuse {name:8s}: frame rate {_range(rate, '{:.0%}')} of quiet, p99 "
              f"{_range(p99, '{:.2f}x')} quiet: {'meets' if row['meets_target'] else 'misses'} "
              f"the target (≥ {TARGET_RATE:.0%}, ≤ {TARGET_P99}x)")  # fmt: skip
    return report


def _machine() -> dict:
    return {"cpus": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(), "load_average": os.getloadavg()}  # fmt: skip


def _range(row: dict | None, form: str) -> str:
    if row is None:
        return "n/a"
    return f"{form.format(row['median'])} ({form.format(row['min'])}-{form.format(row['max'])})"
