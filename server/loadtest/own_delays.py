"""What delays the load generator's own reads, held off where it can be and measured where not.

Two things in the load generator's process make it read a frame the server wrote on time later
than it arrived, and so count the drag it reflects as late (docs/performance/capacity.md, "The
load generator's own delays"):

* its garbage collector: a collection of the oldest generation walks every object the process
  holds, and no client reads while it runs. After the joins, what the process holds lives to the
  end of the run: :class:`QuietCollector` freezes it (``gc.freeze``, out of every later
  collection's walk) and makes the young collections rarer; :class:`CollectorPauses` times the
  collections that are left;
* its waits for a CPU: on a machine shared with the server, the time the process was ready to
  run and waited (:func:`runqueue_wait_s`, the scheduler's own count).
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable

#: Allocations (less frees) between two young collections while a run measures, instead of
#: CPython's 700: a run's young objects (frames, messages, samples) are short-lived or kept to
#: the end, so collecting them rarely frees as much and pauses less often (capacity.md).
GEN0_THRESHOLD = 50_000


class QuietCollector:
    """From :meth:`start` to :meth:`stop`: what the process held at the start frozen out of
    the collector's walks and the young generation collected every ``gen0`` allocations; then
    the collector as it was."""

    def __init__(self, gen0: int = GEN0_THRESHOLD) -> None:
        if gen0 < 1:
            raise ValueError(f"gen0: expected an allocation count >= 1, got {gen0!r}")
        self.gen0 = gen0
        self._saved: tuple[int, int, int] | None = None

    def start(self) -> None:
        if self._saved is not None:
            return
        self._saved = gc.get_threshold()
        gc.collect()  # what is garbage now is not frozen with the rest
        gc.freeze()
        gc.set_threshold(self.gen0, self._saved[1], self._saved[2])

    def stop(self) -> None:
        if self._saved is None:
            return
        gc.set_threshold(*self._saved)
        gc.unfreeze()
        self._saved = None


class CollectorPauses:
    """Each collection's duration (s) and generation from :meth:`start` to :meth:`stop`, timed
    on ``clock`` by the collector's own callbacks (``gc.callbacks``)."""

    def __init__(self, clock: Callable[[], float] = time.perf_counter) -> None:
        self.clock = clock
        self.pauses: list[tuple[int, float]] = []  # (generation, seconds)
        self._began: float | None = None

    def start(self) -> None:
        if self._callback not in gc.callbacks:
            gc.callbacks.append(self._callback)

    def stop(self) -> None:
        if self._callback in gc.callbacks:
            gc.callbacks.remove(self._callback)

    def _callback(self, phase: str, info: dict) -> None:
        if phase == "start":
            self._began = self.clock()
        elif self._began is not None:
            self.pauses.append((int(info["generation"]), self.clock() - self._began))
            self._began = None

    def figures(self) -> dict:
        """The collections' count, their total and longest pause (s), and the count of each
        generation's."""
        seconds = [s for _, s in self.pauses]
        return {
            "collections": len(seconds),
            "pause_total_s": sum(seconds),
            "pause_max_s": max(seconds, default=0.0),
            "by_generation": [sum(g == k for g, _ in self.pauses) for k in range(3)],
        }


def runqueue_wait_s(path: str = "/proc/thread-self/schedstat") -> float | None:
    """How long the calling thread has waited, ready, for a CPU since it started, s (Linux's
    schedstat, second field, ns); None where the kernel does not say."""
    try:
        with open(path) as stat:
            return int(stat.read().split()[1]) / 1e9
    except (OSError, IndexError, ValueError):
        return None
