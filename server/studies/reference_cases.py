"""One case of the refinement study (studies.refinement) run on its own, and merged back.

The whole ``softroom study indentation`` solves every ν and law in one process; its longest
cases (the neo-Hookean law's finest levels) take most of its time. This runs one (ν, law) case,
writing it to a file after every level so that a stopped run keeps what it reached, and merges
such files into a study directory's ``indentation.json``, field cache and chart, keeping its
other cases (docs/studies/continuum.md, "The refinement study", gives the commands).

    python -m studies.reference_cases run --poisson 0.45 --law neo-hookean --out DIR
    python -m studies.reference_cases merge --study docs/studies DIR/case-0.45-neo-hookean.json
    python -m studies.reference_cases table DIR/case-0.45-neo-hookean.json  # markdown rows
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from .common import Progress
from .continuum import LAWS, Elastic
from .indentation import Block
from .refinement import (
    FIELDS_FILE,
    FORCE_N,
    LEVELS,
    POISSON_RATIOS,
    SHAPE,
    YOUNG_MODULUS,
    read_fields,
    refine,
    write_study,
)


def case_path(out: Path, poisson: float, law: str) -> Path:
    return Path(out) / f"case-{poisson}-{law}.json"


def run_case_to_file(
    out: Path, poisson: float, law: str, *, block: Block | None = None, force: float = FORCE_N,
    levels=None,
) -> Path:  # fmt: skip
    """Refine one case, rewriting ``out/case-ν-law.json`` after every level; its path."""
    if law not in LAWS:
        raise ValueError(f"law: expected one of {', '.join(LAWS)}, got {law!r}")
    block = block or Block(SHAPE)
    levels = LEVELS[law] if levels is None else levels
    path = case_path(out, poisson, law)
    path.parent.mkdir(parents=True, exist_ok=True)

    def keep(case: dict) -> None:
        document = {
            "shape": list(block.shape),
            "force_n": force,
            "poisson_ratio": poisson,
            "law": law,
            **case,
            "field": np.asarray(case["field"]).tolist(),
        }
        partial = path.with_suffix(".partial")
        partial.write_text(json.dumps(document, default=float) + "\n")
        partial.replace(path)

    progress = Progress(len(levels), f"nu={poisson} {law}")
    refine(block, Elastic(YOUNG_MODULUS, poisson), force, law, levels, progress, on_level=keep)
    progress.close()
    return path


def merge_cases(study: Path, case_files: list[Path]) -> dict:
    """Replace ``study``'s cases of the same (ν, law) by ``case_files``' and rewrite its
    JSON, field cache and chart; the new document."""
    study = Path(study)
    document = json.loads((study / "indentation.json").read_text())
    block = Block(tuple(document["shape"]))
    force, fields = read_fields(study / FIELDS_FILE, block)
    cases = {
        (c["poisson_ratio"], c["law"]): {**c, "field": fields[f"{c['poisson_ratio']}/{c['law']}"]}
        for c in document["cases"]
    }
    for file in case_files:
        case = json.loads(Path(file).read_text())
        if tuple(case.pop("shape")) != block.shape or case.pop("force_n") != force:
            raise ValueError(f"{file}: not a case of {study}'s block and force")
        case["field"] = np.asarray(case["field"])
        cases[(case["poisson_ratio"], case["law"])] = case
    ordered = [cases[key] for key in sorted(cases, key=lambda k: (k[0], LAWS.index(k[1])))]
    return write_study(study, block, force, ordered, bool(document["quick"]))


TABLE_HEADER = (
    "| ν, law | level (growth) | unknowns | start | Newton steps | MINRES its (per step) "  # noqa: RUF001
    "| time (assembly / MINRES) | load avg | tip (mm) | tip change | profile change |\n"
    "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
)


def table_rows(case: dict) -> list[str]:
    """The case's levels as rows under TABLE_HEADER."""

    def percent(value):
        return "" if value is None else f"{100 * value:.2f} %"

    rows = []
    for level in case["levels"]:
        phases = level.get("phase_seconds", {})
        counts = ", ".join(map(str, level.get("minres_per_solve", [])))
        rows.append(
            f"| {case['poisson_ratio']}, {case['law']} "
            f"| {level['cells_on_patch_half']} ({level['growth']}) "
            f"| {int(level['unknowns']):,} | {level.get('start', '')} "
            f"| {level['newton_iterations']} | {level['minres_iterations']} ({counts}) "
            f"| {level['seconds']:.0f} s ({phases.get('assembly', 0):.0f} / "
            f"{phases.get('minres', 0):.0f} s) | {level.get('load_average', float('nan')):.1f} "
            f"| {1e3 * level['tip_m']:.3f} | {percent(level['tip_change'])} "
            f"| {percent(level['profile_change'])} |"
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m studies.reference_cases")
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="refine one case, kept on disk level by level")
    run.add_argument("--poisson", type=float, required=True, choices=POISSON_RATIOS)
    run.add_argument("--law", required=True, choices=LAWS)
    run.add_argument("--out", type=Path, required=True)
    merge = commands.add_parser("merge", help="merge case files into a study directory")
    merge.add_argument("--study", type=Path, required=True)
    merge.add_argument("cases", type=Path, nargs="+")
    table = commands.add_parser("table", help="print case files' levels as markdown rows")
    table.add_argument("cases", type=Path, nargs="+")
    args = parser.parse_args(argv)
    if args.command == "run":
        print(run_case_to_file(args.out, args.poisson, args.law))
    elif args.command == "table":
        print(TABLE_HEADER)
        for file in args.cases:
            print("\n".join(table_rows(json.loads(Path(file).read_text()))))
    else:
        merge_cases(args.study, args.cases)
        print(f"merged {len(args.cases)} case(s) into {args.study}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
