"""A room's figures: per client (bytes/s, queue, frame lag, round trip), the ``stats`` event
for watchers (SPEC §7.10), and the room as REST and metrics show it."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING

import wire

from .clients import Client
from .stats import RoomStats

if TYPE_CHECKING:
    from .room import Room


class ClientFigures:
    """Per client: bytes/s since the last stats, queue depth, frame lag, round-trip time."""

    def __init__(self, now: float) -> None:
        # By connection, not user: a resumed user's new connection counts from 0, and its old
        # count made its rate negative, which no stats message carries (issue 16).
        self._mark: tuple[float, dict[Client, int]] = (now, {})

    def restart(self, clients: Iterable[Client], now: float) -> None:
        """Start a new bytes/s interval at ``now``, as a stats message does: a due stats that
        no one watches restarts it, so the first one a new watcher gets covers one period."""
        self._mark = (now, {c: c.bytes_sent for c in clients})

    def figures(self, clients: Iterable[Client], grab_node: Callable[[int], int | None],
                now: float) -> list[dict]:  # fmt: skip
        mark_time, mark = self._mark
        span = max(now - mark_time, 1e-9)
        figures = []
        for client in clients:
            rate = (client.bytes_sent - mark.get(client, 0)) / span
            rtt = client.send_state.last_rtt_s
            figures.append({
                "user": client.user, "name": client.name, "role": client.role,
                "bytes_per_s": rate, "queue_depth": client.queue_depth,
                "frame_lag": client.send_state.frame_lag,
                "latency_ms": 0.0 if rtt is None else rtt * 1e3,
                "frames_sent": client.frames_sent, "frames_skipped": client.frames_skipped,
                "grab_node": grab_node(client.user),
            })  # fmt: skip
        return figures

    def stats_message(self, clients: list[Client], grab_node, stats: RoomStats, tick: int,
                      time_s: float, now: float) -> wire.Stats:  # fmt: skip
        """The ``stats`` event (SPEC §7.10), which starts a new bytes/s interval."""
        figures = self.figures(clients, grab_node, now)
        self.restart(clients, now)
        total = sum(f["bytes_per_s"] for f in figures)
        lim = float(wire.LIMITS["max_time_s"])
        return wire.Stats(
            tick=tick, time_s=time_s, tick_ms=min(stats.last_tick_s * 1e3, lim),
            physics_hz=min(stats.physics_hz_achieved, float(wire.LIMITS["max_rate_hz"])),
            active_nodes=stats.active_nodes, bytes_out_per_s=min(total, lim),
            clients=[wire.ClientStats(user=f["user"], latency_ms=min(f["latency_ms"], lim),
                                      bytes_per_s=min(f["bytes_per_s"], lim),
                                      frame_lag=f["frame_lag"]) for f in figures[:64]],
        )  # fmt: skip


def send_stats(room: Room, now: float) -> None:
    """The room's ``stats`` message to its watchers (SPEC §7.10: observers and instructors),
    keyed in their queues so a newer one replaces one still waiting (issue 16); with no watcher
    none is made, and the bytes/s interval restarts as if it had been
    (docs/performance/room-cost.md, "Figures, session 35")."""
    clients = room.member_clients()
    watchers = [c for c in clients if not c.closed and c.role != "trainee"]
    if not watchers:
        room.client_figures.restart(clients, now)
        return
    message = room.client_figures.stats_message(
        clients, room.grab_node, room.stats, room.core.tick, room.latest.time_s, now
    )
    text = wire.encode_control(message)
    for client in watchers:
        client.send_text(text, key="stats")


def room_figures(room: Room) -> dict:
    """The room's statistics for REST and metrics."""
    stats = room.stats
    clients = room.client_figures.figures(room.member_clients(), room.grab_node, room.clock())
    p50, p99 = stats.percentiles_ms(50, 99)
    return {
        "tick": room.tick, "time_s": room.latest.time_s, "frozen": room.frozen,
        "tick_ms_p50": p50, "tick_ms_p99": p99,
        "physics_hz_nominal": room.config.physics_hz,
        "physics_hz_achieved": stats.physics_hz_achieved,
        "physics_rate_ratio": stats.physics_rate_ratio,
        "active_nodes": stats.active_nodes, "regions": stats.regions,
        "cycles": stats.cycles, "dropped_debt": stats.dropped_debt,
        "engine_failures": stats.engine_failures, "errors": dict(stats.errors),
        "engine_failed": room.failures.reason, "refreshes": stats.refreshes, "clients": clients,
        "not_saved": room.not_saved,
    }  # fmt: skip


def describe_room(room: Room) -> dict:
    """The room as REST shows it (no secrets)."""
    return {
        "room": room.id, "source": room.source.summary or {"name": room.source.name},
        "nodes": room.node_count, "triangles": room.triangle_count,
        "settings": wire.object_to_dict(room.core.settings(), "settings"),
        "users": [{"user": m.user, "name": m.name, "role": m.role,
                   "connected": m.client is not None, "grab_node": room.grab_node(m.user)}
                  for m in room.users.values()],
        "figures": room_figures(room),
    }  # fmt: skip
