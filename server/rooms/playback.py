"""A replay's playback clock: paused, playing or ended, at a speed, over a recorded tick span.

Pure and clock-free (the room's clock is passed in as ``now``): the replay room
(:mod:`rooms.replay_room`) asks it, at each cycle boundary, what the cycle does
(:meth:`Playback.step`: a seek to run, or how many ticks to advance), and tells it what the
replayer reached. Playing
keeps an anchor (a wall time and the tick it showed), so the tick to show at ``now`` is
``anchor_tick + (now - anchor_now) * physics_hz * speed`` whatever the cycles' lengths: a
fractional speed spreads its ticks evenly over the cycles and never drifts
(docs/decisions/replay-room.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .schedule import CATCH_UP_CYCLES

#: The speeds a replay plays at (SPEC §6: ``replay_speed``; the codec checks the same range).
MIN_SPEED = 0.25
MAX_SPEED = 8.0

PAUSED, PLAYING, ENDED = "paused", "playing", "ended"

#: Rounding slack when wall seconds become ticks (4 ms x 1000 Hz is 3.9999999999999996).
_EPSILON = 1e-6


@dataclass(frozen=True)
class Step:
    """What one cycle does: restore the recording at ``seek`` (None: no seek), else advance
    ``ticks`` (0: nothing moves)."""

    seek: int | None = None
    ticks: int = 0


class Playback:
    """The playback of a recording from ``start_tick`` to ``end_tick`` (module docstring).

    ``cycle_ticks``: ticks one cycle advances at 1x (RoomConfig.ticks_per_cycle); a late cycle
    advances up to CATCH_UP_CYCLES cycles' worth, and one more than ``max_lag_s`` behind drops
    the debt (the replay then runs slower than asked, as a late live room does).
    """

    def __init__(
        self,
        start_tick: int,
        end_tick: int,
        *,
        physics_hz: float,
        cycle_ticks: int,
        now: float,
        max_lag_s: float = 0.25,
    ) -> None:
        if not 0 <= start_tick <= end_tick:
            raise ValueError(f"ticks: expected 0 <= start <= end, got {start_tick}..{end_tick}")
        if physics_hz <= 0 or cycle_ticks < 1 or max_lag_s < 0:
            raise ValueError("physics_hz and cycle_ticks must be positive, max_lag_s >= 0")
        self.start_tick, self.end_tick = start_tick, end_tick
        self.physics_hz, self.cycle_ticks, self.max_lag_s = physics_hz, cycle_ticks, max_lag_s
        #: The tick the replayer is at (after the last cycle).
        self.tick = start_tick
        self.speed = 1.0
        self.state = ENDED if start_tick == end_tick else PAUSED
        #: A seek asked for and not yet run (a later one replaces it: scrubbing coalesces).
        self.pending_seek: int | None = None
        #: Ticks dropped because the replayer could not keep up (the room's figures show it).
        self.dropped_ticks = 0
        self._anchor = (now, start_tick)

    # --- controls (at a cycle boundary) --------------------------------------------------------

    @property
    def playing(self) -> bool:
        return self.state == PLAYING

    @property
    def shown_tick(self) -> int:
        """The tick the watchers will be at once the pending seek is done."""
        return self.tick if self.pending_seek is None else self.pending_seek

    def play(self, now: float) -> None:
        """Play from where it is; from the start when it has ended (as a video player does)."""
        if self.state == ENDED:
            if self.start_tick == self.end_tick:
                return
            self.seek(self.start_tick, now)
        self.state = PLAYING
        self._anchor = (now, self.shown_tick)

    def pause(self, now: float) -> None:
        if self.state == PLAYING:
            self.state = PAUSED

    def seek(self, tick: int, now: float) -> None:
        """Show ``tick`` next; ValueError outside the recording (the request's ``bad_value``)."""
        if not self.start_tick <= tick <= self.end_tick:
            raise ValueError(
                f"tick {tick} is outside the recording: it has ticks {self.start_tick} to "
                f"{self.end_tick}"
            )
        self.pending_seek = tick
        if self.state == ENDED and tick < self.end_tick:
            self.state = PAUSED
        self._anchor = (now, tick)

    def set_speed(self, speed: float, now: float) -> None:
        """Play at ``speed`` x from the tick showing now; ValueError outside [0.25, 8]."""
        if not MIN_SPEED <= speed <= MAX_SPEED:
            raise ValueError(f"speed {speed!r}: expected {MIN_SPEED:g} to {MAX_SPEED:g}")
        if self.state == PLAYING and self.pending_seek is None:
            self._anchor = (now, self._target(now))
        self.speed = float(speed)

    # --- the cycle -----------------------------------------------------------------------------

    @property
    def max_ticks(self) -> int:
        """The most ticks one cycle advances at this speed."""
        return max(1, math.ceil(self.cycle_ticks * self.speed * CATCH_UP_CYCLES))

    def step(self, now: float) -> Step:
        """What the cycle that starts at ``now`` does; the pending seek is taken by it."""
        if self.pending_seek is not None:
            seek, self.pending_seek = self.pending_seek, None
            return Step(seek=seek)
        if self.state != PLAYING:
            return Step()
        due = min(self._target(now), self.end_tick) - self.tick
        if due > self.max_ticks:
            behind_s = (due - self.max_ticks) / (self.physics_hz * self.speed)
            if behind_s > self.max_lag_s:  # drop the debt: play on from here, not catch up
                self.dropped_ticks += due - self.max_ticks
                self._anchor = (now, self.tick + self.max_ticks)
            due = self.max_ticks
        return Step(ticks=max(due, 0))

    def reached(self, tick: int, now: float, *, seeked: bool = False, stuck: bool = False) -> None:
        """The replayer is at ``tick`` at ``now``; after a seek, playing goes on from now (the
        time the seek took is not owed). ``stuck``: it can go no further (a recording that
        ends frozen short of its end tick): the playback has ended there."""
        self.tick = tick
        if seeked and self.pending_seek is None:
            self._anchor = (now, tick)
        if (tick >= self.end_tick or stuck) and self.pending_seek is None:
            self.state = ENDED

    def _target(self, now: float) -> int:
        anchor_now, anchor_tick = self._anchor
        elapsed = max(now - anchor_now, 0.0) * self.physics_hz * self.speed
        return anchor_tick + math.floor(elapsed + _EPSILON)
