"""``softroom``: build the parser from the installed tools, run the command, one-line errors."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence
from importlib import metadata

from .tools import INSTALL_HINT, Commands, Register, discover, missing

DESCRIPTION = "softroom: collaborative soft-tissue simulation (server and tools)"


def build_parser(tools: Mapping[str, Register] | None = None) -> argparse.ArgumentParser:
    """The parser with each tool's subcommands (``tools``: default the installed ones)."""
    tools = discover() if tools is None else tools
    absent = missing(tools)
    epilog = f"not installed: {', '.join(absent)}; {INSTALL_HINT}" if absent else None
    parser = argparse.ArgumentParser(prog="softroom", description=DESCRIPTION, epilog=epilog)
    parser.add_argument("--version", action="version", version=f"softroom {installed_version()}")
    commands = Commands(parser.add_subparsers(dest="command", required=True))
    for register in tools.values():
        register(commands)
    return parser


def installed_version() -> str:
    """The installed distribution's version (pyproject.toml), or "unknown" run from a tree
    that was never installed."""
    try:
        return metadata.version("softroom")
    except metadata.PackageNotFoundError:
        return "unknown"


def main(argv: Sequence[str] | None = None, tools: Mapping[str, Register] | None = None) -> int:
    tools = discover() if tools is None else tools
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in missing(tools):
        print(f"softroom {argv[0]}: not installed; {INSTALL_HINT}", file=sys.stderr)
        return 2
    args = build_parser(tools).parse_args(argv)
    try:
        return args.run(args)
    except KeyboardInterrupt:
        return 130
    except (ValueError, OSError) as error:
        print(f"softroom {args.command}: {error}", file=sys.stderr)
        return 2
