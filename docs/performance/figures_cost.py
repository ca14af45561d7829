"""CPU per call of what a room computes for its figures, in whichever tree is first on the
path: a room of 5 trainees holding drags on 12×6×12 (loadtest.assessor_cost.held_room), no
watcher. ``send_stats_us``: a stats due with no watcher; ``record_cycle_us``: a cycle's
bookkeeping; ``rates_*_us``: a request's buckets (an ack takes one, a drag or a ping two);
``assessor_sample_us``: a sample of five grasps; ``room_figures_us``: the room's figures as REST
and the summaries read them, a full window of cycle times; ``metrics_render_us``: a scrape of
that room's metrics (docs/performance/room-cost.md, "Figures, session 35").

A/B, alternating (B a worktree of the baseline, W this one)::

    for i in 1 2 3; do
      (cd $B/server && PYTHONPATH=$B/server:$B/protocol/python:$B nice $W/.venv/bin/python \
         $W/docs/performance/figures_cost.py)
      (cd $W/server && nice ../.venv/bin/python ../docs/performance/figures_cost.py); done
"""

import json
from types import SimpleNamespace

from loadtest.assessor_cost import held_room
from loadtest.codec_cost import cpu_us
from rooms import RoomConfig
from rooms.figures import send_stats
from rooms.rates import Rates
from rooms.stats import RoomStats
from tissue.simulation import StepReport
from web.metrics import Metrics

UNLIMITED = 1e9


def main() -> dict[str, float]:
    room = held_room()
    core, assessor = room.core, room.core.assessor
    tick = core.tick
    out = {"send_stats_us": cpu_us(lambda: send_stats(room, room.clock()), 500, 5)}
    stats, report, wall = RoomStats(1000.0, 0.0), StepReport(), [0.0]

    def cycle() -> None:
        wall[0] += 0.004
        stats.record_cycle(wall[0], 1e-4, 0.004, report)

    for _ in range(3000):
        cycle()
    out["record_cycle_us"] = cpu_us(cycle, 20000, 5)
    config = RoomConfig(rate_limit_per_s=UNLIMITED, rate_burst=UNLIMITED,
                        drag_rate_per_s=UNLIMITED, drag_burst=UNLIMITED)  # fmt: skip
    rates, now = Rates(config, 0.0), [0.0]

    def request(kind: str):
        def call() -> None:
            now[0] += 1e-4
            rates.over(kind, now[0])

        return call

    out["rates_ack_us"] = cpu_us(request("ack"), 20000, 5)
    out["rates_drag_us"] = cpu_us(request("drag"), 20000, 5)
    out["assessor_sample_us"] = cpu_us(lambda: assessor.sample(core, tick), 2000, 5)
    room.stats = stats  # a full window of cycle times
    out["room_figures_us"] = cpu_us(room.figures, 200, 5)

    registry = SimpleNamespace(rooms={room.id: room})  # what web.metrics' collector reads
    out["metrics_render_us"] = cpu_us(Metrics(registry).render, 200, 5)  # type: ignore[arg-type]
    return {name: round(us, 3) for name, us in out.items()}


if __name__ == "__main__":
    print(json.dumps(main()))
