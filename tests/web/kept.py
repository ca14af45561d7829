"""Test helpers for web.keeper and web.checkpointing: one server process's store, registry and
keeper on a temporary directory, its rooms driven in line on a fake clock."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from sqlalchemy import insert

from rooms import RoomRegistry, lattice_source
from store import Store
from store.schema import principals
from web.keeper import RoomKeeper
from web.room_bodies import lattice_spec
from web.settings import Settings

sys.path.insert(0, str(Path(__file__).parents[1] / "rooms"))
from driver import FakeClock, drain, join, request

SHAPE = (8, 5, 8)


class InLine:
    """A runner that runs nothing: the test runs the cycles (rooms.registry.RoomRunner)."""

    async def start(self, room) -> None:
        return None

    async def stop(self, room) -> None:
        return None


class Server:
    """What one server process holds: its store, registry and keeper (a restart makes another)."""

    def __init__(self, path: Path, clock: FakeClock, wall: FakeClock, **settings) -> None:
        values = {"checkpoint_interval_s": 1.0, "restart_grace_s": 60.0,
                  "room_idle_close_s": 600.0, **settings}  # fmt: skip
        self.settings = Settings(data_dir=str(path), demo_room_id="", **values)
        self.store = Store(path)
        self.registry = RoomRegistry(InLine(), clock, self.settings.max_rooms)
        self.keeper = RoomKeeper(self.registry, self.store.database, self.store.writer,
                                 self.store.data, self.settings, wall=wall)  # fmt: skip
        self.clock = clock

    def crash(self) -> None:
        """Stop without a checkpoint (what SIGKILL leaves: only what was committed)."""
        self.store.writer.flush()
        self.store.close()


def add_principal(store: Store, owner: str) -> None:
    with store.database.engine.begin() as connection:
        connection.execute(insert(principals).values(
            id=owner, kind="instructor", name=owner, token_hash=owner * 8, created_at=0.0
        ))  # fmt: skip


def clocks() -> tuple[FakeClock, FakeClock]:
    """A room clock and a wall clock."""
    return FakeClock(100.0), FakeClock(1_700_000_000.0)


def close_if_open(server: Server) -> None:
    if server.store.writer._thread.is_alive():
        server.store.close()


async def lattice_room(server: Server, owner: str = "alice", **options):
    spec = lattice_spec(SHAPE, 18, 0.004, "bottom")
    return await server.keeper.create(spec, lattice_source(SHAPE), options, None, owner)


def run(room, clock: FakeClock, seconds: float, keeper: RoomKeeper | None = None) -> None:
    """``seconds`` of the room's loop as web.room_loop runs it: cycles, or tending while idle."""
    end = clock.now + seconds
    while clock.now < end:
        if room.idle:
            room.tend(clock.now)
        else:
            room.run_cycle()
        if keeper is not None:
            keeper.on_boundary(room)
        clock.now += 1.0 / room.config.cycle_hz


def pull(room, clock: FakeClock, keeper: RoomKeeper, seconds: float = 6.0):
    ana = join(room, "ana")
    drain(ana)
    top = int(np.argmax(room.source.model.node_rest_position[:, 1]))
    request(room, ana, "grab", seq=1, node=top)
    request(room, ana, "drag", seq=2, target_m=[0.0, 0.05, 0.0])
    run(room, clock, seconds, keeper)
    return ana
