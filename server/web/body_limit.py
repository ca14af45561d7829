"""A request body over the upload limit is refused with 413 before it is read (issue 16).

The multipart parser read a 23 MB upload whole on the event loop before the route could refuse
it (docs/performance/abuse.md). This middleware refuses a body longer than
``max_upload_bytes`` + ``max_body_overhead_bytes`` (an upload's other form fields and
boundaries) before the app sees it: at once when its ``Content-Length`` says so, and, for a
chunked body, as soon as the chunks counted pass the limit (the app is then told the client
left). uvicorn discards whatever of the body still comes (its cycle's response is complete), so
the client still reads the 413 and nothing of it is kept.
"""

from __future__ import annotations

import json

from .settings import Settings


def body_limit(settings: Settings) -> int:
    """The longest request body a server takes, bytes."""
    return settings.max_upload_bytes + settings.max_body_overhead_bytes


class BodyLimit:
    """ASGI middleware: 413 ``{"detail": {"code": "too_large", ...}}`` for a body over the limit
    (module docstring)."""

    def __init__(self, app, settings: Settings) -> None:
        self.app, self.limit = app, body_limit(settings)

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = _content_length(scope)
        if declared is not None and declared > self.limit:
            await self._refuse(send, f"the request body of {declared} bytes")
            return
        counted, refused, started = 0, False, False

        async def counting():
            nonlocal counted, refused
            if refused:
                return {"type": "http.disconnect"}
            message = await receive()
            if message["type"] == "http.request":
                counted += len(message.get("body", b""))
                if counted > self.limit:
                    refused = True
                    if not started:
                        await self._refuse(send, f"the request body, past {self.limit} bytes,")
                    return {"type": "http.disconnect"}
            return message

        async def tracking(message) -> None:
            nonlocal started
            if refused:
                return  # the app's answer to a body we refused: ours went out
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, counting, tracking)
        except Exception:
            if not refused:
                raise  # else the app only saw the client leave, as we told it

    async def _refuse(self, send, what: str) -> None:
        message = (f"{what} is over this server's limit of {self.limit} bytes "
                   "(max_upload_bytes + max_body_overhead_bytes)")  # fmt: skip
        body = json.dumps({"detail": {"code": "too_large", "message": message}}).encode()
        await send({"type": "http.response.start", "status": 413,
                    "headers": [(b"content-type", b"application/json"),
                                (b"content-length", str(len(body)).encode())]})  # fmt: skip
        await send({"type": "http.response.body", "body": body})


def _content_length(scope) -> int | None:
    for name, value in scope.get("headers") or ():
        if name == b"content-length":
            try:
                return int(value)
            except ValueError:
                return None  # h11 refuses a malformed one before the app
    return None
