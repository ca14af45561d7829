"""``softroom loadtest``, ``softroom bench capacity`` and ``bench abuse``: parsers, runs, reports.

:func:`register` is this tool's entry in the ``softroom`` command line (see :mod:`cli`).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from cli import Commands


def room_body(args) -> dict:
    """The ``POST /api/rooms`` body the options ask for."""
    from .run import DEFAULT_ROOM

    if args.phantom:
        body: dict = {"phantom": args.phantom}
    elif args.lattice:
        try:
            shape = [int(v) for v in args.lattice.split(",")]
        except ValueError:
            raise ValueError(f"--lattice: expected NX,NY,NZ, got {args.lattice!r}") from None
        if len(shape) != 3:
            raise ValueError(f"--lattice: expected NX,NY,NZ, got {args.lattice!r}")
        body = {"lattice": {"shape": shape}}
    else:
        body = json.loads(json.dumps(DEFAULT_ROOM))
    for name, key in (("depth", "depth"), ("physics_hz", "physics_hz"), ("send_hz", "send_hz")):
        value = getattr(args, name, None)
        if value is not None:
            body[key] = value
    return body


def _existing(path: str | None) -> list[dict] | None:
    if not path:
        return None
    data = json.loads(Path(path).read_text())
    rooms = data if isinstance(data, list) else [data]
    for room in rooms:
        if not isinstance(room, dict) or "room" not in room:
            raise ValueError(f"--rooms-json: expected POST /api/rooms answers, got {room!r:.80}")
    return rooms


def loadtest_command(args) -> int:
    """``softroom loadtest``: run, print the table (and the JSON with --json), write --out."""
    from .report import summary_table, write_report
    from .run import LoadConfig, LoadTestError, run_load
    from .script import Script
    from .target import Target

    target = Target.parse(args.url, allow_remote=args.allow_remote)
    script = Script(drag_hz=args.drag_hz, conflict=args.conflict)
    config = LoadConfig(
        target=target, rooms=args.rooms, users=args.users, observers=args.observers,
        observer_processes=args.observer_processes,
        duration_s=args.duration, warmup_s=args.warmup, seed=args.seed, script=script,
        room_body=room_body(args), existing=_existing(args.rooms_json),
        progress=not args.no_progress, compression=None if args.no_compression else "deflate",
    )  # fmt: skip
    try:
        report = asyncio.run(run_load(config))
    except LoadTestError as error:
        print(f"softroom loadtest: {error}", file=sys.stderr)
        return 1
    print(summary_table(report))
    json_path, png_path = write_report(report, args.out)
    print(f"wrote {json_path} and {png_path}")
    if args.json:
        print(json.dumps({k: v for k, v in report.items() if k != "timeline"}, indent=2))
    return 0


def capacity_command(args) -> int:
    """``softroom bench capacity``: see :mod:`loadtest.capacity`."""
    from .capacity import run_capacity

    run_capacity(args.out, quick=args.quick, step_s=args.step_seconds, soak_s=args.soak,
                 soak_rooms=args.soak_rooms, soak_users=args.soak_users,
                 soak_observers=args.soak_observers,
                 room=room_body(args), soak_only=args.soak_only,
                 compression=None if args.no_compression else "deflate",
                 ladders=args.ladder, workers=args.workers,
                 failover_trials=args.failover_trials, machines=args.machines)  # fmt: skip
    return 0


def _room_arguments(parser: argparse.ArgumentParser) -> None:
    """The room a load test creates (POST /api/rooms): a lattice or a phantom, rates, depth."""
    model = parser.add_mutually_exclusive_group()
    model.add_argument("--lattice", help="NX,NY,NZ box lattice (default 30,15,30, the paper's)")
    model.add_argument("--phantom", help="a built-in organ (softroom models)")
    parser.add_argument("--depth", type=int, help="penetration depth n (default the server's)")
    parser.add_argument("--physics-hz", type=float, help="physics rate (default the server's)")
    parser.add_argument("--send-hz", type=float, help="send rate (default the server's)")


def _add_capacity(benches: Commands) -> None:
    capacity = benches.add_parser(
        "capacity", help="start a server on loopback, step load up until p99 or physics breaks"
    )
    capacity.add_argument("--out", default="bench-out", help="directory for capacity.json/.png")
    capacity.add_argument("--quick", action="store_true", help="small ladders (a smoke run)")
    capacity.add_argument("--step-seconds", type=float, help="measured seconds per step (8)")
    capacity.add_argument(
        "--soak", type=float, default=0.0, metavar="SECONDS",
        help="then run this long at the capacity found: RSS and fds",
    )  # fmt: skip
    capacity.add_argument("--soak-rooms", type=int, help="soak rooms (default: capacity found)")
    capacity.add_argument("--soak-users", type=int, help="soak trainees per room")
    capacity.add_argument(
        "--soak-observers", type=int, default=0, help="soak observers per room (default 0)"
    )
    capacity.add_argument("--soak-only", action="store_true", help="skip the ladders, soak only")
    capacity.add_argument("--no-compression", action="store_true", help="no permessage-deflate")
    capacity.add_argument(
        "--ladder", action="append", choices=("users_per_room", "class_demo", "rooms"),
        help="run only this ladder (repeatable; default all)",
    )  # fmt: skip
    capacity.add_argument(
        "--workers", type=int, default=1, metavar="N",
        help="the server's worker processes (softroom serve --workers; default 1)",
    )  # fmt: skip
    capacity.add_argument(
        "--machines", type=int, default=1, metavar="M",
        help="a simulated deployment: M servers of --workers N each on loopback, sharing one "
        "redis-server and one PostgreSQL the bench starts (Debian's binaries; default 1)",
    )  # fmt: skip
    capacity.add_argument(
        "--failover-trials", type=int, default=3, metavar="K",
        help="with 2 workers or more: kill a room's worker K times, time until it is served",
    )  # fmt: skip
    _room_arguments(capacity)
    capacity.set_defaults(run=capacity_command)


def _add_loadtest(commands: Commands) -> None:
    load = commands.add_parser(
        "loadtest", help="scripted users against a server: latency percentiles, bytes, errors"
    )
    load.add_argument("--url", required=True, help="ws://HOST:PORT[/ws] (loopback only)")
    load.add_argument(
        "--allow-remote", action="store_true",
        help="allow a host that is not 127.0.0.1, ::1 or localhost",
    )  # fmt: skip
    load.add_argument("--rooms", type=int, default=1, help="rooms (created, then closed)")
    load.add_argument("--users", type=int, default=5, help="trainees per room")
    load.add_argument("--observers", type=int, default=0, help="observers per room")
    load.add_argument(
        "--observer-processes", type=int, default=1,
        help="processes the observers run in (0: beside the trainees; default 1)",
    )  # fmt: skip
    load.add_argument("--duration", type=float, default=10.0, help="measured seconds")
    load.add_argument("--warmup", type=float, default=2.0, help="unmeasured seconds first")
    load.add_argument("--seed", type=int, default=0, help="seed of the users' scripts")
    load.add_argument("--drag-hz", type=float, default=30.0, help="drags per second per user")
    load.add_argument(
        "--conflict", type=float, default=0.2,
        help="share of grabs aimed at a node another user holds",
    )  # fmt: skip
    load.add_argument("--rooms-json", help="join existing rooms: POST /api/rooms answers (JSON)")
    load.add_argument("--out", default="loadtest-out", help="directory for loadtest.json/.png")
    load.add_argument("--json", action="store_true", help="also print the JSON report")
    load.add_argument("--no-progress", action="store_true", help="no live progress line")
    load.add_argument("--no-compression", action="store_true", help="no permessage-deflate")
    _room_arguments(load)
    load.set_defaults(run=loadtest_command)


def add_loop(benches: Commands) -> None:
    """``softroom bench loop`` (:mod:`loadtest.loop_cost`)."""
    loop = benches.add_parser(
        "loop", help="event-loop CPU per client message, server CPU per room of 5 (12x6x12)"
    )
    loop.add_argument("--out", default="bench-out", help="directory for loop.json")
    loop.add_argument("--baseline", metavar="REF", help="git revision to compare, alternating")
    loop.add_argument("--rounds", type=int, default=4,
                      help="runs of each tree (4; even with --baseline)")  # fmt: skip
    loop.add_argument("--rooms", type=int, default=1, help="rooms of 5 trainees (1)")
    loop.add_argument("--seconds", type=float, default=10.0, help="measured seconds a run (10)")
    loop.set_defaults(run=loop_command)


def loop_command(args) -> int:
    """``softroom bench loop``: see :mod:`loadtest.loop_cost`."""
    from .loop_cost import run_loop_benchmark

    run_loop_benchmark(args.out, baseline=args.baseline, rounds=args.rounds, rooms=args.rooms,
                       seconds=args.seconds)  # fmt: skip
    return 0


def abuse_command(args) -> int:
    """``softroom bench abuse``: see :mod:`loadtest.abuse`; 1 when an abuse misses the target."""
    from .abuse import run_abuse_benchmark

    abuses = args.only.split(",") if args.only else None
    report = run_abuse_benchmark(args.out, abuses=abuses, seconds=args.seconds,
                                 rounds=args.rounds)  # fmt: skip
    return 0 if all(row["meets_target"] for row in report["abuses"].values()) else 1


def _add_abuse(benches: Commands) -> None:
    abuse = benches.add_parser(
        "abuse", help="a normal room's frame rate and p99 while each abuse runs (issue 16)"
    )
    abuse.add_argument("--out", default="bench-out", help="directory for abuse.json")
    abuse.add_argument(
        "--only", help="comma-separated abuses (all: rooms,heads,grabs,flood,uploads,joins)"
    )
    abuse.add_argument("--seconds", type=float, default=10.0, help="seconds a phase (10)")
    abuse.add_argument("--rounds", type=int, default=3, help="rounds of every abuse (3)")
    abuse.set_defaults(run=abuse_command)


def register(commands: Commands) -> None:
    benches = commands.group("bench", help="benchmarks that write JSON and PNG charts")
    _add_capacity(benches)
    _add_abuse(benches)
    add_loop(benches)
    _add_loadtest(commands)
