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
:class:`State` is a view of it. Where a running call is in keeping them is a
:class:`TickStatesCursor`, which the simulation holds.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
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


class TickStatesCursor:
    """Where a running Simulation.advance_ticks call is in keeping a :class:`TickStates`'
    states: the simulation's tick counts after which to keep one, and the next one due. The
    simulation holds one for good; between calls it keeps nothing."""

    def __init__(self) -> None:
        #: The states the running call keeps, or None.
        self.tick_states: TickStates | None = None
        #: The simulation's tick counts after which to keep a state, increasing.
        self.marks: list[int] = []
        #: The index (in :attr:`marks` and ``tick_states.states``) of the next one due.
        self.next = 0

    def start(self, keep: TickStates, node_count: int, tick: int, ticks: int) -> None:
        """A call of ``ticks`` ticks from the simulation's tick count ``tick``, on a model of
        ``node_count`` nodes, keeps ``keep``'s states (its offsets are ticks of that call)."""
        if not keep.offsets:
            return
        if keep.node_count != node_count:
            raise InvalidArgumentError("keep", "states of another model", "TickStates(model)")
        if keep.offsets[-1] > ticks:
            raise InvalidArgumentError("keep", keep.offsets, f"ticks of this call, 1 to {ticks}")
        self.tick_states, self.next = keep, 0
        self.marks = [tick + offset for offset in keep.offsets]

    def stop(self) -> None:
        """The call is over (or failed): nothing is kept until the next :meth:`start`."""
        self.tick_states, self.marks = None, []

    def due(self) -> int | None:
        """The tick count after which the next state is kept, or None."""
        return self.marks[self.next] if self.next < len(self.marks) else None

    def within(self, tick: int, ticks: int) -> list[int]:
        """The marks still due inside the ``ticks`` ticks from tick count ``tick`` (the one at
        their end excluded), as ticks from ``tick``."""
        end = tick + ticks
        return [m - tick for m in self.marks[self.next :] if m < end]

    def through(self, tick: int, state: State, tick_time: Callable[[int], float]) -> None:
        """The marks up to ``tick`` are done: the batches kept those before it, and ``state``,
        the live one, is the one at ``tick`` (after its settle check), kept here; each kept
        state's time is ``tick_time`` of its mark."""
        keep, marks = self.tick_states, self.marks
        while keep is not None and self.next < len(marks) and marks[self.next] <= tick:
            index = self.next
            if marks[index] == tick:
                keep.keep(index, state)
            keep.states[index].time = tick_time(marks[index])
            self.next += 1
