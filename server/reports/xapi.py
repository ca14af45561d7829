"""xAPI statements of a session (IEEE 9274.1.1; issue 19 item 5), for a learning record store.

Per trainee: one ``attempted`` of the session (its metrics as result extensions), and per task
attempt an ``attempted`` at its start and a ``passed`` or ``failed`` at its end (success, score =
criteria passed, each criterion as a result extension). Verbs are ADL's; activities and
extensions are IRIs under ``base`` (the server's own address by default: web.reports_api).
Statement ids are uuid5 of the session, the trainee and the attempt, so a second export of one
session is the same statements and a store that has them ignores them (docs/decisions/reports.md).
"""

from __future__ import annotations

import json
import uuid
from datetime import timedelta
from typing import Any

from .assessment import METRICS, check_assessment, finished, instant, metrics_of

VERBS = {
    name: {"id": f"http://adlnet.gov/expapi/verbs/{name}", "display": {"en-US": name}}
    for name in ("attempted", "passed", "failed")
}
SIMULATION = "http://adlnet.gov/expapi/activities/simulation"
ASSESSMENT = "http://adlnet.gov/expapi/activities/assessment"
PLATFORM = "softroom"


def duration(seconds: float) -> str:
    """``seconds`` as an ISO 8601 duration, to the hundredth (what an LRS keeps of one)."""
    if seconds < 0:
        raise ValueError(f"duration: expected seconds >= 0, got {seconds}")
    hundredths = round(seconds * 100)
    hours, rest = divmod(hundredths, 360000)
    minutes, rest = divmod(rest, 6000)
    whole, fraction = divmod(rest, 100)
    text = "PT" + (f"{hours}H" if hours else "") + (f"{minutes}M" if minutes else "")
    if rest or text == "PT":
        text += f"{whole}.{fraction:02d}".rstrip("0").rstrip(".") + "S"
    return text


def timestamp(started_at: Any, offset_s: float) -> str:
    """The UTC time ``offset_s`` into a session that started at ``started_at``, to the ms."""
    moment = instant(started_at, "started_at") + timedelta(seconds=offset_s)
    return moment.strftime("%Y-%m-%dT%H:%M:%S.") + f"{moment.microsecond // 1000:03d}Z"


class Vocabulary:
    """The IRIs of ours under ``base`` (no trailing slash)."""

    def __init__(self, base: str) -> None:
        if not base.startswith(("https://", "http://")):
            raise ValueError(f"xapi base: expected an http(s) IRI, got {base!r}")
        self.base = base.rstrip("/")
        self.namespace = uuid.uuid5(uuid.NAMESPACE_URL, self.base)

    def extension(self, name: str) -> str:
        return f"{self.base}/extensions/{name}"

    def metric(self, key: str) -> str:
        return f"{self.base}/metrics/{key}"

    def criterion(self, name: str) -> str:
        return f"{self.base}/criteria/{name}"

    def session(self, session: str) -> str:
        return f"{self.base}/sessions/{session}"

    def task(self, name: str) -> str:
        return f"{self.base}/tasks/{name}"

    def statement_id(self, *parts: object) -> str:
        return str(uuid.uuid5(self.namespace, "/".join(str(p) for p in parts)))


def _actor(trainee: dict[str, Any], session: str, homepage: str) -> dict[str, Any]:
    # An invitation or principal id names a person across sessions; without one the user
    # number names them only within this session.
    account = trainee.get("person") or f"{session}/user-{trainee['user']}"
    return {"objectType": "Agent", "name": trainee["name"],
            "account": {"homePage": homepage, "name": str(account)}}  # fmt: skip


def _session_activity(assessment: dict[str, Any], words: Vocabulary) -> dict[str, Any]:
    where = assessment.get("organ") or "a tissue"
    title = f"softroom session {assessment['session']} on {where}"
    return {"objectType": "Activity", "id": words.session(assessment["session"]),
            "definition": {"name": {"en-US": title}, "type": SIMULATION}}  # fmt: skip


def _task_activity(task: dict[str, Any], words: Vocabulary) -> dict[str, Any]:
    definition: dict[str, Any] = {
        "name": {"en-US": str(task.get("title") or task["name"])}, "type": ASSESSMENT,
    }  # fmt: skip
    if task.get("description"):
        definition["description"] = {"en-US": str(task["description"])}
    return {"objectType": "Activity", "id": words.task(task["name"]), "definition": definition}


def _task_of(assessment: dict[str, Any], attempt: dict[str, Any]) -> dict[str, Any]:
    """The task ``attempt`` was of: the session's, unless the instructor changed it since."""
    task = assessment.get("task")
    name = attempt.get("task") or (task or {}).get("name") or "task"
    return task if task is not None and task["name"] == name else {"name": str(name)}


