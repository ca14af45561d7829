"""``softroom serve``: the web package's subcommand (registered through cli's entry points)."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from cli import Commands


def _serve(args: argparse.Namespace) -> int:
    from .settings import Settings
    from .supervisor import supervise

    settings = Settings.from_env(
        host=args.host,
        port=args.port,
        data_dir=args.data,
        public_url=args.public_url,
        database_url=args.database,
        workers=args.workers,
        redis_url=args.redis,
    )
    return supervise(settings, demo=not args.no_demo)


def register(commands: Commands) -> None:
    serve = commands.add_parser("serve", help="run the room server (with a demo room)")
    serve.add_argument("--host", help="address to listen on (default 127.0.0.1)")
    serve.add_argument("--port", type=int, help="port (default 8000)")
    serve.add_argument("--no-demo", action="store_true", help="start without the demo room")
    serve.add_argument(
        "--data", metavar="DIR",
        help="data directory: the rooms, their checkpoints and uploads (default ./softroom-data)",
    )  # fmt: skip
    serve.add_argument(
        "--database", metavar="URL",
        help="keep the rooms and accounts in this database instead of the data directory's "
        "SQLite file, e.g. postgresql+psycopg://softroom@db.example.org/softroom",
    )  # fmt: skip
    serve.add_argument(
        "--public-url", metavar="URL",
        help="the address printed links carry, e.g. https://sim.example.org (default: host:port)",
    )  # fmt: skip
    serve.add_argument(
        "--workers", type=int, metavar="N",
        help="worker processes, on ports P to P+N-1 (default: one a core; 1: one process)",
    )  # fmt: skip
    serve.add_argument(
        "--redis", metavar="URL",
        help="keep the room directory (which worker serves which room) in this Redis, for "
        "workers on several machines, e.g. redis://redis.example.org:6379/0",
    )  # fmt: skip
    serve.set_defaults(run=_serve)
