"""The C heap's settings for a server that writes large frames all the time (glibc only).

Every send allocates and frees a large frame per client; glibc's defaults hand the freed top of
the heap back to the system after each send and fault it back in page by page at the next, so
the server keeps it, at the cost of up to TRIM_THRESHOLD_BYTES of freed heap held by the process
(docs/decisions/heap-retention.md; the figures: docs/performance/server.md, "The C heap").
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging

log = logging.getLogger("softroom.web")

#: glibc's mallopt parameters (malloc.h).
_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_THRESHOLD = -1, -2, -3
#: Free heap kept at the top before it is returned to the system, bytes.
TRIM_THRESHOLD_BYTES = 512 << 20
#: Extra heap asked for each time it grows, bytes.
TOP_PAD_BYTES = 64 << 20
#: Allocations from this size on get their own mapping (a fixed value: glibc otherwise moves it
#: with the sizes it sees), bytes; frames stay below it, in the heap.
MMAP_THRESHOLD_BYTES = 4 << 20


def keep_freed_heap() -> bool:
    """Set the parameters above; False (and nothing changed) where the C library is not glibc."""
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name) if name else None
        mallopt = libc.mallopt if libc is not None else None
    except (OSError, AttributeError):
        mallopt = None
    if mallopt is None:
        log.info("no mallopt in the C library: the heap keeps its defaults")
        return False
    return all(
        mallopt(parameter, value) == 1
        for parameter, value in (
            (_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES),
            (_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES),
            (_M_TOP_PAD, TOP_PAD_BYTES),
        )
    )
