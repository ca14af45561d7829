"""The replay's playback clock, driven by a fake clock: what each cycle advances at each speed,
pause, seek, the end and a replayer that cannot keep up."""

import pytest

from rooms.playback import ENDED, PAUSED, PLAYING, Playback, Step

CYCLE_S = 0.004  # 250 Hz cycles of 4 ticks at 1 kHz


def playback(start=0, end=10_000, now=0.0, **kw) -> Playback:
    return Playback(start, end, physics_hz=1000.0, cycle_ticks=4, now=now, **kw)


def run_cycles(p: Playback, cycles: int, now: float = 0.0) -> tuple[list[int], float]:
    """Run ``cycles`` cycles from ``now`` with a replayer that does what it is told at once."""
    advanced = []
    for _ in range(cycles):
        now += CYCLE_S
        step = p.step(now)
        if step.seek is not None:
            p.reached(step.seek, now, seeked=True)
            advanced.append(0)
        else:
            p.reached(p.tick + step.ticks, now)
            advanced.append(step.ticks)
    return advanced, now


def test_a_new_playback_is_paused_at_the_start_and_moves_nothing():
    p = playback(start=500)
    assert (p.state, p.tick, p.speed) == (PAUSED, 500, 1.0)
    assert run_cycles(p, 10)[0] == [0] * 10


@pytest.mark.parametrize(
    ("speed", "per_cycle"),
    [(1.0, [4] * 8), (0.25, [1] * 8), (8.0, [32] * 8), (0.5, [2] * 8), (2.0, [8] * 8)],
)
def test_each_cycle_advances_its_share_of_the_speed(speed, per_cycle):
    p = playback()
    p.set_speed(speed, 0.0)
    p.play(0.0)
    assert run_cycles(p, 8)[0] == per_cycle


def test_a_fractional_speed_spreads_its_ticks_over_the_cycles_without_drift():
    p = playback()
    p.set_speed(0.3, 0.0)  # 1.2 ticks a cycle
    p.play(0.0)
    advanced, _ = run_cycles(p, 1000)
    assert set(advanced) == {1, 2}
    assert sum(advanced) == 1200  # 4 s of wall time at 0.3x: 1.2 s of recording


def test_pause_stops_the_ticks_and_play_goes_on_from_where_it_paused():
    p = playback()
    p.play(0.0)
    _, now = run_cycles(p, 10)
    p.pause(now)
    assert p.state == PAUSED
    _, now = run_cycles(p, 50, now)  # paused for 200 ms: nothing is owed afterwards
    assert p.tick == 40
    p.play(now)
    advanced, _ = run_cycles(p, 3, now)
    assert advanced == [4, 4, 4] and p.tick == 52


def test_a_speed_change_while_playing_keeps_the_tick_showing():
    p = playback()
    p.play(0.0)
    _, now = run_cycles(p, 5)
    p.set_speed(4.0, now)
    advanced, _ = run_cycles(p, 2, now)
    assert advanced == [16, 16] and p.tick == 20 + 32


@pytest.mark.parametrize("speed", [0.0, -1.0, 0.2, 8.5, float("nan")])
def test_a_speed_out_of_range_is_refused_and_changes_nothing(speed):
    p = playback()
    with pytest.raises(ValueError, match="speed"):
        p.set_speed(speed, 0.0)
    assert p.speed == 1.0


def test_a_seek_is_one_cycle_of_its_own_then_playing_goes_on_from_there():
    p = playback()
    p.play(0.0)
    p.seek(5000, 0.0)
    assert p.shown_tick == 5000
    assert p.step(0.004) == Step(seek=5000)
    p.reached(5000, 2.0, seeked=True)  # the seek took two seconds: they are not owed
    assert p.step(2.004) == Step(ticks=4)


def test_seeks_before_their_cycle_coalesce_into_the_last():
    p = playback()
    for tick in (100, 2000, 300):
        p.seek(tick, 0.0)
    assert p.step(0.004) == Step(seek=300)
    p.reached(300, 0.004, seeked=True)
    assert p.step(0.008) == Step()  # paused: a seek does not start playing


@pytest.mark.parametrize("tick", [-1, 99, 10_001])
def test_a_seek_outside_the_recording_is_refused(tick):
    p = playback(start=100)
    with pytest.raises(ValueError, match="outside the recording: it has ticks 100 to 10000"):
        p.seek(tick, 0.0)
    assert p.pending_seek is None


def test_playing_stops_at_the_last_tick_and_ends():
    p = playback(end=10)
    p.play(0.0)
    advanced, now = run_cycles(p, 5)
    assert advanced == [4, 4, 2, 0, 0] and p.tick == 10 and p.state == ENDED
    p.pause(now)
    assert p.state == ENDED


def test_play_after_the_end_plays_again_from_the_start():
    p = playback(start=3, end=10)
    p.play(0.0)
    _, now = run_cycles(p, 3)
    assert p.state == ENDED
    p.play(now)
    assert p.state == PLAYING and p.step(now + CYCLE_S) == Step(seek=3)


def test_a_seek_back_from_the_end_pauses_there_and_a_seek_to_the_end_ends():
    p = playback(end=10)
    p.play(0.0)
    _, now = run_cycles(p, 3)
    p.seek(5, now)
    assert p.state == PAUSED
    p.seek(10, now)
    run_cycles(p, 1, now)
    assert p.state == ENDED


def test_a_replayer_that_can_go_no_further_ends_the_playback_where_it_is():
    p = playback(end=100)
    p.play(0.0)
    p.step(0.004)
    p.reached(4, 0.004, stuck=True)
    assert p.state == ENDED and p.tick == 4


def test_an_empty_recording_has_ended_and_play_does_nothing():
    p = playback(start=7, end=7)
    p.play(0.0)
    assert p.state == ENDED and p.step(1.0) == Step()


def test_a_late_cycle_catches_up_a_few_cycles_at_once():
    p = playback()
    p.play(0.0)
    assert p.step(0.012) == Step(ticks=12)  # three cycles late: 12 ticks in one call
    p.reached(12, 0.012)
    assert p.dropped_ticks == 0


def test_a_replayer_too_slow_for_its_speed_drops_the_debt_instead_of_running_ever_later():
    p = playback(max_lag_s=0.25)
    p.set_speed(8.0, 0.0)
    p.play(0.0)
    step = p.step(1.0)  # a second late at 8x: 8000 ticks owed
    assert step == Step(ticks=p.max_ticks) and p.max_ticks == 128
    assert p.dropped_ticks == 8000 - 128
    p.reached(128, 1.0)
    assert p.step(1.004) == Step(ticks=32)  # on from now, at its speed


def test_bad_spans_are_refused():
    with pytest.raises(ValueError, match="start <= end"):
        playback(start=5, end=4)
    with pytest.raises(ValueError, match="positive"):
        Playback(0, 1, physics_hz=1000.0, cycle_ticks=0, now=0.0)
