"""The Origin check: a page on another site may not open sockets or change rooms.

A browser sends ``Origin`` with every WebSocket handshake and every cross-site POST, and lets
any page make them: without a check, a page elsewhere could open sockets and post files with
a user's credentials (issue 16). Allowed: no ``Origin`` (a non-browser client: the load tool, a
script), the server's own origin (the ``Host`` the request came to), ``public_url``'s, and each
of ``allowed_origins`` ("*" allows every origin). Checked for WebSocket handshakes and for every
request that changes something (POST, PUT, PATCH, DELETE); reads stay open.
"""

from __future__ import annotations

import json
from urllib.parse import urlsplit

from .settings import Settings

#: Methods that change something: a cross-site page may not send them.
UNSAFE_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})
_DEFAULT_PORTS = {"http": 80, "https": 443, "ws": 80, "wss": 443}


def _origin(url: str) -> tuple[str, str, int] | None:
    """(scheme, host, port) of ``url``, ws/wss as http/https; None if it has no host."""
    try:
        parts = urlsplit(url.strip())
        port = parts.port
    except ValueError:
        return None
    if not parts.hostname or parts.scheme not in _DEFAULT_PORTS:
        return None
    scheme = {"ws": "http", "wss": "https"}.get(parts.scheme, parts.scheme)
    return scheme, parts.hostname.lower(), port or _DEFAULT_PORTS[parts.scheme]


def allowed_origins(settings: Settings) -> frozenset[str]:
    """``allowed_origins`` (comma-separated) and ``public_url``, as given."""
    named = [o.strip() for o in settings.allowed_origins.split(",") if o.strip()]
    return frozenset(named + ([settings.public_url] if settings.public_url else []))


def origin_allowed(origin: str | None, host: str | None, scheme: str, settings: Settings) -> bool:
    """Whether a request with ``Origin: origin`` to ``Host: host`` (over ``scheme``) may go on."""
    if origin is None:
        return True
    allowed = allowed_origins(settings)
    if "*" in allowed:
        return True
    theirs = _origin(origin)
    if theirs is None:  # "null" (a sandboxed page, a file) or garbage: not a site we know
        return False
    own = _origin(f"{scheme}://{host}") if host else None
    return theirs == own or any(theirs == _origin(o) for o in allowed)


class OriginCheck:
    """ASGI middleware: refuse a WebSocket handshake (403) or an unsafe request (403,
    ``{"detail": {"code": "forbidden_origin", ...}}``) from an origin not allowed."""

    def __init__(self, app, settings: Settings) -> None:
        self.app, self.settings = app, settings

    async def __call__(self, scope, receive, send) -> None:
        kind = scope["type"]
        unsafe = kind == "websocket" or (kind == "http" and scope["method"] in UNSAFE_METHODS)
        if unsafe and not self._allowed(scope):
            await self._refuse(kind, receive, send)
            return
        await self.app(scope, receive, send)

    def _allowed(self, scope) -> bool:
        headers = dict(scope.get("headers") or [])
        origin, host = headers.get(b"origin"), headers.get(b"host")
        scheme = scope.get("scheme", "http")
        return origin_allowed(
            None if origin is None else origin.decode("latin-1"),
            None if host is None else host.decode("latin-1"),
            scheme,
            self.settings,
        )

    async def _refuse(self, kind: str, receive, send) -> None:
        if kind == "websocket":
            await receive()  # websocket.connect; closing before accept answers 403
            await send({"type": "websocket.close", "code": 1008})
            return
        message = "this origin may not change rooms (setting SOFTROOM_ALLOWED_ORIGINS)"
        body = json.dumps({"detail": {"code": "forbidden_origin", "message": message}}).encode()
        await send({"type": "http.response.start", "status": 403,
                    "headers": [(b"content-type", b"application/json"),
                                (b"content-length", str(len(body)).encode())]})  # fmt: skip
        await send({"type": "http.response.body", "body": body})
