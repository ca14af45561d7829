"""``softroom bench loop``: what the server's event loop costs per client message, and what a
room of 5 dragging trainees costs the server, this tree against a baseline in the same run.

Each run starts ``softroom serve`` in its own process (loadtest.server_process), and runs the
tree's own load generator in another (loadtest.loop_load: it warms the server, then runs one
``run_load`` of ``rooms`` rooms of 5 trainees on a 12×6×12 lattice, the capacity ladder's rooms,
without compression, and reads the server process's CPU over the load: all threads, and its
main thread, the event loop), and counts the messages the clients sent and received (the join,
grabs, drags, pings, releases and acks; frames, pongs, forces and the rest), and the codec's
commonest operations (loadtest.codec_cost, CPU µs per call, in a process of their own). Figures
per run: ``loop_ms_per_message`` (the loop's CPU over the messages in and out),
``server_cores_per_room``, ``loop_cores_per_room``, the drag p99 and the physics rate.

``--baseline REF``: the same runs against the tree of git revision REF (``git archive`` into a
temporary directory): its server, its load generator and its codec, each first on the
``PYTHONPATH`` of its process (a revision speaks its own protocol version), alternating with
this tree, the order swapped each round, since the machine is shared and noisy: the medians,
ranges and per-round ratios are in ``DIR/loop.json`` with each run's load average
(docs/performance/server.md, issue 22). ``steady_ratios`` keeps the rounds where both runs held
the physics rate (``STEADY_RATE``): a starved run does less of the room's work.

The two sides are made alike before they are compared (docs/performance/capacity.md, "bench
loop's sides"): each tree's server is started once and closed before the first round
(:func:`prepare`), so that no measured server is the one that compiled its tree's numba kernels
(an archived tree has no cache of its own), and with a baseline the rounds are even, so each
tree runs first in as many rounds as the other (the run second in its round reads more, and
with an odd count one tree is first once more).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from collections.abc import Iterator
from pathlib import Path

from . import loop_load
from .run import ADMIN_TOKEN_VARIABLE

LATTICE = loop_load.LATTICE
USERS_PER_ROOM = 5
REPO = Path(__file__).resolve().parents[2]
#: How long a server may take to answer its health check, s: a baseline's tree compiles its
#: numba kernels first, which took over 300 s on this 2-core machine at load average ~25.
SERVER_READY_TIMEOUT_S = 900.0


@contextlib.contextmanager
def baseline_tree(ref: str) -> Iterator[Path]:
    """The tree of git revision ``ref`` in a temporary directory."""
    with tempfile.TemporaryDirectory(prefix="softroom-baseline-") as where:
        archive = subprocess.run(["git", "-C", str(REPO), "archive", ref, "server", "protocol"],
                                 check=True, capture_output=True).stdout  # fmt: skip
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(where, filter="data")
        yield Path(where)


def tree_environment(tree: Path) -> dict[str, str]:
    """The environment a process of ``tree`` runs in: that tree's packages (the server, the
    load generator, the codec) first on ``PYTHONPATH``, ahead of this checkout's install."""
    paths = (tree / "server", tree / "protocol" / "python", tree)
    return {**os.environ, "PYTHONPATH": os.pathsep.join(str(path) for path in paths)}


@contextlib.contextmanager
def _environment(env: dict[str, str]) -> Iterator[None]:
    """``env`` as this process's environment while a child (ServerProcess) is started."""
    saved = dict(os.environ)
    os.environ.clear()
    os.environ.update(env)
    try:
        yield
    finally:
        os.environ.clear()
        os.environ.update(saved)


def load_command(tree: Path, job: dict) -> tuple[list[str], dict[str, str], Path]:
    """The argv, environment and working directory of one measured load of ``tree`` by that
    tree's own load generator (:mod:`loadtest.loop_load`'s source, run with ``-c`` so that no
    module of this checkout comes first on its path)."""
    source = Path(loop_load.__file__).read_text()
    return [sys.executable, "-c", source, json.dumps(job)], tree_environment(tree), tree


