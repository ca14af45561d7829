"""The served process's CPU per observer join, by thread and by stage, this tree against
another revision's tree, alternating (issue 16, the joins; docs/performance/abuse.md, "The
joins' cost per join, session 35").

Each tree's ``softroom serve`` runs in a child process with loadtest.join_probe on its path
(its thread CPU and its join stages' CPU, read at each phase's edges); both trees must speak
this tree's protocol version. This process is the
class: ``--joins`` observers with personal invitations to one small room, in rounds of three
phases, each tree's round in turn (A B B A ...):

* ``handshakes``: each opens a WebSocket and closes it without a join (the upgrade and the
  close alone);
* ``joins``: each opens, joins, reads its welcome and snapshot, and once all are in, closes;
  the room's leaves applied, the phase ends;
* ``idle``: as long as the joins took, nothing (the served process's own cost at rest, taken
  off the two before).

``python -m loadtest.join_cost --baseline /tmp/base-a80`` prints the medians and ranges, µs
of CPU per connection (and each phase's wall time), and this tree's over the baseline's as
JSON.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import signal
import statistics
import sys
import tempfile
import time
from pathlib import Path

import httpx
import websockets

import wire

from .abusers import SOURCES
from .server_process import ServerProcess

ROOM = {"lattice": {"shape": [12, 6, 12]}}
#: Under a room's max_users (256): each join is welcomed.
JOINS, ROUNDS = 250, 5
HERE = Path(__file__).resolve()
TREE = HERE.parents[2]
#: How long after the last close the leaves are surely applied (a room applies them at its
#: next cycle boundary, within a send period or two).
SETTLE_S = 1.0


class Served:
    """One tree's server with the probe."""

    def __init__(self, tree: Path, probe_dir: str) -> None:
        self.tree = tree
        self.out = os.path.join(probe_dir, f"probe-{abs(hash(str(tree)))}.json")
        paths = [probe_dir, tree / "server", tree / "protocol" / "python", tree]
        previous = os.environ.get("PYTHONPATH")
        os.environ["PYTHONPATH"] = os.pathsep.join(str(p) for p in paths)
        os.environ["SOFTROOM_JOIN_PROBE"] = self.out
        try:
            self.server = ServerProcess(cwd=str(tree))
        finally:
            os.environ.pop("SOFTROOM_JOIN_PROBE")
            if previous is None:
                os.environ.pop("PYTHONPATH")
            else:
                os.environ["PYTHONPATH"] = previous
        self.server.wait_ready(120)
        self.http = httpx.Client(
            base_url=self.server.base,
            timeout=60,
            headers={"Authorization": f"Bearer {self.server.admin_token}"},
        )
        self.room = self.http.post("/api/rooms", json=ROOM).json()["room"]
        self.tokens: list[str] = []

    def invite(self, count: int) -> None:
        names = [f"crowd{k}" for k in range(count)]
        made = self.http.post(f"/api/rooms/{self.room}/invitations/batch",
                              json={"names": names, "role": "observer"})  # fmt: skip
        made.raise_for_status()
        self.tokens = [one["token"] for one in made.json()]

    def probe(self) -> dict:
        """The probe's figures now (it writes them when signalled)."""
        before = os.stat(self.out).st_mtime_ns if os.path.exists(self.out) else 0
        os.kill(self.server.process.pid, signal.SIGUSR1)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            if os.path.exists(self.out) and os.stat(self.out).st_mtime_ns != before:
                with contextlib.suppress(json.JSONDecodeError, OSError):
                    return json.loads(Path(self.out).read_text())
            time.sleep(0.01)
        raise RuntimeError(f"the probe of {self.tree} did not answer")

    def close(self) -> None:
        self.http.close()
        self.server.close()


async def _connect(url: str, k: int):
    """A socket from one of the loopback sources (the per-address cap, as loadtest.abusers)."""
    return await websockets.connect(
        url,
        max_size=None,
        ping_interval=None,
        compression=None,
        open_timeout=60,
        local_addr=(SOURCES[k % len(SOURCES)], 0),
    )


async def _handshake(url: str, k: int) -> None:
    ws = await _connect(url, k)
    await ws.close()


async def _join(url: str, room: str, token: str, k: int):
    ws = await _connect(url, k)
    await ws.send(json.dumps({"type": "join", "seq": 1, "room": room, "role": "observer",
                              "protocol": wire.PROTOCOL_VERSION, "client": f"c{k}",
                              "credentials": token}))  # fmt: skip
    while True:  # the welcome (text), then the snapshot (binary)
        data = await asyncio.wait_for(ws.recv(), 60)
        if isinstance(data, bytes):
            return ws
        if json.loads(data).get("type") == "error":
            raise RuntimeError(f"join refused: {data}")


