"""The TCP door: connection caps, request-head and body deadlines, the join deadline.

uvicorn's h11 protocol times out nothing before a connection's first response: a client that
sends half a request head holds its connection, and a few thousand of them locked every new
client out (issue 16). Here uvicorn's own protocols are subclassed, not replaced:

* :class:`GuardedH11Protocol` refuses a connection past ``max_connections`` in all or
  ``max_connections_per_ip`` from one address (503, closed at once), closes one whose request
  head is not complete ``http_head_timeout_s`` after it was accepted or after its last
  response, and one whose body is not complete ``http_body_timeout_s`` after its head.
* A connection's first bytes (its request head) are not handled until its turn
  (web.accept_pace), so a burst of handshakes cannot hold the loop.
* :class:`GuardedWebSocketProtocol` aborts a socket that has not joined ``join_timeout_s`` +
  ``ws_close_timeout_s`` after the TCP accept (SPEC §1.5: the join deadline runs from the
  connection, not from the app's accept; the close of 4002 waited 10 s for a client that never
  answers it). A joined client's close keeps uvicorn's 10 s: a busy client may answer late.

:class:`ConnectionGuard` holds the counts, keyed by transport: counted in at the accept, out when
the protocol that owns the connection then (h11's, or the WebSocket one after an upgrade) loses
it.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import h11
from uvicorn.protocols.http.h11_impl import H11Protocol
from uvicorn.protocols.websockets.websockets_sansio_impl import WebSocketsSansIOProtocol

from .accept_pace import AcceptPace
from .frame_reader import FrameReading
from .frame_writer import FrameWriting
from .settings import Settings

_BUSY = (
    b"HTTP/1.1 503 Service Unavailable\r\ncontent-type: text/plain\r\nconnection: close\r\n"
    b"retry-after: 5\r\ncontent-length: %d\r\n\r\n%s"
)


@dataclass
class _Entry:
    ip: str
    accepted_at: float
    peer: tuple
    joined: bool = False


@dataclass
class ConnectionGuard:
    """Every open TCP connection of a server, by transport, with its address and accept time."""

    settings: Settings
    clock: Callable[[], float] = time.monotonic
    #: New connections read at the loop's pace (web.accept_pace); None: each read at once.
    pace: AcceptPace | None = None
    _open: dict[asyncio.BaseTransport, _Entry] = field(default_factory=dict)
    _by_peer: dict[tuple, asyncio.BaseTransport] = field(default_factory=dict)
    _per_ip: dict[str, int] = field(default_factory=dict)

    def admit(self, transport) -> str | None:
        """Count ``transport`` in, or say why not (it is then not counted)."""
        peer = transport.get_extra_info("peername")
        ip = str(peer[0]) if isinstance(peer, tuple) and peer else "?"
        if len(self._open) >= self.settings.max_connections:
            return f"the server holds its limit of {self.settings.max_connections} connections"
        if self._per_ip.get(ip, 0) >= self.settings.max_connections_per_ip:
            limit = self.settings.max_connections_per_ip
            return f"this address holds its limit of {limit} connections"
        self._open[transport] = _Entry(
            ip, self.clock(), peer[:2] if isinstance(peer, tuple) else ()
        )
        self._per_ip[ip] = self._per_ip.get(ip, 0) + 1
        if isinstance(peer, tuple):
            self._by_peer[peer[:2]] = transport
        return None

    def release(self, transport) -> None:
        """``transport``'s connection is lost (a transport not counted in is ignored)."""
        entry = self._open.pop(transport, None)
        if entry is None:
            return
        self._per_ip[entry.ip] -= 1
        if not self._per_ip[entry.ip]:
            del self._per_ip[entry.ip]
        if self._by_peer.get(entry.peer) is transport:
            del self._by_peer[entry.peer]

    def accepted_at(self, peer) -> float | None:
        """When the connection from ``peer`` (an ASGI scope's ``client``) was accepted."""
        entry = self._entry(peer)
        return None if entry is None else entry.accepted_at

    def mark_joined(self, peer) -> None:
        """The connection from ``peer`` joined a room: its join deadline no longer applies."""
        entry = self._entry(peer)
        if entry is not None:
            entry.joined = True

    def joined(self, transport) -> bool:
        entry = self._open.get(transport)
        return entry is None or entry.joined

    @property
    def open_count(self) -> int:
        return len(self._open)

    def _entry(self, peer) -> _Entry | None:
        transport = self._by_peer.get(tuple(peer)[:2]) if peer else None
        return None if transport is None else self._open.get(transport)


