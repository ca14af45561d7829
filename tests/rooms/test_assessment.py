"""The assessment samples the core at fixed ticks without changing it: the state hash at every
tick is the one without it, a held grasp allocates nothing that stays, its figures are those of
the reaction force at the sampled ticks, and a join that comes while the physics runs is
assessed as its replay assesses it."""

import gc
import math
import tracemalloc

import numpy as np
import pytest
from driver import SHAPE, top_node
from session import CONFIG, run_session

import wire
from rooms import RoomConfig, lattice_source
from rooms.assessment import MAX_SERIES_POINTS, SAMPLE_TICKS, Assessor, ForceSeries
from rooms.core import RoomCore
from rooms.inputs import Joined, Left, Requested
from rooms.replay import replay
from tissue.tick_states import TickStates


@pytest.fixture(scope="module")
def session():
    return run_session()


def _hashes(log, end_tick, ticks_per_call, assessed):
    core = RoomCore(lattice_source(SHAPE), RoomConfig(**CONFIG))
    if assessed:
        core.assessor = Assessor(core)
    hashes = {}
    replay(core, log, end_tick, ticks_per_call=ticks_per_call,
           on_tick=lambda c: hashes.__setitem__(c.tick, c.state_hash()))  # fmt: skip
    return core, hashes


@pytest.mark.parametrize("ticks_per_call", [1, 7])
def test_sampling_splits_the_advance_without_changing_the_hash_at_any_tick(session, ticks_per_call):
    room, live = session
    assert room.core.assessor is not None  # the live room sampled as it ran
    log, end = room.core.log, room.core.tick
    _, without = _hashes(log, end, ticks_per_call, assessed=False)
    core, sampled = _hashes(log, end, ticks_per_call, assessed=True)
    assert without == sampled
    assert [h for t, h in live.items() if t in sampled] == [
        sampled[t] for t in live if t in sampled
    ]
    assert core.assessor.result() == room.core.assessor.result()
    assert core.assessor.end_tick == end // SAMPLE_TICKS * SAMPLE_TICKS


def _held_core(assessed: bool) -> tuple[RoomCore, int]:
    core = RoomCore(lattice_source(SHAPE), RoomConfig())
    if assessed:
        core.assessor = Assessor(core)
    node = top_node()
    core.apply(Joined(0, 1, "ana", "trainee"))
    core.apply(Requested(0, 1, wire.Grab(seq=1, node=node)))
    target = core.source.model.node_rest_position[node] + [0.0, 0.01, 0.0]
    core.apply(Requested(0, 1, wire.Drag(seq=2, target_m=target.tolist())))
    return core, node


def _growth(assessed: bool, windows: int = 3) -> int:
    """The least a window of 1000 advances grew the heap by, over ``windows`` in a row: what
    every window keeps shows in each, a one-off allocation (a buffer grown once, an interned
    object) in one only."""
    core, _ = _held_core(assessed)
    for _ in range(1000):  # warm: every path taken, the series' arrays made
        core.advance(4)
    tracemalloc.start()
    try:
        growths = []
        for _ in range(windows):
            gc.collect()  # a full collection also empties the free lists
            before = tracemalloc.get_traced_memory()[0]
            for _ in range(1000):
                core.advance(4)
            gc.collect()
            growths.append(tracemalloc.get_traced_memory()[0] - before)
        return min(growths)
    finally:
        tracemalloc.stop()


def test_a_held_grasp_allocates_nothing_per_tick_that_stays():
    plain, sampled = _growth(False), _growth(True)
    # 4000 ticks, 400 samples: a float kept per sample would show as 9600 bytes more (the
    # engine's own few kB vary from run to run)
    assert sampled - plain < 4000, (plain, sampled)


def test_the_figures_are_those_of_the_reaction_force_at_the_sampled_ticks():
    core, node = _held_core(True)
    core.force_limits = wire.ForceLimits(warning_n=0.2, damage_n=0.5)
    contact = core.users[1].grab.contact
    forces = []
    for _ in range(100):  # 1 s
        core.advance(SAMPLE_TICKS)
        forces.append(float(np.linalg.norm(core.sim.reaction_force(contact))))
    core.apply(Requested(core.tick, 1, wire.Release(seq=3)))
    core.advance(SAMPLE_TICKS)
    result = core.assessor.result()
    (ana,) = result["trainees"]
    metrics, (grasp,) = ana["metrics"], ana["grasps"]
    assert metrics["grasps"] == 1 and grasp["node"] == node
    assert math.isclose(metrics["peak_force_n"], max(forces), rel_tol=1e-12)
    assert math.isclose(metrics["mean_force_n"], sum(forces) / 100, rel_tol=1e-12)
    assert math.isclose(metrics["impulse_n_s"], sum(forces) * 0.01, rel_tol=1e-12)
    over = sum(f > 0.2 for f in forces) * 0.01
    assert math.isclose(metrics["time_over_warning_s"], over, abs_tol=1e-9)
    assert metrics["grasp_time_s"] == pytest.approx(1.0)
    assert metrics["path_length_m"] == 0.0  # the target moved once, before the first sample
    assert 0.002 < metrics["max_displacement_m"] < 0.01 and metrics["peak_strain"] > 0
    levels = [b["level"] for b in result["breaches"]]
    assert levels == ["warning", "damage"][: len(levels)] and metrics["breaches"] == len(levels)
    assert ana["force_series"]["force_n"][:100] == pytest.approx(forces, rel=1e-12)
    assert ana["force_series"]["force_n"][100:] == [0.0]


