"""The FastAPI app: REST under ``/api``, the WebSocket at ``/ws``, metrics at ``/metrics``.

One process owns its rooms (docs/design.md §2); the app's lifespan opens the demo room (if
configured)
and closes every room with 4010 ``server_shutdown`` when the server stops.
"""

from __future__ import annotations

import asyncio
import dataclasses
import logging
import os
import socket
import sys
import time
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Response, WebSocket
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles
from sqlalchemy.exc import OperationalError

from rooms import Room, RoomRegistry, phantom_source
from rooms.delta import warm_up as warm_up_deltas
from rooms.grasps import warm_up as warm_up_grasps
from rooms.watch import warm_up as warm_up_views
from store import Store, StoreError
from store.outage import is_outage
from store.writer import StoreUnavailable
from tissue.warmup import warm_up as warm_up_engine

from .accept_pace import AcceptPace, PaceLimits
from .access import Access, Principal
from .access_api import link
from .access_api import router as access_router
from .api import router
from .assessments import Assessments
from .body_limit import BodyLimit
from .builder_process import start_fork_server
from .collector import FullCollections, freeze_startup_heap
from .forwarding import ForwardToOwner
from .guard import ConnectionGuard, protocols
from .join_gate import JoinGate
from .keeper import KeeperError, RoomKeeper
from .listening import PortInUseError, bind_listener, keep_kernel_queue, link_base
from .logs import RateLimitedLog, limit_server_logs
from .metrics import CONTENT_TYPE, Metrics
from .origins import OriginCheck
from .pass_budget import PassBudgets
from .replay_api import router as replay_router
from .replays import ReplayRooms
from .reports_api import router as reports_router
from .room_bodies import phantom_spec
from .room_loop import RoomLoops
from .routing import Router
from .sessions_api import router as sessions_router
from .settings import Settings
from .socket import Connection
from .upload_preview import router as upload_preview_router
from .workers import Identity, Peers, Worker

log = logging.getLogger("softroom.web")


def demo_links(links: dict[str, str], room_id: str) -> str:
    """The lines ``softroom serve`` prints so a user can open the demo room at once: ``links``
    (web.access_api.link) by what they open.

    Tokens ride in the URL fragment (#...), which browsers never send to the server, so they
    stay out of access logs; they are the demo's invitations, printed only on the console of
    the person who started it.
    """
    return "\n".join(
        [f"softroom: demo room {room_id!r} is open"]
        + [f"  {what + ':':<14} {url}" for what, url in links.items()]
    )


#: The demo's invitations: what each link opens, (role, kind, name). The trainee link is a class
#: link (each trainee enrols a name); the trainee page always joins as a trainee, observers
#: watch on the dashboard, read-only (client/README.md).
DEMO_INVITATIONS = {
    "trainee view": ("trainee", "class", None),
    "dashboard": ("instructor", "personal", "Demo instructor"),
    "observer view": ("observer", "personal", "Demo observer"),
}


async def open_demo(app: FastAPI, settings: Settings, owner: Principal) -> Room | None:
    """The demo room on ``settings.demo_phantom``, owned by ``owner`` (made at the first start,
    restored or reopened at the next), and fresh links to it printed (the earlier ones still
    work: tokens are kept only hashed, so they cannot be printed again); None when another
    worker serves it (web.workers)."""
    keeper: RoomKeeper = app.state.keeper
    access: Access = app.state.access
    room_id = settings.demo_room_id
    room = app.state.registry.get(room_id)
    if room is None and await asyncio.to_thread(keeper.record, room_id) is not None:
        try:
            room = await keeper.reopen(room_id)
        except KeeperError as error:  # served by another worker (web.workers): links only
            if error.code != "exists":
                raise
            await print_demo_links(app, settings, room_id)
            return None
    if room is None:
        spec, source = phantom_spec(settings.demo_phantom), phantom_source(settings.demo_phantom)
        room = await keeper.create(spec, source, {}, None, owner.id, owner_is_operator=True,
                                   room_id=room_id)  # fmt: skip
    access.attach(room)
    await print_demo_links(app, settings, room.id)
    return room


async def print_demo_links(app: FastAPI, settings: Settings, room_id: str) -> None:
    access: Access = app.state.access
    links = {}
    for what, (role, kind, name) in DEMO_INVITATIONS.items():
        issued = await asyncio.wrap_future(access.invite(room_id, role, kind, name))
        links[what] = link(settings, room_id, role, kind, issued.token, name)
    print(demo_links(links, room_id), flush=True)


