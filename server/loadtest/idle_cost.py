"""What an idle room costs its process: rooms on 12×6×12 run by web.room_loop.RoomLoops, each
with trainees joined who hold no grab and ping once a second as the browser client does
(client/src/net/connection.js), acking every frame; once every room is idle, the process's CPU
and the event loop's thread CPU per room, in cores, over ``seconds`` (issue 22's idle row,
docs/decisions/idle-rooms.md). Without sockets, as loadtest.room_cost: the stack's share of a
ping a second is not in it.

``python -m loadtest.idle_cost [SECONDS] [ROOMS]`` prints one JSON line.
"""

from __future__ import annotations

import asyncio
import json
import os
import sys
import time

import wire
from rooms import Admission, Room, RoomConfig, lattice_source
from web.room_loop import RoomLoops

SHAPE = (12, 6, 12)
USERS, PING_S, SETTLE_TIMEOUT_S = 5, 1.0, 30.0


def _join(room: Room, k: int):
    join = wire.Join(seq=1, room=room.id, role="trainee", credentials="-", client=f"u{k}",
                     protocol=max(wire.SUPPORTED_VERSIONS), resume_token=None)  # fmt: skip
    return room.join(join, Admission(f"u{k}", f"person{k}", "trainee"))


async def measure(seconds: float, room_count: int) -> dict:
    rooms = [Room(f"idle{r}", lattice_source(SHAPE), RoomConfig(), clock=time.monotonic)
             for r in range(room_count)]  # fmt: skip
    loops = RoomLoops()
    members = [(room, _join(room, k)) for room in rooms for k in range(USERS)]
    for room in rooms:
        await loops.start(room)
    seqs = {id(client): 10 for _room, client in members}

    def next_seq(client) -> int:
        seqs[id(client)] += 1
        return seqs[id(client)]

    async def pings() -> None:
        while True:
            for room, client in members:  # each once a second, spread over the second
                room.submit(client, wire.Ping(seq=next_seq(client), time_s=0.0))
                await asyncio.sleep(PING_S / len(members))

    async def transport() -> None:  # what each connection's writer takes, every 5 ms
        while True:
            await asyncio.sleep(0.005)
            for room, client in members:
                while (item := client.next_item()) is not None:
                    client.written(item)
                    head = wire.read_frame_header(item) if isinstance(item, bytes) else None
                    if isinstance(head, wire.StateHeader):
                        room.submit(client, wire.Ack(seq=next_seq(client), frame=head.frame_seq))

    tasks = [asyncio.create_task(pings()), asyncio.create_task(transport())]
    start = time.monotonic()
    while not all(room.idle for room in rooms):
        if time.monotonic() - start > SETTLE_TIMEOUT_S:
            raise SystemExit("idle_cost: the rooms did not come to rest")
        await asyncio.sleep(0.05)
    cycles = sum(room.stats.cycles for room in rooms)
    wall, loop_cpu, cpu = time.perf_counter(), time.thread_time(), time.process_time()
    await asyncio.sleep(seconds)
    wall = time.perf_counter() - wall
    loop_cpu, cpu = time.thread_time() - loop_cpu, time.process_time() - cpu
    cycles = sum(room.stats.cycles for room in rooms) - cycles
    for task in tasks:
        task.cancel()
    for room in rooms:
        room.dispose()
        await loops.stop(room)
    return {
        "rooms": room_count, "users_per_room": USERS, "seconds": wall,
        "process_cores_per_room": cpu / wall / room_count,
        "loop_cores_per_room": loop_cpu / wall / room_count,
        "cycles_per_room_per_s": cycles / wall / room_count,
        "load_average_1min": os.getloadavg()[0],
    }  # fmt: skip


def main(argv: list[str]) -> int:
    seconds = float(argv[0]) if argv else 10.0
    room_count = int(argv[1]) if len(argv) > 1 else 10
    if not seconds > 0 or room_count < 1:
        raise SystemExit("idle_cost: expected seconds > 0 and rooms >= 1")
    print(json.dumps(asyncio.run(measure(seconds, room_count))))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