def test_the_force_series_keeps_at_most_its_points_and_every_peak():
    series = ForceSeries()
    for i in range(5 * MAX_SERIES_POINTS + 3):
        series.add(i * SAMPLE_TICKS, 100.0 if i == 7777 else float(i % 3))
    ticks, force = series.points()
    assert len(ticks) <= MAX_SERIES_POINTS and max(force) == 100.0
    assert ticks == sorted(ticks) and ticks[0] == 0


class JoinsWhileItSamples(Assessor):
    """The assessor of a room whose event loop applies Bo's join while its physics thread is
    past the sample of ``join_after`` in a call (rooms.room.Room.join applies it at once)."""

    def __init__(self, core: RoomCore, join_after: int) -> None:
        super().__init__(core)
        self.join_after = join_after

    def sample(self, core: RoomCore, tick: int, state=None) -> None:
        super().sample(core, tick, state)
        if tick == self.join_after:  # the core's tick is still the call's start
            core.apply(Joined(core.tick, 2, "bo", "trainee"))


@pytest.mark.parametrize("join_after", [20, 40])  # mid-call; after the call's last sample
def test_a_join_while_the_physics_runs_is_assessed_from_its_tick_as_its_replay_is(join_after):
    core = RoomCore(lattice_source(SHAPE), RoomConfig(), log=[])
    core.assessor = JoinsWhileItSamples(core, join_after)
    core.apply(Joined(0, 1, "ana", "trainee"))
    core.apply(Requested(0, 1, wire.Grab(seq=1, node=top_node())))
    core.advance(40)  # one call of the lazy loop (RoomConfig.ticks_per_wake): Bo joins in it
    core.apply(Requested(core.tick, 2, wire.Grab(seq=1, node=top_node(2, 2))))
    core.advance(40)
    again = RoomCore(lattice_source(SHAPE), RoomConfig())
    again.assessor = Assessor(again)
    replay(again, core.log, core.tick)
    live = core.assessor.result()
    assert live == again.assessor.result()
    bo = live["trainees"][1]
    assert bo["force_series"]["t_s"][:2] == pytest.approx([0.01, 0.02])  # from tick 10 on


def test_a_grasp_ends_at_the_first_sample_after_its_user_left_and_only_then():
    # The departed users are looked for only when the users changed (rooms.assessment._users).
    core, _node = _held_core(assessed=True)
    core.advance(20)
    record = core.assessor.records[1]
    grasp = record.open
    assert grasp is not None and grasp.samples == 2
    core.apply(Left(core.tick, 1, "left"))
    core.advance(20)
    assert record.open is None and record.grasps == [grasp] and grasp.samples == 2
    core.apply(Joined(core.tick, 2, "bo", "trainee"))
    core.advance(20)
    assert record.open is None and record.series.points()[1][-1] == grasp.force
    assert core.assessor.records[2].series.points()[1] == [0.0, 0.0]


WHOLE_BODY = (12, 6, 12)  # five grabs at the default depth: the banded whole body


def _five_dragging(kept: bool, ticks: int):
    """A 12×6×12 core of five trainees dragging, advanced in 60 calls of ``ticks`` ticks, with
    the states kept for its samples or (``kept`` False) none kept, its advance split at each
    sample as before issue 22's item 2; (the core, its advance calls)."""
    core = RoomCore(lattice_source(WHOLE_BODY), RoomConfig())
    core.assessor = Assessor(core)
    if not kept:
        core._kept, core._kept_model = TickStates(core.sim.model, most=0), core.sim.model
    rest = core.source.model.node_rest_position
    nodes = [int(np.ravel_multi_index((x, 5, z), WHOLE_BODY)) for x, z in GRABS]
    for user, node in enumerate(nodes, 1):
        core.apply(Joined(0, user, f"u{user}", "trainee"))
        core.apply(Requested(0, user, wire.Grab(seq=1, node=node)))
    calls = [0]
    advance = core.sim.advance_ticks

    def counted(*args):
        calls[0] += 1
        return advance(*args)

    core.sim.advance_ticks = counted
    for cycle in range(60):
        for user, node in enumerate(nodes, 1):
            lift = 0.003 * (1 + 0.5 * math.sin(cycle / 10 + user))
            target = (rest[node] + [0.0, lift, 0.0]).tolist()
            core.apply(Requested(core.tick, user, wire.Drag(seq=cycle + 2, target_m=target)))
        core.advance(ticks)
    return core, calls[0]


GRABS = ((2, 2), (2, 9), (9, 2), (9, 9), (6, 6))


# A room's cycle, and a lazy loop's longest call (its 5 samples inside: one more than it keeps).
@pytest.mark.parametrize(("ticks", "advances"), [(4, 60), (60, 120)])
def test_a_whole_body_room_samples_from_kept_states_in_one_advance_per_call(ticks, advances):
    kept, kept_calls = _five_dragging(True, ticks)
    split, split_calls = _five_dragging(False, ticks)
    assert kept.sim._banded and kept_calls == advances and split_calls > advances
    assert kept.assessor.result() == split.assessor.result()
    assert kept.state_hash() == split.state_hash()
