"""A room's figures: tick time percentiles, achieved physics rate, bytes and errors.

Plain numbers, no Prometheus here: :mod:`web.metrics` reads them when scraped.
"""

from __future__ import annotations

from collections import Counter, deque
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from tissue.simulation import StepReport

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
        self._report: StepReport | None = None  # the last cycle's: read when a figure is
        self.errors: Counter[str] = Counter()
        self.closes: Counter[int] = Counter()
        self.refreshes = 0  # slow clients' waiting frames replaced by a snapshot (rooms.clients)
        self.engine_failures = 0
        self._last_wall: float | None = None

    def record_cycle(
        self, wall_now: float, compute_s: float, simulated_s: float, report: StepReport | None
    ) -> None:
        """One advanced cycle: its compute wall time and the simulated time it covered. Every
        cycle, and most figures are read once a second or never: what can wait for a read does
        (docs/performance/room-cost.md, "Figures, session 35")."""
        self.cycles += 1
        self.tick_s.append(compute_s)
        last = self._last_wall
        if last is not None:
            self.running_wall_s += wall_now - last
            self.simulated_s += simulated_s
        self._last_wall = wall_now
        self._rate.append((wall_now, self.simulated_s))
        if report is not None:
            self._report = report

    @property
    def last_tick_s(self) -> float:
        """The last cycle's compute wall time, s."""
        return self.tick_s[-1] if self.tick_s else 0.0

    @property
    def active_nodes(self) -> int:
        """Nodes the last cycle simulated."""
        return 0 if self._report is None else int(self._report.active_nodes)

    @property
    def regions(self) -> int:
        """Deformation regions among them."""
        return 0 if self._report is None else int(self._report.regions)

    def pause(self) -> None:
        """The clock stopped (frozen): the next cycle starts a new rate interval."""
        self._last_wall = None
        self._rate.clear()

    def percentiles_ms(self, *qs: float) -> tuple[float, ...]:
        """The cycle compute time's percentiles ``qs`` over the window, ms (0 before a cycle):
        one copy of the window for them all (a read's cost is the copy and the partition)."""
        if not self.tick_s:
            return tuple(0.0 for _ in qs)
        window = np.fromiter(self.tick_s, float, len(self.tick_s))
        return tuple(float(p) * 1e3 for p in np.percentile(window, qs))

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
