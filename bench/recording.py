"""``softroom bench recording``: what recording a session costs (issue 19).

A room on ``organ`` with ``trainees`` trainees, each holding a node of its own and dragging it
along a slow loop at a browser's rate (60 drags a second), its cycles run in line on a fake clock
as fast as this machine runs them, ``seconds`` of room time a run. Runs alternate without and
with recording (web.recordings' SessionRecorders on a real store in a temporary directory: the
recorder at every cycle boundary, the chunks encoded and written on the store's writer thread,
as the server does), ``pairs`` pairs, the order flipped every other pair. Reported:
* the physics rate of each run (room seconds per wall second) and the ratio with/without per
  pair: median and range (on a machine other processes load, wall time drifts by more than
  what is measured: hence also)
* the CPU time of each recorded run's threads (time.thread_time): the loop's on the recorder
  (drain, captures) and the writer's (hashes, encoding, SQLite), as shares of the loop's CPU
  time on the cycles themselves (the physics: the room's physics rate falls by the loop's
  share when the loop's thread is the bottleneck);
* the recording's bytes per hour of room time: inputs (their drag targets on the room's 1 µm
  grid, rooms.inputs.on_micrometre_grid), keyframes (their mean after the first, at rest, per
  keyframe interval), hashes apart;
* the time a seek takes at its worst (just before a keyframe: the one before restored, a whole
  keyframe interval replayed) and the replay's rate.
Writes ``DIR/recording.json``. Figures and what they mean: docs/performance/recording.md.
"""

from __future__ import annotations

import json
import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import wire
from rooms import Admission, Room, RoomConfig, phantom_source
from rooms.clients import Client
from rooms.replayer import Replayer
from store import Store
from store import recordings as stored
from web.recordings import SessionRecorders, load_recording
from web.room_bodies import phantom_spec
from web.settings import Settings

from .machine import machine_info

DRAG_HZ = 60.0
#: How far each trainee lifts its node, and the loop it drags it around, m.
LIFT_M, LOOP_M = 0.01, 0.005


class _Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def _grab_nodes(room: Room, count: int) -> list[int]:
    """``count`` free nodes on top of the body, spread along its longest horizontal axis."""
    model = room.source.model
    rest, free = model.node_rest_position, ~np.asarray(model.node_fixed, dtype=bool)
    axis = int(np.argmax(np.ptp(rest[:, [0, 2]], axis=0))) * 2
    low, high = rest[:, axis].min(), rest[:, axis].max()
    nodes = []
    for k in range(count):
        lo = low + (high - low) * (k + 0.25) / count
        hi = low + (high - low) * (k + 0.75) / count
        band = np.flatnonzero(free & (rest[:, axis] >= lo) & (rest[:, axis] <= hi))
        nodes.append(int(band[np.argmax(rest[band, 1])]))
    return nodes


def _join(room: Room, name: str) -> Client:
    join = wire.Join(seq=1, room=room.id, role="trainee", credentials="bench",
                     protocol=max(wire.SUPPORTED_VERSIONS), client=name)  # fmt: skip
    return room.join(join, Admission(name, f"bench:{name}", "trainee"))


def _drain(clients: list[Client]) -> None:
    for client in clients:
        while (item := client.next_item()) is not None:
            client.written(item)


def _run(organ: str, seconds: float, trainees: int, sessions: SessionRecorders | None) -> dict:
    """One run; its physics rate, and its session's id when recorded."""
    clock = _Clock()
    room = Room("bench", phantom_source(organ), RoomConfig(), clock=clock)
    session = None
    if sessions is not None:
        session = sessions.start(room, source=phantom_spec(organ), material=None, options={})
    clients = [_join(room, f"t{k}") for k in range(trainees)]
    nodes = _grab_nodes(room, trainees)
    rest = room.source.model.node_rest_position
    for seq, (client, node) in enumerate(zip(clients, nodes, strict=True), start=1):
        room.submit(client, wire.Grab(seq=seq, node=node))
    every = max(1, round(room.config.cycle_hz / DRAG_HZ))
    cycles, seq = 0, 100
    end_tick = round(seconds * room.config.physics_hz)
    cycles_cpu = recorder_cpu = 0.0
    writer_start = sessions.writer.submit(lambda _c: time.thread_time()) if sessions else None
    started = time.perf_counter()
    while room.core.tick < end_tick:
        for k, (client, node) in enumerate(zip(clients, nodes, strict=True)):
            if (cycles + k) % every == 0:
                phase = 2 * math.pi * room.core.time_s / 4.0 + k
                offset = [LOOP_M * math.cos(phase), LIFT_M, LOOP_M * math.sin(phase)]
                seq += 1
                target = tuple(float(v) for v in rest[node] + offset)
                room.submit(client, wire.Drag(seq=seq, target_m=target))
        before = time.thread_time()
        clock.now += room.run_cycle()
        between = time.thread_time()
        if sessions is not None:
            sessions.boundary(room)
        recorder_cpu += time.thread_time() - between
        cycles_cpu += between - before
        _drain(clients)
        cycles += 1
    wall = time.perf_counter() - started
    run = {"rate": room.core.time_s / wall, "session": session, "room": room,
           "cycles_cpu_s": cycles_cpu}  # fmt: skip
    if sessions is not None and writer_start is not None:
        before = time.thread_time()
        sessions.finish(room)
        recorder_cpu += time.thread_time() - before
        writer_cpu = sessions.writer.submit(lambda _c: time.thread_time()).result()
        run["recorder_cpu_s"] = recorder_cpu
        run["writer_cpu_s"] = writer_cpu - writer_start.result()
    return run