async def _drain(ws) -> None:
    with contextlib.suppress(websockets.ConnectionClosed):
        async for _ in ws:
            pass


async def _joins(served: Served) -> None:
    url = served.server.url
    sockets = await asyncio.gather(
        *(_join(url, served.room, t, k) for k, t in enumerate(served.tokens))
    )
    drains = [asyncio.create_task(_drain(ws)) for ws in sockets]
    await asyncio.gather(*(ws.close() for ws in sockets), return_exceptions=True)
    for drain in drains:
        drain.cancel()
    await asyncio.sleep(SETTLE_S)


def _difference(after: dict, before: dict) -> dict:
    threads = {name: after["threads"].get(name, 0.0) - before["threads"].get(name, 0.0)
               for name in after["threads"]}  # fmt: skip
    stages = {name: after["stages"].get(name, 0.0) - before["stages"].get(name, 0.0)
              for name in after["stages"]}  # fmt: skip
    return {"wall": after["at"] - before["at"], "process": after["process"] - before["process"],
            "threads": threads, "stages": stages}  # fmt: skip


def _round(served: Served, joins: int) -> dict:
    """One round's phases; µs of CPU per connection, the idle phase's rate taken off."""
    start = served.probe()
    asyncio.run(_many(_handshake, served.server.url, joins))
    handshaken = served.probe()
    asyncio.run(_joins(served))
    joined = served.probe()
    time.sleep(max(joined["at"] - handshaken["at"], 0.5))
    idle = _difference(served.probe(), joined)
    phases = {
        "handshakes": _difference(handshaken, start),
        "joins": _difference(joined, handshaken),
    }
    out: dict = {}
    for phase, figures in phases.items():
        share = figures["wall"] / idle["wall"]  # the idle cost of as long a time

        def per(value: float, at_rest: float, share: float = share) -> float:
            return round((value - at_rest * share) / joins * 1e6, 1)

        out[phase] = {
            "wall ms": round(figures["wall"] * 1e3, 1),
            "process": per(figures["process"], idle["process"]),
            **{f"thread {n}": per(v, idle["threads"].get(n, 0.0))
               for n, v in figures["threads"].items() if abs(v) > 1e-4},
            **{f"stage {n}": round(v / joins * 1e6, 1) for n, v in figures["stages"].items()
               if v > 0},
        }  # fmt: skip
    return out


async def _many(connect, url: str, count: int) -> None:
    await asyncio.gather(*(connect(url, k) for k in range(count)))


def _summary(runs: list[dict]) -> dict:
    out: dict = {}
    for phase in runs[0]:
        keys = sorted({key for run in runs for key in run[phase]})
        out[phase] = {}
        for key in keys:
            values = [run[phase].get(key, 0.0) for run in runs]
            out[phase][key] = {"median": round(statistics.median(values), 1),
                               "min": min(values), "max": max(values)}  # fmt: skip
    return out


def measure(baseline: Path | None, joins: int = JOINS, rounds: int = ROUNDS) -> dict:
    """Each tree's rounds, alternating; their summaries and this tree's medians over the
    baseline's."""
    trees = {"this": TREE} if baseline is None else {"this": TREE, "baseline": baseline}
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="join-cost-") as probe_dir:
        Path(probe_dir, "sitecustomize.py").write_text(
            f"exec(compile(open({str(HERE.with_name('join_probe.py'))!r}).read(), "
            "'join_probe.py', 'exec'))\n"
        )
        served = {}
        try:
            for name, tree in trees.items():
                served[name] = Served(tree, probe_dir)
                served[name].invite(joins)
            for one in served.values():  # a warm-up round each, not counted
                asyncio.run(_joins(one))
            runs: dict[str, list[dict]] = {name: [] for name in trees}
            for round_ in range(rounds):
                order = list(trees) if round_ % 2 == 0 else list(reversed(trees))
                for name in order:
                    runs[name].append(_round(served[name], joins))
        finally:
            for one in served.values():
                one.close()
    out: dict = {"joins": joins, "rounds": rounds,
                 "load": [round(load, 2), round(os.getloadavg()[0], 2)]}  # fmt: skip
    out |= {name: _summary(values) for name, values in runs.items()}
    if baseline is not None:
        out["ratio"] = {
            phase: {key: round(value["median"] / base[key]["median"], 3)
                    for key, value in figures.items()
                    if key in base and base[key]["median"] > 0}
            for phase, figures in out["this"].items()
            for base in [out["baseline"][phase]]
        }  # fmt: skip
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m loadtest.join_cost")
    parser.add_argument("--baseline", type=Path, help="another revision's tree (a worktree)")
    parser.add_argument("--joins", type=int, default=JOINS)
    parser.add_argument("--rounds", type=int, default=ROUNDS)
    args = parser.parse_args(argv)
    json.dump(measure(args.baseline, args.joins, args.rounds), sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
