"""The cyclic garbage collector in a long-running server: what the start made is kept out of
its passes, and the server, not an allocation, decides when the oldest generation is collected.

A full collection walks every object the collector tracks, and most of a server's are what
its start made (the engine's compiled kernels, the app, its rooms restored), which live as long
as the process: a class's connections set off full collections that held the event loop, a
stall every room on the server felt (docs/performance/abuse.md, the joins). ``gc.freeze`` moves
every object there is to a permanent generation that no collection walks; collected first, so
no garbage is kept. What a connection made is freed as it ends, by reference counting, not left
to a full collection (docs/decisions/connections-freed.md).

CPython 3.11 (Modules/gcmodule.c) collects the oldest generation once the objects promoted into
it since the last full collection reach a quarter of those that one left. After the freeze that
left few, so a class's live objects met the rule at once and each burst paid a full walk of
them while they were still alive. Here the rule is the server's: a full collection is due at
the same growth (and at least ``min_objects``), and it waits for the moment the walk is cheap,
when half the memory the growth took has been freed again (the class has left), or ``wait_s``
at most (docs/decisions/full-collections.md).
"""

from __future__ import annotations

import asyncio
import gc
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

#: The oldest generation's threshold while the server schedules its collections: CPython
#: counts young collections against it (a C int), so none of its own full collections comes.
NEVER = 2**31 - 1
OLDEST = 2


def freeze_startup_heap() -> int:
    """Collect, then freeze what is left out of every later collection; returns how many objects
    are frozen. Call it once the server has started, before it serves."""
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()


@dataclass(frozen=True)
class FullCollectionPolicy:
    """When the server collects the oldest generation (web.settings: full_collection_*).

    check_s: how often the loop looks. growth, min_objects: a full collection is due once the
    oldest generation has grown by this fraction of what the last one left, and by at least
    this many objects. wait_s: the longest a due collection waits for half the memory that
    growth took to be freed."""

    check_s: float = 1.0
    growth: float = 0.25
    min_objects: int = 50_000
    wait_s: float = 30.0

    def __post_init__(self) -> None:
        if not (self.check_s > 0 and self.growth > 0 and self.min_objects >= 0
                and self.wait_s >= 0):  # fmt: skip
            raise ValueError(f"full collections: expected check_s > 0, growth > 0, "
                             f"min_objects >= 0 and wait_s >= 0, got {self}")  # fmt: skip


def oldest_generation_size() -> int:
    return len(gc.get_objects(generation=OLDEST))


class FullCollections:
    """The server's schedule for the oldest generation's collections, once it takes them over.

    ``check`` (every ``policy.check_s`` on the loop, from ``run``) reads the allocator's blocks
    in use (``sys.getallocatedblocks``, a walk of its pools, not of the objects) and counts the
    oldest generation (a walk of its list, not of the objects' references) only after as many
    young collections as CPython's own threshold counts, or once the blocks have grown by
    ``min_objects`` from their least since the last count. A due collection follows the blocks,
    which fall as a burst's objects are freed (each object holds at least one); once they have
    fallen by half its growth, the oldest generation is counted again: if half the growth has
    gone, it runs when what is left is still growth enough (garbage, or objects that stay), else
    it is no longer due."""

    def __init__(self, policy: FullCollectionPolicy,
                 clock: Callable[[], float] = time.monotonic) -> None:  # fmt: skip
        self.policy = policy
        self.clock = clock
        self.collections = 0
        self._saved: tuple[int, ...] | None = None
        self._young_per_look = gc.get_threshold()[OLDEST]
        self._due_since: float | None = None
        self._growth = self._peak_growth = self._blocks_peak = 0
        self._measure()

    def _measure(self) -> None:
        """What the oldest generation holds now, the measure of its growth."""
        self._left = oldest_generation_size()
        self._looked_at = gc.get_count()[OLDEST]
        self._blocks_looked_at = sys.getallocatedblocks()

    def take_over(self) -> None:
        """From now on only ``check`` collects the oldest generation."""
        if self._saved is None:
            self._saved = gc.get_threshold()
            self._young_per_look = self._saved[OLDEST]
            gc.set_threshold(self._saved[0], self._saved[1], NEVER)
        self._measure()

    def give_back(self) -> None:
        """CPython's own thresholds again."""
        if self._saved is not None:
            gc.set_threshold(*self._saved)
            self._saved = None

    @property
    def due(self) -> bool:
        return self._due_since is not None

    def check(self) -> bool:
        """Collect the oldest generation if it is due and its moment has come; whether it did."""
        blocks = sys.getallocatedblocks()
        if self._due_since is None:
            young = gc.get_count()[OLDEST]  # young collections since the last full one
            self._blocks_looked_at = min(self._blocks_looked_at, blocks)  # growth from the least
            grown = blocks - self._blocks_looked_at >= self.policy.min_objects
            if not grown and young - self._looked_at < self._young_per_look:
                return False
            self._looked_at, self._blocks_looked_at = young, blocks
            growth = oldest_generation_size() - self._left
            if not self._grown(growth):
                return False
            self._due_since, self._blocks_peak = self.clock(), blocks
            self._growth = self._peak_growth = growth
        self._blocks_peak = max(self._blocks_peak, blocks)
        waited = self.clock() - self._due_since >= self.policy.wait_s
        if not (waited or self._blocks_peak - blocks >= self._growth / 2):
            return False
        if not waited:  # the blocks say half may have gone: the count says whether it did
            growth = oldest_generation_size() - self._left
            if growth > self._peak_growth / 2:  # not the class leaving: follow on from here
                self._peak_growth = self._growth = max(self._peak_growth, growth)
                self._blocks_peak = blocks
                return False
            if not self._grown(growth):
                # What is left is little: the burst was freed by reference counting, and a
                # collection now would walk what stays to free little.
                self._due_since = None
                self._looked_at, self._blocks_looked_at = gc.get_count()[OLDEST], blocks
                return False
        gc.collect()
        self.collections += 1
        self._due_since = None
        self._measure()
        return True

    def _grown(self, growth: int) -> bool:
        return growth >= max(self.policy.min_objects, self.policy.growth * self._left)

    async def run(self) -> None:
        """``check`` every ``policy.check_s`` until cancelled."""
        while True:
            await asyncio.sleep(self.policy.check_s)
            self.check()
