"""The CSV download: one row per trainee grasp, then a summary row per trainee (issue 19 item 5),
each with the session's columns so rows from many sessions concatenate into one sheet."""

from __future__ import annotations

import csv
import io
from typing import Any

from .assessment import GRASP_METRICS, METRICS, check_assessment, finished

SESSION_COLUMNS = ("session", "room", "organ", "task", "warning_n", "damage_n")
ROW_COLUMNS = ("user", "name", "role", "person", "row", "grasp", "start_s", "end_s", "node")
ATTEMPT_COLUMNS = ("attempts", "attempts_passed")
#: A spreadsheet runs a cell that starts with one of these as a formula (OWASP "CSV injection"):
#: a trainee's name is what anyone typed.
FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")


def _text(value: Any) -> Any:
    if isinstance(value, str) and value.startswith(FORMULA_STARTS):
        return "'" + value
    return value


def columns() -> list[str]:
    metrics = [m.key for m in METRICS]
    return [*SESSION_COLUMNS, *ROW_COLUMNS, *metrics, *ATTEMPT_COLUMNS]


def _session_cells(assessment: dict[str, Any]) -> dict[str, Any]:
    task = assessment.get("task")
    return {
        "session": assessment.get("session"), "room": assessment.get("room"),
        "organ": assessment.get("organ"), "task": task["name"] if task else "",
        "warning_n": assessment["limits"]["warning_n"],
        "damage_n": assessment["limits"]["damage_n"],
    }  # fmt: skip


def rows(assessment: dict[str, Any]) -> list[dict[str, Any]]:
    """The CSV's rows as dicts by column (the grasps of a trainee, then its summary)."""
    check_assessment(assessment)
    session = _session_cells(assessment)
    out: list[dict[str, Any]] = []
    for trainee in assessment["trainees"]:
        who = {"user": trainee["user"], "name": trainee["name"],
               "role": trainee.get("role", "trainee"), "person": trainee.get("person")}  # fmt: skip
        for grasp in trainee["grasps"]:
            cells = {**session, **who, "row": "grasp", "grasp": grasp["number"]}
            cells.update({k: grasp.get(k) for k in ("start_s", "end_s", "node")})
            cells.update({m.key: grasp.get(m.key) for m in GRASP_METRICS})
            out.append(cells)
        attempts = trainee.get("attempts") or []
        summary = {**session, **who, "row": "summary", "start_s": 0.0,
                   "end_s": assessment["duration_s"]}  # fmt: skip
        summary.update({m.key: trainee["metrics"].get(m.key) for m in METRICS})
        summary["attempts"] = len(attempts)
        summary["attempts_passed"] = sum(1 for a in attempts if finished(a) and a["passed"])
        out.append(summary)
    return out


def report_csv(assessment: dict[str, Any]) -> str:
    """The CSV text of ``assessment`` (RFC 4180: CRLF line ends, a header row)."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns(), extrasaction="ignore")
    writer.writeheader()
    for row in rows(assessment):
        writer.writerow({key: _text("" if value is None else value) for key, value in row.items()})
    return buffer.getvalue()
