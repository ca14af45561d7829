"""Session 35's physics calls of a room (engine.md, "The physics call's Python"), A/B.

A 12×6×12 lattice room (864 nodes, 18 neighbours, the room's defaults: depth 5, 1 kHz physics,
30 Hz sends, a loop woken only for its sends and inputs, ticks_per_wake 40) of 5 trainees,
each holding a top-face node and sending a drag and a ping at 30 Hz (the load tool's
trainee, loadtest.client), driven in line as web.room_loop drives it (plan_cycle, physics,
send_due, finish_cycle, wait_after) with a fake clock that jumps to each wake and to each
request's arrival. So per send period the physics makes the calls the server's thread makes:
a catch-up call (~28 ticks) and the share call (5-6 ticks, the share quantised after them).

Prints one JSON line of thread CPU time per call kind, medians and means over the calls after
a warm-up: ``catch_up`` and ``share`` (Room.physics), their ticks, and ``per_period_us``, the
physics thread's CPU per send period (mean of every call × calls per period). With
``--gil``, also what of it holds the GIL: time inside the numba kernels compiled with
``nogil=True`` is measured by a wrapper on each such dispatcher (its own cost, a few hundred
ns a call, counted as GIL-held) and subtracted. ``--profile N``: cProfile (thread clock) of
the physics calls, top N. Run with either tree's venv or PYTHONPATH at a baseline worktree,
alternating (helper-common.md).
"""

import cProfile
import json
import pstats
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests" / "rooms"))
from driver import FakeClock, drain, join, request

from rooms import Room, RoomConfig, lattice_source

SHAPE = (12, 6, 12)
GRABS = ((2, 2), (2, 9), (9, 2), (9, 9), (6, 6))
DRAG_HZ = 30.0
args = sys.argv[1:]
PROFILE = GIL = 0
if "--profile" in args:
    at = args.index("--profile")
    PROFILE = int(args[at + 1])
    del args[at : at + 2]
if "--gil" in args:
    GIL = 1
    args.remove("--gil")
PERIODS = int(args[0]) if args else 600
WARM_PERIODS = 60

clock = FakeClock()
room = Room("r1", lattice_source(SHAPE), RoomConfig(), clock=clock)
rest = room.source.model.node_rest_position
nodes = [int(np.ravel_multi_index((x, SHAPE[1] - 1, z), SHAPE)) for x, z in GRABS]
clients = [join(room, f"u{i}") for i in range(5)]
for client, node in zip(clients, nodes, strict=True):
    request(room, client, "grab", node=node)

# --- the GIL-free time: each nogil dispatcher wrapped (--gil) ---------------------------------
kernel_s = [0.0]


def _wrap_nogil_kernels() -> int:
    import numba.core.registry

    wrapped = 0
    for name, module in list(sys.modules.items()):
        if not (name.startswith(("tissue.", "rooms.")) and module):
            continue
        for attr, value in list(vars(module).items()):
            options = getattr(value, "targetoptions", None)
            if not isinstance(value, numba.core.registry.CPUDispatcher) or not options:
                continue
            if not options.get("nogil"):
                continue

            def timed(*a, _k=value):
                start = time.thread_time()
                try:
                    return _k(*a)
                finally:
                    kernel_s[0] += time.thread_time() - start

            setattr(module, attr, timed)
            wrapped += 1
    return wrapped


bare_physics = room.physics
profiler = cProfile.Profile(time.thread_time) if PROFILE else None
calls: list[tuple[bool, int, float, float]] = []  # (share, ticks, cpu s, in kernels s)
measuring = [False]


def timed_physics(plan):
    kernel_s[0] = 0.0
    start = time.thread_time()
    if profiler is not None and measuring[0]:
        result = profiler.runcall(bare_physics, plan)
    else:
        result = bare_physics(plan)
    spent = time.thread_time() - start
    if measuring[0] and plan.ticks:
        calls.append((plan.share, plan.ticks, spent, kernel_s[0]))
    return result


room.physics = timed_physics
woken = [False]
room.on_input = lambda: woken.__setitem__(0, True)
period = 1.0 / DRAG_HZ
next_drag = [clock.now + 0.0011 + i * period / 5 for i in range(5)]
seq = [100] * 5


def arrive(i: int) -> None:
    seq[i] += 2
    target = rest[nodes[i]] + [0.0, 0.003 * (1 + 0.5 * np.sin(seq[i] / 20)), 0.0]
    request(room, clients[i], "drag", seq=seq[i], target_m=target.tolist())
    request(room, clients[i], "ping", seq=seq[i] + 1, time_s=clock.now)
    next_drag[i] += period


def wake() -> None:
    """One turn of web.room_loop._run, then the fake clock to the next wake."""
    plan = room.plan_cycle(clock.now)
    physics = room.physics(plan)
    room.send_due(plan, clock.now)
    delay = room.finish_cycle(plan, physics, clock.now)
    for client in clients:
        for item in drain(client):
            frame = getattr(item, "frame_seq", None)
            if frame is not None:
                room.submit(client, __import__("wire").Ack(seq=1, frame=frame))
    wait, on_input = room.wait_after(delay)
    until = clock.now + wait
    woken[0] = False
    while True:
        i = int(np.argmin(next_drag))
        if next_drag[i] >= until or (on_input and woken[0]):
            break
        clock.now = max(clock.now, next_drag[i])
        arrive(i)
    if not (on_input and woken[0]):
        clock.now = max(clock.now, until)


for _ in range(20):  # the grabs applied
    wake()
if GIL:
    WRAPPED = _wrap_nogil_kernels()
start_time = clock.now
while clock.now < start_time + WARM_PERIODS / room.config.send_hz:
    wake()
measuring[0] = True
start_time = clock.now
while clock.now < start_time + PERIODS / room.config.send_hz:
    wake()
periods = (clock.now - start_time) * room.config.send_hz
if profiler is not None:
    pstats.Stats(profiler).sort_stats("tottime").print_stats(PROFILE)
    pstats.Stats(profiler).sort_stats("cumulative").print_stats(PROFILE)


def figures(rows):
    spent = np.array([r[2] for r in rows])
    inside = np.array([r[3] for r in rows])
    ticks = np.array([r[1] for r in rows])
    out = {
        "calls": len(rows),
        "ticks": float(np.median(ticks)),
        "us": float(np.median(spent)) * 1e6,
        "mean_us": float(np.mean(spent)) * 1e6,
    }
    if GIL:
        out["gil_us"] = float(np.median(spent - inside)) * 1e6
        out["gil_mean_us"] = float(np.mean(spent - inside)) * 1e6
    return out


share = [c for c in calls if c[0]]
catch_up = [c for c in calls if not c[0]]
result = {
    "tree": str(Path(sys.modules["tissue"].__file__).parents[2]),
    "active": int(room.core.active_nodes),
    "periods": round(periods, 1),
    "catch_up": figures(catch_up),
    "share": figures(share),
    "per_period_us": sum(c[2] for c in calls) / periods * 1e6,
    # The same on either tree, bit for bit: the room's state and its assessment.
    "hash": room.core.state_hash(),
    "assessment": __import__("hashlib")
    .sha256(json.dumps(room.core.assessor.result(), sort_keys=True, default=str).encode())
    .hexdigest()[:16],
}
if GIL:
    result["gil_per_period_us"] = sum(c[2] - c[3] for c in calls) / periods * 1e6
    result["nogil_kernels_wrapped"] = WRAPPED
print(json.dumps(result))
