"""Which ticks of a call run as one batch, and what happens between batches.

Simulation.advance_ticks must give, bit for bit, what one call per tick gives. So the time is a
tick count times the tick (not a float sum), and everything done between batches falls on a
tick boundary that does not depend on the grouping: a settle check at the end of the first tick
at or past its due time, an adaptive-depth update at the start of every DEPTH_UPDATE_TICKS-th
tick, a new energy budget at the start of the first tick after the loads changed. The ticks
between two such boundaries run as one batch.
"""

from __future__ import annotations

from .depth import FixedDepth
from .lifecycle import SETTLE_CHECK_INTERVAL, WHOLE_BODY_SETTLE_CHECK_INTERVAL
from .report import StepReport
from .steppers import BodyForceStepper

#: Ticks between adaptive-depth updates in advance_ticks, counted from the tick clock's start
#: so that the schedule does not depend on how the ticks are grouped into calls.
DEPTH_UPDATE_TICKS = 4


class TickSchedule:
    """The schedule's part of Simulation (a mixin over the simulation's clock and lifecycle)."""

    _tick_s: float | None
    _tick_origin: float
    _ticks: int

    def _use_tick_clock(self, tick_s: float) -> None:
        if self._tick_s != tick_s:
            self._tick_s = tick_s
            self._tick_origin = self.state.time
            self._ticks = 0

    def _tick_time(self, ticks: int) -> float:
        return self._tick_origin + ticks * self._tick_s

    def _ticks_without_checks(self, most: int) -> int:
        """How many of the next ``most`` ticks can run as one batch: up to the first tick
        that ends with a settle check or starts with an adaptive-depth update."""
        span = most
        if not isinstance(self.depth_policy, FixedDepth):
            span = min(span, DEPTH_UPDATE_TICKS - self._ticks % DEPTH_UPDATE_TICKS)
        if self._order.size and self._lingering_count():
            for tick in range(1, span):
                if self._tick_time(self._ticks + tick) >= self._next_settle_check:
                    return tick
        return span

    def _prepare_batch(self) -> None:
        """What a batch needs first: the current topology and, if the loads changed, a new
        energy budget (a body force is evaluated for it)."""
        self._refresh_topology()
        load_changed = self.contacts.load_version != self._load_seen
        if self._body_force is not None and (load_changed or not self._body_force_seen):
            self._apply_body_force()  # its first evaluation is a load change too
        if self.contacts.load_version != self._load_seen:
            self._load_seen = self.contacts.load_version
            self._reset_budget()

    def _run_ticks(self, ticks: int, steps: int, dt: float) -> StepReport:
        report = StepReport(dt=dt)
        if self._order.size and isinstance(self._stepper, BodyForceStepper):
            # A body force evaluated between the steps: the guard judges each step on its own
            # (its budget does not follow the force's work over a tick).
            self._run_guarded(ticks * steps, 1, dt, report)
        elif self._order.size:
            self._run_guarded(ticks, steps, dt, report)
        if self._tick_s is None:
            self.state.time += steps * dt
        else:
            self._ticks += ticks
            self.state.time = self._tick_time(self._ticks)
        self.total_steps += ticks * steps
        if (
            self._order.size
            and self._lingering_count()
            and self.state.time >= self._next_settle_check
        ):
            interval = WHOLE_BODY_SETTLE_CHECK_INTERVAL if self._banded else SETTLE_CHECK_INTERVAL
            self._next_settle_check = self.state.time + interval
            self._let_settled_go()
        report.steps = ticks * steps * (1 if report.fell_back else self._substep_factor)
        report.active_nodes = int(self._order.size)
        report.regions = self._region_count()
        report.substep_factor = self._substep_factor
        return report
