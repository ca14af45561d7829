"""A room: one tissue that every user in it acts on together (DESIGN §2, issue 5).

Lifecycle (Colyseus): :meth:`Room.start` (create: the loop starts), :meth:`Room.join`,
:meth:`Room.leave`, :meth:`Room.dispose`. The room never touches a socket: it writes into each
:class:`rooms.clients.Client`'s outbox.

Two clocks. The physics clock: each loop cycle advances the simulation by ``ticks_per_cycle``
ticks of 1/physics_hz simulated seconds (the two cycles before a send by fewer, Room._run; the
engine substeps inside at its stable step), in a worker thread, so the event loop keeps serving
sockets while the numba kernels run without the GIL. Cycles are scheduled on absolute
deadlines, so time is kept whatever the network does; a room that cannot keep up catches up to
``max_catch_up_s`` behind and then drops the debt, and its achieved physics rate says so. A late
loop advances up to CATCH_UP_CYCLES cycles in one call: each call's handoff to the worker and
the engine's Python around its kernels cost as much as a small scene's physics (10 rooms of 5
trainees on 12×6×12, alternating runs: 28–30 % of their rate with a call per cycle, 89–96 % so;
10 trainees + 50 observers on 30×15×30: 74–86 % against 100 %). The
send clock: at send_hz each client gets a delta against what it holds (:mod:`rooms.delta`), and
each grabbing user its reaction force.

Requests are applied at cycle boundaries, in arrival order, never while the engine runs; each is
handled on its own, so a bad one is answered with its error and the loop goes on. All users'
contacts live in one Simulation: the engine's multi-source BFS merges their regions into one
propagation queue, each region with its own depth. Room-wide changes (freeze, resume, reset,
material, depth) apply at one boundary whose tick every client is told in ``room_changed``
before any frame of that tick.
"""

from __future__ import annotations

import asyncio
import hmac
import logging
import secrets
import time
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import tissue
import wire
from tissue.depth import AdaptiveDepth
from tissue.simulation import Simulation

from .clients import Client
from .config import ADAPTIVE_DEPTH_FRACTIONS, ADAPTIVE_FORCES_N, RoomConfig
from .credentials import Credentials
from .delta import Quantiser, Shared
from .errors import JoinError, RequestError
from .locks import LeaseTable
from .sources import RoomSource
from .stats import RoomStats
from .watch import WatchView

#: Ticks of the cycle whose state a send carries (see Room._run): one, so a request that makes
#: it is in the frame after one tick of physics.
SHARE_TICKS = 1

#: Most cycles one physics call advances when the loop is late (Room._run).
CATCH_UP_CYCLES = 4

log = logging.getLogger("softroom.rooms")

#: Random bytes in a resume token (SPEC §6.1): 32 URL-safe characters.
RESUME_TOKEN_BYTES = 24

#: Requests each role may send besides ping and ack (SPEC §6).
TRAINEE_REQUESTS = frozenset({"grab", "drag", "push", "release"})
INSTRUCTOR_REQUESTS = TRAINEE_REQUESTS | {
    "freeze", "resume", "reset", "set_material", "set_depth", "release_user", "remove_user",
}  # fmt: skip
ROLE_REQUESTS = {
    "trainee": TRAINEE_REQUESTS,
    "instructor": INSTRUCTOR_REQUESTS,
    "observer": frozenset(),
}
_MAX_LOCK_NODES = int(wire.LIMITS["max_lock_nodes"])
_MAX_MESSAGE = int(wire.LIMITS["max_error_message_bytes"])


@dataclass
class Grab:
    """A user's hold on the organ: request ``seq``, contact ``node``, engine contact id."""

    seq: int
    node: int
    contact: int
    mode: str = "drag"  # or "push"


@dataclass
class RoomUser:
    """A user's identity in the room; ``client`` is None while dropped (resumable)."""

    user: int
    name: str
    role: str
    client: Client | None
    grab: Grab | None = None
    dropped_at: float | None = None
    #: The secret a reconnecting client shows to take this identity back (SPEC §6.1).
    resume_token: str = field(default_factory=lambda: secrets.token_urlsafe(RESUME_TOKEN_BYTES))