async def close_idle_rooms(keeper: RoomKeeper, every_s: float) -> None:
    """Close the rooms no one has been in for ``room_idle_close_s`` (web.keeper), forever."""
    while True:
        await asyncio.sleep(every_s)
        try:
            await keeper.close_idle()
        except Exception:  # the sweep must not die with one room
            log.exception("closing idle rooms failed")


def warm_up_kernels() -> None:
    """Compile the engine's and the deltas' kernels (8.0 s with an empty numba cache here, 0.16 s
    with a filled one)."""
    warm_up_engine()
    warm_up_deltas()
    warm_up_views()
    warm_up_grasps()


def create_app(
    settings: Settings | None = None, *, demo: bool = False, store: Store | None = None,
    admin_token: str | None = None, announce: bool = False, peers: Peers | None = None,
    freeze_heap: bool = False,
) -> FastAPI:  # fmt: skip
    """The server's app. ``demo``: open ``settings.demo_room_id`` on ``settings.demo_phantom``.
    ``store``: where rooms and access last (default: ``settings.data_dir``, opened here, so a
    directory another server holds fails now with StoreError); the app closes it when it stops.
    ``admin_token``: the operator's token (default SOFTROOM_ADMIN_TOKEN; neither: one is made
    at the first start and printed once). ``announce``: say on stdout what the start is doing
    (``softroom serve``). ``freeze_heap``: once started, keep what the start made out of the
    garbage collector's passes (web.collector; a server's process, not a test's)."""
    settings = settings or Settings.from_env()
    # A flood of broken connections or failing cycles logs a line per interval (web.logs).
    limit_server_logs(settings.log_interval_s)
    store = store or Store(settings.data_dir, url=settings.database_url or None,
                           limits=settings.store_limits())  # fmt: skip
    loops = RoomLoops(RateLimitedLog(logging.getLogger("softroom.rooms"), settings.log_interval_s),
                      placement=settings.physics_placement())  # fmt: skip
    registry = RoomRegistry(loops, time.monotonic, settings.max_rooms)
    keeper = RoomKeeper(registry, store.database, store.writer, store.data, settings)
    loops.on_boundary = keeper.on_boundary
    metrics = Metrics(registry)
    access = Access(store.database, store.writer)
    replays = ReplayRooms(registry, access, store.data, settings)
    access.admitters.append(replays.admit)  # a replay room's pass (web.replays)
    admin_token = admin_token or os.environ.get("SOFTROOM_ADMIN_TOKEN")
    new_token = access.ensure_operator(admin_token)

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        # Compile the kernels before the first room needs them (tissue.warmup says why).
        if announce:
            print("softroom: compiling the engine's kernels (up to a minute the first time, "
                  "about a second once cached)...", flush=True)  # fmt: skip
        started = time.monotonic()
        start_fork_server()  # web.builder_process: its imports meanwhile, in its own process
        await asyncio.to_thread(warm_up_kernels)
        if announce:
            print(f"softroom: kernels ready in {time.monotonic() - started:.1f} s", flush=True)
        if new_token is not None:
            print("softroom: the operator's token (shown once; SOFTROOM_ADMIN_TOKEN sets your "
                  f"own): {new_token}", flush=True)  # fmt: skip
        if worker is None:
            for room in await keeper.restore_all():
                access.attach(room)
                log.info("room %s restored at tick %d", room.id, room.tick)
        else:  # its share of the open rooms comes by takeover (web.takeover)
            await worker.announce()
            app.state.heartbeat = asyncio.create_task(worker.run())
        if demo and settings.demo_room_id:
            operator = access.operator()
            app.state.demo_room = await open_demo(app, settings, operator)
        full_collections = None
        if freeze_heap:  # what the start made, out of the collector's passes (web.collector)
            log.info("%d objects frozen out of the collector's passes", freeze_startup_heap())
            full_collections = FullCollections(settings.full_collection_policy())
            full_collections.take_over()  # the oldest generation at the server's moments
            app.state.full_collections = asyncio.create_task(full_collections.run())
        sweep_s = max(1.0, min(60.0, settings.room_idle_close_s / 10))
        sweeper = asyncio.create_task(close_idle_rooms(keeper, sweep_s))
        try:
            yield
        finally:
            sweeper.cancel()
            if full_collections is not None:
                app.state.full_collections.cancel()
                full_collections.give_back()
            await stop_rooms(app)
            await asyncio.to_thread(store.close)

    app = FastAPI(
        title="softroom",
        summary="Collaborative soft-tissue simulation: one authoritative tissue per room.",
        version="0.1.0",
        lifespan=lifespan,
    )
    app.state.settings = settings
    # A connection's wait for its first read counts against its join deadline (SPEC §1.5).
    wait_max_s = min(settings.accept_wait_max_s, settings.join_timeout_s / 4)
    limits = PaceLimits(settings.accept_lag_s, settings.accepts_per_probe,
                        settings.accept_probe_s, wait_max_s)  # fmt: skip
    app.state.guard = ConnectionGuard(settings, pace=AcceptPace(limits))
    app.state.registry = registry
    app.state.metrics = metrics
    app.state.access = access
    app.state.keeper = keeper
    app.state.store = store
    app.state.replays = replays
    app.state.worker = app.state.heartbeat = worker = moves = None
    if peers is not None:  # one of several workers (web.workers, docs/decisions/workers.md)
        worker = Worker(peers.directory, peers.identity, settings, keeper)
        worker.on_restored = access.attach
        keeper.lease_from(worker)
        app.state.worker = worker
        moves = Router(peers.directory, peers.identity.worker_id, peers.identity.public_url,
                       registry, keeper, access)  # fmt: skip
    #: Where web.reports_api finds a session's assessment (a callable: session id → dict/None).
    app.state.load_assessment = Assessments(
        store, settings, is_live=lambda s: keeper.sessions.session_id(s.room_id) == s.id
    )
    app.include_router(router)
    app.include_router(access_router)
    app.include_router(sessions_router)
    app.include_router(replay_router)
    app.include_router(reports_router)
    app.include_router(upload_preview_router)
    app.add_middleware(ForwardToOwner, timeout_s=settings.forward_timeout_s,
                       max_body_bytes=settings.max_upload_bytes + (1 << 20))  # fmt: skip
    app.add_middleware(OriginCheck, settings=settings)  # web.origins: no cross-site changes
    app.add_middleware(BodyLimit, settings=settings)  # web.body_limit: 413 before it is read
    app.add_exception_handler(OperationalError, database_away)
    app.add_exception_handler(StoreUnavailable, database_away)

    @app.get("/metrics", include_in_schema=False)
    def get_metrics() -> Response:
        return Response(metrics.render(), media_type=CONTENT_TYPE)

    @app.get("/api/health", summary="liveness")
    def health() -> dict:
        worker = {} if peers is None else {"worker": peers.identity.worker_id}
        return {"ok": True, "rooms": len(registry.rooms), **worker}

    joins = JoinGate(settings.join_rate_per_s, settings.join_burst)
    passes = app.state.passes = PassBudgets.of(settings.joins_per_pass, settings.ends_per_pass)

    @app.websocket("/ws")
    async def websocket(ws: WebSocket) -> None:
        await Connection(ws, registry, settings, metrics, access, app.state.guard, moves,
                         joins, passes).run()  # fmt: skip

    # The browser client (client/, built by Vite into client/dist): / and /dashboard/. Last, so
    # every route above wins; absent (not built), the API still serves.
    default_client = Path(__file__).parents[2] / "client" / "dist"
    client = Path(os.environ.get("SOFTROOM_CLIENT_DIST") or default_client)
    if client.is_dir():
        app.mount("/", StaticFiles(directory=client, html=True), name="client")
    return app


