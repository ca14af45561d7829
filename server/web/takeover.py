"""Taking over the rooms of a worker that died (issue 21 item 3; docs/decisions/workers.md).

Every heartbeat each worker looks for rooms recorded open that no live lease holds (their
worker stopped renewing: it died, or stalled past ``lease_ttl_s``). The least-loaded live
worker claims them, one lease each (the directory's claim is atomic: of two workers that both
think themselves least loaded, one gets it), and restores each from its last checkpoint
(web.keeper's restore path); its clients reconnect and resume by themselves (SPEC §1.7).
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Iterable
from typing import TYPE_CHECKING

from rooms import RequestError
from store.rooms import OPEN, RoomRecord

from .keeper import KeeperError
from .room_bodies import BodyError

if TYPE_CHECKING:
    from directory import Lease, WorkerPresence

    from .workers import Worker

log = logging.getLogger("softroom.takeover")


def orphans(records: Iterable[RoomRecord], leases: Iterable[Lease], skip: set[str]) -> list[str]:
    """The rooms recorded open that no live lease holds, but those in ``skip``."""
    held = {lease.room_id for lease in leases}
    return sorted(r.id for r in records if r.state == OPEN and r.id not in held | skip)


def least_loaded(workers: Iterable[WorkerPresence]) -> WorkerPresence | None:
    """The worker a new or orphaned room goes to: the least measured load (to a tenth of a
    core: idle workers tie, docs/decisions/workers.md), then the fewest rooms, then the id (so
    every worker picks the same one from the same presences)."""
    return min(workers, key=lambda w: (round(w.load, 1), w.rooms, w.worker_id), default=None)


async def take_over(worker: Worker) -> list[str]:
    """Claim and restore the orphaned rooms when ``worker`` is the least loaded; the ids of
    the rooms it restored."""
    directory, keeper = worker.directory, worker.keeper

    def look() -> tuple[list[str], list[WorkerPresence]]:
        skip = set(keeper.registry.rooms) | set(keeper.unavailable)
        return orphans(keeper.list_records(), directory.leases(), skip), directory.workers()

    lost, workers = await asyncio.to_thread(look)
    chosen = least_loaded(workers)
    if not lost or chosen is None or chosen.worker_id != worker.worker_id:
        return []
    restored = []
    for room_id in lost:
        if await restore(worker, room_id):
            restored.append(room_id)
    return restored


async def restore(worker: Worker, room_id: str) -> bool:
    """Claim ``room_id`` and restore it; False when another worker got it first, or when it
    cannot be restored here (its lease released again, so another may try)."""
    keeper = worker.keeper
    try:
        await worker.claim(room_id)
    except KeeperError:
        return False
    record = await asyncio.to_thread(keeper.record, room_id)
    if record is None or record.state != OPEN:  # closed or deleted meanwhile
        await worker.release(room_id)
        return False
    try:
        room = await keeper.open(record)
    except (BodyError, KeeperError, RequestError) as error:
        reason = getattr(error, "message", None) or str(error)
        log.error("room %s cannot be taken over by %s: %s", room_id, worker.worker_id, reason)
        keeper.unavailable[room_id] = reason  # not tried here again; another worker may
        await worker.release(room_id)
        return False
    worker.on_restored(room)
    log.info("room %s taken over by %s at tick %d", room_id, worker.worker_id, room.tick)
    return True