class GuardedH11Protocol(H11Protocol):
    """uvicorn's h11 protocol with the guard's caps and deadlines (module docstring)."""

    guard: ConnectionGuard  # set by :func:`protocols`

    _head_timer: asyncio.TimerHandle | None = None
    _body_timer: asyncio.TimerHandle | None = None

    def connection_made(self, transport) -> None:
        self._head_timer = self._body_timer = None
        self._upgraded = False
        refused = self.guard.admit(transport)
        super().connection_made(transport)
        if refused is not None:
            body = refused.encode()
            transport.write(_BUSY % (len(body), body))
            transport.close()
            return
        if self.guard.pace is not None:
            self.guard.pace.attach(self.loop)
            self._paced = False
        self._arm_head()

    #: Whether this connection's first bytes have had their turn (web.accept_pace).
    _paced = True
    _held = b""

    def data_received(self, data: bytes) -> None:
        if not self._paced:
            # Its first bytes are handled at the loop's pace, not its first read: a client
            # let read before it sent anything (a class connecting at once, its heads sent
            # later together) would otherwise have its head and upgrade in one pass with all
            # the others (docs/decisions/accept-pace.md).
            self._paced = True
            assert self.guard.pace is not None
            if not self.guard.pace.arrive(self, self._take_turn, self.loop.time()):
                self._held = data
                self.transport.pause_reading()  # the rest waits in the kernel for its turn
                return
        super().data_received(data)
        if self._upgraded or self.transport.is_closing():
            return
        state = self.conn.their_state
        if state is h11.IDLE:  # waiting for a head: after keep-alive's first byte too
            if self._head_timer is None:
                self._arm_head()
            return
        self._cancel("_head_timer")
        if state is h11.SEND_BODY and self._body_timer is None:
            self._body_timer = self.loop.call_later(
                self.guard.settings.http_body_timeout_s, self._timed_out
            )
        elif state is not h11.SEND_BODY:
            self._cancel("_body_timer")

    def _take_turn(self) -> None:
        """This connection's turn (web.accept_pace): its first bytes handled, the rest read."""
        data, self._held = self._held, b""
        if not self.transport.is_closing():
            self.transport.resume_reading()
            self.data_received(data)

    def on_response_complete(self) -> None:
        self._cancel("_body_timer")
        super().on_response_complete()  # arms keep-alive's timer, cancelled by the next byte

    def handle_websocket_upgrade(self, event) -> None:
        self._upgraded = True
        self._cancel("_head_timer")
        self._cancel("_body_timer")
        super().handle_websocket_upgrade(event)

    def connection_lost(self, exc) -> None:
        self._cancel("_head_timer")
        self._cancel("_body_timer")
        if self.guard.pace is not None:
            self.guard.pace.forget(self)
        if not self._upgraded:  # else the WebSocket protocol owns the connection now
            self.guard.release(self.transport)
        super().connection_lost(exc)

    def _arm_head(self) -> None:
        self._head_timer = self.loop.call_later(
            self.guard.settings.http_head_timeout_s, self._timed_out
        )

    def _timed_out(self) -> None:
        self._head_timer = self._body_timer = None
        if not self._upgraded:
            self.transport.abort()  # a slow client gets no answer: it would not read it

    def _cancel(self, name: str) -> None:
        timer = getattr(self, name, None)
        if timer is not None:
            timer.cancel()
            setattr(self, name, None)


class GuardedWebSocketProtocol(WebSocketsSansIOProtocol):
    """uvicorn's default WebSocket protocol (sans-I/O) with the join deadline."""

    guard: ConnectionGuard  # set by :func:`protocols`

    def connection_made(self, transport) -> None:
        super().connection_made(transport)
        settings = self.guard.settings
        peer = transport.get_extra_info("peername")
        accepted = self.guard.accepted_at(peer) if isinstance(peer, tuple) else None
        start = self.guard.clock() if accepted is None else accepted
        deadline = start + settings.join_timeout_s + settings.ws_close_timeout_s
        # At least one close timeout from now: a late upgrade is still told 4002 first.
        delay = max(settings.ws_close_timeout_s, deadline - self.guard.clock())
        self._join_timer = self.loop.call_later(delay, self._join_deadline, transport)

    def _join_deadline(self, transport) -> None:
        if not self.guard.joined(transport) and not transport.is_closing():
            transport.abort()

    def connection_lost(self, exc) -> None:
        timer = getattr(self, "_join_timer", None)
        if timer is not None:
            timer.cancel()
        self.guard.release(self.transport)
        super().connection_lost(exc)
        _unhook_scope(self)


def _unhook_scope(protocol) -> None:
    """Drop the connection's scope extensions bound to its ``protocol`` (web.frame_reader's,
    web.frame_writer's), now useless: the scope held the protocol that holds the scope, so a
    class's connections were freed only by a full collection, which stalled the event loop
    (docs/decisions/connections-freed.md)."""
    extensions = getattr(protocol, "scope", {}).get("extensions") or {}
    for key in [k for k, v in extensions.items() if getattr(v, "__self__", None) is protocol]:
        del extensions[key]


def protocols(guard: ConnectionGuard) -> dict[str, type]:
    """uvicorn.Config's ``http`` and ``ws`` protocol classes bound to ``guard``."""
    http = type("GuardedH11", (GuardedH11Protocol,), {"guard": guard})
    ws = type("GuardedWebSocket", (FrameReading, FrameWriting, GuardedWebSocketProtocol),
              {"guard": guard, "read_ahead_bytes": guard.settings.ws_read_ahead_bytes,
               "close_grace_s": guard.settings.ws_close_timeout_s})  # fmt: skip
    return {"http": http, "ws": ws}