async def database_away(_request, error: Exception) -> Response:
    """A request that read the database while it cannot be reached: 503, saying so (the rooms
    go on: docs/decisions/store-outage.md), not a traceback's 500."""
    if isinstance(error, StoreUnavailable):  # a write that could not wait for it
        detail = {"code": "store_unavailable", "message": f"{error}: try again shortly"}
        return JSONResponse({"detail": detail}, 503)
    if not is_outage(error):
        log.error("a request failed on the database: %s", error)
        detail = {"code": "internal", "message": "the database failed this request"}
        return JSONResponse({"detail": detail}, status_code=500)
    reason = (str(getattr(error, "orig", None) or error).strip().splitlines() or [""])[0]
    message = f"the database cannot be reached ({reason}): try again shortly"
    return JSONResponse({"detail": {"code": "store_unavailable", "message": message}}, 503)


async def stop_rooms(app: FastAPI) -> None:
    """The heartbeat stopped (no takeover while stopping), every room checkpointed and stopped,
    then a worker's leases released for the others to take over at once."""
    if app.state.heartbeat is not None:
        app.state.heartbeat.cancel()
    await app.state.keeper.shutdown()
    if app.state.worker is not None:
        await app.state.worker.leave()


def uvicorn_config(app: FastAPI, settings: Settings, **overrides):
    """uvicorn's configuration for ``app``: frames over ``max_frame_bytes`` closed with 1009,
    the connection caps and deadlines of :mod:`web.guard`."""
    import uvicorn

    values: dict[str, Any] = {
        "host": settings.host, "port": settings.port, "ws_max_size": settings.max_frame_bytes,
        "log_level": settings.log_level, "lifespan": "on", "ws_ping_interval": None,
        "timeout_graceful_shutdown": 5, "ws_per_message_deflate": settings.ws_compression,
        "timeout_keep_alive": settings.http_keep_alive_s, "backlog": settings.accepts_per_pass,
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
        async def startup(self, sockets=None) -> None:
            await super().startup(sockets)
            keep_kernel_queue(s for each in getattr(self, "servers", ()) for s in each.sockets)

        async def shutdown(self, sockets=None) -> None:
            await stop_rooms(app)  # checkpointed, clients closed with 4010
            deadline = time.monotonic() + settings.ws_close_timeout_s
            while _closing(self.server_state.connections) and time.monotonic() < deadline:
                await asyncio.sleep(0.01)  # the rooms' close frames go out first
            await super().shutdown(sockets)

    return Server(uvicorn_config(app, settings, **overrides))


def _closing(connections) -> bool:
    """Whether a WebSocket connection has a close to send (its room closed it)."""
    return any(getattr(c, "handshake_complete", False) and not c.close_sent
               and not c.transport.is_closing() for c in connections)  # fmt: skip


def serve_worker(settings: Settings, listener, lock_fd: int, *, demo: bool) -> int:
    """One of ``softroom serve --workers N``'s workers (web.supervisor) on ``listener``, its
    data directory held through its supervisor's lock (``lock_fd``), in the room directory
    (``--redis``, or the database's own)."""
    from directory import DirectoryUnavailable, open_directory

    from .heap import keep_freed_heap

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    logging.getLogger("alembic").setLevel(logging.WARNING)
    keep_freed_heap()
    store = Store(settings.data_dir, url=settings.database_url or None, lock_fd=lock_fd,
                  limits=settings.store_limits())  # fmt: skip
    try:
        directory = open_directory(settings.redis_url or None, store.database)
    except DirectoryUnavailable as error:  # its supervisor starts it again (store-outage.md)
        store.close()
        print(f"softroom worker: {error}", file=sys.stderr, flush=True)
        return 3
    worker_id = f"{settings.worker_id or socket.gethostname()}:{settings.port}/{os.getpid()}"
    identity = Identity(worker_id, settings.worker_url, settings.internal_url)
    try:
        app = create_app(settings, demo=demo, store=store, announce=demo,
                         peers=Peers(directory, identity), freeze_heap=True)  # fmt: skip
        server(app, settings).run(sockets=[listener])
    finally:
        directory.close()
    return 0


def serve(settings: Settings, *, demo: bool = True) -> int:
    """``softroom serve``: run the server until interrupted."""

    from .heap import keep_freed_heap

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    logging.getLogger("alembic").setLevel(logging.WARNING)  # its migration steps, every start
    keep_freed_heap()
    try:
        listener = bind_listener(settings.host, settings.port)
    except PortInUseError as error:
        print(f"softroom serve: {error.strerror}", file=sys.stderr)
        return 2
    if settings.port == 0:  # the port the system chose is the one links must carry
        settings = dataclasses.replace(settings, port=listener.getsockname()[1])
    try:
        app = create_app(settings, demo=demo, announce=True, freeze_heap=True)
    except StoreError as error:  # a directory in use, a damaged or newer database: say so
        listener.close()
        print(f"softroom serve: {error.message}", file=sys.stderr)
        return 2
    print(f"softroom: listening on {link_base(settings.host, settings.port, '')}", flush=True)
    server(app, settings).run(sockets=[listener])
    return 0
