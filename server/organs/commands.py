"""``softroom models`` and ``softroom mesh check``: the organs package's subcommands."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from cli import Commands


def _models(args: argparse.Namespace) -> int:
    from .describe import models_table

    print(models_table())
    return 0


def _mesh_check(args: argparse.Namespace) -> int:
    from .describe import check_mesh_file

    code, text = check_mesh_file(args.file, units=args.units, build=args.build, fixed=args.fixed)
    print(text if code == 0 else f"softroom mesh check: {text}", file=sys.stderr if code else None)
    return code


def register(commands: Commands) -> None:
    models = commands.add_parser("models", help="list the built-in organ phantoms")
    models.set_defaults(run=_models)

    meshes = commands.group("mesh", help="mesh files a user brings to a room")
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
