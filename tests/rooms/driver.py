"""Drive a room without a server: a fake clock, clients whose outboxes the test reads, and the
room's cycle run in line (tests of rooms)."""

from __future__ import annotations

import json

import numpy as np

import wire
from rooms import Admission, Room, RoomConfig, lattice_source
from rooms.clients import Client, Close

SHAPE = (10, 6, 10)


class FakeClock:
    """Seconds that move only when the test says so."""

    def __init__(self, now: float = 100.0) -> None:
        self.now = now

    def __call__(self) -> float:
        return self.now


def make_room(clock: FakeClock, **config) -> Room:
    """A room on a small box that keeps its input log (``room.core.log``)."""
    return Room("r1", lattice_source(SHAPE), RoomConfig(**config), clock=clock, log=[])


def join(room: Room, name: str, role: str = "trainee", resume_token: str | None = None,
         person: str | None = None) -> Client:  # fmt: skip
    """``name`` joins as ``role``; the same ``person`` (by default one per name and role) is
    the same identity, as web.access admits it."""
    message = wire.Join(seq=1, room=room.id, role=role, credentials="checked by web.access",
                        protocol=max(wire.SUPPORTED_VERSIONS), client=name,
                        resume_token=resume_token)  # fmt: skip
    return room.join(message, Admission(name, person or f"{role}:{name}", role))


def request(room: Room, client: Client, kind: str, seq: int = 7, **fields) -> None:
    """``client`` sends a ``kind`` request, as the socket would decode it."""
    text = json.dumps({"type": kind, "seq": seq, **fields})
    room.submit(client, wire.decode_control(text, "client"))


def drain(client: Client) -> list:
    """What the client's transport writes now: control messages decoded, frames decoded, and
    the Close if it was closed."""
    out = []
    while (item := client.next_item()) is not None:
        client.written(item)
        if isinstance(item, Close):
            out.append(item)
        elif isinstance(item, bytes):
            out.append(wire.decode_binary(item))
        else:
            out.append(wire.decode_control(item, "server"))
    return out


def messages(items: list, kind: str) -> list:
    return [m for m in items if getattr(m, "type", None) == kind]


def joined(items: list) -> list[wire.User]:
    """The users the ``roster`` messages among ``items`` say joined (SPEC §7.5)."""
    return [user for m in messages(items, "roster") for user in m.joined]


def left(items: list) -> list[wire.Departure]:
    """The users the ``roster`` messages among ``items`` say left (SPEC §7.5)."""
    return [gone for m in messages(items, "roster") for gone in m.left]


def run(room: Room, clock: FakeClock, seconds: float, *, each_cycle=None) -> None:
    """Cycles for ``seconds`` of the fake clock, each taking no time; ``each_cycle(room)``
    after each."""
    end = clock.now + seconds
    while clock.now < end - 1e-12:
        clock.now += room.run_cycle()
        if each_cycle is not None:
            each_cycle(room)


def top_node(ix: int = 5, iz: int = 5) -> int:
    return int(np.ravel_multi_index((ix, SHAPE[1] - 1, iz), SHAPE))
