"""Prometheus metrics at ``/metrics`` (prometheus-client), one registry per app.

Counters the web layer counts itself (connections, errors by code, closes by code) plus a
collector that reads every room's figures when scraped (rooms import no Prometheus).
"""

from __future__ import annotations

from prometheus_client import CollectorRegistry, Counter, generate_latest
from prometheus_client.core import CounterMetricFamily, GaugeMetricFamily
from prometheus_client.registry import Collector

from rooms import RoomRegistry

CONTENT_TYPE = "text/plain; version=0.0.4; charset=utf-8"


class RoomCollector(Collector):
    """Per-room gauges and counters, read from :meth:`rooms.Room.figures` when scraped."""

    def __init__(self, registry: RoomRegistry) -> None:
        self.registry = registry

    def collect(self):
        gauges = {
            "rooms": GaugeMetricFamily("softroom_rooms", "rooms open"),
            "users": GaugeMetricFamily("softroom_room_users", "users in a room", labels=["room"]),
            "rate": GaugeMetricFamily(
                "softroom_room_physics_hz", "achieved physics rate, Hz", labels=["room"]
            ),
            "ratio": GaugeMetricFamily(
                "softroom_room_physics_rate_ratio", "achieved / nominal physics rate",
                labels=["room"],
            ),
            "p50": GaugeMetricFamily(
                "softroom_room_tick_seconds_p50", "cycle compute time, median", labels=["room"]
            ),
            "p99": GaugeMetricFamily(
                "softroom_room_tick_seconds_p99", "cycle compute time, 99th percentile",
                labels=["room"],
            ),
            "active": GaugeMetricFamily(
                "softroom_room_active_nodes", "nodes simulated", labels=["room"]
            ),
            "regions": GaugeMetricFamily(
                "softroom_room_regions", "deformation regions", labels=["room"]
            ),
        }  # fmt: skip
        sent = CounterMetricFamily(
            "softroom_room_bytes_sent", "bytes written to clients", labels=["room"]
        )
        errors = CounterMetricFamily(
            "softroom_room_errors", "requests refused, by code", labels=["room", "code"]
        )
        gauges["rooms"].add_metric([], len(self.registry.rooms))
        for room_id, room in list(self.registry.rooms.items()):
            stats = room.stats
            gauges["users"].add_metric([room_id], len(room.users))
            gauges["rate"].add_metric([room_id], stats.physics_hz_achieved)
            gauges["ratio"].add_metric([room_id], stats.physics_rate_ratio)
            p50_ms, p99_ms = stats.percentiles_ms(50, 99)
            gauges["p50"].add_metric([room_id], p50_ms / 1e3)
            gauges["p99"].add_metric([room_id], p99_ms / 1e3)
            gauges["active"].add_metric([room_id], stats.active_nodes)
            gauges["regions"].add_metric([room_id], stats.regions)
            sent.add_metric([room_id], room.bytes_out_total)
            for code, count in stats.errors.items():
                errors.add_metric([room_id, code], count)
        yield from gauges.values()
        yield sent
        yield errors


class Metrics:
    """The app's registry and the counters the web layer increments."""

    def __init__(self, rooms: RoomRegistry) -> None:
        self.registry = CollectorRegistry()
        self.connections = Counter(
            "softroom_connections", "WebSocket connections accepted", registry=self.registry
        )
        self.errors = Counter(
            "softroom_frame_errors", "frames refused by the codec, by code", ["code"],
            registry=self.registry,
        )  # fmt: skip
        self.closes = Counter(
            "softroom_closes", "connections closed by the server, by close code", ["code"],
            registry=self.registry,
        )  # fmt: skip
        self.registry.register(RoomCollector(rooms))

    def render(self) -> bytes:
        return generate_latest(self.registry)
