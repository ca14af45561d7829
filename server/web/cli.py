"""The ``softroom`` command line.

Each subcommand imports what it needs when it runs, so ``softroom bench engine`` works without
the web stack loaded, and a bad argument prints a one-line error, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

Command = Callable[[argparse.Namespace], int]


def _bench_engine(args: argparse.Namespace) -> int:
    from bench.engine import run_engine_benchmark

    run_engine_benchmark(args.out, quick=args.quick)
    return 0


def _bench_recovery(args: argparse.Namespace) -> int:
    from bench.recovery import run_recovery_benchmark

    meshes = [(path, args.units) for path in args.mesh]
    run_recovery_benchmark(
        args.out, meshes, phantoms=tuple(args.phantom or ("liver", "stomach")),
        pulls=args.pulls, distance=args.distance, settle_s=args.settle,
    )  # fmt: skip
    print(f"softroom bench recovery: wrote {args.out}/recovery.json")
    return 0


def _bench_protocol(args: argparse.Namespace) -> int:
    from bench.protocol import run_protocol_benchmark

    run_protocol_benchmark(args.out, quick=args.quick)
    return 0


def _bench_server(args: argparse.Namespace) -> int:
    from bench.server_bench import run_server_benchmark

    users = tuple(int(u) for u in args.users.split(",")) if args.users else None
    run_server_benchmark(args.out, quick=args.quick, users=users, seconds=args.seconds)
    return 0


def _bench_capacity(args: argparse.Namespace) -> int:
    from loadtest.command import capacity_command

    return capacity_command(args)


def _loadtest(args: argparse.Namespace) -> int:
    from loadtest.command import loadtest_command

    return loadtest_command(args)


def _room_arguments(parser: argparse.ArgumentParser) -> None:
    """The room a load test creates (POST /api/rooms): a lattice or a phantom, rates, depth."""
    model = parser.add_mutually_exclusive_group()
    model.add_argument("--lattice", help="NX,NY,NZ box lattice (default 30,15,30, the paper's)")
    model.add_argument("--phantom", help="a built-in organ (softroom models)")
    parser.add_argument("--depth", type=int, help="penetration depth n (default the server's)")
    parser.add_argument("--physics-hz", type=float, help="physics rate (default the server's)")
    parser.add_argument("--send-hz", type=float, help="send rate (default the server's)")


def _serve(args: argparse.Namespace) -> int:
    from web.app import serve
    from web.settings import Settings

    return serve(Settings.from_env(host=args.host, port=args.port), demo=not args.no_demo)


def _demo(args: argparse.Namespace) -> int:
    from bench.demo import run_demo

    return run_demo(seconds=args.seconds)


def _models(args: argparse.Namespace) -> int:
    from organs.describe import models_table

    print(models_table())
    return 0


def _mesh_check(args: argparse.Namespace) -> int:
    from organs.describe import check_mesh_file

    code, text = check_mesh_file(args.file, units=args.units, build=args.build, fixed=args.fixed)
    print(text if code == 0 else f"softroom mesh check: {text}", file=sys.stderr if code else None)
    return code


def _study(args: argparse.Namespace) -> int:
    from studies import run_study

    run_study(args.name, args.out, quick=args.quick)
    print(f"softroom study {args.name}: wrote {args.out}/{args.name}.json and charts")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="softroom", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)

    demo = commands.add_parser("demo", help="pull the paper's box in the terminal (engine demo)")
    demo.add_argument("--seconds", type=float, default=2.0, help="simulated time, s")
    demo.set_defaults(run=_demo)

    bench = commands.add_parser("bench", help="benchmarks that write JSON and PNG charts")
    benches = bench.add_subparsers(dest="bench", required=True)
    engine = benches.add_parser("engine", help="engine timings: the paper's Fig. 6 and more")
    engine.add_argument("--out", default="bench-out", help="directory for engine.json/.png")
    engine.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    engine.set_defaults(run=_bench_engine)
    protocol = benches.add_parser("protocol", help="wire format sizes and codec timings")
    protocol.add_argument("--out", default="bench-out", help="directory for protocol.json")
    protocol.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    protocol.set_defaults(run=_bench_protocol)

    recovery = benches.add_parser(
        "recovery", help="pull organs and let go: how many come back to rest (bench/recovery.py)"
    )
    recovery.add_argument("--out", default="bench-out", help="directory for recovery.json")
    recovery.add_argument(
        "--mesh", action="append", default=[], help="a mesh file to pull too (repeatable)"
    )
    recovery.add_argument("--units", choices=("m", "cm", "mm"), help="the mesh files' unit")
    recovery.add_argument(
        "--phantom", action="append", choices=("liver", "stomach"),
        help="phantoms to pull (repeatable; default liver and stomach)",
    )  # fmt: skip
    recovery.add_argument("--pulls", type=int, default=20, help="pulls per organ (20)")
    recovery.add_argument("--distance", type=float, default=0.02, help="pull length, m (0.02)")
    recovery.add_argument("--settle", type=float, default=60.0, help="settling limit, s (60)")
    recovery.set_defaults(run=_bench_recovery)

    server = benches.add_parser("server", help="room server: drag latency, bytes, physics rate")
    server.add_argument("--out", default="bench-out", help="directory for server.json")
    server.add_argument("--quick", action="store_true", help="short runs (a smoke run)")
    server.add_argument("--users", help="comma-separated user counts (default 1,10,50)")
    server.add_argument("--seconds", type=float, help="measured seconds per user count")
    server.set_defaults(run=_bench_server)

    capacity = benches.add_parser(
        "capacity", help="start a server on loopback, step load up until p99 or physics breaks"
    )
    capacity.add_argument("--out", default="bench-out", help="directory for capacity.json/.png")
    capacity.add_argument("--quick", action="store_true", help="small ladders (a smoke run)")
    capacity.add_argument("--step-seconds", type=float, help="measured seconds per step (8)")
    capacity.add_argument(
        "--soak",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="then run this long at the capacity found: RSS and fds",
    )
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
    _room_arguments(capacity)
    capacity.set_defaults(run=_bench_capacity)

    load = commands.add_parser(
        "loadtest", help="scripted users against a server: latency percentiles, bytes, errors"
    )
    load.add_argument("--url", required=True, help="ws://HOST:PORT[/ws] (loopback only)")
    load.add_argument(
        "--allow-remote",
        action="store_true",
        help="allow a host that is not 127.0.0.1, ::1 or localhost",
    )
    load.add_argument("--rooms", type=int, default=1, help="rooms (created, then closed)")
    load.add_argument("--users", type=int, default=5, help="trainees per room")
    load.add_argument("--observers", type=int, default=0, help="observers per room")
    load.add_argument(
        "--observer-processes",
        type=int,
        default=1,
        help="processes the observers run in (0: beside the trainees; default 1)",
    )
    load.add_argument("--duration", type=float, default=10.0, help="measured seconds")
    load.add_argument("--warmup", type=float, default=2.0, help="unmeasured seconds first")
    load.add_argument("--seed", type=int, default=0, help="seed of the users' scripts")
    load.add_argument("--drag-hz", type=float, default=30.0, help="drags per second per user")
    load.add_argument(
        "--conflict",
        type=float,
        default=0.2,
        help="share of grabs aimed at a node another user holds",
    )
    load.add_argument("--rooms-json", help="join existing rooms: POST /api/rooms answers (JSON)")
    load.add_argument("--out", default="loadtest-out", help="directory for loadtest.json/.png")
    load.add_argument("--json", action="store_true", help="also print the JSON report")
    load.add_argument("--no-progress", action="store_true", help="no live progress line")
    load.add_argument("--no-compression", action="store_true", help="no permessage-deflate")
    _room_arguments(load)
    load.set_defaults(run=_loadtest)

    serve = commands.add_parser("serve", help="run the room server (with a demo room)")
    serve.add_argument("--host", help="address to listen on (default 127.0.0.1)")
    serve.add_argument("--port", type=int, help="port (default 8000)")
    serve.add_argument("--no-demo", action="store_true", help="start without the demo room")
    serve.set_defaults(run=_serve)

    models = commands.add_parser("models", help="list the built-in organ phantoms")
    models.set_defaults(run=_models)

    mesh = commands.add_parser("mesh", help="mesh files a user brings to a room")
    meshes = mesh.add_subparsers(dest="mesh", required=True)
    check = meshes.add_parser("check", help="load a mesh as a room would and say what it built")
    check.add_argument("file", help="a mesh file: .msh .vtk .vtu .mesh .inp .obj .stl .ply .off")
    check.add_argument(
        "--units", choices=("m", "cm", "mm"), help="the file's unit (default: its header's, else m)"
    )
    how = check.add_mutually_exclusive_group()
    for flag, build in (("--solid", "solid"), ("--hollow", "hollow"), ("--fill", "fill")):
        how.add_argument(
            flag,
            dest="build",
            action="store_const",
            const=build,
            help=f"build it {build} (see organs.load)",
        )
    check.add_argument(
        "--fixed",
        choices=("bottom", "none"),
        default="bottom",
        help="attachment: the bottom tenth of its height, y up (default), or none (organs.load)",
    )
    check.set_defaults(run=_mesh_check, build="auto")

    study = commands.add_parser("study", help="accuracy, FEM, stability, calibration, paper")
    study.add_argument(
        "name", choices=("accuracy", "fem", "stability", "calibration", "paper"), help="the study"
    )
    study.add_argument("--out", default="study-out", help="directory for NAME.json and charts")
    study.add_argument("--quick", action="store_true", help="a small version (under a minute)")
    study.set_defaults(run=_study)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except KeyboardInterrupt:
        return 130
    except (ValueError, OSError) as error:
        print(f"softroom {args.command}: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
