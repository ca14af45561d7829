"""A room's physics thread: one call at a time handed from the event loop, its result an asyncio
future.

What ``loop.run_in_executor`` does for a room's calls at half its cost to the loop: no
``concurrent.futures`` future, work item or idle semaphore per call and no chained future, only
a queue's put and, from the thread, one ``call_soon_threadsafe`` (docs/performance/server.md,
"The physics handoff").
"""

from __future__ import annotations

import asyncio
import queue
import threading
from collections.abc import Callable
from typing import Any

_STOP = object()


class PhysicsWorker:
    """A thread that runs ``fn(argument)`` for :meth:`call`, in the order called."""

    def __init__(self, loop: asyncio.AbstractEventLoop, name: str) -> None:
        self.loop = loop
        self._calls: queue.SimpleQueue = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._work, name=name, daemon=True)
        self._thread.start()

    def call(
        self, fn: Callable[[Any], Any], argument: Any, then: Callable[[Any], Any] | None = None
    ) -> asyncio.Future:
        """The future of ``fn(argument)`` run in the thread (its exception, if it raises), or of
        ``then(fn(argument))`` when ``then`` is given: run on the loop in the callback that
        brings the result, a pass before a task awaiting the future would run. Cancelling the
        future does not stop a call that has begun, and skips ``then``."""
        future = self.loop.create_future()
        self._calls.put((future, fn, argument, then))
        return future

    async def close(self) -> None:
        """No more calls; returns once the thread has finished the ones it was given."""
        self._calls.put(_STOP)
        await asyncio.to_thread(self._thread.join)

    def _work(self) -> None:
        while (item := self._calls.get()) is not _STOP:
            future, fn, argument, then = item
            try:
                result, error = fn(argument), None
            except BaseException as raised:  # the loop's future carries it
                result, error = None, raised
            try:
                self.loop.call_soon_threadsafe(_settle, future, result, error, then)
            except RuntimeError:  # the loop is closed: no one waits for the result
                return


def _settle(
    future: asyncio.Future,
    result: Any,
    error: BaseException | None,
    then: Callable[[Any], Any] | None,
) -> None:
    if future.done():  # cancelled: its loop stopped waiting
        return
    if error is None and then is not None:
        try:
            result = then(result)
        except Exception as raised:
            error = raised
    if error is not None:
        future.set_exception(error)
    else:
        future.set_result(result)
