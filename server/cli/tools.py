"""How a tool's subcommands reach the ``softroom`` parser: entry points and ``register``.

A tool's distribution declares, in its pyproject.toml::

    [project.entry-points."softroom.commands"]
    serve = "web.commands:register"

and ``register(commands: Commands) -> None`` adds its parsers with ``commands.add_parser``
(argparse's signature) or ``commands.group(name, help)`` for a command whose subcommands come
from several tools (``bench``). Each parser sets ``run``: a function of the parsed namespace
that returns the exit code. ``register`` imports only the standard library, so ``softroom
--help`` loads no tool; ``run`` imports what the command needs when it runs.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterable
from importlib.metadata import entry_points

ENTRY_POINT_GROUP = "softroom.commands"

#: The tools a server-only install lacks (entry-point name: how to get it), for the hint.
OPTIONAL_TOOLS = {
    "bench": "softroom-tools",
    "loadtest": "softroom-tools",
    "study": "softroom-tools",
}
INSTALL_HINT = "they come with softroom-tools: pip install -e tools in the repository"


class Commands:
    """One level of subcommands: argparse's subparsers, plus groups that several tools share."""

    def __init__(self, subparsers: argparse._SubParsersAction) -> None:
        self._subparsers = subparsers
        self._groups: dict[str, Commands] = {}

    def add_parser(self, name: str, **kwargs) -> argparse.ArgumentParser:
        return self._subparsers.add_parser(name, **kwargs)

    def group(self, name: str, help: str) -> Commands:
        """The subcommands of ``name`` (created by the first tool that asks; its help stays)."""
        if name not in self._groups:
            parser = self._subparsers.add_parser(name, help=help)
            self._groups[name] = Commands(parser.add_subparsers(dest=name, required=True))
        return self._groups[name]


Register = Callable[[Commands], None]


def discover() -> dict[str, Register]:
    """The installed tools' ``register`` functions by entry-point name, in name order.

    A tool whose module is gone though its metadata is left (an uninstall half done) counts as
    not installed; a module it imports that is missing is an error, not an absent tool.
    """
    found: dict[str, Register] = {}
    for point in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda p: p.name):
        try:
            found[point.name] = point.load()
        except ModuleNotFoundError as error:
            if not _is_package_of(error.name or "", point.module):
                raise
    return found


def _is_package_of(name: str, module: str) -> bool:
    return module == name or module.startswith(name + ".")


def missing(installed: Iterable[str]) -> list[str]:
    """The optional tools that are not installed, by command name."""
    return sorted(set(OPTIONAL_TOOLS) - set(installed))
