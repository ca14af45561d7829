"""A room's figures: tick time percentiles, achieved physics rate, bytes and errors.

Plain numbers, no Prometheus here: :mod:`web.metrics` reads them when scraped.
"""

from __future__ import annotations

from collections import Counter, deque

import numpy as np

#: Cycles kept for the tick time percentiles and the rate window.
WINDOW = 2000


class RoomStats:
    """Figures of one room's loop, kept over the last :data:`WINDOW` cycles; ``now`` s on the
    room's clock."""

    def __init__(self, physics_hz: float, now: float) -> None:
        self.physics_hz = float(physics_hz)
        self.tick_s: deque[float] = deque(maxlen=WINDOW)
        self._rate: deque[tuple[float, float]] = deque(maxlen=WINDOW)  # (wall s, sim s)
        self.started = now
        self.running_wall_s = 0.0  # unfrozen wall time, s
        self.simulated_s = 0.0
        self.cycles = 0
        self.dropped_debt = 0  # times the loop gave up catching up
        self.last_tick_s = 0.0
        self.active_nodes = 0
        self.regions = 0
        self.errors: Counter[str] = Counter()
        self.closes: Counter[int] = Counter()
        self.refreshes = 0  # slow clients' waiting frames replaced by a snapshot (rooms.clients)
        self.engine_failures = 0
        self._last_wall: float | None = None

    def record_cycle(self, wall_now: float, compute_s: float, simulated_s: float, report) -> None:
        """One advanced cycle: its compute wall time and the simulated time it covered."""
        self.cycles += 1
        self.tick_s.append(compute_s)
        self.last_tick_s = compute_s
        if self._last_wall is not None:
            self.running_wall_s += wall_now - self._last_wall
            self.simulated_s += simulated_s
        self._last_wall = wall_now
        self._rate.append((wall_now, self.simulated_s))
        if report is not None:
            self.active_nodes = int(report.active_nodes)
            self.regions = int(report.regions)

    def pause(self) -> None:
        """The clock stopped (frozen): the next cycle starts a new rate interval."""
        self._last_wall = None
        self._rate.clear()

    def percentile_ms(self, q: float) -> float:
        return float(np.percentile(self.tick_s, q) * 1e3) if self.tick_s else 0.0

    @property
    def physics_hz_achieved(self) -> float:
        """Simulated time over wall time in the window, times the nominal rate, Hz."""
        if len(self._rate) < 2:
            return 0.0
        (w0, s0), (w1, s1) = self._rate[0], self._rate[-1]
        return (s1 - s0) / (w1 - w0) * self.physics_hz if w1 > w0 else 0.0

    @property
    def physics_rate_ratio(self) -> float:
        """Since the room started (unfrozen time only): simulated / wall time."""
        return self.simulated_s / self.running_wall_s if self.running_wall_s > 0 else 0.0
