"""A/B of the load generator alone (docs/performance/capacity.md, "The load generator's own
delays"): one server of this tree, and against it, alternating, the load generator of this tree
and of a baseline tree (``loadtest.loop_load``, each in a process with its tree first on the
path), the order swapped each round; ``rooms`` rooms of 5 trainees on 12×6×12 for ``seconds``.
Prints each run's drag p50/p99 and the generator's loop lag p99, then ours / baseline ratios.

Run: .venv/bin/python docs/performance/ab_loadgen.py /tmp/base-eb3 [ROOMS] [ROUNDS] [SECONDS]
"""

import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

from loadtest.loop_cost import REPO, load_command
from loadtest.run import ADMIN_TOKEN_VARIABLE
from loadtest.server_process import ServerProcess

FIGURES = ("latency_p50_s", "latency_p99_s", "client_loop_lag_p99_s")


def run(tree: Path, server: ServerProcess, rooms: int, seconds: float) -> dict:
    job = {"url": server.url, "admin_token": server.admin_token, "rooms": rooms, "users": 5,
           "seconds": seconds, "pid": server.process.pid}  # fmt: skip
    argv, env, cwd = load_command(tree, job)
    env[ADMIN_TOKEN_VARIABLE] = server.admin_token
    done = subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True, check=True)
    row = json.loads(done.stdout.strip().splitlines()[-1])
    row["load_average_1min"] = os.getloadavg()[0]
    return row


def main(argv: list[str]) -> None:
    base = Path(argv[0])
    rooms, rounds, seconds = (int(argv[1]) if len(argv) > 1 else 10,
                              int(argv[2]) if len(argv) > 2 else 3,
                              float(argv[3]) if len(argv) > 3 else 8.0)  # fmt: skip
    trees = {"ours": REPO, "baseline": base}
    runs: dict[str, list[dict]] = {name: [] for name in trees}
    server = ServerProcess()
    try:
        server.wait_ready(timeout_s=900)
        for round_ in range(rounds):
            for name in list(trees) if round_ % 2 == 0 else list(reversed(trees)):
                row = run(trees[name], server, rooms, seconds)
                runs[name].append(row)
                print(f"round {round_ + 1} {name:8s}: " + ", ".join(
                    f"{k} {1e3 * (row[k] or 0):.1f} ms" for k in FIGURES
                ) + f", physics {100 * (row['physics_rate_ratio_min'] or 0):.1f} %, errors "
                    f"{row['errors']}, disconnects {row['disconnects']}, load "
                    f"{row['load_average_1min']:.1f}", flush=True)  # fmt: skip
    finally:
        server.close()
    for key in FIGURES:
        ratios = [o[key] / b[key] for o, b in zip(runs["ours"], runs["baseline"], strict=True)
                  if o[key] and b[key]]  # fmt: skip
        if ratios:
            print(f"ours / baseline, {key}: median {statistics.median(ratios):.2f} "
                  f"({min(ratios):.2f}..{max(ratios):.2f}, {len(ratios)} rounds)")  # fmt: skip


if __name__ == "__main__":
    main(sys.argv[1:])
