"""The cyclic garbage collector in a long-running server: what the start made is kept out of
its passes.

A full collection walks every object the collector tracks. After its start (the engine's
compiled kernels, the app, its rooms restored) a server holds about 230,000 of them, which live
as long as the process; the burst of garbage a class's connections leave behind set off a full
collection that held the event loop for a third of a second under load, a stall every room
on the server felt (docs/performance/abuse.md, the joins). ``gc.freeze`` moves every object
there is to a permanent generation that no collection walks; collected first, so no garbage is
kept.
"""

from __future__ import annotations

import gc


def freeze_startup_heap() -> int:
    """Collect, then freeze what is left out of every later collection; returns how many objects
    are frozen. Call it once the server has started, before it serves."""
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()
