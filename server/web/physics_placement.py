"""Where a room's physics call runs: in line on the event loop, or handed to the room's thread.

The thread lets the kernels run beside the loop, but a hand-off waits: for the thread to get a
core and the interpreter lock, for the lock again after each kernel, and for the loop's passes
to pick the result up: short on a quiet server, but while a class joined another room those
waits were most of a small room's late frames (docs/performance/abuse.md, "The joins, session
34"). So a call runs in line when it costs less
than a hand-off does anyway (``inline_s``), or when the room's hand-offs have been slow and the
call is small (``slow_call_s``), within a budget of the loop's time that all of a process's rooms
share, so that many rooms' calls cannot take the loop (docs/decisions/physics-placement.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: A call expected to take less than this, s, runs in line (web.settings.Settings.inline_physics_s).
INLINE_PHYSICS_S = 1e-4
#: A room's hand-offs waiting longer than this, s, on average, are slow
#: (web.settings.Settings.slow_handoff_s).
SLOW_HANDOFF_S = 4e-3
#: While its hand-offs are slow, a room's call expected to take less than this, s, runs in line
#: (web.settings.Settings.inline_when_slow_s).
INLINE_WHEN_SLOW_S = 3e-3
#: The share of the loop's time that calls run in line because hand-offs are slow may take,
#: over all of a process's rooms (web.settings.Settings.inline_share).
INLINE_SHARE = 0.25
#: Weight of the latest measure in a running cost or wait.
WEIGHT = 0.25
#: While a room runs in line because its hand-offs are slow, one call in this many seconds still
#: goes to the thread to measure them; each slow one doubles the interval, up to
#: ``PROBE_MAX_S``, a fast one resets it.
PROBE_S = 0.25
PROBE_MAX_S = 2.0


@dataclass(frozen=True)
class PlacementLimits:
    """A process's limits on physics in line (the module docstring; web.settings)."""

    inline_s: float = INLINE_PHYSICS_S
    slow_handoff_s: float = SLOW_HANDOFF_S
    slow_call_s: float = INLINE_WHEN_SLOW_S
    share: float = INLINE_SHARE

    def __post_init__(self) -> None:
        for name in ("inline_s", "slow_handoff_s", "slow_call_s"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name}: expected seconds >= 0, got {getattr(self, name)!r}")
        if not 0 <= self.share <= 1:
            raise ValueError(f"share: expected a fraction of the loop's time, got {self.share!r}")


class InlineBudget:
    """The loop's time for calls in line because hand-offs are slow: a token bucket filled at
    ``share`` seconds a second, holding at most one second's worth."""

    def __init__(self, share: float) -> None:
        self.share = share
        self.tokens_s = share
        self._at: float | None = None

    def take(self, cost_s: float, now: float) -> bool:
        """Whether a call expected to cost ``cost_s`` may run in line at ``now``; taken if so."""
        if self._at is not None:
            self.tokens_s = min(self.share, self.tokens_s + (now - self._at) * self.share)
        self._at = now
        if cost_s > self.tokens_s:
            return False
        self.tokens_s -= cost_s
        return True

    def refund(self, expected_s: float, cost_s: float) -> None:
        """A call taken at ``expected_s`` cost ``cost_s``: the difference back (or owed)."""
        self.tokens_s = min(self.share, self.tokens_s + expected_s - cost_s)


class Placement:
    """One room's calls: their CPU per tick, how long its hand-offs wait, and so where the next
    call runs (:meth:`in_line`). Told each call's outcome by :meth:`ran_in_line` or
    :meth:`ran_in_thread`. Clocks are the caller's (seconds)."""

    def __init__(self, limits: PlacementLimits, budget: InlineBudget) -> None:
        self.limits = limits
        self.budget = budget
        #: CPU seconds a tick, from the calls' own thread CPU time (not their wall time, which
        #: the waits inflate); unknown until the first call (in the thread) is measured.
        self.per_tick_s = math.inf
        #: The running mean of the hand-offs' waits, s: a call's time from the loop's hand-off
        #: to its result back on the loop, less its CPU.
        self.handoff_s = 0.0
        self._probe_s = PROBE_S
        self._next_probe: float = -math.inf
        self._taken: float | None = None  # what the call in line was expected to cost

    @property
    def slow(self) -> bool:
        return self.handoff_s > self.limits.slow_handoff_s

    def in_line(self, ticks: int, now: float) -> bool:
        """Whether a call of ``ticks`` ticks at ``now`` runs in line."""
        self._taken = None
        expected = ticks * self.per_tick_s
        if expected < self.limits.inline_s:
            return True
        if not (self.limits.share and self.slow) or expected >= self.limits.slow_call_s:
            return False
        if now >= self._next_probe:  # this one measures the hand-offs again
            return False
        if not self.budget.take(expected, now):
            return False
        self._taken = expected
        return True

    def ran_in_line(self, ticks: int, cpu_s: float) -> None:
        self._cost(ticks, cpu_s)
        if self._taken is not None:
            self.budget.refund(self._taken, cpu_s)
            self._taken = None

    def ran_in_thread(self, ticks: int, cpu_s: float, waited_s: float, now: float) -> None:
        """A call handed off at some time, its result back on the loop ``waited_s`` later
        than its CPU time alone would have been (at ``now``)."""
        self._cost(ticks, cpu_s)
        waited_s = max(waited_s, 0.0)
        if self.slow and waited_s > self.limits.slow_handoff_s:  # slow still: probe less often
            self._probe_s = min(2 * self._probe_s, PROBE_MAX_S)
        else:
            self._probe_s = PROBE_S
        self._next_probe = now + self._probe_s
        self.handoff_s += WEIGHT * (waited_s - self.handoff_s)

    def _cost(self, ticks: int, cpu_s: float) -> None:
        per_tick = cpu_s / ticks
        if math.isinf(self.per_tick_s):
            self.per_tick_s = per_tick
        else:
            self.per_tick_s += WEIGHT * (per_tick - self.per_tick_s)
