"""A recorded session played again (issue 19): a core restored from the nearest keyframe and
run forward over the recording's input log, each recorded state hash checked as it passes.

Pure, like :mod:`rooms.replay`: no clock, no I/O. A replay room (web) drives it at a speed;
re-scoring (rooms.assessment) attaches to each core it builds through ``on_core``. A mismatch is
kept (:attr:`Replayer.mismatch_tick`), never raised: the replay goes on and says so
(docs/decisions/recording.md).
"""

from __future__ import annotations

import bisect
from collections.abc import Callable

from . import checkpoint
from .config import RoomConfig
from .core import RoomCore
from .recording import Keyframe, Recording
from .sources import RoomSource

#: Most ticks one call of the core's advance takes: the engine refuses a call of more than
#: tissue.simulation.MAX_STEPS_PER_CALL steps (a stiff material's ticks take many), and the
#: state does not depend on how ticks are grouped (docs/decisions/room-core.md).
TICKS_PER_CALL = 100


def _nothing(_core: RoomCore) -> None:
    pass


class Replayer:
    """Plays ``recording`` on ``source`` with ``config`` (the room's own), from its start.

    ``on_core(core)`` is called with each core it builds (at the start and at every seek that
    restores a keyframe), before any input is applied to it. The core's outputs
    (``core.take_outputs()``) hold what :meth:`advance` applied; a :meth:`seek` drops them (a
    snapshot follows a seek). rooms.checkpoint.CheckpointError when a keyframe does not restore
    (another body, or restored to another state than it recorded).
    """

    def __init__(
        self,
        source: RoomSource,
        recording: Recording,
        config: RoomConfig,
        *,
        on_core: Callable[[RoomCore], None] = _nothing,
    ) -> None:
        self.source, self.recording, self.config = source, recording, config
        self.on_core = on_core
        self._keyframe_ticks = [k.tick for k in recording.keyframes]
        #: The last tick whose recorded hash matched (the start: its keyframe restored to the
        #: state it recorded).
        self.checked_tick = recording.start_tick
        #: The first tick whose recorded hash did not match; None: none so far.
        self.mismatch_tick: int | None = None
        self.core: RoomCore = self._restore(recording.keyframes[0])

    @property
    def tick(self) -> int:
        return self.core.tick

    @property
    def start_tick(self) -> int:
        return self.recording.start_tick

    @property
    def end_tick(self) -> int:
        return self.recording.end_tick

    @property
    def truncated(self) -> bool:
        """The recording was cut off (the server killed mid-session): it plays up to its last
        whole chunk."""
        return not self.recording.complete

    @property
    def at_end(self) -> bool:
        return self.core.tick >= self.end_tick or self._stuck

    def seek(self, tick: int) -> None:
        """The state at ``tick`` (every input of that tick applied): from here when ``tick`` is
        ahead and no keyframe lies between, else from the nearest keyframe at or before it.
        ValueError for a tick outside the recording."""
        if not self.start_tick <= tick <= self.end_tick:
            raise ValueError(
                f"tick {tick} is outside the recording: it holds ticks {self.start_tick} to"
                f" {self.end_tick}"
            )
        keyframe = self.recording.keyframes[bisect.bisect_right(self._keyframe_ticks, tick) - 1]
        if not keyframe.tick <= self.core.tick <= tick:
            self.core = self._restore(keyframe)
        self._play_to(tick)
        self.core.take_outputs()

    def advance(self, ticks: int) -> int:
        """Play ``ticks`` more ticks, or up to the end; the ticks played."""
        if ticks < 0:
            raise ValueError(f"ticks: expected >= 0, got {ticks}")
        start = self.core.tick
        self._play_to(min(start + ticks, self.end_tick))
        return self.core.tick - start

    # --- the play -------------------------------------------------------------------------------

    def _restore(self, keyframe: Keyframe) -> RoomCore:
        snapshot = checkpoint.decode(keyframe.blob)
        core = checkpoint.restore(self.source, self.config, snapshot)
        self._applied = keyframe.log_index
        marks = self.recording.hashes
        self._mark = bisect.bisect_left(marks, (keyframe.tick, keyframe.log_index))
        self._stuck = False
        self.checked_tick = max(self.checked_tick, keyframe.tick)
        self.on_core(core)
        return core

    def _play_to(self, target: int) -> None:
        """Apply the inputs and advance to ``target``, every input of it applied, checking each
        mark passed. A core frozen with no input left stays where it is (:attr:`at_end`)."""
        core, inputs = self.core, self.recording.inputs
        while True:
            while self._applied < len(inputs) and inputs[self._applied].tick == core.tick:
                self._check_marks()
                core.apply(inputs[self._applied])
                self._applied += 1
            self._check_marks()
            if core.tick >= target:
                return
            if self._applied < len(inputs) and inputs[self._applied].tick < core.tick:
                raise ValueError(f"input {self._applied} is for tick"
                                 f" {inputs[self._applied].tick}, before now")  # fmt: skip
            if core.frozen:
                if self._applied < len(inputs):
                    raise ValueError(f"input {self._applied} comes after a freeze no input lifts")
                self._stuck = True
                return
            stop = min(target, core.tick + TICKS_PER_CALL)
            if self._applied < len(inputs):
                stop = min(stop, inputs[self._applied].tick)
            if self._mark < len(self.recording.hashes):
                stop = min(stop, max(core.tick + 1, self.recording.hashes[self._mark].tick))
            core.advance(stop - core.tick)

    def _check_marks(self) -> None:
        """Check the marks at the core's tick and inputs applied; skip those it went past."""
        marks, core = self.recording.hashes, self.core
        here = (core.tick, self._applied)
        while self._mark < len(marks) and marks[self._mark][:2] <= here:
            mark = marks[self._mark]
            self._mark += 1
            if mark[:2] != here:
                continue
            if core.state_hash() == mark.state_hash:
                self.checked_tick = max(self.checked_tick, mark.tick)
            elif self.mismatch_tick is None or mark.tick < self.mismatch_tick:
                self.mismatch_tick = mark.tick
