"""What an idle room costs its process: rooms on 12×6×12 run by web.room_loop.RoomLoops, each
with trainees joined who hold no grab and ping once a second as the browser client does
(client/src/net/connection.js), acking every frame; once every room is idle, the process's CPU
and the event loop's thread CPU per room, in cores, over ``seconds`` (issue 22's idle row,
docs/decisions/idle-rooms.md). Without sockets, as loadtest.room_cost: the stack's share of a
ping a second is not in it. The harness itself stays out of the figure as far as it can: each
trainee's transport takes its outbox when the room queues something, after the event loop's
pass, as web.socket's writer does (not on a timer of its own), and one timer pings the next
trainee of every room at once.

``python -m loadtest.idle_cost [SECONDS] [ROOMS]`` prints one JSON line.
"""

from __future__ import annotations

import asyncio
import itertools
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
    pongs = [0]

    def next_seq(client) -> int:
        seqs[id(client)] += 1
        return seqs[id(client)]

    def take(room: Room, client) -> None:  # what the connection's writer writes
        while (item := client.next_item()) is not None:
            client.written(item)
            if isinstance(item, str) and item.startswith('{"type":"pong"'):
                pongs[0] += 1
            head = wire.read_frame_header(item) if isinstance(item, bytes) else None
            if isinstance(head, wire.StateHeader):
                room.submit(client, wire.Ack(seq=next_seq(client), frame=head.frame_seq))

    loop = asyncio.get_running_loop()
    for room, client in members:
        _write_when_ready(loop, room, client, take)

    by_room = [(room, [c for r, c in members if r is room]) for room in rooms]

    async def pings() -> None:
        for turn in itertools.count():  # each trainee once a second, a room's spread over it
            for room, clients in by_room:
                client = clients[turn % USERS]
                room.submit(client, wire.Ping(seq=next_seq(client), time_s=0.0))
            await asyncio.sleep(PING_S / USERS)

    tasks = [asyncio.create_task(pings())]
    start = time.monotonic()
    while not all(room.idle for room in rooms):
        if time.monotonic() - start > SETTLE_TIMEOUT_S:
            raise SystemExit("idle_cost: the rooms did not come to rest")
        await asyncio.sleep(0.05)
    cycles, answered = sum(room.stats.cycles for room in rooms), pongs[0]
    # The process's interval encloses the loop thread's: its CPU is never less.
    wall, cpu, loop_cpu = time.perf_counter(), time.process_time(), time.thread_time()
    await asyncio.sleep(seconds)
    loop_cpu = time.thread_time() - loop_cpu
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    cycles = sum(room.stats.cycles for room in rooms) - cycles
    answered = pongs[0] - answered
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
        "pongs_per_room_per_s": answered / wall / room_count,
        "load_average_1min": os.getloadavg()[0],
    }  # fmt: skip


def _write_when_ready(loop: asyncio.AbstractEventLoop, room: Room, client, take) -> None:
    """``take(room, client)`` once after the event loop's pass in which the room queued
    something for ``client`` (web.socket's one write per pass)."""
    due = False

    def flush() -> None:
        nonlocal due
        due = False
        take(room, client)

    def ready() -> None:
        nonlocal due
        if not due:
            due = True
            loop.call_soon(flush)

    client.on_ready = ready
    ready()  # the welcome and snapshot queued at the join


def main(argv: list[str]) -> int:
    seconds = float(argv[0]) if argv else 10.0
    room_count = int(argv[1]) if len(argv) > 1 else 10
    if not seconds > 0 or room_count < 1:
        raise SystemExit("idle_cost: expected seconds > 0 and rooms >= 1")
    print(json.dumps(asyncio.run(measure(seconds, room_count))))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
