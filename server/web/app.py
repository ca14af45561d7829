"""The FastAPI app: REST under ``/api``, the WebSocket at ``/ws``, metrics at ``/metrics``.

One process owns its rooms (docs/design.md §2); the app's lifespan opens the demo room (if
configured)
and closes every room with 4010 ``server_shutdown`` when the server stops.
"""

from __future__ import annotations

import asyncio
import logging
import os
import time
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Response, WebSocket
from fastapi.staticfiles import StaticFiles

from rooms import RoomRegistry, phantom_source
from rooms.delta import warm_up as warm_up_deltas
from rooms.watch import warm_up as warm_up_views
from tissue.warmup import warm_up as warm_up_engine

from .api import router
from .guard import ConnectionGuard, protocols
from .logs import RateLimitedLog, limit_server_logs
from .metrics import CONTENT_TYPE, Metrics
from .origins import OriginCheck
from .room_loop import RoomLoops
from .settings import Settings
from .socket import Connection

log = logging.getLogger("softroom.web")


def demo_links(settings: Settings, room_id: str, credentials: dict[str, str]) -> str:
    """The lines ``softroom serve`` prints so a user can open the demo room at once.

    Credentials ride in the URL fragment (#...), which browsers never send to the server, so
    they stay out of access logs; they are the room's secrets, printed only on the console of
    the person who started it.
    """
    host = "127.0.0.1" if settings.host in ("0.0.0.0", "::") else settings.host
    base = f"http://{host}:{settings.port}"
    return "\n".join(
        [
            f"softroom: demo room {room_id!r} is open",
            f"  trainee view:  {base}/#room={room_id}&credentials={credentials['trainee']}",
            f"  dashboard:     {base}/dashboard/#room={room_id}"
            f"&credentials={credentials['instructor']}",
            # The trainee page always joins as a trainee; observers watch on the dashboard,
            # read-only (client/README.md).
            f"  observer view: {base}/dashboard/#room={room_id}&role=observer"
            f"&credentials={credentials['observer']}",
        ]
    )


def warm_up_kernels() -> None:
    """Compile the engine's and the deltas' kernels (8.0 s with an empty numba cache here, 0.16 s
    with a filled one)."""
    warm_up_engine()
    warm_up_deltas()
    warm_up_views()


def create_app(settings: Settings | None = None, *, demo: bool = False) -> FastAPI:
    """The server's app. ``demo``: open ``settings.demo_room_id`` on ``settings.demo_phantom``."""
    settings = settings or Settings.from_env()
    # A flood of broken connections or failing cycles logs a line per interval (web.logs).
    limit_server_logs(settings.log_interval_s)
    loops = RoomLoops(RateLimitedLog(logging.getLogger("softroom.rooms"), settings.log_interval_s))
    registry = RoomRegistry(loops, time.monotonic, settings.max_rooms)
    metrics = Metrics(registry)

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        # Compile the kernels before the first room needs them (tissue.warmup says why).
        await asyncio.to_thread(warm_up_kernels)
        if demo and settings.demo_room_id:
            room = await registry.create(
                phantom_source(settings.demo_phantom), settings.room_config(),
                room_id=settings.demo_room_id,
            )  # fmt: skip
            app.state.demo_room = room
            print(demo_links(settings, room.id, room.credentials.as_dict()), flush=True)
        try:
            yield
        finally:
            await registry.close_all("server_shutdown")

    app = FastAPI(
        title="softroom",
        summary="Collaborative soft-tissue simulation: one authoritative tissue per room.",
        version="0.1.0",
        lifespan=lifespan,
    )
    app.state.settings = settings
    app.state.guard = ConnectionGuard(settings)
    app.state.registry = registry
    app.state.metrics = metrics
    app.include_router(router)
    app.add_middleware(OriginCheck, settings=settings)  # web.origins: no cross-site changes

    @app.get("/metrics", include_in_schema=False)
    def get_metrics() -> Response:
        return Response(metrics.render(), media_type=CONTENT_TYPE)

    @app.get("/api/health", summary="liveness")
    def health() -> dict:
        return {"ok": True, "rooms": len(registry.rooms)}

    @app.websocket("/ws")
    async def websocket(ws: WebSocket) -> None:
        await Connection(ws, registry, settings, metrics, app.state.guard).run()

    # The browser client (client/, built by Vite into client/dist): / and /dashboard/. Last, so
    # every route above wins; absent (not built), the API still serves.
    default_client = Path(__file__).parents[2] / "client" / "dist"
    client = Path(os.environ.get("SOFTROOM_CLIENT_DIST") or default_client)
    if client.is_dir():
        app.mount("/", StaticFiles(directory=client, html=True), name="client")
    return app


def uvicorn_config(app: FastAPI, settings: Settings, **overrides):
    """uvicorn's configuration for ``app``: frames over ``max_frame_bytes`` closed with 1009,
    the connection caps and deadlines of :mod:`web.guard`."""
    import uvicorn

    values: dict[str, Any] = {
        "host": settings.host, "port": settings.port, "ws_max_size": settings.max_frame_bytes,
        "log_level": settings.log_level, "lifespan": "on", "ws_ping_interval": None,
        "timeout_graceful_shutdown": 5, "ws_per_message_deflate": settings.ws_compression,
        "timeout_keep_alive": settings.http_keep_alive_s,
        "h11_max_incomplete_event_size": settings.max_head_bytes,
        **protocols(app.state.guard),
    }  # fmt: skip
    values.update(overrides)
    return uvicorn.Config(app, **values)


def server(app: FastAPI, settings: Settings, **overrides):
    """uvicorn's server for ``app`` that closes every room with 4010 ``server_shutdown``
    (SPEC §9.2, clients resume after a restart) before uvicorn closes what is left with 1012."""
    import uvicorn

    class Server(uvicorn.Server):
        async def shutdown(self, sockets=None) -> None:
            await app.state.registry.close_all("server_shutdown")
            deadline = time.monotonic() + settings.ws_close_timeout_s
            while _closing(self.server_state.connections) and time.monotonic() < deadline:
                await asyncio.sleep(0.01)  # the rooms' close frames go out first
            await super().shutdown(sockets)

    return Server(uvicorn_config(app, settings, **overrides))


def _closing(connections) -> bool:
    """Whether a WebSocket connection has a close to send (its room closed it)."""
    return any(getattr(c, "handshake_complete", False) and not c.close_sent
               and not c.transport.is_closing() for c in connections)  # fmt: skip


def serve(settings: Settings, *, demo: bool = True) -> int:
    """``softroom serve``: run the server until interrupted."""

    from .heap import keep_freed_heap

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    keep_freed_heap()
    app = create_app(settings, demo=demo)
    server(app, settings).run()
    return 0
