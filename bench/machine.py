"""What a benchmark ran on: CPU, cores, load, versions, and numba's threading setup.

Every figure in a benchmark JSON is only meaningful next to this (docs/design.md §5): the targets
are
set for a 2-core machine, and numba's threading layer and thread count change the parallel
kernels' times by up to 45× when another process holds a core (tissue.parallelism).
"""

from __future__ import annotations

import os
import platform
import sys


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo, else platform.processor()."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as cpuinfo:
            for line in cpuinfo:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def usable_cores() -> int:
    """Cores this process may run on (its affinity mask), else os.cpu_count()."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def load_average() -> list[float] | None:
    """The 1, 5 and 15 minute load averages, or None where the OS has none."""
    try:
        return [round(value, 2) for value in os.getloadavg()]
    except OSError:
        return None


def machine_info() -> dict:
    """A JSON-ready description of this machine and the numerical stack."""
    import numba
    import numpy as np

    from tissue import parallelism

    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "usable_cores": usable_cores(),
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "numba": numba.__version__,
        "threading_layer": parallelism.threading_layer(),
        "threading_layer_env": os.environ.get("NUMBA_THREADING_LAYER"),
        "numba_threads": parallelism.thread_count(),
        "parallel_min_nodes": parallelism.PARALLEL_MIN_NODES,
        "load_average": load_average(),
    }
