"""Session 32's event-loop figures (abuse.md, "No one request stalls the loop"), A/B.

A probe task on the event loop sleeps 1 ms at a time and records each gap; a step's figure is
the longest gap while it runs and the loop thread's CPU time (``time.thread_time``), which the
machine's other load does not inflate. Run from a tree's root with its PYTHONPATH (either
tree: it uses that tree's tests/web/kept.py and tests/rooms/driver.py), alternating:

    python docs/performance/loop_stalls.py build [N]      # a 64³ build_source, N times, each
                                                          # against an idle window as long
    python docs/performance/loop_stalls.py boundary [N]   # a running 64³ room's checkpoint
    python docs/performance/loop_stalls.py material       # a set_material (E, ν) on 32³
    python docs/performance/loop_stalls.py pings [N]      # 125 allowed pings a second
    python docs/performance/loop_stalls.py served-material SIDE  # a set_material (E, ν) on a
                                                          # served SIDE³ room, a trainee dragging
    python docs/performance/loop_stalls.py served-refused SIDE   # the same, refused for its step
"""

import asyncio
import gc
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path.cwd() / "tests" / "web"))
sys.path.insert(0, str(Path.cwd() / "tests" / "rooms"))

import wire


class Probe:
    """The loop's gaps while a coroutine runs."""

    def __init__(self) -> None:
        self.gaps: list[float] = []
        self.running = False

    async def _tick(self) -> None:
        last = time.perf_counter()
        while self.running:
            await asyncio.sleep(0.001)
            now = time.perf_counter()
            self.gaps.append(now - last)
            last = now

    async def around(self, coroutine):
        """(result, longest gap ms, wall s, loop thread CPU ms)."""
        self.running = True
        ticker = asyncio.create_task(self._tick())
        await asyncio.sleep(0.01)
        self.gaps = []
        cpu, start = time.thread_time(), time.perf_counter()
        result = await coroutine
        wall, cpu = time.perf_counter() - start, time.thread_time() - cpu
        await asyncio.sleep(0.005)
        self.running = False
        await ticker
        return result, max(self.gaps) * 1e3, wall, cpu * 1e3

    def summary(self) -> str:
        gaps = sorted(self.gaps)
        return (f"max {gaps[-1] * 1e3:.1f} ms, p99 {gaps[int(len(gaps) * 0.99)] * 1e3:.1f} ms, "
                f"gaps over 10 ms {sum(g > 0.010 for g in gaps)}")  # fmt: skip


async def build(runs: int) -> None:
    from web.builder_process import start_fork_server
    from web.room_bodies import build_source, lattice_spec
    from web.settings import Settings

    settings = Settings(data_dir=tempfile.mkdtemp(), demo_room_id="")
    start_fork_server()
    probe, spec = Probe(), lattice_spec((64, 64, 64), 18, 0.004, "bottom")
    for _ in range(runs):
        source, _, wall, cpu = await probe.around(build_source(spec, None, settings))
        print(f"build_source 64³ {wall:.1f} s: {probe.summary()}, loop CPU {cpu:.0f} ms")
        del source
        gc.collect()
        _, _, _, cpu = await probe.around(asyncio.sleep(wall))
        print(f"idle         {wall:.1f} s: {probe.summary()}, loop CPU {cpu:.0f} ms", flush=True)


async def boundary(runs: int) -> None:
    import kept

    from rooms import lattice_source
    from web.room_bodies import lattice_spec

    clock, wall = kept.clocks()
    server = kept.Server(Path(tempfile.mkdtemp()), clock, wall, record_hash_interval_s=1e6,
                         record_keyframe_interval_s=1e6)  # fmt: skip
    kept.add_principal(server.store, "alice")
    shape = (64, 64, 64)
    source = await asyncio.to_thread(lattice_source, shape)
    spec = lattice_spec(shape, 18, 0.004, "bottom")
    room = await server.keeper.create(spec, source, {}, None, "alice")
    ana = kept.join(room, "ana")
    top = int(np.argmax(room.source.model.node_rest_position[:, 1]))
    kept.request(room, ana, "grab", seq=1, node=top)
    kept.request(room, ana, "drag", seq=2, target_m=[0.0, 0.3, 0.0])

    async def at_boundary():
        held = server.keeper.on_boundary(room)
        if held is not None:  # this branch: the capture copied on a thread
            await held

    probe, gaps, cpus = Probe(), [], []
    for _ in range(runs):
        room.run_cycle()
        kept.drain(ana)
        clock.now += server.settings.checkpoint_interval_s
        _, gap, _, cpu = await probe.around(at_boundary())
        server.store.writer.flush()
        gaps.append(round(gap, 1))
        cpus.append(round(cpu, 1))
    print(f"64³ checkpoint boundary: longest gap {gaps} ms (median {statistics.median(gaps):.1f}), "
          f"loop CPU {cpus} ms (median {statistics.median(cpus):.1f})")  # fmt: skip
    server.store.close()


