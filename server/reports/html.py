"""The printable per-session report (issue 19 item 5): the session and its limits, a summary row
per trainee, then each trainee's metrics, force–time plot with the limit lines, grasps and task
attempts (pass/fail per criterion), and the breaches. One self-contained page: styles inline,
plots inline SVG (reports.plot), every name escaped."""

from __future__ import annotations

from html import escape
from typing import Any

from .assessment import (
    GRASP_METRICS,
    Metric,
    check_assessment,
    finished,
    format_value,
    instant,
    limit_steps,
    metrics_of,
)
from .plot import force_plot

STYLE = """
body { font: 14px/1.4 system-ui, sans-serif; color: #111; margin: 2em auto; max-width: 60em;
  padding: 0 1em; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; } h2 { font-size: 1.2em; margin-top: 1.6em; }
h3 { font-size: 1em; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: left; }
td.number { text-align: right; font-variant-numeric: tabular-nums; }
.pass { color: #0a6b2d; font-weight: 600; } .fail { color: #b00020; font-weight: 600; }
dl.facts { display: grid; grid-template-columns: max-content auto; gap: 0.1em 1em; }
dl.facts dt { font-weight: 600; } dl.facts dd { margin: 0; }
svg.plot { width: 100%; height: auto; max-width: 48em; }
svg .grid { stroke: #e4e4e4; } svg .frame { fill: none; stroke: #888; }
svg .force { fill: none; stroke: #1f4e9c; stroke-width: 1.2; }
svg .limit { fill: none; stroke-width: 1.2; stroke-dasharray: 6 4; }
svg .limit.warning { stroke: #c77700; } svg .limit.damage { stroke: #b00020; }
svg .limit-label { font-size: 11px; } svg .limit-label.warning { fill: #c77700; }
svg .limit-label.damage { fill: #b00020; }
svg .breach { stroke: #fff; stroke-width: 1; } svg .breach.warning { fill: #c77700; }
svg .breach.damage { fill: #b00020; } svg .tick, svg .axis, svg .empty { font-size: 11px; }
section.trainee { break-inside: avoid-page; }
@media print { body { margin: 0; max-width: none; } section.trainee { break-before: page; }
  a { color: inherit; text-decoration: none; } }
"""


def _when(value: Any) -> str:
    return "—" if value is None else instant(value).strftime("%Y-%m-%d %H:%M:%S UTC")


def _cell(value: Any, metric: Metric) -> str:
    return f'<td class="number">{escape(format_value(value, metric))}</td>'


def _heading(metric: Metric) -> str:
    unit = f" ({metric.unit})" if metric.unit else ""
    return f'<th title="{escape(metric.label)}">{escape(metric.short + unit)}</th>'


def _verdict(passed: bool | None) -> str:
    if passed is None:
        return '<span class="unfinished">unfinished</span>'
    return '<span class="pass">pass</span>' if passed else '<span class="fail">fail</span>'


def _facts(assessment: dict[str, Any]) -> str:
    limits = assessment["limits"]
    steps = limit_steps(assessment)
    limits_label = "Force limits at the end" if len(steps) > 1 else "Force limits"
    rows = [
        ("Session", assessment.get("session")), ("Room", assessment.get("room")),
        ("Organ", assessment.get("organ")), ("Started", _when(assessment.get("started_at"))),
        ("Ended", _when(assessment.get("ended_at"))),
        ("Duration", f"{assessment['duration_s']:.1f} s"),
        ("Rates", f"physics {assessment['physics_hz']:g} Hz, "
                  f"sampled {assessment['sample_hz']:g} Hz"),
        (limits_label, f"warning {limits['warning_n']:g} N, damage {limits['damage_n']:g} N"),
        ("Source of the limits", limits.get("source") or "—"),
    ]  # fmt: skip
    replay = assessment.get("replay")
    if replay:
        cut = "cut off; " if replay.get("truncated") else ""
        rows.append(("Scored", f"by replaying its recording ({cut}hashes checked to tick "
                               f"{replay.get('checked_tick')})"))  # fmt: skip
    if len(steps) > 1:
        changes = "; ".join(f"from {t:.1f} s: {w:g} N, {d:g} N" for t, w, d in steps)
        rows.append(("Limits over the session", changes))
    items = "".join(
        f"<dt>{escape(name)}</dt><dd>{escape(str(value if value is not None else '—'))}</dd>"
        for name, value in rows
    )
    warning = ""
    if replay and replay.get("mismatch_tick") is not None:
        warning = (f'<p class="fail">The replay no longer matched the recording from tick '
                   f"{replay['mismatch_tick']} (another engine version recorded it): the figures "
                   "after it are not the session's.</p>")  # fmt: skip
    return f'<dl class="facts">{items}</dl>{warning}'


def _task(task: dict[str, Any] | None) -> str:
    if task is None:
        return "<p>No task: free practice, assessed on the force limits only.</p>"
    title = escape(str(task.get("title") or task["name"]))
    criteria = task.get("criteria") or {}
    listed = "".join(
        f"<li>{escape(str(name))}: {escape(str(value))}</li>" for name, value in criteria.items()
    )
    return f"<h2>Task: {title}</h2><p>{escape(str(task.get('description') or ''))}</p>" + (
        f"<p>Every criterion must pass:</p><ul>{listed}</ul>" if listed else ""
    )


def _attempt_counts(trainee: dict[str, Any]) -> str:
    attempts = trainee.get("attempts") or []
    if not attempts:
        return "—"
    passed = sum(1 for attempt in attempts if finished(attempt) and attempt["passed"])
    return f"{passed} of {len(attempts)}"


