"""The assessment dict every report reads (rooms.assessment's ``Assessor.result()`` with what the
web layer adds: session, room, organ, started_at, ended_at, each trainee's person; the shape is
docs/decisions/reports.md's), checked once so that each renderer can trust it.

The metrics are named here once, with their labels, units and how many decimals a report shows,
so the HTML, the CSV and the xAPI statements agree on them.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any


class ReportError(ValueError):
    """An assessment a report cannot be made from: the message names the field and what came."""


@dataclass(frozen=True)
class Metric:
    """``label`` for a row of its own, ``short`` for a column head beside the others."""

    key: str
    label: str
    short: str
    unit: str
    decimals: int


#: A trainee's metrics, in the order a report shows them; a grasp has all but ``grasps``.
METRICS = (
    Metric("peak_force_n", "Peak force", "Peak", "N", 2),
    Metric("mean_force_n", "Mean force", "Mean", "N", 2),
    Metric("impulse_n_s", "Force\N{EN DASH}time integral", "Impulse", "N·s", 2),
    Metric("time_over_warning_s", "Time over warning", "> warning", "s", 2),
    Metric("time_over_damage_s", "Time over damage", "> damage", "s", 2),
    Metric("breaches", "Breaches", "Breaches", "", 0),
    Metric("grasps", "Grasps", "Grasps", "", 0),
    Metric("grasp_time_s", "Grasp time", "Held", "s", 2),
    Metric("path_length_m", "Tool path length", "Path", "m", 3),
    Metric("max_displacement_m", "Tissue displacement (max)", "Displ.", "m", 4),
    Metric("peak_strain", "Peak strain near the grasp", "Strain", "", 3),
)
GRASP_METRICS = tuple(m for m in METRICS if m.key != "grasps")
#: What a grasp or a trainee carries besides its metrics.
NOT_METRICS = frozenset({"number", "user", "start_s", "end_s", "node", "start_tick", "end_tick"})
_KNOWN = {m.key for m in METRICS} | NOT_METRICS


def metrics_of(values: dict[str, Any], known: tuple[Metric, ...] = METRICS) -> list[Metric]:
    """The metrics ``values`` carries: the known ones in their order, then any other number a
    newer assessment added (shown under its key, so no figure is silently dropped)."""
    extra = [
        Metric(key, key.replace("_", " "), key.replace("_", " "), "", 3)
        for key, value in values.items()
        if key not in _KNOWN and _is_number(value)
    ]
    return [m for m in known if m.key in values] + extra


def format_value(value: Any, metric: Metric) -> str:
    """``value`` as a report prints it ("—" for none)."""
    if value is None:
        return "—"
    if isinstance(value, bool) or not _is_number(value):
        return str(value)
    return f"{value:.{metric.decimals}f}"


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _fail(where: str, expected: str, got: Any) -> ReportError:
    shown = repr(got)
    if len(shown) > 60:
        shown = shown[:57] + "..."
    return ReportError(f"assessment {where}: expected {expected}, got {shown}")


def _need(container: dict[str, Any], key: str, where: str, kind: type | tuple, what: str) -> Any:
    if key not in container:
        raise ReportError(f"assessment {where}: the field {key!r} is missing")
    value = container[key]
    # bool is an int to isinstance, never a number or a count here.
    wrong = not isinstance(value, kind) or isinstance(value, bool)
    if wrong or (isinstance(value, float) and not math.isfinite(value)):
        raise _fail(f"{where}.{key}", what, value)
    return value


def _check_numbers(values: dict[str, Any], where: str, keys: Any = None) -> None:
    """Each of ``keys`` (default all) that ``values`` has is a finite number or None."""
    for key in values if keys is None else (k for k in keys if k in values):
        value = values[key]
        if value is not None and not (_is_number(value) and math.isfinite(value)):
            raise _fail(f"{where}.{key}", "a finite number or null", value)


def _check_series(trainee: dict[str, Any], where: str) -> None:
    series = trainee.get("force_series")
    if series is None:
        return
    if not isinstance(series, dict):
        raise _fail(f"{where}.force_series", "an object", series)
    t = _need(series, "t_s", f"{where}.force_series", list, "a list of seconds")
    f = _need(series, "force_n", f"{where}.force_series", list, "a list of newtons")
    if len(t) != len(f):
        raise _fail(f"{where}.force_series", "t_s and force_n of one length", (len(t), len(f)))
    for name, values in (("t_s", t), ("force_n", f)):
        if not all(_is_number(v) and math.isfinite(v) for v in values):
            raise _fail(f"{where}.force_series.{name}", "finite numbers", values)


def _check_trainee(trainee: Any, where: str) -> None:
    if not isinstance(trainee, dict):
        raise _fail(where, "an object", trainee)
    _need(trainee, "user", where, int, "a user number")
    _need(trainee, "name", where, str, "a name")
    _check_numbers(
        _need(trainee, "metrics", where, dict, "an object of metrics"), f"{where}.metrics"
    )
    for i, grasp in enumerate(_need(trainee, "grasps", where, list, "a list of grasps")):
        if not isinstance(grasp, dict):
            raise _fail(f"{where}.grasps[{i}]", "an object", grasp)
        _need(grasp, "number", f"{where}.grasps[{i}]", int, "a grasp number")
        _check_numbers(grasp, f"{where}.grasps[{i}]", [*_KNOWN, "start_s", "end_s"])
    for i, attempt in enumerate(trainee.get("attempts") or []):
        at = f"{where}.attempts[{i}]"
        if not isinstance(attempt, dict):
            raise _fail(at, "an object", attempt)
        _need(attempt, "number", at, int, "an attempt number")
        _need(attempt, "start_s", at, (int, float), "seconds")
        if attempt.get("passed") not in (True, False, None):
            raise _fail(f"{at}.passed", "true, false or null (not finished)", attempt["passed"])
        for j, criterion in enumerate(attempt.get("criteria") or []):
            if not isinstance(criterion, dict) or "name" not in criterion:
                raise _fail(f"{at}.criteria[{j}]", "an object with a name", criterion)
    _check_series(trainee, where)


def limit_steps(assessment: dict[str, Any]) -> list[tuple[float, float, float]]:
    """The limits over the session as (time s, warning N, damage N), each held until the next:
    its ``limit_changes`` (the instructor may change them), else ``limits`` throughout."""
    changes = assessment.get("limit_changes") or []
    if changes:
        return [(c["time_s"], c["warning_n"], c["damage_n"]) for c in changes]
    limits = assessment["limits"]
    return [(0.0, limits["warning_n"], limits["damage_n"])]


def finished(attempt: dict[str, Any]) -> bool:
    """Whether ``attempt`` ended within the session: one still going when the session ended
    (``open``, or without an end or verdict) has no pass or fail."""
    return not attempt.get("open") and attempt.get("end_s") is not None and (
        attempt.get("passed") is not None)  # fmt: skip


def _check_limits(assessment: dict[str, Any]) -> None:
    limits = _need(assessment, "limits", "", dict, "an object")
    changes = assessment.get("limit_changes") or []
    if not isinstance(changes, list):
        raise _fail("limit_changes", "a list", changes)
    for where, entry in [("limits", limits)] + [
            (f"limit_changes[{i}]", c) for i, c in enumerate(changes)]:  # fmt: skip
        if not isinstance(entry, dict):
            raise _fail(where, "an object", entry)
        warning = _need(entry, "warning_n", where, (int, float), "newtons")
        damage = _need(entry, "damage_n", where, (int, float), "newtons")
        if not 0 < warning <= damage:
            raise _fail(where, "0 < warning_n <= damage_n", (warning, damage))
        if where != "limits":
            _need(entry, "time_s", where, (int, float), "seconds")


def check_assessment(assessment: Any) -> dict[str, Any]:
    """``assessment`` if a report can be made from it; ReportError naming the first bad field."""
    if not isinstance(assessment, dict):
        raise _fail("", "an object", assessment)
    for key in ("physics_hz", "sample_hz", "duration_s"):
        _need(assessment, key, "", (int, float), "a number")
    _check_limits(assessment)
    task = assessment.get("task")
    if task is not None and not (isinstance(task, dict) and isinstance(task.get("name"), str)):
        raise _fail("task", "null or an object with a name", task)
    for i, trainee in enumerate(_need(assessment, "trainees", "", list, "a list")):
        _check_trainee(trainee, f"trainees[{i}]")
    for i, breach in enumerate(assessment.get("breaches") or []):
        if not isinstance(breach, dict) or breach.get("level") not in ("warning", "damage"):
            raise _fail(f"breaches[{i}]", "an object with level warning or damage", breach)
    if assessment.get("replay") is not None and not isinstance(assessment["replay"], dict):
        raise _fail("replay", "null or an object", assessment["replay"])
    for key in ("started_at", "ended_at"):
        if assessment.get(key) is not None:
            instant(assessment[key], key)
    return assessment


def instant(value: Any, where: str = "time") -> datetime:
    """A time the web layer gave (epoch seconds, or ISO 8601 with a zone) as a UTC datetime."""
    if _is_number(value) and math.isfinite(value):
        return datetime.fromtimestamp(value, UTC)
    if isinstance(value, str):
        try:
            parsed = datetime.fromisoformat(value.replace("Z", "+00:00"))
        except ValueError:
            parsed = None
        if parsed is not None and parsed.tzinfo is not None:
            return parsed.astimezone(UTC)
    raise _fail(where, "epoch seconds or ISO 8601 with a time zone", value)


def json_text(assessment: dict[str, Any]) -> str:
    """The JSON download: the assessment itself, checked (no NaN: JSON has none)."""
    return json.dumps(check_assessment(assessment), indent=1, ensure_ascii=False, allow_nan=False)