async def material() -> None:
    from driver import FakeClock, drain, join

    from rooms import Room, RoomConfig, lattice_source

    fields = {"young_modulus_pa": 4000.0, "poisson_ratio": 0.45, "retardation_time_s": 0.0,
              "relaxation_ratio": 0.0, "relaxation_time_s": 0.1, "stiffening": 0.0}  # fmt: skip
    text = json.dumps({"type": "set_material", "seq": 2, "material": fields})
    clock, shape = FakeClock(), (32, 32, 32)
    room = Room("r", await asyncio.to_thread(lattice_source, shape), RoomConfig(), clock=clock)
    try:  # this branch: what web.room_loop gives a served room (fd4303a has neither)
        from web.room_loop import offloader

        room.materials.offload = offloader(asyncio.get_running_loop())
    except (ImportError, AttributeError):
        pass
    teacher = join(room, "teacher", role="instructor")
    drain(teacher)
    cycle = []

    async def change():
        room.submit(teacher, wire.decode_control(text, "client"))
        while not room.inbox:  # this branch: held while its model is made on a thread
            await asyncio.sleep(0.001)
        start = time.perf_counter()
        room.run_cycle()  # in line: its physics too, which a served room runs on its thread
        cycle.append(time.perf_counter() - start)

    _, gap, wall, cpu = await Probe().around(change())
    applied = any(getattr(m, "type", "") == "room_changed" for m in drain(teacher))
    print(f"32³ set_material (E, nu): {wall:.2f} s, longest gap {gap:.0f} ms, loop CPU {cpu:.0f} "
          f"ms, the cycle applying it {cycle[0] * 1e3:.0f} ms, applied {applied}")  # fmt: skip