def _context(assessment: dict[str, Any], words: Vocabulary, trainee: dict[str, Any],
             attempt: int | None = None) -> dict[str, Any]:  # fmt: skip
    limits = assessment["limits"]
    extensions: dict[str, Any] = {
        words.extension("session"): assessment["session"],
        words.extension("room"): assessment.get("room"),
        words.extension("organ"): assessment.get("organ"),
        words.extension("user"): trainee["user"],
        words.extension("force-limits"): {
            "warning_n": limits["warning_n"], "damage_n": limits["damage_n"],
            "source": limits.get("source"),
        },
    }  # fmt: skip
    context: dict[str, Any] = {
        "registration": words.statement_id(assessment["session"]),
        "platform": PLATFORM, "language": "en",
    }  # fmt: skip
    if attempt is not None:
        extensions[words.extension("attempt")] = attempt
        context["contextActivities"] = {"parent": [_session_activity(assessment, words)]}
    context["extensions"] = {k: v for k, v in extensions.items() if v is not None}
    return context


def _statement(statement_id: str, actor: dict[str, Any], verb: str, activity: dict[str, Any],
               context: dict[str, Any], started_at: Any, offset_s: float,
               result: dict[str, Any] | None = None) -> dict[str, Any]:  # fmt: skip
    statement = {"id": statement_id, "actor": actor, "verb": VERBS[verb], "object": activity}
    if result is not None:
        statement["result"] = result
    statement["context"] = context
    if started_at is not None:
        statement["timestamp"] = timestamp(started_at, offset_s)
    return statement


def _session_result(trainee: dict[str, Any], assessment: dict[str, Any], words: Vocabulary):
    values = trainee["metrics"]
    extensions = {
        words.metric(m.key): values[m.key]
        for m in metrics_of(values, METRICS)
        if values[m.key] is not None
    }
    return {"duration": duration(assessment["duration_s"]), "extensions": extensions}


def _attempt_result(attempt: dict[str, Any], words: Vocabulary) -> dict[str, Any]:
    criteria = attempt.get("criteria") or []
    passed = sum(1 for c in criteria if c.get("passed") is True)
    spent_s = attempt["end_s"] - attempt["start_s"]
    result: dict[str, Any] = {"success": bool(attempt["passed"]), "duration": duration(spent_s)}
    if criteria:
        result["score"] = {"raw": passed, "min": 0, "max": len(criteria),
                           "scaled": round(passed / len(criteria), 4)}  # fmt: skip
        result["extensions"] = {
            words.criterion(str(c["name"])): {k: c.get(k) for k in ("value", "limit", "passed")}
            for c in criteria
        }
    return result


def statements(assessment: dict[str, Any], *, base: str, homepage: str) -> list[dict[str, Any]]:
    """The statements of ``assessment`` (which needs its ``session``): IRIs under ``base``,
    each actor an account on ``homepage``, for its trainees only (an instructor who grasped to
    demonstrate is in the assessment under its role, docs/decisions/demonstration-grab.md).
    ReportError for a bad assessment."""
    check_assessment(assessment)
    if not isinstance(assessment.get("session"), str) or not assessment["session"]:
        raise ValueError("xapi: the assessment has no session id (the web layer adds it)")
    words = Vocabulary(base)
    session, started_at = assessment["session"], assessment.get("started_at")
    out = []
    for trainee in assessment["trainees"]:
        if trainee.get("role", "trainee") != "trainee":
            continue  # an instructor's demonstration is no learning experience to record
        actor = _actor(trainee, session, homepage)
        out.append(_statement(
            words.statement_id(session, trainee["user"], "session"), actor, "attempted",
            _session_activity(assessment, words), _context(assessment, words, trainee),
            started_at, 0.0, _session_result(trainee, assessment, words),
        ))  # fmt: skip
        for attempt in trainee.get("attempts") or []:
            activity = _task_activity(_task_of(assessment, attempt), words)
            number = attempt["number"]
            context = _context(assessment, words, trainee, number)
            key = (session, trainee["user"], "attempt", number)
            out.append(_statement(words.statement_id(*key, "attempted"), actor, "attempted",
                                  activity, context, started_at, attempt["start_s"]))  # fmt: skip
            if not finished(attempt):
                continue  # still going when the session ended: attempted only
            verb = "passed" if attempt["passed"] else "failed"
            out.append(_statement(words.statement_id(*key, verb), actor, verb, activity,
                                  context, started_at, attempt["end_s"],
                                  _attempt_result(attempt, words)))  # fmt: skip
    return out


def statements_json(assessment: dict[str, Any], *, base: str, homepage: str) -> str:
    """The xAPI download: :func:`statements` as a JSON list (what an LRS's POST takes)."""
    made = statements(assessment, base=base, homepage=homepage)
    return json.dumps(made, indent=1, ensure_ascii=False, allow_nan=False)
