"""A/B of the room's send and cycle (docs/performance/server.md, "The room core"): the same
workload on whichever ``rooms`` is importable, so that two trees are compared in alternating
processes (the room before and after issue 17 share package names).

10 trainees dragging and 50 observers on the paper's 30×15×30 box, a transport that writes
everything at once; times one send (every client's frame and forces) and one cycle's work
(apply the drags, advance 4 ticks, read the forces), medians.

Run, alternating: PYTHONPATH=OLD/server:OLD/protocol/python:OLD python ab_room_send.py
                  .venv/bin/python docs/performance/ab_room_send.py
"""

import json
import statistics
import sys
import time

import numpy as np

import wire
from rooms import Room, RoomConfig, lattice_source

SHAPE, TRAINEES, OBSERVERS, CYCLES = (30, 15, 30), 10, 50, 210


def _join(room, name, role):
    join = wire.Join(seq=1, room=room.id, role=role, credentials=room.credentials.as_dict()[role],
                     protocol=max(wire.SUPPORTED_VERSIONS), client=name)  # fmt: skip
    return room.join(join)


def _written(clients):
    for client in clients:
        while client.outbox:
            client.written(client.outbox[0])


def main() -> None:
    source = lattice_source(SHAPE)
    new = "clock" in Room.__init__.__code__.co_varnames
    room = Room("ab", source, RoomConfig(), clock=time.monotonic) if new else Room("ab", source)
    trainees = [_join(room, f"t{i}", "trainee") for i in range(TRAINEES)]
    watchers = [_join(room, f"o{i}", "observer") for i in range(OBSERVERS)]
    clients = trainees + watchers
    nx, ny, nz = SHAPE
    nodes = [(3 * i % nx * ny + ny - 1) * nz + (7 * i % nz) for i in range(TRAINEES)]
    rest = source.model.node_rest_position
    for client, node in zip(trainees, nodes, strict=True):
        room.submit(client, wire.decode_control(json.dumps(
            {"type": "grab", "seq": 1, "node": node}), "client"))  # fmt: skip
    sends, physics = [], []
    for k in range(CYCLES):
        for i, (client, node) in enumerate(zip(trainees, nodes, strict=True)):
            offset = 0.004 * np.array([np.sin(0.3 * k + i), 0.5, np.cos(0.2 * k)])
            room.submit(client, wire.decode_control(json.dumps({
                "type": "drag", "seq": 2, "target_m": (rest[node] + offset).tolist()}),
                "client"))  # fmt: skip
        start = time.perf_counter()
        (_new_cycle if new else _old_cycle)(room)
        physics.append(time.perf_counter() - start)
        _written(clients)
        start = time.perf_counter()
        if new:
            room.broadcast.latest = room._share()
            room._send(time.monotonic())
        else:
            room.latest = room._share()
            room._send_states(time.monotonic())
        sends.append(time.perf_counter() - start)
        _written(clients)
    print(json.dumps({"tree": "new" if new else "old",
                      "send_ms": statistics.median(sends) * 1e3,
                      "cycle_ms": statistics.median(physics) * 1e3}))  # fmt: skip


def _new_cycle(room) -> None:
    """One cycle's work without its clock: apply the requests, advance 4 ticks, the forces."""
    room._apply_inbox(time.monotonic())
    contacts = room.core.contacts()
    report = room.core.step_physics(room.config.ticks_per_cycle)
    for _, contact in contacts:
        room.sim.reaction_force(contact)
    room.core.commit_ticks(room.config.ticks_per_cycle, report)


def _old_cycle(room) -> None:
    """The same in the room before issue 17 (Room._run's cycle without its clock)."""
    room._apply_requests(time.monotonic())
    contacts = [(u.user, u.grab.contact) for u in room.users.values() if u.grab]
    room._advance(room.config.ticks_per_cycle, contacts, False)
    room.tick += room.config.ticks_per_cycle


if __name__ == "__main__":
    sys.exit(main())
