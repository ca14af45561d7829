"""The ``softroom`` command line: a parser with no commands of its own.

Each tool adds its subcommands through a ``register(commands)`` function that its distribution
names in the ``softroom.commands`` entry-point group (docs/decisions/packaging.md), so the
server's install has ``serve`` and ``mesh`` and the tools' install adds ``bench``, ``study``
and ``loadtest``; this package imports none of them.
"""

from .main import build_parser, main
from .tools import ENTRY_POINT_GROUP, Commands, Register, discover

__all__ = ["ENTRY_POINT_GROUP", "Commands", "Register", "build_parser", "discover", "main"]