def _summary(assessment: dict[str, Any]) -> str:
    trainees = assessment["trainees"]
    if not trainees:
        return "<p>No trainee took part in this session.</p>"
    shown = metrics_of({k: 0 for t in trainees for k in t["metrics"]})
    head = "<th>Trainee</th>" + "".join(_heading(m) for m in shown) + "<th>Attempts passed</th>"
    rows = "".join(
        f"<tr><td>{escape(t['name'])}</td>"
        + "".join(_cell(t["metrics"].get(m.key), m) for m in shown)
        + f"<td>{_attempt_counts(t)}</td></tr>"
        for t in trainees
    )
    return f'<h2>Summary</h2><table class="summary"><tr>{head}</tr>{rows}</table>'


def _grasps(grasps: list[dict[str, Any]]) -> str:
    if not grasps:
        return "<p>No grasps.</p>"
    shown = metrics_of({k: 0 for g in grasps for k in g}, GRASP_METRICS)
    seconds = Metric("", "", "", "s", 2)
    head = "<th>#</th><th>From (s)</th><th>To (s)</th>" + "".join(_heading(m) for m in shown)
    rows = "".join(
        f"<tr><td>{g['number']}</td>{_cell(g.get('start_s'), seconds)}"
        f"{_cell(g.get('end_s'), seconds)}"
        + "".join(_cell(g.get(m.key), m) for m in shown)
        + "</tr>"
        for g in grasps
    )
    return f'<h3>Grasps</h3><table class="grasps"><tr>{head}</tr>{rows}</table>'


def _plain(value: Any) -> str:
    if value is None:
        return "—"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _attempts(attempts: list[dict[str, Any]]) -> str:
    if not attempts:
        return ""
    rows = []
    for attempt in attempts:
        criteria = attempt.get("criteria") or []
        detail = "; ".join(
            f"{escape(str(c['name']))} {escape(_plain(c.get('value')))} "
            f"(limit {escape(_plain(c.get('limit')))}) {_verdict(c.get('passed'))}"
            for c in criteria
        )
        span = f"{attempt['start_s']:.1f}\N{EN DASH}" + (
            f"{attempt['end_s']:.1f}" if finished(attempt) else ""
        )
        verdict = attempt["passed"] if finished(attempt) else None
        rows.append(
            f"<tr><td>{attempt['number']}</td><td>{escape(str(attempt.get('task') or ''))}</td>"
            f"<td>{span} s</td><td>{_verdict(verdict)}</td><td>{detail}</td></tr>"
        )
    head = "<th>#</th><th>Task</th><th>Time</th><th>Result</th><th>Criteria</th>"
    return f'<h3>Attempts</h3><table class="attempts"><tr>{head}</tr>{"".join(rows)}</table>'


def _trainee(trainee: dict[str, Any], assessment: dict[str, Any]) -> str:
    series = trainee.get("force_series") or {"t_s": [], "force_n": []}
    role = trainee.get("role")
    name = escape(trainee["name"] + (f" ({role})" if role and role != "trainee" else ""))
    metrics = "".join(
        f"<tr><th>{escape(m.label)}{' (' + escape(m.unit) + ')' if m.unit else ''}</th>"
        f"{_cell(trainee['metrics'].get(m.key), m)}</tr>"
        for m in metrics_of(trainee["metrics"])
    )
    plot = force_plot(
        series["t_s"], series["force_n"], limit_steps(assessment), assessment["duration_s"],
        f"force applied by {trainee['name']} over time",
        [(b["time_s"], b["force_n"], b["level"]) for b in assessment.get("breaches") or []
         if b.get("user") == trainee["user"] and "time_s" in b and "force_n" in b],
    )  # fmt: skip
    return (
        f'<section class="trainee" id="user-{trainee["user"]}"><h2>{name}</h2>'
        f'<table class="metrics">{metrics}</table><h3>Force over time</h3>{plot}'
        f"{_grasps(trainee['grasps'])}{_attempts(trainee.get('attempts') or [])}</section>"
    )


def _breaches(assessment: dict[str, Any]) -> str:
    breaches = assessment.get("breaches") or []
    if not breaches:
        return "<h2>Breaches</h2><p>No limit was crossed.</p>"
    names = {t["user"]: t["name"] for t in assessment["trainees"]}
    rows = "".join(
        f"<tr><td>{b.get('time_s', 0):.2f}</td>"
        f"<td>{escape(str(names.get(b.get('user'), b.get('user'))))}</td>"
        f'<td class="{"fail" if b["level"] == "damage" else ""}">{b["level"]}</td>'
        f'<td class="number">{b.get("force_n", 0):.2f}</td></tr>'
        for b in breaches
    )
    head = "<th>Time (s)</th><th>Trainee</th><th>Limit</th><th>Force (N)</th>"
    return f'<h2>Breaches</h2><table class="breaches"><tr>{head}</tr>{rows}</table>'


def report_html(assessment: dict[str, Any]) -> str:
    """The report page of ``assessment`` (checked: ReportError if it is not one)."""
    check_assessment(assessment)
    title = f"softroom session report {assessment.get('session') or ''}".strip()
    return (
        f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f'<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{escape(title)}</title><style>{STYLE}</style></head><body>"
        f"<h1>{escape(title)}</h1>{_facts(assessment)}{_task(assessment.get('task'))}"
        f"{_summary(assessment)}"
        + "".join(_trainee(t, assessment) for t in assessment["trainees"])
        + f"{_breaches(assessment)}</body></html>\n"
    )
