"""What one room of 5 dragging trainees costs its process without sockets: a room on 12×6×12
run by web.room_loop.RoomLoops, each trainee holding a grab and sending a drag and a ping at
30 Hz through Room.submit, acking every frame; the event loop's thread CPU and the process's,
in cores, over ``seconds`` after a 2 s warm-up (docs/performance/server.md, issue 22).

``python -m loadtest.room_cost [SECONDS]`` prints one JSON line. It imports only ``rooms``,
``web.room_loop`` and ``wire``, so another revision's tree runs it too: ``PYTHONPATH=TREE/server:
TREE/protocol/python python server/loadtest/room_cost.py`` (its figures are the A/B of a change
to the room's cycle, without the socket stack's share of the loop).
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import sys
import time

import numpy as np

import wire
from rooms import Admission, Room, RoomConfig, lattice_source
from web.room_loop import RoomLoops

SHAPE = (12, 6, 12)
USERS, DRAG_HZ, WARM_S = 5, 30.0, 2.0


async def measure(seconds: float, warm_s: float = WARM_S) -> dict:
    room = Room("cost", lattice_source(SHAPE), RoomConfig(), clock=time.monotonic)
    loops = RoomLoops()
    clients = []
    for k in range(USERS):
        join = wire.Join(seq=1, room=room.id, role="trainee", credentials="-", client=f"u{k}",
                         protocol=max(wire.SUPPORTED_VERSIONS), resume_token=None)  # fmt: skip
        clients.append(room.join(join, Admission(f"u{k}", f"person{k}", "trainee")))
    await loops.start(room)
    rest = room.source.model.node_rest_position
    nodes = [
        int(np.ravel_multi_index((2 + 2 * k, SHAPE[1] - 1, 3 + k), SHAPE)) for k in range(USERS)
    ]
    seqs = [10] * USERS
    frames = [0]
    for client, node in zip(clients, nodes, strict=True):
        room.submit(client, wire.Grab(seq=2, node=node))

    def next_seq(k: int) -> int:
        seqs[k] += 1
        return seqs[k]

    async def trainee(k: int) -> None:
        for t in range(1, 1 << 30):
            await asyncio.sleep(1 / DRAG_HZ + 0.0017 * k)  # not all in one cycle
            lift = 0.003 * math.sin(t / 7 + k)
            target = (float(rest[nodes[k], 0]), float(rest[nodes[k], 1] + lift),
                      float(rest[nodes[k], 2]))  # fmt: skip
            room.submit(clients[k], wire.Drag(seq=next_seq(k), target_m=target))
            room.submit(clients[k], wire.Ping(seq=next_seq(k), time_s=0.0))

    async def transport() -> None:  # what each connection's writer takes, every 5 ms
        while True:
            await asyncio.sleep(0.005)
            for k, client in enumerate(clients):
                while (item := client.next_item()) is not None:
                    client.written(item)
                    head = wire.read_frame_header(item) if isinstance(item, bytes) else None
                    if isinstance(head, wire.StateHeader):  # not the welcome
                        frames[0] += 1
                        room.submit(client, wire.Ack(seq=next_seq(k), frame=head.frame_seq))

    tasks = [asyncio.create_task(trainee(k)) for k in range(USERS)]
    tasks.append(asyncio.create_task(transport()))
    await asyncio.sleep(warm_s)
    wall, loop_cpu, cpu, seen = (
        time.perf_counter(),
        time.thread_time(),
        time.process_time(),
        frames[0],
    )
    await asyncio.sleep(seconds)
    wall = time.perf_counter() - wall
    loop_cpu, cpu = time.thread_time() - loop_cpu, time.process_time() - cpu
    for task in tasks:
        task.cancel()
    room.dispose()
    await loops.stop(room)
    return {
        "loop_cores": loop_cpu / wall, "process_cores": cpu / wall,
        "frames_per_s": (frames[0] - seen) / wall, "ticks": room.core.tick,
        "dropped_debt": room.stats.dropped_debt, "load_average_1min": os.getloadavg()[0],
    }  # fmt: skip


def main(argv: list[str]) -> int:
    seconds = float(argv[0]) if argv else 6.0
    if not seconds > 0:
        raise SystemExit("room_cost: expected seconds > 0")
    print(json.dumps(asyncio.run(measure(seconds))))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
