"""The one thread that writes the database, in batched transactions (issue 18 item 1).

Callers hand it work as ``fn(connection) -> result`` and get a :class:`concurrent.futures.Future`
(``asyncio.wrap_future`` on the event loop): nothing on the event loop or the physics thread
waits for a disk. What queued while a transaction ran goes into the next one, so a burst of
small writes costs one commit. A batch that fails is retried one write at a time, so one bad
write (a full disk, a broken row) fails alone and the others still land.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any

from sqlalchemy import Connection, Engine

log = logging.getLogger("softroom.store")

Write = Callable[[Connection], Any]
#: Most writes committed in one transaction.
MAX_BATCH = 256


class WriterClosedError(RuntimeError):
    """The writer was closed before the write was taken."""


class Writer:
    """Writes to ``engine`` on its own thread until :meth:`close`."""

    def __init__(self, engine: Engine, name: str = "softroom-store") -> None:
        self.engine = engine
        self._queue: queue.Queue[tuple[Write, Future] | None] = queue.Queue()
        self._closed = False
        self.batches = 0
        self.failures = 0
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, write: Write) -> Future:
        future: Future = Future()
        if self._closed:
            future.set_exception(WriterClosedError("the store is closed"))
            return future
        self._queue.put((write, future))
        return future

    def flush(self, timeout: float | None = None) -> None:
        """Wait until everything submitted before this call is committed (or has failed)."""
        self.submit(lambda _connection: None).result(timeout)

    def close(self, timeout: float | None = 30.0) -> None:
        """Commit what is queued, then stop the thread."""
        if self._closed:
            return
        self._closed = True
        self._queue.put(None)
        self._thread.join(timeout)

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            batch: list[tuple[Write, Future]] = []
            stop = item is None
            if item is not None:
                batch.append(item)
            while not stop and len(batch) < MAX_BATCH:
                try:
                    item = self._queue.get_nowait()
                except queue.Empty:
                    break
                if item is None:
                    stop = True
                else:
                    batch.append(item)
            if batch:
                self._commit(batch)
            if stop:
                return

    def _commit(self, batch: list[tuple[Write, Future]]) -> None:
        live = [(write, future) for write, future in batch if future.set_running_or_notify_cancel()]
        try:
            with self.engine.begin() as connection:
                results = [write(connection) for write, _ in live]
        except Exception as error:
            if len(live) == 1:
                self._fail(live[0][1], error)
                return
            for write, future in live:  # isolate the failing write
                try:
                    with self.engine.begin() as connection:
                        future.set_result(write(connection))
                except Exception as error:
                    self._fail(future, error)
            return
        self.batches += 1
        for (_, future), result in zip(live, results, strict=True):
            future.set_result(result)

    def _fail(self, future: Future, error: Exception) -> None:
        self.failures += 1
        log.warning("store: a write failed: %s", error)
        future.set_exception(error)