async def served_material(side: int, refused: bool) -> None:
    """A set_material on a served side³ room (physics on its own thread, web.room_loop), a
    trainee dragging at 30 Hz: from the request until its answer, the probe's gaps and the loop
    thread's CPU, against a window as long of the same room dragging (session 33). The window
    goes on a second past the answer, while the physics thread rebuilds for the new model."""
    from rooms import Admission, RoomConfig, RoomRegistry, lattice_source
    from web.room_loop import RoomLoops

    stiff = {"stiffness_n_per_m": [1e7, 1e7, 1e7], "retardation_time_s": 0.0,
             "relaxation_ratio": 0.0, "relaxation_time_s": 0.1, "stiffening": 0.0}  # fmt: skip
    fields = stiff if refused else {"young_modulus_pa": 4000.0, "poisson_ratio": 0.45,
                                    "retardation_time_s": 0.0, "relaxation_ratio": 0.0,
                                    "relaxation_time_s": 0.1, "stiffening": 0.0}  # fmt: skip
    registry = RoomRegistry(RoomLoops(), time.monotonic)
    source = await asyncio.to_thread(lattice_source, (side, side, side))
    room = await registry.create(source, RoomConfig())
    answers: list[str] = []

    def joined(name: str, role: str):
        client = room.join(wire.Join(seq=1, room=room.id, role=role, credentials="-",
                                     protocol=max(wire.SUPPORTED_VERSIONS), client=name),
                           Admission(name, f"inv_{name}", role))  # fmt: skip

        def write_all():  # a transport that keeps up
            while client.outbox:
                item = client.outbox[0]
                if isinstance(item, str) and ('"room_changed"' in item or '"seq":2,' in item):
                    answers.append(item)
                client.written(item)

        client.on_ready = write_all
        write_all()
        return client

    teacher, ana = joined("teacher", "instructor"), joined("ana", "trainee")
    answers.clear()
    top = int(np.argmax(room.source.model.node_rest_position[:, 1]))
    rest = room.source.model.node_rest_position[top]
    room.submit(ana, wire.decode_control(json.dumps({"type": "grab", "seq": 1, "node": top}),
                                         "client"))  # fmt: skip

    async def drag(until) -> None:
        k = 0
        while not until():
            k += 1
            target = [float(rest[0]), float(rest[1]) + 0.002 * (k % 20) / 20, float(rest[2])]
            text = json.dumps({"type": "drag", "seq": 3, "target_m": target})
            room.submit(ana, wire.decode_control(text, "client"))
            await asyncio.sleep(1 / 30)

    await drag(lambda: len(answers) > 0 or room.core.tick > 2000)  # warmed up
    answers.clear()
    text = json.dumps({"type": "set_material", "seq": 2, "material": fields})
    probe = Probe()

    async def change():  # and a second after its answer: the physics thread's rebuild
        room.submit(teacher, wire.decode_control(text, "client"))
        await drag(lambda: bool(answers))
        end = time.perf_counter() + 1.0
        await drag(lambda: time.perf_counter() >= end)

    _, _, wall, cpu = await probe.around(change())
    what = "refused" if refused else "(E, nu)"
    print(f"{side}³ set_material {what}: {wall:.2f} s, {probe.summary()}, loop CPU {cpu:.0f} ms;"
          f" {answers[0][:60]}", flush=True)  # fmt: skip
    end = time.perf_counter() + wall
    _, _, _, cpu = await probe.around(drag(lambda: time.perf_counter() >= end))
    print(f"{side}³ dragging, no change, {wall:.2f} s: {probe.summary()}, loop CPU {cpu:.0f} ms")
    await registry.close(room.id)


async def pings(pairs: int, rate: float = 125.0, seconds: float = 4.0) -> None:
    from rooms import Admission, RoomConfig, RoomRegistry
    from rooms import lattice_source as box
    from web.room_loop import RoomLoops

    registry = RoomRegistry(RoomLoops(), time.monotonic)
    room = await registry.create(box((12, 6, 12)), RoomConfig())
    client = room.join(wire.Join(seq=1, room=room.id, role="trainee", credentials="-",
                                 protocol=max(wire.SUPPORTED_VERSIONS), client="flood"),
                       Admission("flood", "inv_flood", "trainee"))  # fmt: skip

    def write_all():  # a transport that keeps up
        while client.outbox:
            client.written(client.outbox[0])

    client.on_ready = write_all
    write_all()
    text = json.dumps({"type": "ping", "seq": 3, "time_s": 0.0})

    async def window(send: bool) -> tuple[float, float]:
        sent, cpu, start = 0, time.thread_time(), time.perf_counter()
        due = start
        while time.perf_counter() - start < seconds:
            due += 1.0 / rate
            await asyncio.sleep(max(0.0, due - time.perf_counter()))
            if send and not room.refused_for_rate(client, "ping", 3):  # as web.socket does
                room.submit(client, wire.decode_control(text, "client"), checked=True)
                sent += 1
        return (time.thread_time() - cpu) / seconds, sent / seconds

    await asyncio.sleep(1.0)
    each = []
    for _ in range(pairs):
        quiet, _ = await window(False)  # the same timer, no ping
        busy, per_s = await window(True)
        each.append((busy - quiet) / per_s * 1e6)
        print(f"loop CPU {quiet:.1%} of a core without pings, {busy:.1%} with {per_s:.0f} "
              f"allowed a second: {each[-1]:.0f} µs a ping", flush=True)  # fmt: skip
    print(f"median {statistics.median(each):.0f} µs a ping ({min(each):.0f} to {max(each):.0f})")
    await registry.close(room.id)


if __name__ == "__main__":
    what, count = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 3
    steps = {"build": lambda: build(count), "boundary": lambda: boundary(count),
             "material": material, "pings": lambda: pings(count),
             "served-material": lambda: served_material(count, False),
             "served-refused": lambda: served_material(count, True)}  # fmt: skip
    asyncio.run(steps[what]())
