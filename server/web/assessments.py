"""A recorded session's assessment as the reports read it (web.reports_api): the one kept with
the session (store.recordings: the room's final assessment, saved when the session ended), else
a re-scoring of its recording by replay (rooms.replayer with rooms.assessment on each core it
builds: the same samples at the same ticks give the same figures), kept once the session no
longer runs; with the session's facts added: its id, room, body, start and end, and each user's
person (docs/decisions/reports.md has the dict).
"""

from __future__ import annotations

import asyncio
import logging
import threading
from collections.abc import Callable
from typing import Any

from rooms.checkpoint import CheckpointError
from rooms.replayer import Replayer
from store import Store
from store import recordings as stored

from .recordings import load_recording
from .replays import build_replayer
from .room_bodies import BodyError, build_source
from .settings import Settings

log = logging.getLogger("softroom.web")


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


def replayed_facts(replayer: Replayer) -> dict[str, Any]:
    """How a re-scoring's replay went: the recorded hashes it checked, the first that did not
    match (then the figures are not the session's: the report says so), a cut-off recording."""
    return {"by": "replay", "checked_tick": replayer.checked_tick,
            "mismatch_tick": replayer.mismatch_tick, "truncated": replayer.truncated}  # fmt: skip


class Assessments:
    """``load_assessment(session_id)`` for web.reports_api over ``store``: the kept assessment,
    else one re-scored by replay (kept unless ``is_live(record)``: a session still recording
    goes on). None: no such session, or its recording cannot be replayed (logged).
    One re-scoring at a time: each is a whole replay of the session."""

    def __init__(self, store: Store, settings: Settings,
                 is_live: Callable[[stored.SessionRecord], bool] = lambda _: False,
                 ) -> None:  # fmt: skip
        self.store, self.settings, self.is_live = store, settings, is_live
        self._replaying = threading.Lock()

    def __call__(self, session_id: str) -> dict[str, Any] | None:
        with self.store.database.engine.connect() as connection:
            record = stored.get_session(connection, session_id)
            users = stored.list_session_users(connection, session_id)
        if record is None:
            return None
        assessment = record.assessment
        if assessment is None:
            with self._replaying:
                assessment = self.rescore(session_id)
            if assessment is None:
                return None
            if not self.is_live(record):
                kept = assessment
                self.store.writer.submit(lambda c: stored.save_assessment(c, session_id, kept))
        return with_session_facts(assessment, record, users)

    def rescore(self, session_id: str) -> dict[str, Any] | None:
        """The assessment of ``session_id``'s recording replayed from its start to its end."""
        try:
            with self.store.database.engine.connect() as connection:
                loaded = load_recording(connection, session_id)
            if loaded is None:
                return None
            record, recording = loaded
            # A fresh loop on this worker thread: an upload's body is rebuilt in a child process.
            source = asyncio.run(build_source(record.source, self.store.data, self.settings))
            config = self.settings.room_config(**record.options)
            replayer = build_replayer(source, recording, config)
            replayer.advance(recording.end_tick - recording.start_tick)
            assessor = replayer.core.assessor
            assert assessor is not None  # build_replayer assesses every core it builds
        except (BodyError, CheckpointError, ValueError) as error:
            log.error("session %s cannot be re-scored: %s", session_id, error)
            return None
        return {**assessor.result(), "replay": replayed_facts(replayer)}
