"""The tables of docs/studies/continuum.md's lattice sections from ``continuum.json``.

``python -m studies.continuum_tables docs/studies/continuum.json`` prints them as Markdown:
per load, the done-when table (field rel. L2 / tip / tool-force error at each depth, per ν) and
every row with the energy norm, the max nodal error and whether the solve converged.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def depth_name(depth) -> str:
    return "full" if depth is None else str(depth)


def load_title(load: dict) -> str:
    lattice = load.get("lattice", "springs only")
    return (
        f"{load['force_n']:g} N against the {load['reference']} reference, "
        f"{load.get('load_steps', 1)} load step(s); {lattice}"
    )


def summary_table(load: dict) -> str:
    """ν by depth: field rel. L2 / tip / tool-force error, %."""
    rows = load["rows"]
    depths = list(dict.fromkeys(r["depth"] for r in rows))
    lines = [
        "| ν | " + " | ".join(f"depth {depth_name(d)}" for d in depths) + " |",  # noqa: RUF001
        "|---" * (len(depths) + 1) + "|",
    ]
    for poisson in dict.fromkeys(r["poisson_ratio"] for r in rows):
        cells = []
        for depth in depths:
            found = [r for r in rows if r["poisson_ratio"] == poisson and r["depth"] == depth]
            cells.append(_summary_cell(found[0]) if found else "not run")
        lines.append(f"| {poisson} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def percent(value, digits: int = 1, sign: str = "") -> str:
    return "not solved" if value is None else f"{100 * value:{sign}.{digits}f}"


def _summary_cell(row: dict) -> str:
    text = (
        f"{percent(row['rel_l2'])} / {percent(row['tip'], 2)} / "
        f"{percent(row.get('force_error'), 1, '+')}"
    )
    return text if row["converged"] else text + " (unconverged)"


def rows_table(load: dict) -> str:
    """Every row of one load."""
    lines = [
        "| ν | depth (nodes) | field rel. L2 | energy | max nodal | tip | tool force | "  # noqa: RUF001
        "volume change | converged |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in load["rows"]:
        lines.append(
            f"| {r['poisson_ratio']} | {depth_name(r['depth'])} ({r['nodes']:,}) "
            f"| {100 * r['rel_l2']:.1f} % | {100 * r['energy']:.1f} % "
            f"| {100 * r['max_nodal']:.1f} % | {100 * r['tip']:.2f} % "
            f"| {percent(r.get('force_error'), 1, '+')} % "
            f"| {percent(r.get('volume_change'), 3, '+')} % "
            f"| {r['converged']} |"
        )
    return "\n".join(lines)


def markdown(document: dict) -> str:
    """Every load's two tables, each under its title, field / tip / tool force in %."""
    parts = []
    for load in document["loads"]:
        parts += [
            f"**{load_title(load)}** (field rel. L2 / tip / tool force, %)",
            summary_table(load),
            rows_table(load),
        ]
    return "\n\n".join(parts) + "\n"


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: python -m studies.continuum_tables PATH/continuum.json", file=sys.stderr)
        return 2
    print(markdown(json.loads(Path(argv[0]).read_text())), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
