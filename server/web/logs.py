"""Log lines that cannot flood: one line per cause per interval, with how many were held back.

A room whose physics fails every cycle, or thousands of broken connections, once wrote a
traceback each (~150k lines, ~200 KiB/s: issue 16). A :class:`RateLimitedLog` writes a cause's
first occurrence with its traceback, then at most one line per ``interval_s`` for it, saying how
many occurrences it did not write since the last (docs/decisions/hardening.md).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

#: Default interval between two lines of one cause, s.
LOG_INTERVAL_S = 10.0
#: Causes remembered at most; past it the oldest is forgotten (a cause names a room or a
#: client's address, which an attacker can vary).
MAX_CAUSES = 1024


class RateLimitedLog:
    """A logger's lines, rate-limited by cause (module docstring)."""

    def __init__(
        self,
        logger: logging.Logger,
        interval_s: float = LOG_INTERVAL_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.logger, self.interval_s, self.clock = logger, interval_s, clock
        self._last: dict[str, float] = {}
        self._held: dict[str, int] = {}
        self._seen: set[str] = set()

    def log(self, level: int, cause: str, message: str, *args, error: BaseException | None = None):
        """Write ``message % args`` for ``cause`` unless one was written less than
        ``interval_s`` ago; ``error``'s traceback goes with the cause's first line only.
        Returns whether a line was written."""
        now = self.clock()
        last = self._last.get(cause)
        if last is not None and now - last < self.interval_s:
            self._held[cause] = self._held.get(cause, 0) + 1
            return False
        held = self._held.pop(cause, 0)
        if held and last is not None:
            message += f" ({held} more in the last {now - last:.0f} s)"
        first = cause not in self._seen
        if error is not None and not first:
            message += f": {type(error).__name__}: {error}"
        self._remember(cause, now)
        exc_info = (
            (type(error), error, error.__traceback__) if error is not None and first else None
        )
        self.logger.log(level, message, *args, exc_info=exc_info)
        return True

    def _remember(self, cause: str, now: float) -> None:
        self._last.pop(cause, None)
        self._last[cause] = now
        self._seen.add(cause)
        while len(self._last) > MAX_CAUSES:
            oldest = next(iter(self._last))
            del self._last[oldest]
            self._held.pop(oldest, None)
            self._seen.discard(oldest)


class RateLimitFilter(logging.Filter):
    """A :class:`logging.Filter` that lets one record per message template per interval pass,
    telling how many it held back: for loggers the server does not write itself (uvicorn's
    "Invalid HTTP request received." for every broken connection)."""

    def __init__(self, interval_s: float = LOG_INTERVAL_S, clock=time.monotonic) -> None:
        super().__init__()
        self.interval_s, self.clock = interval_s, clock
        self._last: dict[str, float] = {}
        self._held: dict[str, int] = {}

    def filter(self, record: logging.LogRecord) -> bool:
        cause, now = f"{record.name}:{record.msg}", self.clock()
        last = self._last.get(cause)
        if last is not None and now - last < self.interval_s:
            self._held[cause] = self._held.get(cause, 0) + 1
            return False
        held = self._held.pop(cause, 0)
        if held and last is not None:
            record.msg = f"{record.msg} ({held} more in the last {now - last:.0f} s)"
        if last is not None:
            record.exc_info = record.exc_text = None  # a traceback once per cause
        self._last[cause] = now
        if len(self._last) > MAX_CAUSES:
            del self._last[next(iter(self._last))]
        return True


def limit_server_logs(names: tuple[str, ...] = ("uvicorn.error", "softroom.web")) -> None:
    """Rate-limit the loggers ``names`` (once each, however often called)."""
    for name in names:
        logger = logging.getLogger(name)
        if not any(isinstance(f, RateLimitFilter) for f in logger.filters):
            logger.addFilter(RateLimitFilter())
