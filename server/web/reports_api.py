"""The downloads of a recorded session's assessment (issue 19 item 5; docs/decisions/reports.md).

* ``GET /api/sessions/{session}/report`` — the printable report page (text/html, shown in the
  browser; ``?download=true`` saves it instead).
* ``GET /api/sessions/{session}/report.csv`` — a row per trainee grasp and per trainee.
* ``GET /api/sessions/{session}/report.json`` — the assessment dict itself.
* ``GET /api/sessions/{session}/xapi.json`` — xAPI statements for a learning record store.

Who may: the owner of the session's room (as recorded with the session) and the operator
(``Authorization: Bearer``), as for the session itself. Errors are ``{"detail": {"code",
"message"}}``: 401, 403 not yours, 404 ``no_such_session`` or ``no_assessment`` (a session
that has none to report), 500 ``bad_assessment``.

The assessment comes from ``app.state.load_assessment(session_id) -> dict | None`` (web.app
sets web.assessments.StoredAssessments: the one kept with the session); it runs on a thread.
"""

from __future__ import annotations

import asyncio
import functools
import logging
from collections.abc import Callable
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Request, Response

import reports
from store import recordings as stored

from .access_api import fail
from .sessions_api import session_of
from .settings import Settings

router = APIRouter(prefix="/api", tags=["reports"])
log = logging.getLogger("softroom.web")


def xapi_iris(settings: Settings) -> tuple[str, str]:
    """(the base of our xAPI IRIs, the actors' homepage): the settings', else the server's
    public address (``public_url``, else http://host:port) and its ``/xapi``."""
    site = settings.public_url.rstrip("/")
    if not site:
        host = "127.0.0.1" if settings.host in ("0.0.0.0", "::") else settings.host
        site = f"http://{host}:{settings.port}"
    return settings.xapi_base or f"{site}/xapi", settings.xapi_homepage or site


def _render(request: Request, session: str, render: Callable[[dict[str, Any]], str]) -> str:
    load: Callable[[str], dict[str, Any] | None] = request.app.state.load_assessment
    assessment = load(session)
    if assessment is None:
        raise fail(404, "no_assessment", f"session {session!r} has no assessment to report")
    assessment = {"session": session, **assessment}
    try:
        return render(assessment)
    except (reports.ReportError, ValueError) as error:
        log.error("session %s: its assessment cannot be reported: %s", session, error)
        raise fail(500, "bad_assessment", f"session {session!r}: {error}") from None


async def _download(
    request: Request, session: str, render: Callable[[dict[str, Any]], str], media_type: str,
    filename: str, disposition: str = "attachment",
) -> Response:  # fmt: skip
    # Off the loop: the loader reads the store, or may re-score the session by replaying it.
    text = await asyncio.to_thread(_render, request, session, render)
    headers = {"Content-Disposition": f'{disposition}; filename="{filename}"'}
    return Response(text, media_type=media_type, headers=headers)


#: A session the caller may read (web.sessions_api: its room's owner, the operator).
Readable = Annotated[stored.SessionRecord, Depends(session_of)]


@router.get("/sessions/{session_id}/report", summary="the printable report of a session (HTML)")
async def get_report(record: Readable, request: Request, download: bool = False) -> Response:
    disposition = "attachment" if download else "inline"
    return await _download(request, record.id, reports.report_html, "text/html; charset=utf-8",
                           f"softroom-{record.id}-report.html", disposition)  # fmt: skip


@router.get("/sessions/{session_id}/report.csv", summary="a session's metrics as CSV")
async def get_report_csv(record: Readable, request: Request) -> Response:
    return await _download(request, record.id, reports.report_csv, "text/csv; charset=utf-8",
                           f"softroom-{record.id}.csv")  # fmt: skip


@router.get("/sessions/{session_id}/report.json", summary="a session's assessment as JSON")
async def get_report_json(record: Readable, request: Request) -> Response:
    return await _download(request, record.id, reports.json_text, "application/json",
                           f"softroom-{record.id}.json")  # fmt: skip


@router.get("/sessions/{session_id}/xapi.json", summary="a session's xAPI statements")
async def get_xapi(record: Readable, request: Request) -> Response:
    base, homepage = xapi_iris(request.app.state.settings)
    render = functools.partial(reports.statements_json, base=base, homepage=homepage)
    return await _download(request, record.id, render, "application/json",
                           f"softroom-{record.id}-xapi.json")  # fmt: skip
