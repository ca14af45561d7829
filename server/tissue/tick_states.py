"""The states a call of Simulation.advance_ticks passed through at chosen ticks (issue 22).

A room samples its tissue every few ticks (rooms.assessment) and used to split its advance at
each sample to read the live state there. A :class:`TickStates` asked for ticks inside the call
(:meth:`TickStates.want`) is filled with the state after each of them instead: inside the
stepping kernel where the stepper can (``keeps_states``: the banded whole body), else by a
copy at a batch boundary the simulation puts there, so the call is split only for steppers
that cannot (docs/decisions/states-kept-in-the-batch.md). A kept state's positions and
velocities are bit for bit the live state's at its tick, its relaxation forces too for a model
that has them (others never change theirs from zero; tests/tissue/test_tick_states.py).

The buffers are made once, for at most :attr:`TickStates.capacity` states, never per call: one
(M, 2, N, 3) float64 array, each kept state's position and velocity (a kernel writes it); each
:class:`State` is a view of it.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import pairwise

import numpy as np

from .errors import InvalidArgumentError
from .model import Model, State

#: Most bytes one kept state may take: a whole state's copy grows with the body where the split
#: of the advance it replaces does not, so a larger body's caller splits instead (capacity 0;
#: docs/decisions/states-kept-in-the-batch.md).
MAX_KEPT_STATE_BYTES = 256 * 1024
#: Most states one call keeps (its caller splits a call that would need more): the samples of a
#: call of RoomConfig.ticks_per_wake's ticks; the room holds them for good.
MAX_KEPT_STATES = 4


class TickStates:
    """The states after chosen ticks of the next advance_ticks call (module docstring)."""

    def __init__(self, model: Model, most: int = MAX_KEPT_STATES) -> None:
        self.node_count = model.node_count
        self.spring_count = model.spring_count
        self.relaxation = bool(model.has_relaxation)
        size = 48 * self.node_count + (8 * self.spring_count if self.relaxation else 0)
        #: How many states it keeps at most (0: the body is too large to keep one).
        self.capacity = max(0, int(most)) if size <= MAX_KEPT_STATE_BYTES else 0
        #: (M, 2, N, 3) float64: each kept state's position and velocity (a kernel writes it).
        self.buffer = np.zeros((self.capacity, 2, self.node_count, 3))
        unrelaxed = np.zeros(self.spring_count)  # never written: a model without relaxation
        self.states = [
            State(self.buffer[i, 0], self.buffer[i, 1],
                  np.zeros(self.spring_count) if self.relaxation else unrelaxed)
            for i in range(self.capacity)
        ]  # fmt: skip
        #: The ticks wanted, counted from the call's start, increasing, each >= 1.
        self.offsets: list[int] = []

    def want(self, offsets: Sequence[int]) -> None:
        """Keep the state after each tick of ``offsets`` (from the call's start, increasing,
        each >= 1; the call checks they are within it) in :attr:`states`, in that order."""
        offsets = [int(o) for o in offsets]
        if any(o < 1 for o in offsets) or any(b <= a for a, b in pairwise(offsets)):
            raise InvalidArgumentError("offsets", offsets, "increasing ticks, each at least 1")
        if len(offsets) > self.capacity:
            raise InvalidArgumentError("offsets", len(offsets), f"at most {self.capacity}")
        self.offsets = offsets

    def fits(self, model: Model) -> bool:
        """Whether its states are of ``model``'s shape and kind."""
        shape = (model.node_count, model.spring_count, bool(model.has_relaxation))
        return shape == (self.node_count, self.spring_count, self.relaxation)

    def keep(self, index: int, state: State) -> None:
        """Copy ``state`` (the live one, at the tick of ``offsets[index]``) into its slot."""
        kept = self.states[index]
        np.copyto(kept.node_position, state.node_position)
        np.copyto(kept.node_velocity, state.node_velocity)
        if self.relaxation:
            np.copyto(kept.spring_relaxation_force, state.spring_relaxation_force)
        kept.time = state.time
