"""Session 33's in-process A/B of the assessor's kept states against a split advance (engine.md).

The core of docs/performance/ab_engine_room.py's room (12×6×12, five trainees dragging, the
assessor on), `RoomCore.step_physics(4)` per cycle, in blocks of 100 cycles alternating the
states kept (tissue.tick_states) and none kept (the advance split at each sample, as before);
prints the thread CPU per call, median and mean, of the cycles with a sample inside their
ticks and of the others. ``python docs/performance/ab_kept_states.py [blocks]``.
"""

import math
import sys
import time

import numpy as np

import wire
from rooms import RoomConfig, lattice_source
from rooms.assessment import SAMPLE_TICKS, Assessor
from rooms.core import RoomCore
from rooms.inputs import Joined, Requested
from tissue.tick_states import TickStates

SHAPE = (12, 6, 12)
GRABS = ((2, 2), (2, 9), (9, 2), (9, 9), (6, 6))
BLOCKS = int(sys.argv[1]) if len(sys.argv) > 1 else 40

core = RoomCore(lattice_source(SHAPE), RoomConfig())
core.assessor = Assessor(core)
rest = core.source.model.node_rest_position
nodes = [int(np.ravel_multi_index((x, SHAPE[1] - 1, z), SHAPE)) for x, z in GRABS]
for user, node in enumerate(nodes, 1):
    core.apply(Joined(0, user, f"u{user}", "trainee"))
    core.apply(Requested(0, user, wire.Grab(seq=1, node=node)))
modes = {"kept": TickStates(core.sim.model), "split": TickStates(core.sim.model, most=0)}
times: dict[tuple[str, bool], list[float]] = {(m, s): [] for m in modes for s in (True, False)}
count = 0
for block in range(BLOCKS):
    mode = "kept" if block % 2 == 0 else "split"
    core._kept, core._kept_model = modes[mode], core.sim.model
    for _ in range(100):
        count += 1
        for user, node in enumerate(nodes, 1):
            if (count + user) % 2 == 0:
                lift = 0.003 * (1 + 0.5 * math.sin(count / 10))
                target = (rest[node] + [0.0, lift, 0.0]).tolist()
                core.apply(Requested(core.tick, user, wire.Drag(seq=count + 2, target_m=target)))
        first = (core.tick // SAMPLE_TICKS + 1) * SAMPLE_TICKS
        inside = first < core.tick + 4
        start = time.thread_time()
        report = core.step_physics(4)
        spent = time.thread_time() - start
        core.commit_ticks(4, report)
        if block >= 2:
            times[mode, inside].append(spent)
for (mode, inside), spent in times.items():
    kind = "a sample inside" if inside else "no sample inside"
    median, mean = np.median(spent) * 1e6, np.mean(spent) * 1e6
    print(f"{mode:5} {kind:17} {len(spent):5} cycles  median {median:6.1f} µs  mean {mean:6.1f}")