def codec_costs_of(tree: Path) -> dict[str, float]:
    """``tree``'s loadtest.codec_cost figures for its own ``wire``, in a process of their own;
    {} for a tree without that module."""
    if not (tree / "server" / "loadtest" / "codec_cost.py").is_file():
        return {}
    done = subprocess.run([sys.executable, "-m", "loadtest.codec_cost"], check=True, cwd=tree,
                          capture_output=True, text=True, env=tree_environment(tree))  # fmt: skip
    return json.loads(done.stdout)


def prepare(tree: Path) -> None:
    """Start ``tree``'s server once and close it: its numba kernels compiled into its cache
    (tissue.warmup), which every later server of the tree then loads."""
    from .server_process import ServerProcess

    with _environment(tree_environment(tree)):
        server = ServerProcess(cwd=str(tree))
    try:
        server.wait_ready(timeout_s=SERVER_READY_TIMEOUT_S)
    finally:
        server.close()


def check_rounds(rounds: int, rooms: int, seconds: float, baseline: str | None) -> None:
    """The arguments of a run, refused before any server starts."""
    if rounds < 1 or rooms < 1 or seconds <= 0:
        raise ValueError("--rounds and --rooms must be at least 1, --seconds above 0")
    if baseline is not None and rounds % 2:
        raise ValueError(
            f"--rounds: expected an even number with --baseline (each tree first in as many "
            f"rounds as the other), got {rounds}"
        )


def measure(tree: Path, rooms: int, seconds: float) -> dict:
    """One run of ``tree``'s load generator against a fresh server of ``tree``: its figures."""
    from .server_process import ServerProcess

    with _environment(tree_environment(tree)):
        server = ServerProcess(cwd=str(tree))
    try:
        server.wait_ready(timeout_s=SERVER_READY_TIMEOUT_S)
        job = {"url": server.url, "admin_token": server.admin_token, "rooms": rooms,
               "users": USERS_PER_ROOM, "seconds": seconds, "pid": server.process.pid}  # fmt: skip
        argv, env, cwd = load_command(tree, job)
        env[ADMIN_TOKEN_VARIABLE] = server.admin_token  # a revision without admin_token
        done = subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True)
        if done.returncode:
            raise RuntimeError(f"the load of {tree} failed: {done.stderr[-2000:]}")
        load = json.loads(done.stdout.strip().splitlines()[-1])
    finally:
        server.close()
    wall, cpu, loop = load["wall_s"], load["server_cpu_s"], load["loop_cpu_s"]
    messages = load["messages_sent"] + load["messages_received"]
    return {
        "rooms": rooms, "wall_s": wall, "server_cpu_s": cpu, "loop_cpu_s": loop,
        "messages": messages, "messages_per_s": messages / wall,
        "loop_ms_per_message": 1e3 * loop / messages if messages else None,
        "server_cores_per_room": cpu / wall / rooms, "loop_cores_per_room": loop / wall / rooms,
        "latency_p99_s": load["latency_p99_s"],
        "physics_rate_ratio_min": load["physics_rate_ratio_min"],
        "errors": load["errors"], "disconnects": load["disconnects"],
        "load_average_1min": os.getloadavg()[0],
    }  # fmt: skip


FIGURES = ("loop_ms_per_message", "server_cores_per_room", "loop_cores_per_room")
#: A run whose physics kept at least this share of its rate did the room's whole work: on a
#: starved machine the room steps, sends and the clients send less, and the figures mean less.
STEADY_RATE = 0.95


def steady(run: dict) -> bool:
    rate = run["physics_rate_ratio_min"]
    return rate is not None and rate >= STEADY_RATE and not run["errors"] and not run["disconnects"]


