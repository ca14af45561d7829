"""How long a thread may hold the interpreter lock while another waits for it, while the server
serves (issue 16 finding 5, the ``joins`` abuse).

A room's physics runs on its own thread (web.room_loop, web.physics_worker), and its kernels
release the lock: the thread takes it again when a call reaches it, after each kernel, and as it
hands its result back. While the event loop's thread runs Python without a pause (a class
joining: its handshakes, welcomes and ends) and the joins' credential reads run on the default
executor's threads, each of those takes waits until the holder drops the lock, which CPython
asks of it only after its switch interval (5 ms by default). A 12x6x12 room's call of 2 ms of
CPU took 20-60 ms on its thread so, and the send waiting for it went out that much late
(docs/performance/abuse.md, the joins, session 34). While the server serves, the interval is
``switch_interval_s``; the interpreter's own comes back when it stops.
"""

from __future__ import annotations

import sys

#: The longest interval the setting may ask (CPython's default is 5 ms).
MAX_SWITCH_INTERVAL_S = 0.1


class SwitchInterval:
    """The interpreter's switch interval set to ``seconds`` from :meth:`take_over` until
    :meth:`give_back`; 0 leaves the interpreter's own."""

    def __init__(self, seconds: float) -> None:
        if not 0 <= seconds <= MAX_SWITCH_INTERVAL_S:  # NaN too
            raise ValueError(f"switch interval: expected 0 (the interpreter's own) or seconds "
                             f"up to {MAX_SWITCH_INTERVAL_S:g}, got {seconds!r}")  # fmt: skip
        self.seconds = float(seconds)
        self._saved: float | None = None

    def take_over(self) -> None:
        if self.seconds and self._saved is None:
            self._saved = sys.getswitchinterval()
            sys.setswitchinterval(self.seconds)

    def give_back(self) -> None:
        if self._saved is not None:
            sys.setswitchinterval(self._saved)
            self._saved = None
