"""loadtest.own_delays: the collector held off while a run measures, its pauses timed."""

from __future__ import annotations

import gc
import itertools

import pytest

from loadtest.own_delays import CollectorPauses, QuietCollector, runqueue_wait_s


@pytest.fixture
def collector():
    """The collector as the test found it, whatever the test did."""
    saved = gc.get_threshold()
    yield
    gc.unfreeze()
    gc.set_threshold(*saved)


def test_a_quiet_collector_freezes_what_is_held_and_raises_the_young_threshold(collector):
    before = gc.get_threshold()
    held = [object() for _ in range(100)]
    quiet = QuietCollector(gen0=12_345)
    quiet.start()
    assert gc.get_freeze_count() >= len(held)
    assert gc.get_threshold() == (12_345, before[1], before[2])
    quiet.start()  # a second start keeps the collector as the first left it
    quiet.stop()
    assert gc.get_freeze_count() == 0
    assert gc.get_threshold() == before
    quiet.stop()  # and a second stop changes nothing
    assert gc.get_threshold() == before


def test_a_quiet_collector_refuses_a_threshold_below_one():
    with pytest.raises(ValueError, match="gen0"):
        QuietCollector(gen0=0)


def test_collector_pauses_are_timed_by_generation_on_the_injected_clock(collector):
    ticks = itertools.count()
    pauses = CollectorPauses(clock=lambda: float(next(ticks)))
    pauses.start()
    try:
        gc.collect(2)
        gc.collect(0)
    finally:
        pauses.stop()
    gc.collect()  # not counted: stopped
    figures = pauses.figures()
    # each collection read the clock once at its start and once at its end: one tick each
    assert figures["collections"] == len(pauses.pauses) >= 2
    assert figures["pause_max_s"] == 1.0 and figures["pause_total_s"] == figures["collections"]
    assert figures["by_generation"][2] >= 1 and figures["by_generation"][0] >= 1
    assert pauses._callback not in gc.callbacks


def test_no_collection_no_pause():
    assert CollectorPauses().figures() == {
        "collections": 0, "pause_total_s": 0, "pause_max_s": 0.0, "by_generation": [0, 0, 0],
    }  # fmt: skip


def test_runqueue_wait_reads_the_schedulers_second_field(tmp_path):
    stat = tmp_path / "schedstat"
    stat.write_text("123456789 2500000000 77\n")
    assert runqueue_wait_s(str(stat)) == 2.5
    assert runqueue_wait_s(str(tmp_path / "missing")) is None
    stat.write_text("garbage\n")
    assert runqueue_wait_s(str(stat)) is None
