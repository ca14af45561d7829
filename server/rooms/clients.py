"""A connected client as the room sees it: identity, outbox, send state and rate limit.

The room writes into a client's outbox and never waits for a socket (websockets' ``broadcast``
trade-off, with the alternative its docs show: one bounded queue per client). The transport
adapter (:mod:`web.sender`) sets :attr:`Client.on_ready` to wake its writer, takes items from
the outbox and reports each one :meth:`Client.written`. No I/O and no clock of its own here: the
room's clock is injected. Backpressure:
* state frames: at most one waits in the outbox; while it waits, the room skips this client's
  sends, so the next delta coalesces everything since (it is relative to what the client holds);
* control messages: at most ``max_queue_messages`` wait; one sent with a ``key`` (a reaction
  force, the figures) replaces the one of that key still waiting, so what is sent every send or
  stats period holds one place in a slow watcher's queue, not one per period;
* a state frame waiting longer than ``stale_frame_s`` is replaced, with any other state frame
  behind the head, by one fresh snapshot after the control messages waiting (SPEC §1.6: "the
  server MAY send a fresh snapshot"); only if that snapshot too waits past ``too_slow_s``, or
  the control queue fills, is the client closed with 4007 ``too_slow``, saying why. The others
  never wait for it.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import wire
from wire import CLOSE_CODES

from .config import RoomConfig
from .delta import SendState
from .rates import Rates, Strikes


@dataclass(frozen=True)
class Close:
    """An outbox item: close the connection with ``code`` and ``reason``."""

    code: int
    reason: str


Clock = Callable[[], float]


def _nothing() -> None:
    pass


def _is_state_frame(item: str | bytes | Close) -> bool:
    return isinstance(item, bytes) and isinstance(wire.read_frame_header(item), wire.StateHeader)


class Client:
    """One connection of user ``user`` (``name``, ``role``) to a room; ``clock`` the room's."""

    def __init__(
        self,
        user: int,
        name: str,
        role: str,
        config: RoomConfig,
        node_count: int,
        threshold: float,
        *,
        clock: Clock,
        rates: Rates | None = None,
    ) -> None:
        self.user, self.name, self.role = user, name, role
        self.config = config
        self.clock = clock
        self.send_state = SendState(node_count, threshold, clock=clock)
        self.outbox: deque[str | bytes | Close] = deque()
        self.state_waiting_since: float | None = None
        #: Its waiting frames were replaced by a fresh snapshot (:meth:`refresh`), which has not
        #: been written yet: the next wait past a limit is the last.
        self.refreshed = False
        #: The person's request buckets (rooms.rates: a room passes those its last connection
        #: left; new ones by default).
        self.rates = rates if rates is not None else Rates(config, clock())
        self._keyed: dict[object, str] = {}  # the keyed text still waiting, by key
        self.rate_strikes = Strikes(config.rate_strikes, config.rate_strike_window_s)
        self.bad_frames = 0
        self.bytes_sent = 0
        self.frames_sent = 0
        self.frames_skipped = 0
        self.closed: Close | None = None
        #: Called when an item joins the outbox, and when the client is closed (the transport's
        #: writer and its receive loop wait on these).
        self.on_ready: Callable[[], None] = _nothing
        self.on_close: Callable[[], None] = _nothing
        self.joined_at = clock()

    # --- the room's side ------------------------------------------------------------------------

    @property
    def state_pending(self) -> bool:
        return self.state_waiting_since is not None

    @property
    def queue_depth(self) -> int:
        return len(self.outbox)

    def send_message(self, message: wire.Message) -> None:
        self.send_text(wire.encode_control(message))

    def allowed(self, message_type: str, now: float) -> str | None:
        """None if a ``message_type`` request may go on now, else the limit it is over."""
        return self.rates.over(message_type, now)

    def send_text(self, text: str, key: object = None) -> None:
        """Queue ``text``; with a ``key``, in place of the text of that key still waiting
        behind the head (the head may be being written)."""
        if self.closed:
            return
        if key is not None and self._replace(key, text):
            return
        if len(self.outbox) >= self.config.max_queue_messages:
            self.close("too_slow", f"too slow: {len(self.outbox)} messages waiting")
            return
        self.outbox.append(text)
        if key is not None:
            self._keyed[key] = text
        self.on_ready()

    def _replace(self, key: object, text: str) -> bool:
        waiting = self._keyed.get(key)
        if waiting is None or (self.outbox and self.outbox[0] is waiting):
            return False  # none waits, or it is the head, which may be being written
        for at in range(len(self.outbox) - 1, 0, -1):
            if self.outbox[at] is waiting:
                self.outbox[at] = text
                self._keyed[key] = text
                return True
        del self._keyed[key]
        return False

    def send_frame(self, frame: bytes, state: bool = True) -> None:
        if self.closed:
            return
        if state:
            self.state_waiting_since = self.clock()
        self.outbox.append(frame)
        self.on_ready()

    def too_slow(self, now: float) -> bool:
        """Whether a state frame has waited past ``too_slow_s``."""
        since = self.state_waiting_since
        return since is not None and now - since > self.config.too_slow_s

    def stale(self, now: float) -> bool:
        """Whether a state frame has waited past ``stale_frame_s`` and no fresh snapshot has
        replaced it yet (:meth:`refresh`)."""
        since = self.state_waiting_since
        return since is not None and not self.refreshed and now - since > self.config.stale_frame_s

    def refresh(self, snapshot: bytes) -> None:
        """Drop the state frames waiting behind the head (it may be being written) and queue
        ``snapshot`` after the control messages, which stay in their order; its wait starts
        now."""
        if self.closed:
            return
        head = self.outbox[0] if self.outbox else None
        self.outbox = deque(
            item for item in self.outbox if item is head or not _is_state_frame(item)
        )
        self.outbox.append(snapshot)
        self.state_waiting_since = self.clock()
        self.refreshed = True
        self.on_ready()

    def close(self, name: str, reason: str = "") -> None:
        """Close with the close code ``name`` (SPEC §9.2) once the messages before it are out;
        ``too_slow`` drops what waits (the client would never read it)."""
        if self.closed:
            return
        reason = reason.encode("utf-8")[:123].decode("utf-8", "ignore")  # RFC 6455: 125 bytes
        self.closed = Close(CLOSE_CODES[name], reason)
        if name == "too_slow":
            self.outbox.clear()
            self._keyed.clear()
            self.state_waiting_since = None
        self.outbox.append(self.closed)
        self.on_ready()
        self.on_close()

    # --- the transport's side -------------------------------------------------------------------

    def next_item(self) -> str | bytes | Close | None:
        """The head of the outbox (it stays there until :meth:`written`), or None."""
        return self.outbox[0] if self.outbox else None

    def written(self, item: str | bytes | Close) -> None:
        """The transport wrote ``item`` (the head of the outbox)."""
        if self.outbox and self.outbox[0] is item:
            self.outbox.popleft()
        if self._keyed and isinstance(item, str):
            for key, waiting in self._keyed.items():
                if waiting is item:
                    del self._keyed[key]  # sent: the next of its key queues anew
                    break
        if isinstance(item, bytes):
            self.bytes_sent += len(item)
            if self.state_waiting_since is not None and not any(
                isinstance(i, bytes) for i in self.outbox
            ):
                self.state_waiting_since = None
                self.refreshed = False
            self.frames_sent += 1
        elif isinstance(item, str):
            self.bytes_sent += len(item.encode("utf-8"))

    def written_all(self, items: Sequence[str | bytes | Close]) -> None:
        """The transport wrote ``items``, the head of the outbox in order: as :meth:`written`
        of each in turn, in one pass (web.sender writes a pass's at once)."""
        outbox, keyed, frames, size = self.outbox, self._keyed, 0, 0
        for item in items:
            if outbox and outbox[0] is item:
                outbox.popleft()
            if isinstance(item, bytes):
                frames += 1
                size += len(item)
            elif isinstance(item, str):
                size += len(item) if item.isascii() else len(item.encode("utf-8"))
                if keyed:
                    for key, waiting in keyed.items():
                        if waiting is item:
                            del keyed[key]  # sent: the next of its key queues anew
                            break
        self.bytes_sent += size
        if frames:
            self.frames_sent += frames
            if self.state_waiting_since is not None and not any(
                isinstance(i, bytes) for i in outbox
            ):
                self.state_waiting_since = None
                self.refreshed = False
