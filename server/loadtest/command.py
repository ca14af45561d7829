"""``softroom loadtest`` and ``softroom bench capacity``: arguments to a run, a run to a report.

The parsers live in :mod:`web.cli`; these functions take its namespace.
"""

from __future__ import annotations

import asyncio
import json
import sys
from pathlib import Path

from .run import DEFAULT_ROOM, LoadConfig, LoadTestError, run_load
from .script import Script
from .target import Target


def room_body(args) -> dict:
    """The ``POST /api/rooms`` body the options ask for."""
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
        if not isinstance(room, dict) or "room" not in room or "credentials" not in room:
            raise ValueError(f"--rooms-json: expected POST /api/rooms answers, got {room!r:.80}")
    return rooms


def loadtest_command(args) -> int:
    """``softroom loadtest``: run, print the table (and the JSON with --json), write --out."""
    from .report import summary_table, write_report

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
                 ladders=args.ladder)  # fmt: skip
    return 0
