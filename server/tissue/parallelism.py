"""When the engine runs its full-body kernels in parallel, and on which threading layer.

On this project's 2-core machines the OpenMP layer's spinning workers made parallel loops
10–45× slower whenever another process held the second core, as the server's event loop does
(the figures: docs/performance/engine.md). So the engine:

* uses the ``workqueue`` layer unless the user chose one (NUMBA_THREADING_LAYER), which parks
  idle workers instead of spinning;
* runs a loop in parallel only from PARALLEL_MIN_NODES nodes and with more than one thread
  (below that serial was never slower);
* otherwise runs the serial kernel (the propagation region update is serial).
"""

from __future__ import annotations

import os

import numba

#: Smallest node count for which a full-body loop is split across threads.
PARALLEL_MIN_NODES = int(os.environ.get("SOFTROOM_PARALLEL_MIN_NODES", "250000"))

if "NUMBA_THREADING_LAYER" not in os.environ:
    numba.config.THREADING_LAYER = "workqueue"


def thread_count() -> int:
    """The number of threads numba's parallel loops use."""
    return int(numba.get_num_threads())


def use_parallel(node_count: int) -> bool:
    """Whether a full-body loop over ``node_count`` nodes should run on the parallel kernel."""
    return node_count >= PARALLEL_MIN_NODES and thread_count() > 1


def threading_layer() -> str:
    """The layer numba chose, or the configured one if no parallel loop has run yet."""
    try:
        return str(numba.threading_layer())
    except ValueError:
        return str(numba.config.THREADING_LAYER)