def adaptive_policy(depth: int) -> AdaptiveDepth:
    """The default adaptive table (rooms.config) scaled to at most ``depth``."""
    depths = [max(1, round(depth * f)) for f in ADAPTIVE_DEPTH_FRACTIONS]
    return AdaptiveDepth(forces=ADAPTIVE_FORCES_N, depths=tuple(np.maximum.accumulate(depths)))


def _material_to_wire(material: tissue.Material) -> wire.Material:
    return wire.Material(
        stiffness_n_per_m=tuple(float(k) for k in material.stiffness),
        retardation_time_s=float(material.retardation_time),
        relaxation_ratio=float(material.relaxation_ratio),
        relaxation_time_s=float(material.relaxation_time),
        stiffening=float(material.stiffening),
    )


def material_from_wire(material: wire.Material) -> tissue.Material:
    return tissue.Material(
        stiffness=tuple(material.stiffness_n_per_m),
        retardation_time=material.retardation_time_s,
        relaxation_ratio=material.relaxation_ratio,
        relaxation_time=material.relaxation_time_s,
        stiffening=material.stiffening,
    )


def _clip(text: str, limit: int = _MAX_MESSAGE) -> str:
    return text.encode("utf-8")[:limit].decode("utf-8", "ignore")


class Room:
    """One tissue, its users and its loop. See the module docstring."""

    def __init__(
        self,
        room_id: str,
        source: RoomSource,
        config: RoomConfig | None = None,
        credentials: Credentials | None = None,
        material: tissue.Material | None = None,
    ) -> None:
        self.id = room_id
        self.source = source
        self.config = config or RoomConfig()
        self.credentials = credentials or Credentials()
        self.created = time.time()
        model = source.model
        self.node_count = model.node_count
        self.triangle_count = len(source.triangles)
        policy = self._policy(self.config.depth_policy, self.config.depth)
        self.sim = Simulation(model, depth=policy)
        self.depth_policy, self.depth = self.config.depth_policy, int(self.config.depth)
        if material is not None:
            self.sim.set_material(material)
        meta = self.sim.model.metadata.get("material")
        if not isinstance(meta, tissue.Material):
            meta = material or tissue.Material()
        self.material = meta
        if source.body_force is not None and hasattr(self.sim, "set_body_force"):
            self.sim.set_body_force(source.body_force)
        self.tick = 0
        self.frozen = False
        self.users: dict[int, RoomUser] = {}
        self._next_user = 1
        rest = model.node_rest_position
        self.leases = LeaseTable(rest, self.config.lock_radius_m, self.config.lease_timeout_s)
        self.quantiser = Quantiser(rest, self.config.box_margin_m, self.config.quantised)
        threshold = self.config.delta_threshold_m
        self.threshold = self.quantiser.half_step_m if threshold is None else float(threshold)
        self._rest32 = rest.astype(np.float32)
        self._triangles = np.asarray(source.triangles, dtype=np.uint32).reshape(-1, 3)
        self.inbox: deque[tuple[int, Client | None, Any]] = deque()
        self.stats = RoomStats(self.config.physics_hz)
        self.latest: Shared = self.quantiser.shared(0, 0.0, self.sim.state.node_position)
        # What each watching role holds (rooms.watch): instructors every change the trainees
        # get, observers what they can see.
        observer_threshold = max(self.threshold, self.config.observer_threshold_m)
        self.views = {
            "instructor": WatchView(self.quantiser, self.threshold, self.latest),
            "observer": WatchView(self.quantiser, observer_threshold, self.latest),
        }
        self._departed_bytes = 0
        self._bytes_mark: tuple[float, dict[int, int]] = (time.monotonic(), {})
        self.client_bytes_per_s: dict[int, float] = {}
        self.forces: dict[int, tuple[float, float, float]] = {}
        self._executor = ThreadPoolExecutor(1, thread_name_prefix=f"room-{room_id}")
        self._task: asyncio.Task | None = None
        self._running = False
        self.closed = False
        self.cycle_event = asyncio.Event()  # set after every cycle (tests wait on it)
        self.send_count = 0
        self.last_sent: Shared = self.latest  # the state of the last send (tests compare it)

    # --- lifecycle ------------------------------------------------------------------------------

    async def start(self) -> None:
        """on_create: start the loop."""
        if self._task is None:
            self._running = True
            self._task = asyncio.create_task(self._run(), name=f"room-{self.id}")

    async def dispose(self, close: str = "room_closed", reason: str = "room closed") -> None:
        """on_dispose: close every client, stop the loop and the worker thread."""
        if self.closed:
            return
        self.closed = True
        self._running = False
        for user in self.users.values():
            if user.client is not None:
                user.client.close(close, reason)
        if self._task is not None:
            try:
                await asyncio.wait_for(self._task, timeout=5)
            except (TimeoutError, asyncio.CancelledError):
                self._task.cancel()
        self._executor.shutdown(wait=False, cancel_futures=True)

    def join(self, join: wire.Join) -> Client:
        """on_join: a checked join message; the new client, with its welcome and snapshot queued.

        Raises JoinError (unsupported_version, unauthorised, room_full).
        """
        if self.closed:
            raise JoinError("unauthorised", "the room is closed", "room_closed")
        if join.protocol not in wire.SUPPORTED_VERSIONS:
            raise JoinError(
                "unsupported_version", f"protocol {join.protocol} is not supported",
                "unsupported_version",
            )  # fmt: skip
        if not self.credentials.check(join.role, join.credentials):
            raise JoinError("unauthorised", "wrong credentials for this room and role",
                              "unauthorised")  # fmt: skip
        user = self._resumable(join)
        if user is not None and user.client is not None:
            # The new connection takes the identity, and its grab if any; the old one's leave,
            # queued when its socket closes, finds another client on the user and does nothing.
            old = user.client
            if not old.closed:
                old.close("replaced", "this identity joined again on another connection")
                self.stats.closes[old.closed.code] += 1
        if user is None:
            connected = len(self.users)
            if connected >= self.config.max_users:
                raise JoinError("room_full", f"the room has {connected} users", "room_full")
            user = RoomUser(self._next_user, join.client, join.role, None)
            self._next_user += 1
            self.users[user.user] = user
            for other in self._clients(exclude=user.user):
                other.send_message(wire.UserJoined(user=user.user, name=user.name, role=user.role))
        user.dropped_at = None
        client = Client(
            user.user, user.name, user.role, self.config, self.node_count, self.threshold
        )
        user.client = client
        welcome = wire.Welcome(
            seq=join.seq, client_id=user.user, room=self.id, role=user.role,
            protocol=join.protocol, tick=self.latest.tick, settings=self.settings(),
            users=[wire.User(user=u.user, name=u.name, role=u.role)
                   for u in self.users.values() if u.user != user.user],
            resume_token=user.resume_token,
        )  # fmt: skip
        client.send_frame(wire.encode_welcome(welcome, self._rest32, self._triangles), state=False)
        self._send_snapshot(client)
        for lease in self.leases.leases.values():  # the locks in force (SPEC §7.7)
            self._send_lock(lease.user, True, lease.nodes, [client])
        for other in self.users.values():  # the grabs in force (a resumed user's own too)
            if other.grab is not None:
                client.send_message(
                    wire.GrabGranted(
                        user=other.user, seq=other.grab.seq, node=other.grab.node, tick=self.tick
                    )
                )
        return client

    def _resumable(self, join: wire.Join) -> RoomUser | None:
        """The user whose resume token the join shows, of the same role (SPEC §6.1): dropped
        and within its grace period, or still connected (a reconnect before the server saw the
        old socket die). A name alone never resumes: anyone may choose any name."""
        if join.resume_token is None:
            return None
        shown = join.resume_token.encode()
        for user in self.users.values():
            if hmac.compare_digest(user.resume_token.encode(), shown) and user.role == join.role:
                return user
        return None

    def leave(self, client: Client, reason: str = "left") -> None:
        """on_leave: ``reason`` "left" (a clean close) or "dropped" (resumable for a while).

        Applied at the next cycle boundary (the engine may be running)."""
        self.inbox.append((client.user, client, ("leave", reason)))

    # --- requests -------------------------------------------------------------------------------

    def submit(self, client: Client, message: wire.Message) -> None:
        """A decoded request from ``client``: answered at once (ping, ack, refusals) or queued."""
        if client.closed:
            return
        kind = message.type
        seq = getattr(message, "seq", None)
        if not client.bucket.take():
            client.rate_strikes += 1
            self.stats.errors["rate_limited"] += 1
            if client.rate_strikes > self.config.rate_strikes:
                client.close("protocol_error", "rate limit exceeded")
            else:
                self._error(
                    client,
                    seq,
                    "rate_limited",
                    f"more than {self.config.rate_limit_per_s:g} requests per second",
                )
            return
        client.rate_strikes = 0
        if kind == "ping":
            client.send_message(
                wire.Pong(seq=seq, time_s=message.time_s, server_time_s=self.latest.time_s)
            )
        elif kind == "ack":
            client.send_state.ack(message.frame)
        elif kind == "join":
            self._error(client, seq, "already_joined", "this connection has joined")
        elif kind not in ROLE_REQUESTS.get(client.role, ()):
            self._error(client, seq, "forbidden", f"a {client.role} may not send {kind}")
        else:
            self.inbox.append((client.user, client, message))

    def _error(self, client: Client, seq: int | None, code: str, message: str) -> None:
        self.stats.errors[code] += 1
        client.send_message(wire.Error(seq=seq, code=code, message=_clip(message)))

    def _apply_requests(self, now: float) -> None:
        for _ in range(len(self.inbox)):
            user_id, client, message = self.inbox.popleft()
            try:
                if isinstance(message, tuple):
                    self._leave_now(user_id, client, message[1], now)
                    continue
                user = self.users.get(user_id)
                if user is None or user.client is not client or client.closed:
                    continue  # it left before its request came up
                getattr(self, f"_on_{message.type}")(user, message, now)
            except RequestError as error:
                self._error(client, getattr(message, "seq", None), error.code, error.message)
            except (tissue.TissueError, ValueError) as error:
                self._error(client, getattr(message, "seq", None), "bad_value", str(error))
            except Exception as error:  # never let one request stop the room
                log.exception("room %s: request %r failed", self.id, message)
                if client is not None:
                    seq = getattr(message, "seq", None)
                    self._error(client, seq, "internal", type(error).__name__)

    # grabs

    def _on_grab(self, user: RoomUser, msg: wire.Grab, now: float) -> None:
        node = self._contact_node(msg)
        if self.source.model.node_fixed[node]:
            raise RequestError("bad_value", f"node {node} is fixed (the organ's attachment)")
        if self.frozen:
            self._broadcast(wire.GrabRefused(user=user.user, seq=msg.seq, code="frozen"))
            return
        holder = self.leases.conflict(user.user, node)
        if holder is not None:
            self._broadcast(
                wire.GrabRefused(user=user.user, seq=msg.seq, code="node_locked", holder=holder)
            )
            other = self.users.get(holder)
            name = other.name if other else "?"
            self._error(user.client, msg.seq, "node_locked",
                        f"node {node} is held by user {holder} ({name})")  # fmt: skip
            return
        if user.grab is not None:
            self._end_grab(user, None)  # one grab per client: the new one replaces it
        target = self.sim.state.node_position[node].copy()
        contact = self.sim.add_drag(node, target)
        user.grab = Grab(msg.seq, node, contact)
        lease = self.leases.acquire(user.user, node, now)
        self._broadcast(wire.GrabGranted(user=user.user, seq=msg.seq, node=node, tick=self.tick))
        self._send_lock(user.user, True, lease.nodes, self._clients())

    def _contact_node(self, msg: wire.Grab) -> int:
        if msg.node is not None:
            if msg.node >= self.node_count:
                raise RequestError(
                    "bad_value", f"node: expected < {self.node_count}, got {msg.node}"
                )
            return int(msg.node)
        if msg.triangle >= self.triangle_count:
            raise RequestError(
                "bad_value", f"triangle: expected < {self.triangle_count}, got {msg.triangle}"
            )
        corners = self._triangles[msg.triangle]
        return int(corners[int(np.argmax(msg.barycentric))])  # the nearest corner

    def _on_drag(self, user: RoomUser, msg: wire.Drag, now: float) -> None:
        grab = self._grab_of(user)
        target = np.asarray(msg.target_m, dtype=np.float64)
        if grab.mode != "drag":
            self.sim.remove_contact(grab.contact)
            grab.contact, grab.mode = self.sim.add_drag(grab.node, target), "drag"
        else:
            self.sim.move_drag(grab.contact, target)
        self.leases.touch(user.user, now)

    def _on_push(self, user: RoomUser, msg: wire.Push, now: float) -> None:
        grab = self._grab_of(user)
        force = np.asarray(msg.force_n, dtype=np.float64)
        if grab.mode != "push":
            self.sim.remove_contact(grab.contact)
            grab.contact, grab.mode = self.sim.add_push(grab.node, force), "push"
        else:
            self.sim.set_force(grab.contact, force)
        self.leases.touch(user.user, now)

    def _on_release(self, user: RoomUser, msg: wire.Release, now: float) -> None:
        self._grab_of(user)
        self._end_grab(user, "released")

    def _grab_of(self, user: RoomUser) -> Grab:
        if user.grab is None:
            raise RequestError("no_grab", "this client holds no grab")
        return user.grab

    def _end_grab(self, user: RoomUser, reason: str | None) -> None:
        """End ``user``'s grab and lease; tell everyone (``reason`` None: replaced, no event)."""
        grab, user.grab = user.grab, None
        if grab is None:
            return
        self.sim.remove_contact(grab.contact)
        self.forces.pop(user.user, None)
        lease = self.leases.release(user.user)
        if reason is not None:
            self._broadcast(wire.GrabEnded(user=user.user, reason=reason, tick=self.tick))
        if lease is not None:
            self._send_lock(user.user, False, lease.nodes, self._clients())

    def _send_lock(self, user: int, held: bool, nodes: np.ndarray, clients) -> None:
        for start in range(0, len(nodes), _MAX_LOCK_NODES):
            chunk = tuple(int(n) for n in nodes[start : start + _MAX_LOCK_NODES])
            text = wire.encode_control(wire.Lock(user=user, held=held, nodes=chunk))
            for client in clients:
                client.send_text(text)

    # instructor commands (SPEC §6.8–6.13)

    def _on_freeze(self, user: RoomUser, msg, now: float) -> None:
        self.frozen = True
        self.stats.pause()
        self._room_changed(user, msg, "freeze")

    def _on_resume(self, user: RoomUser, msg, now: float) -> None:
        self.frozen = False
        self._room_changed(user, msg, "resume")

    def _on_reset(self, user: RoomUser, msg, now: float) -> None:
        for other in self.users.values():
            self._end_grab(other, "reset")
        self.sim.reset()
        self.leases.clear()
        self._room_changed(user, msg, "reset")
        self.latest = self._share()
        for client in self._clients():  # SPEC §6.9: a snapshot to everyone
            self._send_snapshot(client)

    def _on_set_material(self, user: RoomUser, msg: wire.SetMaterial, now: float) -> None:
        material = material_from_wire(msg.material)
        self.sim.set_material(material)
        self.material = material
        self._room_changed(user, msg, "material")

    def _on_set_depth(self, user: RoomUser, msg: wire.SetDepth, now: float) -> None:
        self.sim.set_depth_policy(self._policy(msg.policy, msg.depth))
        self.depth_policy, self.depth = msg.policy, int(msg.depth)
        self._room_changed(user, msg, "depth")

    def _on_release_user(self, user: RoomUser, msg: wire.ReleaseUser, now: float) -> None:
        target = self._user(msg.user)
        if target.grab is None:
            raise RequestError("no_grab", f"user {msg.user} holds no grab")
        self._end_grab(target, "overridden")

    def _on_remove_user(self, user: RoomUser, msg: wire.RemoveUser, now: float) -> None:
        target = self._user(msg.user)
        self._end_grab(target, "removed")
        del self.users[target.user]
        if target.client is not None:
            target.client.close("removed", msg.reason or "removed by the instructor")
        self._broadcast(wire.UserLeft(user=target.user, reason="removed"))

    def _user(self, user_id: int) -> RoomUser:
        user = self.users.get(user_id)
        if user is None:
            raise RequestError("no_such_user", f"no user {user_id} in this room")
        return user

    def _room_changed(self, user: RoomUser, msg, change: str) -> None:
        self._broadcast(wire.RoomChanged(
            user=user.user, seq=msg.seq, change=change, tick=self.tick, settings=self.settings()
        ))  # fmt: skip

    def _policy(self, policy: str, depth: int):
        return adaptive_policy(int(depth)) if policy == "adaptive" else int(depth)

    # leaving

    def _leave_now(self, user_id: int, client: Client | None, reason: str, now: float) -> None:
        user = self.users.get(user_id)
        if user is None or user.client is not client:
            return  # already removed, or resumed by a newer connection
        self._end_grab(user, "released")
        self._departed_bytes += client.bytes_sent if client is not None else 0
        user.client = None
        if reason == "dropped" and self.config.resume_grace_s > 0:
            user.dropped_at = now
            return
        del self.users[user_id]
        reason = "left" if reason == "left" else "disconnected"
        self._broadcast(wire.UserLeft(user=user_id, reason=reason))

    def _expire(self, now: float) -> None:
        for user_id in self.leases.expired(now):
            user = self.users.get(user_id)
            if user is not None:
                self._end_grab(user, "expired")
            else:
                self.leases.release(user_id)
        for user in list(self.users.values()):
            if user.dropped_at is not None and now - user.dropped_at > self.config.resume_grace_s:
                del self.users[user.user]
                self._broadcast(wire.UserLeft(user=user.user, reason="timeout"))

    # --- the loop -------------------------------------------------------------------------------

    @property
    def bytes_out_total(self) -> int:
        """Bytes written to every client since the room started."""
        return self._departed_bytes + sum(
            u.client.bytes_sent for u in self.users.values() if u.client is not None
        )

    @property
    def time_s(self) -> float:
        return self.latest.time_s

    def settings(self) -> wire.Settings:
        return wire.Settings(
            physics_hz=float(self.config.physics_hz), send_hz=float(self.config.send_hz),
            frozen=self.frozen, depth_policy=self.depth_policy, depth=self.depth,
            material=_material_to_wire(self.material),
        )  # fmt: skip

    def _clients(self, exclude: int | None = None) -> list[Client]:
        return [
            u.client
            for u in self.users.values()
            if u.client is not None and not u.client.closed and u.user != exclude
        ]

    def _broadcast(self, message: wire.Message, clients=None) -> None:
        text = wire.encode_control(message)
        for client in self._clients() if clients is None else clients:
            client.send_text(text)

    def _share(self) -> Shared:
        return self._share_at(self.tick)

    def _send_snapshot(self, client: Client) -> None:
        """A snapshot of the latest state: a watcher's of its role's view, brought up to it."""
        view = self.views.get(client.role)
        if view is None:
            client.send_frame(client.send_state.snapshot(self.latest))
        else:
            view.advance(self.latest)
            client.send_frame(view.snapshot(client))

    def _advance(self, ticks: int, contacts: list[tuple[int, int]], share: bool):
        """Worker thread: advance, then copy what the loop needs (forces; positions, quantised,
        when ``share``: only before a send, since quantising every node every cycle cost more
        than the cycle's physics on the 30×15×30 box)."""
        start = time.perf_counter()
        report = self.sim.advance(ticks / self.config.physics_hz)
        forces = {user: self.sim.reaction_force(contact) for user, contact in contacts}
        shared = self._share_at(self.tick + ticks) if share else None
        return report, shared, forces, time.perf_counter() - start

    def _share_at(self, tick: int) -> Shared:
        return self.quantiser.shared(tick, self.sim.state.time, self.sim.state.node_position)

    async def _run(self) -> None:
        """The room loop: at each cycle boundary, apply requests, then advance the physics in
        the worker thread; sends go out as soon as the state they carry exists.

        A send's state comes from a cycle of SHARE_TICKS ticks that ends on the send's due
        time (the cycle before it is cut to fit), which quantises its final state (``share``);
        the send goes out as soon as that cycle's physics is done. So sends are 33 or 34 ms
        apart at 30 Hz (not 32 or 36, as whole 4 ms cycles made them), and a request that makes
        the send's cycle is in the frame one tick of physics later. A send whose cycle made no
        share (a frozen room, or a loop that fell behind) goes out at the next boundary, while
        that cycle's physics runs (the numba step runs without the GIL). Measured with 10
        trainees on the 30×15×30 box (bench/server_bench.py): whole cycles with a send after the
        physics only when on time gave a p99 of 39.7–41.3 ms; this, 35.3–40.1 ms in seven runs
        (median 36.9; with two-tick send cycles 36.9–39.7, median 37.4), with the capacity
        ladder's physics rates as high or higher (RoomConfig). (When a tick took three
        substeps, sending after the physics in every case let the cycles overrun: 78 %.)
        The worker quantises only in a cycle with no send in flight, so the quantiser has one
        writer at a time.
        """
        loop = asyncio.get_running_loop()
        config = self.config
        send_s, stats_s = 1 / config.send_hz, 1 / config.stats_hz
        tick_s, cycle_ticks = 1 / config.physics_hz, config.ticks_per_cycle
        share_ticks = min(SHARE_TICKS, cycle_ticks)
        now = time.monotonic()
        next_cycle, next_send, next_stats = now, now + send_s, now + stats_s
        while self._running:
            try:
                now = time.monotonic()
                self._apply_requests(now)
                self._expire(now)
                sending = now >= next_send
                if sending and self.latest.tick != self.tick:
                    # Frozen, or no cycle quantised for this send: the engine is idle here.
                    self.latest = self._share()
                advancing = None
                # A loop that is whole cycles late catches up in one call of up to
                # CATCH_UP_CYCLES cycles: each call's handoff and glue cost a cycle's worth.
                late = int((now - next_cycle) / (cycle_ticks * tick_s))
                ticks = cycle_ticks * min(1 + max(late, 0), CATCH_UP_CYCLES)
                if not self.frozen:
                    contacts = [(u.user, u.grab.contact) for u in self.users.values() if u.grab]
                    to_send = round((next_send - next_cycle) / tick_s)  # ticks to the due send
                    if not sending and 0 < to_send <= ticks + share_ticks:
                        # Leave exactly share_ticks for the send's own cycle, or be it.
                        ticks = to_send - share_ticks if to_send > share_ticks else to_send
                    share = not sending and next_cycle + (ticks + 0.5) * tick_s >= next_send
                    advancing = loop.run_in_executor(
                        self._executor, self._advance, ticks, contacts, share
                    )
                if sending:  # while the physics runs
                    self._send_states(now)
                    next_send = max(next_send + send_s, now + send_s / 2)
                if now >= next_stats:
                    self._send_stats(now)
                    next_stats = max(next_stats + stats_s, now)
                if advancing is not None:
                    report, shared, forces, compute_s = await advancing
                    self.tick += ticks
                    if shared is not None:
                        self.latest = shared
                    self.forces = {
                        u: tuple(float(v) for v in f) for u, f in forces.items()
                        if self.users.get(u) and self.users[u].grab
                    }  # fmt: skip
                    self.stats.record_cycle(time.monotonic(), compute_s, ticks * tick_s, report)
                    now = time.monotonic()
                    if shared is not None:  # right after the share's physics, late or not
                        self._send_states(now)
                        next_send = max(next_send + send_s, now + send_s / 2)
            except asyncio.CancelledError:
                raise
            except Exception:
                self.stats.engine_failures += 1
                log.exception("room %s: cycle failed", self.id)
            self.cycle_event.set()
            self.cycle_event = asyncio.Event()
            next_cycle += ticks * tick_s
            delay = next_cycle - time.monotonic()
            if delay < -config.max_catch_up_s:
                next_cycle, delay = time.monotonic(), 0.0
                self.stats.dropped_debt += 1
            await asyncio.sleep(max(delay, 0.0))

    def _send_states(self, now: float) -> None:
        """Send each client its delta from ``latest`` (the engine may be running: this reads
        only the shared copy, and the quantiser, which the worker leaves alone this cycle)."""
        self.send_count += 1
        shared = self.last_sent = self.latest
        clients = self._clients()
        by_view: dict[str, list[Client]] = {role: [] for role in self.views}
        for client in clients:
            if client.too_slow(now):
                waited = self.config.too_slow_s
                client.close("too_slow", f"too slow: no frame written for {waited:g} s")
                self.stats.closes[client.closed.code] += 1
                continue
            if client.state_pending:
                client.frames_skipped += 1  # coalesced into the next delta
                continue
            if client.role in by_view:
                by_view[client.role].append(client)
                continue
            changed = self.quantiser.changed_since(client.send_state.last_serial)
            client.send_frame(client.send_state.delta(shared, changed))
        for role, members in by_view.items():
            if members:
                self.views[role].advance(shared)
                self.views[role].send(members)
        if not self.forces:
            return
        # SPEC §7.9: a trainee gets its own force; observers and instructors one `forces` with
        # everyone's (one `force` per user per watcher was 15,000 messages a second with 10
        # trainees and 50 observers, and the room's physics fell to 52–58 % of its rate).
        for user_id, force in self.forces.items():
            user = self.users.get(user_id)
            client = user.client if user is not None and user.role == "trainee" else None
            if client is not None and not client.closed:
                client.send_text(
                    wire.encode_control(wire.Force(user=user_id, tick=shared.tick, force_n=force))
                )
        watchers = [c for c in clients if c.role != "trainee" and not c.closed]
        if watchers:
            text = wire.encode_control(wire.Forces(tick=shared.tick, forces=[
                wire.UserForce(user=user_id, force_n=force)
                for user_id, force in self.forces.items()
            ]))  # fmt: skip
            for client in watchers:
                client.send_text(text)

    def client_figures(self, now: float) -> list[dict]:
        """Per client: bytes/s since the last stats, queue depth, frame lag, round-trip time."""
        mark_time, mark = self._bytes_mark
        span = max(now - mark_time, 1e-9)
        figures = []
        for user in self.users.values():
            client = user.client
            if client is None:
                continue
            rate = (client.bytes_sent - mark.get(user.user, 0)) / span
            self.client_bytes_per_s[user.user] = rate
            rtt = client.send_state.last_rtt_s
            figures.append({
                "user": user.user, "name": user.name, "role": user.role,
                "bytes_per_s": rate, "queue_depth": client.queue_depth,
                "frame_lag": client.send_state.frame_lag,
                "latency_ms": 0.0 if rtt is None else rtt * 1e3,
                "frames_sent": client.frames_sent, "frames_skipped": client.frames_skipped,
                "grab_node": None if user.grab is None else user.grab.node,
            })  # fmt: skip
        return figures

    def _send_stats(self, now: float) -> None:
        figures = self.client_figures(now)
        total = sum(f["bytes_per_s"] for f in figures)
        sent = {u.user: u.client.bytes_sent for u in self.users.values() if u.client}
        self._bytes_mark = (now, sent)
        lim = float(wire.LIMITS["max_time_s"])
        message = wire.Stats(
            tick=self.tick, time_s=self.latest.time_s,
            tick_ms=min(self.stats.last_tick_s * 1e3, lim),
            physics_hz=min(self.stats.physics_hz_achieved, float(wire.LIMITS["max_rate_hz"])),
            active_nodes=self.stats.active_nodes, bytes_out_per_s=min(total, lim),
            clients=[wire.ClientStats(user=f["user"], latency_ms=min(f["latency_ms"], lim),
                                      bytes_per_s=min(f["bytes_per_s"], lim),
                                      frame_lag=f["frame_lag"]) for f in figures[:64]],
        )  # fmt: skip
        self._broadcast(message, [c for c in self._clients() if c.role != "trainee"])

    def figures(self) -> dict:
        """The room's statistics for REST and metrics."""
        stats = self.stats
        return {
            "tick": self.tick, "time_s": self.latest.time_s, "frozen": self.frozen,
            "tick_ms_p50": stats.percentile_ms(50), "tick_ms_p99": stats.percentile_ms(99),
            "physics_hz_nominal": self.config.physics_hz,
            "physics_hz_achieved": stats.physics_hz_achieved,
            "physics_rate_ratio": stats.physics_rate_ratio,
            "active_nodes": stats.active_nodes, "regions": stats.regions,
            "cycles": stats.cycles, "dropped_debt": stats.dropped_debt,
            "engine_failures": stats.engine_failures, "errors": dict(stats.errors),
            "clients": self.client_figures(time.monotonic()),
        }  # fmt: skip

    def describe(self) -> dict:
        """The room as REST shows it (no secrets)."""
        return {
            "room": self.id, "source": self.source.summary or {"name": self.source.name},
            "nodes": self.node_count, "triangles": self.triangle_count,
            "settings": wire.object_to_dict(self.settings(), "settings"),
            "users": [{"user": u.user, "name": u.name, "role": u.role,
                       "connected": u.client is not None,
                       "grab_node": None if u.grab is None else u.grab.node}
                      for u in self.users.values()],
            "figures": self.figures(),
        }  # fmt: skip
