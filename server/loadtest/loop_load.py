"""One measured load of ``softroom bench loop``, run in a process of its own with the load
generator of the tree under test (``loadtest.loop_cost``): a revision's server speaks its own
protocol, so only that revision's ``loadtest`` can drive it (issue 22: a baseline of protocol 6
against this tree's 7).

This file is run as ``python -c SOURCE`` (:func:`loadtest.loop_cost.load_command`), with that
tree's packages first on ``PYTHONPATH``: it imports only the standard library at the top, and
that tree's ``loadtest`` in :func:`main`. Its one argument is a JSON object: ``url``,
``admin_token``, ``rooms``, ``users``, ``seconds``, ``pid`` (the server's). It warms the server
(one user, 2 s), then runs the load and prints, as the last line of its output, a JSON object
with the server's CPU over the load (all threads, and its main thread: the event loop), the
wall time, and the report's counts.
"""

from __future__ import annotations

import asyncio
import dataclasses
import json
import os
import sys
import time

LATTICE = {"lattice": {"shape": [12, 6, 12]}}
WARM_S = 2.0
#: The report's figures the benchmark reads (every revision's ``run_load`` gives them).
REPORT_KEYS = ("messages_sent", "messages_received", "latency_p99_s", "physics_rate_ratio_min",
               "errors", "disconnects", "latency_p50_s", "client_loop_lag_p99_s")  # fmt: skip


def process_cpu_s(pid: int, thread: int | None = None) -> float:
    """User + system CPU time of process ``pid`` (all threads), or of its thread ``thread``."""
    path = f"/proc/{pid}/stat" if thread is None else f"/proc/{pid}/task/{thread}/stat"
    with open(path) as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def config_arguments(known: set[str], wanted: dict) -> dict:
    """``wanted`` less the fields this revision's ``LoadConfig`` does not have (an older one
    lacks ``admin_token``, say: it then reads the token from the environment)."""
    return {name: value for name, value in wanted.items() if name in known}


def main(argv: list[str]) -> int:
    from loadtest.run import LoadConfig, run_load
    from loadtest.target import Target

    job = json.loads(argv[0])
    known = {field.name for field in dataclasses.fields(LoadConfig)}
    target, pid = Target.parse(job["url"]), int(job["pid"])

    def load(rooms: int, users: int, seconds: float) -> dict:
        wanted = {"target": target, "rooms": rooms, "users": users, "observers": 0,
                  "duration_s": seconds, "warmup_s": 2.0, "seed": 1, "room_body": LATTICE,
                  "progress": False, "compression": None,
                  "admin_token": job["admin_token"]}  # fmt: skip
        return asyncio.run(run_load(LoadConfig(**config_arguments(known, wanted))))

    load(1, 1, WARM_S)  # the server's kernels and caches
    cpu, loop, wall = process_cpu_s(pid), process_cpu_s(pid, pid), time.perf_counter()
    report = load(int(job["rooms"]), int(job["users"]), float(job["seconds"]))
    wall = time.perf_counter() - wall
    cpu, loop = process_cpu_s(pid) - cpu, process_cpu_s(pid, pid) - loop
    out = {"wall_s": wall, "server_cpu_s": cpu, "loop_cpu_s": loop}
    out |= {key: report.get(key) for key in REPORT_KEYS}
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
