"""A recorded session's assessment as the reports read it (web.reports_api): the one kept with
the session (store.recordings; the room's final assessment, saved when the session ended, or a
re-scoring by replay), with the session's facts added: its id, room, body, start and end, and
each user's person (docs/decisions/reports.md has the dict).
"""

from __future__ import annotations

from typing import Any

from store import Database
from store import recordings as stored


def body_name(source: dict[str, Any]) -> str:
    """What a session simulated, in words, from its room's body spec (web.room_bodies)."""
    kind = source.get("kind")
    if kind == "phantom":
        return str(source.get("name"))
    if kind == "lattice":
        return "lattice " + "\N{MULTIPLICATION SIGN}".join(str(n) for n in source.get("shape", []))
    if kind == "upload":
        return f"uploaded {source.get('filename') or 'mesh'}"
    return str(kind or "unknown body")


def with_session_facts(
    assessment: dict[str, Any], record: stored.SessionRecord, users: list[stored.SessionUser]
) -> dict[str, Any]:
    """``assessment`` (rooms.assessment's result) with what the reports name the session by."""
    persons = {user.user: user.person for user in users}
    trainees = [
        {**trainee, "person": trainee.get("person") or persons.get(trainee.get("user"))}
        for trainee in assessment.get("trainees", [])
    ]
    return {
        **assessment, "trainees": trainees, "session": record.id, "room": record.room_id,
        "organ": body_name(record.source), "started_at": record.started_at,
        "ended_at": record.ended_at,
    }  # fmt: skip


class StoredAssessments:
    """``load_assessment(session_id)`` from the store: the kept assessment with its facts;
    None for a session that has none kept (cut off, or still running)."""

    def __init__(self, database: Database) -> None:
        self.database = database

    def __call__(self, session_id: str) -> dict[str, Any] | None:
        with self.database.engine.connect() as connection:
            record = stored.get_session(connection, session_id)
            if record is None or record.assessment is None:
                return None
            users = stored.list_session_users(connection, session_id)
        return with_session_facts(record.assessment, record, users)