def summary(runs: list[dict]) -> dict:
    """Median and range of each figure over ``runs``, and how many were steady."""
    out: dict = {"steady_runs": sum(steady(r) for r in runs)}
    for name in FIGURES:
        values = [r[name] for r in runs if r[name] is not None]
        out[name] = ({"median": statistics.median(values), "min": min(values),
                      "max": max(values)} if values else None)  # fmt: skip
    out["load_average_1min"] = [round(r["load_average_1min"], 2) for r in runs]
    return out


def ratios(pairs: list[tuple[dict, dict]]) -> dict[str, list[float]]:
    """Each figure of ours over the baseline's, round by round."""
    return {name: [o[name] / b[name] for o, b in pairs if o[name] and b[name]] for name in FIGURES}


def run_loop_benchmark(out: str | Path, *, baseline: str | None = None, rounds: int = 4,
                       rooms: int = 1, seconds: float = 10.0) -> dict:  # fmt: skip
    """``rounds`` runs of this tree (and of ``baseline``, alternating); writes DIR/loop.json."""
    check_rounds(rounds, rooms, seconds, baseline)
    runs: dict[str, list[dict]] = {"ours": []}
    codec: dict[str, list[dict]] = {"ours": []}
    with contextlib.ExitStack() as stack:
        trees: dict[str, Path] = {"ours": REPO}
        if baseline is not None:
            trees["baseline"] = stack.enter_context(baseline_tree(baseline))
            runs["baseline"], codec["baseline"] = [], []
        for tree in trees.values():
            prepare(tree)
        for round_ in range(rounds):
            order = list(trees) if round_ % 2 == 0 else list(reversed(trees))
            for name in order:
                codec[name].append(codec_costs_of(trees[name]))
                row = measure(trees[name], rooms, seconds)
                row["position"] = order.index(name) + 1  # first or second in its round
                runs[name].append(row)
                print(f"round {round_ + 1} {name:8s}: loop {row['loop_ms_per_message']:.3f} ms "
                      f"per message ({row['messages_per_s']:.0f}/s), server "
                      f"{row['server_cores_per_room']:.3f} cores per room (loop "
                      f"{row['loop_cores_per_room']:.3f}), p99 "
                      f"{1e3 * (row['latency_p99_s'] or 0):.1f} ms, physics "
                      f"{100 * (row['physics_rate_ratio_min'] or 0):.1f} %, load "
                      f"{row['load_average_1min']:.1f}", flush=True)  # fmt: skip
    report = {
        "benchmark": "loop", "baseline": baseline, "rooms": rooms,
        "users_per_room": USERS_PER_ROOM, "room": LATTICE, "seconds": seconds, "runs": runs,
        "summary": {name: summary(rows) for name, rows in runs.items()},
        "codec_us": {name: {key: statistics.median(r[key] for r in rows) for key in rows[0]}
                     for name, rows in codec.items()},
        "codec_runs": codec,
    }  # fmt: skip
    if baseline is not None:
        pairs = list(zip(runs["ours"], runs["baseline"], strict=True))
        report["ratios"] = ratios(pairs)
        report["steady_ratios"] = ratios([p for p in pairs if steady(p[0]) and steady(p[1])])
    path = Path(out)
    path.mkdir(parents=True, exist_ok=True)
    (path / "loop.json").write_text(json.dumps(report, indent=2) + "\n")
    for which in ("ratios", "steady_ratios"):
        for name, figures in report.get(which, {}).items():
            if figures:
                print(
                    f"ours / baseline, {name} ({which}, {len(figures)} rounds): median "
                    f"{statistics.median(figures):.2f} ({min(figures):.2f}..{max(figures):.2f})"
                )
    for name, figures in report["codec_us"].items():
        print(f"codec, {name}: " + ", ".join(f"{k} {v:.1f}" for k, v in figures.items()))
    print(f"softroom bench loop: wrote {path / 'loop.json'}")
    return report
