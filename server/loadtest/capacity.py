"""``softroom bench capacity``: how much load one server process holds on this machine.

Starts ``softroom serve`` in its own process on 127.0.0.1 (a free port), then runs three ladders
of load (each step one :func:`loadtest.run_load` of ``step_s`` measured seconds after a 2 s
warm-up; rooms are created per step and closed after it), each stopped at its first failure:

* ``users_per_room``: one room, trainees 1, 2, 3, 5, 10, 15, 20, 30, 40, 64 (64 is the protocol's
  ``max_users``, SPEC §3.3);
* ``class_demo``: one room, 10 trainees and 0, 10, 20, 50, 100 observers (the issue's class:
  110 users, under the server's default ``max_users`` of 128);
* ``rooms``: 5 trainees per room, 1, 2, 3, 5, 10, 15, 20, 25, 30 rooms.

Clients offer permessage-deflate as browsers do (the server decides); ``compression=None``
(``--no-compression``) offers none.

A step **holds** when the drag → reflecting-frame p99 is ≤ 50 ms, every room's physics rate
(simulated over wall time in the window, from the server's REST figures) is ≥ 95 %, and no
client saw an error or a disconnect. A step that breaks is run once more (a busy machine can
break one) and the ladder stops when the retry breaks too. The client runs in this process on
the same machine (2 cores here): its event-loop lag, both processes' CPU use (cores; the
server's also split into its main thread, the event loop, and the others, mostly the rooms'
physics workers) and the machine's load average are in each step's row, so a busy client, a
saturated loop or a busy machine shows.

``--soak S``: then S seconds at the largest ``rooms`` step that held (or ``--soak-rooms`` /
``--soak-users``, with ``--soak-observers`` per room; ``--soak-only`` skips the ladders),
sampling the server process's resident memory (``/proc/PID/status`` VmRSS) and open file
descriptors (``/proc/PID/fd``) every 10 s, reported with least-squares slopes.

``ladders`` (``--ladder NAME``, repeatable) runs only the ladders named.

``--workers N``: the server is ``softroom serve --workers N`` (the load reaches worker 0, which
places rooms and tells clients where each is, docs/decisions/workers.md); CPU figures are the
workers' together; with N ≥ 2, ``--failover-trials`` kills time how long a room whose worker
died is not served (loadtest.failover).

``--machines M`` (with ``--workers N`` each): a simulated larger deployment, M supervisors of N
workers on loopback sharing one redis-server and one PostgreSQL that the bench starts
(loadtest.deployment); REST reaches machine 0's worker 0, trainees start at every worker in
turn and follow ``moved``; CPU figures are every worker's together.

Writes ``DIR/capacity.json`` and ``DIR/capacity.png``.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import platform
import time
from pathlib import Path

from .deployment import Deployment
from .failover import measure_failover
from .figures import ms, slope_per_min
from .run import DEFAULT_ROOM, LoadConfig, run_load
from .server_process import ServerProcess
from .target import Target

TARGET_P99_S = 0.050
TARGET_RATE = 0.95
LADDERS = {
    "users_per_room": [
        dict(rooms=1, users=u, observers=0) for u in (1, 2, 3, 5, 10, 15, 20, 30, 40, 64)
    ],
    "class_demo": [dict(rooms=1, users=10, observers=o) for o in (0, 10, 20, 50, 100)],
    "rooms": [dict(rooms=r, users=5, observers=0) for r in (1, 2, 3, 5, 7, 10, 15, 20, 25, 30)],
}
QUICK_LADDERS = {
    "users_per_room": [dict(rooms=1, users=u, observers=0) for u in (1, 5)],
    "class_demo": [dict(rooms=1, users=2, observers=o) for o in (0, 4)],
    "rooms": [dict(rooms=r, users=2, observers=0) for r in (1, 3)],
}
SOAK_SAMPLE_S = 10.0


def process_sample(pid: int) -> dict:
    """Resident memory (bytes), open file descriptors and threads of process ``pid`` (Linux)."""
    rss = threads = None
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                rss = int(line.split()[1]) * 1024
            elif line.startswith("Threads:"):
                threads = int(line.split()[1])
    return {"rss_bytes": rss, "fds": len(os.listdir(f"/proc/{pid}/fd")), "threads": threads}


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of process ``pid`` (all its threads), s (``/proc/PID/stat``)."""
    with open(f"/proc/{pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main_thread_cpu_seconds(pid: int) -> float:
    """User + system CPU time of the main thread of process ``pid`` (the thread whose id is the
    process id: the server's event loop), s (``/proc/PID/task/PID/stat``). The process's total
    less this is every other thread's, those that ended included (room physics workers end
    with their rooms)."""
    with open(f"/proc/{pid}/task/{pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _load_generator_cpu() -> float:
    """CPU seconds of this process and of its children that have ended (the load generator's
    observer processes end with each step; the server, a child too, is still running)."""
    import resource

    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def _total(seconds, pids: list[int]) -> float:
    """``seconds(pid)`` summed over ``pids`` (a worker gone since counts nothing)."""
    total = 0.0
    for pid in pids:
        with contextlib.suppress(OSError):
            total += seconds(pid)
    return total


def holds(report: dict) -> bool:
    p99, rate = report["latency_p99_s"], report["physics_rate_ratio_min"]
    return (p99 is not None and p99 <= TARGET_P99_S and rate is not None and rate >= TARGET_RATE
            and report["errors"] == 0 and report["disconnects"] == 0)  # fmt: skip


def _step_row(report: dict) -> dict:
    keep = ("rooms", "users_per_room", "observers_per_room", "users", "observers",
            "latency_p50_s", "latency_p90_s", "latency_p99_s", "latency_max_s", "latency_samples",
            "visible_latency_p99_s", "physics_rate_ratio_min", "deltas_per_s",
            "bytes_per_s_per_client", "drags_sent", "drags_unmatched", "deltas_received",
            "refused_grabs", "errors", "errors_by_code", "disconnects", "disconnect_codes",
            "client_loop_lag_p99_s", "window_s")  # fmt: skip
    row = {k: report[k] for k in keep}
    row["observer_loop_lag_p99_s"] = report.get("observer_loop_lag_p99_s")
    row["client_gc_pause_max_s"] = report.get("client_collector", {}).get("pause_max_s")
    row["client_runqueue_wait_share"] = report.get("client_runqueue_wait_share")
    row["tick_ms_p99_max"] = max(
        (r["server"]["tick_ms_p99"] for r in report["rooms_detail"] if r["server"]), default=None
    )
    row["holds"] = holds(report)
    return row


def _print_row(name: str, row: dict) -> None:
    print(f"{name:15s} {row['rooms']:3d} room(s) x {row['users_per_room']:2d} + "
          f"{row['observers_per_room']:2d} obs: p50 {ms(row['latency_p50_s'])} "
          f"p99 {ms(row['latency_p99_s'])}, physics {_pct(row['physics_rate_ratio_min'])}, "
          f"errors {row['errors']}, disconnects {row['disconnects']}, client lag p99 "
          f"{ms(row['client_loop_lag_p99_s'])} (gc {ms(row['client_gc_pause_max_s'])}, waits "
          f"{_pct(row['client_runqueue_wait_share'])}), cpu server "
          f"{row['server_cpu_cores']:.2f} (loop "
          f"{row['server_loop_cpu_cores']:.2f}, others {row['server_other_threads_cpu_cores']:.2f})"
          f" client "
          f"{row['client_cpu_cores']:.2f}, load {row['load_average_1min']:.1f} -> "
          f"{'holds' if row['holds'] else 'BREAKS'}",
          flush=True)  # fmt: skip


def _pct(value) -> str:
    return "n/a" if value is None else f"{value:.1%}"


def run_capacity(
    out: str | Path, *, quick: bool = False, step_s: float | None = None, soak_s: float = 0.0,
    soak_rooms: int | None = None, soak_users: int | None = None, soak_observers: int = 0,
    room: dict | None = None,
    soak_only: bool = False, compression: str | None = "deflate", ladders: list[str] | None = None,
    workers: int = 1, failover_trials: int = 3, machines: int = 1,
) -> dict:  # fmt: skip
    """Start a server (``workers`` processes; on each of ``machines`` sharing a Redis and a
    PostgreSQL when more than one), climb the ladders, optionally soak; with two workers or
    more, time ``failover_trials`` kills (loadtest.failover); write capacity.json/.png."""
    step_s = step_s or (3.0 if quick else 8.0)
    every = QUICK_LADDERS if quick else LADDERS
    unknown = set(ladders or ()) - set(every)
    if unknown:
        raise ValueError(f"--ladder: expected one of {', '.join(every)}, got {sorted(unknown)}")
    ladders = {name: steps for name, steps in every.items() if not ladders or name in ladders}
    room = room or DEFAULT_ROOM
    if machines < 1:
        raise ValueError(f"--machines: expected >= 1, got {machines}")
    server = Deployment(machines, workers) if machines > 1 else ServerProcess(workers=workers)
    entry_urls = tuple(server.ws_urls) if machines > 1 else ()
    results: dict = {}
    soak = failover = None
    try:
        server.wait_ready()
        target = Target.parse(server.url)

        def load(step: dict, duration: float, **extra) -> dict:
            config = LoadConfig(target=target, duration_s=duration, warmup_s=2.0, seed=1,
                                room_body=room, progress=False, compression=compression,
                                admin_token=server.admin_token, entry_urls=entry_urls, **step,
                                **extra)  # fmt: skip
            return asyncio.run(run_load(config))

        def measured(step: dict) -> dict:
            pids = server.pids()
            server_cpu, loop_cpu, client_cpu, wall = (
                _total(cpu_seconds, pids), _total(main_thread_cpu_seconds, pids),
                _load_generator_cpu(), time.perf_counter(),
            )  # fmt: skip
            row = _step_row(load(step, step_s))
            wall = time.perf_counter() - wall
            row["server_cpu_cores"] = (_total(cpu_seconds, pids) - server_cpu) / wall
            row["server_loop_cpu_cores"] = (_total(main_thread_cpu_seconds, pids) - loop_cpu) / wall
            row["server_other_threads_cpu_cores"] = max(
                row["server_cpu_cores"] - row["server_loop_cpu_cores"], 0.0
            )
            row["client_cpu_cores"] = (_load_generator_cpu() - client_cpu) / wall
            row["load_average_1min"] = os.getloadavg()[0]
            return row

        # Warm the server (kernels, caches): a room for each worker, placed as the load's are.
        load(dict(rooms=len(server.bases), users=1, observers=0), 2.0)
        results = _climb({} if soak_only else ladders, measured)
        if soak_s > 0:
            held = [r for r in results.get("rooms", []) if r["holds"]]
            rooms = soak_rooms or (held[-1]["rooms"] if held else 1)
            users = soak_users or (held[-1]["users_per_room"] if held else 5)
            soak = _soak(load, server, rooms, users, soak_observers, soak_s)
        if len(server.bases) > 1 and failover_trials > 0:
            failover = asyncio.run(measure_failover(server.bases, server.url, server.admin_token,
                                                    room, failover_trials))  # fmt: skip
    finally:
        server.close()
    report = {
        "benchmark": "capacity",
        "room": room,
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform()},
        "workers": workers,
        "machines": machines,
        "failover": failover,
        "targets": {
            "latency_p99_s": TARGET_P99_S,
            "physics_rate_ratio": TARGET_RATE,
            "class_demo": "1 room, 10 trainees + 100 observers",
            "rooms": "20 rooms x 5 trainees",
        },
        "step_s": step_s,
        "compression": compression,
        "ladders": results,
        "capacity": _capacity(results),
        "soak": soak,
    }
    path = Path(out)
    path.mkdir(parents=True, exist_ok=True)
    (path / "capacity.json").write_text(json.dumps(report, indent=2) + "\n")
    _chart(report, path / "capacity.png")
    print(_verdict(report))
    return report


def _climb(ladders: dict[str, list[dict]], measured) -> dict[str, list[dict]]:
    """Each ladder's rows, step by step (``measured(step)`` a row), up to the first step that
    does not hold."""
    results: dict[str, list[dict]] = {}
    for name, steps in ladders.items():
        rows = results[name] = []
        for step in steps:
            row = measured(step)
            _print_row(name, row)
            if not row["holds"]:  # once more: a busy machine, not the server, may break one
                row = {**measured(step), "retry_of": row}
                _print_row(name + " (retry)", row)
            rows.append(row)
            if not row["holds"]:
                break
    return results


def _capacity(results: dict) -> dict:
    def largest(name: str, key: str):
        held = [r[key] for r in results.get(name, []) if r["holds"]]
        return max(held) if held else 0

    demo = [r for r in results.get("class_demo", []) if r["holds"]]
    twenty = [r for r in results.get("rooms", []) if r["rooms"] == 20]
    hundred = [r for r in results.get("class_demo", []) if r["observers_per_room"] == 100]
    first = {name: rows[0] for name, rows in results.items() if rows}
    return {
        "class_demo_trainees": first.get("class_demo", {}).get("users_per_room"),
        "rooms_trainees_per_room": first.get("rooms", {}).get("users_per_room"),
        "users_per_room": largest("users_per_room", "users_per_room"),
        "observers_beside_trainees": max((r["observers_per_room"] for r in demo), default=None),
        "rooms": largest("rooms", "rooms"),
        "class_demo_10_plus_100_holds": hundred[0]["holds"] if hundred else None,
        "rooms_20x5_holds": twenty[0]["holds"] if twenty else None,
    }


def _verdict(report: dict) -> str:
    c = report["capacity"]
    lines = [f"users per room that hold: {c['users_per_room']}",
             f"observers beside {c['class_demo_trainees']} trainees that hold: "
             f"{c['observers_beside_trainees']}",
             f"rooms of {c['rooms_trainees_per_room']} trainees that hold: {c['rooms']}",
             f"20 rooms x 5: {c['rooms_20x5_holds']}",
             f"10 trainees + 100 observers: {c['class_demo_10_plus_100_holds']}"]  # fmt: skip
    failover = report.get("failover")
    if failover:
        low, high = failover["served_again_range_s"]
        lines.append(f"a killed worker's room served again after "
                     f"{failover['served_again_median_s']:.1f} s (median of "
                     f"{failover['trials']}, {low:.1f}-{high:.1f} s)")  # fmt: skip
    soak = report["soak"]
    if soak:
        lines.append(
            f"soak {soak['seconds']:.0f} s at {soak['rooms']} x {soak['users_per_room']}"
            f" + {soak.get('observers_per_room', 0)} observers: RSS "
            f"{soak['rss_start_mb']:.0f} -> {soak['rss_end_mb']:.0f} MB "
            f"({soak['rss_slope_mb_per_min']:+.2f} MB/min), fds {soak['fds_start']} -> "
            f"{soak['fds_end']} ({soak['fds_slope_per_min']:+.2f}/min), p99 "
            f"{ms(soak['latency_p99_s'])}"
        )
    return "\n".join(lines)


def _soak(load, server: ServerProcess, rooms: int, users: int, observers: int,
          seconds: float) -> dict:  # fmt: skip
    pid = server.process.pid  # with --workers, the supervisor's: soak one process instead

    def sampler(t_s: float) -> dict:
        return process_sample(pid)

    report = load(dict(rooms=rooms, users=users, observers=observers), seconds, sampler=sampler,
                  sample_s=SOAK_SAMPLE_S)  # fmt: skip
    samples = report.get("samples", [])
    after = process_sample(pid)  # the rooms are closed: what is left
    t = [s["t_s"] for s in samples]
    rss = [s["rss_bytes"] / 1e6 for s in samples]
    fds = [s["fds"] for s in samples]
    # slopes after the warm-up and first sample (allocations that happen once, at start)
    steady = [i for i, v in enumerate(t) if v >= 2.0 + SOAK_SAMPLE_S]
    return {
        "seconds": report["window_s"],
        "rooms": rooms,
        "users_per_room": users,
        "observers_per_room": observers,
        "samples": samples,
        "rss_start_mb": rss[0] if rss else None,
        "rss_end_mb": rss[-1] if rss else None,
        "rss_max_mb": max(rss) if rss else None,
        "rss_slope_mb_per_min": slope_per_min([t[i] for i in steady], [rss[i] for i in steady]),
        "fds_start": fds[0] if fds else None,
        "fds_end": fds[-1] if fds else None,
        "fds_slope_per_min": slope_per_min([t[i] for i in steady], [fds[i] for i in steady]),
        "after_rooms_closed": after,
        **{
            k: report[k]
            for k in (
                "latency_p50_s",
                "latency_p99_s",
                "latency_max_s",
                "physics_rate_ratio_min",
                "errors",
                "disconnects",
                "drags_sent",
                "deltas_received",
            )
        },
    }


def _chart(report: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    soak = report["soak"]
    fig, axes = plt.subplots(1, 3 if soak else 2, figsize=(15 if soak else 11, 4.2))
    labels = {"users_per_room": ("users_per_room", "trainees in 1 room"),
              "class_demo": ("observers_per_room", "observers beside 10 trainees"),
              "rooms": ("rooms", "rooms of 5 trainees")}  # fmt: skip
    for name, rows in report["ladders"].items():
        key, label = labels[name]
        x = list(range(len(rows)))
        p99 = [(r["latency_p99_s"] or 0) * 1e3 for r in rows]
        axes[0].plot(x, p99, "o-", label=label)
        axes[1].plot(x, [100 * (r["physics_rate_ratio_min"] or 0) for r in rows], "o-",
                     label=label)  # fmt: skip
        for i, r in enumerate(rows):
            axes[0].annotate(str(r[key]), (i, p99[i]), fontsize=7, xytext=(2, 2),
                             textcoords="offset points")  # fmt: skip
    axes[0].axhline(TARGET_P99_S * 1e3, color="grey", ls="--", lw=0.8)
    axes[0].set(xlabel="ladder step (label: the load)", ylabel="drag latency p99, ms",
                title="latency p99 per step")  # fmt: skip
    axes[1].axhline(TARGET_RATE * 100, color="grey", ls="--", lw=0.8)
    axes[1].set(xlabel="ladder step", ylabel="physics rate, % of nominal (worst room)",
                title="physics rate per step")  # fmt: skip
    if any(report["ladders"].values()):  # a soak alone has no ladder to label
        axes[0].legend(fontsize=8)
    if soak:
        t = [s["t_s"] for s in soak["samples"]]
        ax = axes[2]
        ax.plot(t, [s["rss_bytes"] / 1e6 for s in soak["samples"]], "-", label="RSS, MB")
        ax.set(xlabel="soak time, s", ylabel="server RSS, MB", title="soak: memory and fds")
        twin = ax.twinx()
        twin.plot(t, [s["fds"] for s in soak["samples"]], "-", color="tab:orange", label="fds")
        twin.set_ylabel("open file descriptors")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