def _sizes(store: Store, session_id: str, seconds: float, settings: Settings) -> dict:
    """Bytes per hour of room time, by part."""
    with store.database.engine.connect() as connection:
        parts = stored.recording_bytes(connection, session_id)
        _, recording = stored.load_recording(connection, session_id)
    keyframes = [len(k.blob) for k in recording.keyframes]
    moving = keyframes[1:] or keyframes  # the first is at rest
    per_hour = {
        "inputs": parts["inputs"] * 3600.0 / seconds,
        "keyframes": statistics.mean(moving) * 3600.0 / settings.record_keyframe_interval_s,
        "hashes": parts["hashes"] / len(recording.marks) * 3600.0 / settings.record_hash_interval_s,
    }
    per_hour["total"] = per_hour["inputs"] + per_hour["keyframes"] + per_hour["hashes"]
    return {"bytes_per_hour": per_hour, "keyframe_bytes": keyframes}


def _seek(store: Store, session_id: str, room: Room) -> dict:
    """The worst seek: just before the last keyframe (the one before it restored, a keyframe
    interval replayed), timed; and the replay's rate over it."""
    with store.database.engine.connect() as connection:
        _, recording = load_recording(connection, session_id)
    replayer = Replayer(room.source, recording, room.config)
    if len(recording.keyframes) < 2:
        return {}
    before = recording.keyframes[-2]
    target = recording.keyframes[-1].tick - 1
    started = time.perf_counter()
    replayer.seek(target)
    took = time.perf_counter() - started
    ticks = target - before.tick
    return {"seek_s": took, "ticks_replayed": ticks,
            "replay_rate": ticks / room.config.physics_hz / took,
            "mismatch_tick": replayer.mismatch_tick}  # fmt: skip


def run_recording_benchmark(
    out: str, *, organ: str = "liver", seconds: float = 20.0, pairs: int = 5, trainees: int = 5
) -> dict:
    settings = Settings(demo_room_id="")
    rates: dict[str, list[float]] = {"without": [], "with": []}
    shares: dict[str, list[float]] = {"loop": [], "writer": []}
    sizes, seek = {}, {}
    with tempfile.TemporaryDirectory(prefix="softroom-bench-recording-") as data:
        store = Store(Path(data))
        try:
            sessions = SessionRecorders(store.writer, settings, time.time)
            _run(organ, 1.0, trainees, None)  # the kernels compiled or loaded
            for pair in range(pairs):
                order = ("without", "with") if pair % 2 == 0 else ("with", "without")
                for mode in order:
                    run = _run(organ, seconds, trainees, sessions if mode == "with" else None)
                    rates[mode].append(run["rate"])
                    if mode == "with":
                        shares["loop"].append(run["recorder_cpu_s"] / run["cycles_cpu_s"])
                        shares["writer"].append(run["writer_cpu_s"] / run["cycles_cpu_s"])
                        last = run
            sizes = _sizes(store, last["session"], seconds, settings)
            seek = _seek(store, last["session"], last["room"])
        finally:
            store.close()
    ratios = [w / o for w, o in zip(rates["with"], rates["without"], strict=True)]
    report = {
        "machine": machine_info(), "organ": organ, "trainees": trainees, "drag_hz": DRAG_HZ,
        "seconds": seconds, "pairs": pairs, "physics_rate": rates,
        "ratio": {"median": statistics.median(ratios), "min": min(ratios), "max": max(ratios),
                  "each": ratios},
        "cpu_share": {name: {"median": statistics.median(v), "min": min(v), "max": max(v),
                             "each": v} for name, v in shares.items()},
        "hash_interval_s": settings.record_hash_interval_s,
        "keyframe_interval_s": settings.record_keyframe_interval_s,
        **sizes, "seek": seek,
    }  # fmt: skip
    Path(out).mkdir(parents=True, exist_ok=True)
    (Path(out) / "recording.json").write_text(json.dumps(report, indent=2))
    mb = {k: v / 1e6 for k, v in sizes["bytes_per_hour"].items()}
    print(
        f"softroom bench recording: {organ}, {trainees} trainees dragging at {DRAG_HZ:g} Hz: "
        f"{mb['total']:.1f} MB/h (inputs {mb['inputs']:.1f}; keyframes {mb['keyframes']:.1f};"
        f" hashes"
        f" {mb['hashes']:.2f}); recording's CPU per the cycles' CPU: loop"
        f" {100 * statistics.median(shares['loop']):.2f} %, writer"
        f" {100 * statistics.median(shares['writer']):.2f} %; physics rate with/without"
        f" {report['ratio']['median']:.3f} (range {min(ratios):.3f}-{max(ratios):.3f},"
        f" {pairs} pairs); worst seek {seek.get('seek_s', float('nan')):.2f} s;"
        f" wrote {out}/recording.json"
    )
    return report
