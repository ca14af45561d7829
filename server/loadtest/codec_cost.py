"""CPU per call of the codec's commonest operations on a room's hot path (``softroom bench
loop``): decoding a drag and a ping, encoding a pong and a reaction force, and a 700-node
quantised delta of a 12×6×12 room. ``python -m loadtest.codec_cost`` prints them as JSON for the
``wire`` on its path (a baseline's tree, first on ``PYTHONPATH``)."""

from __future__ import annotations

import json
import time
from collections.abc import Callable

import numpy as np

import wire

REPEATS, ROUNDS = 3000, 5


def cpu_us(call: Callable[[], object], repeats: int = REPEATS, rounds: int = ROUNDS) -> float:
    """The median over ``rounds`` of the CPU time (process time, not wall) per call, µs."""
    for _ in range(repeats // 10):
        call()
    times = []
    for _ in range(rounds):
        start = time.process_time()
        for _ in range(repeats):
            call()
        times.append((time.process_time() - start) / repeats * 1e6)
    return sorted(times)[len(times) // 2]


def codec_costs(repeats: int = REPEATS) -> dict[str, float]:
    drag = '{"type":"drag","seq":123,"target_m":[0.0123456,0.02,-0.0031]}'
    ping = '{"type":"ping","seq":124,"time_s":12.345}'
    pong = wire.Pong(seq=124, time_s=12.345, server_time_s=3.456)
    force = wire.Force(user=3, tick=12345, force_n=(0.1234, -0.5, 1e-3))
    index = np.arange(700, dtype=np.uint32)
    values = np.random.default_rng(0).integers(0, 65535, (700, 3)).astype(np.uint16)
    box = wire.Box(minimum=(-0.1, -0.1, -0.1), step=(1e-5, 1e-5, 1e-5))

    def delta() -> bytes:
        return wire.encode_quantised_delta(5, 4, 100, 0.1, index, values, node_total=864,
                                           box=box, displacement=True)  # fmt: skip

    return {
        "decode_drag_us": cpu_us(lambda: wire.decode_control(drag, sender="client"), repeats),
        "decode_ping_us": cpu_us(lambda: wire.decode_control(ping, sender="client"), repeats),
        "encode_pong_us": cpu_us(lambda: wire.encode_control(pong), repeats),
        "encode_force_us": cpu_us(lambda: wire.encode_control(force), repeats),
        "encode_delta_700_us": cpu_us(delta, repeats),
    }


if __name__ == "__main__":
    print(json.dumps(codec_costs()))
