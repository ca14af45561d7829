"""rooms.replayer: the scripted session (tests/rooms/session.py) recorded live and played again
passes every recorded hash, and a seek to any tick, from the nearest keyframe, gives the state
the live room had there; a tampered hash is reported, not hidden; a cut-off recording plays to
its last whole chunk; ticks outside the recording are refused."""

import dataclasses

import pytest
from driver import SHAPE
from session import run_session

from rooms import RoomConfig, lattice_source
from rooms.checkpoint import CheckpointError
from rooms.core import RoomCore
from rooms.recording import Recorder, Recording, StateMark
from rooms.replayer import Replayer

KEYFRAME_INTERVAL_S = 2.0


@pytest.fixture(scope="module")
def session():
    chunks = []

    def on_start(room):
        room.recorder = Recorder(room.core, keyframe_interval_s=KEYFRAME_INTERVAL_S)
        chunks.append(room.recorder.boundary())

    def at_boundary(room, _elapsed):
        chunk = room.recorder.boundary()
        if chunk is not None:
            chunks.append(chunk)

    room, live = run_session(on_start=on_start, at_boundary=at_boundary)
    chunks.append(room.recorder.finish())
    return room, live, chunks


@pytest.fixture(scope="module")
def recording(session):
    return Recording.from_chunks(session[2])


def _replayer(room, recording, **kwargs):
    return Replayer(room.source, recording, room.config, **kwargs)


def test_the_recording_holds_the_session(session, recording):
    room, _, _ = session
    assert recording.complete and not recording.truncated
    assert (recording.start_tick, recording.end_tick) == (0, room.core.tick)
    assert len(recording.keyframes) == 1 + room.core.tick // 2000
    assert len(recording.hashes) >= room.core.tick // 1000
    assert sum(1 for e in recording.inputs if getattr(e, "message", None)) > 400  # the drags


def test_playing_it_through_passes_every_recorded_hash(session, recording):
    room, _, _ = session
    replayer = _replayer(room, recording)
    while not replayer.at_end:
        assert replayer.advance(777) > 0
    assert replayer.tick == recording.end_tick
    assert replayer.mismatch_tick is None
    assert replayer.checked_tick == recording.hashes[-1].tick == recording.end_tick
    assert replayer.core.state_hash() == room.core.state_hash()
    assert replayer.advance(10) == 0


def test_a_seek_to_any_tick_gives_the_live_state_there(session, recording):
    room, live, _ = session
    replayer = _replayer(room, recording)
    keyframes = [k.tick for k in recording.keyframes]
    ticks = sorted(live)
    # around each keyframe, the freeze, and a spread; visited out of order, back and forth
    wanted = {t for k in keyframes for t in (k - 4, k, k + 4)} | set(ticks[:: len(ticks) // 9])
    wanted = [t for t in sorted(wanted) if t in live]
    order = wanted[::2] + wanted[1::2][::-1]
    for tick in order:
        replayer.seek(tick)
        assert replayer.tick == tick
        assert replayer.core.state_hash() == live[tick], f"tick {tick}"
    assert replayer.mismatch_tick is None


def test_a_seek_restores_only_when_it_must(session, recording):
    room, _, _ = session
    built = []
    replayer = _replayer(room, recording, on_core=built.append)
    assert built == [replayer.core]
    replayer.seek(recording.keyframes[1].tick - 8)  # ahead, no keyframe between: goes on
    assert len(built) == 1
    replayer.seek(recording.keyframes[2].tick + 8)  # past a keyframe: restores it
    replayer.seek(recording.keyframes[1].tick)  # back
    assert len(built) == 3 and built[-1] is replayer.core


def test_a_tampered_hash_is_reported_and_the_replay_goes_on(session, recording):
    room, _, _ = session
    marks = list(recording.hashes)
    index = len(marks) // 2
    marks[index] = StateMark(marks[index].tick, marks[index].log_index, "0" * 32)
    replayer = _replayer(room, dataclasses.replace(recording, hashes=marks))
    while not replayer.at_end:
        replayer.advance(1000)
    assert replayer.mismatch_tick == marks[index].tick
    assert replayer.checked_tick == recording.end_tick  # the later hashes still match


def test_a_cut_off_recording_plays_to_its_last_whole_chunk(session):
    room, _, chunks = session
    kept = chunks[: len(chunks) * 2 // 3]
    recording = Recording.from_chunks(kept)
    replayer = _replayer(room, recording)
    assert replayer.truncated and recording.end_tick == kept[-1].end_tick
    replayer.seek(recording.end_tick)
    assert replayer.core.state_hash() == kept[-1].marks[-1].state_hash
    assert replayer.mismatch_tick is None and replayer.checked_tick == recording.end_tick
    with pytest.raises(ValueError, match="outside the recording"):
        replayer.seek(recording.end_tick + 1)


def test_ticks_outside_the_recording_are_refused(session, recording):
    room, _, _ = session
    replayer = _replayer(room, recording)
    for tick in (-1, recording.end_tick + 1):
        with pytest.raises(ValueError, match=f"tick {tick} is outside the recording"):
            replayer.seek(tick)
    with pytest.raises(ValueError, match="ticks: expected >= 0"):
        replayer.advance(-1)


def test_a_recording_of_another_body_does_not_restore(recording):
    other = lattice_source((SHAPE[0] + 1, SHAPE[1], SHAPE[2]))
    with pytest.raises(CheckpointError) as refused:
        Replayer(other, recording, RoomConfig())
    assert refused.value.code == "checkpoint_model"


def test_a_long_stretch_without_inputs_or_marks_plays_in_calls_the_engine_takes():
    core = RoomCore(lattice_source(SHAPE), RoomConfig())
    recorder = Recorder(core, hash_interval_s=100.0, keyframe_interval_s=100.0)
    chunks = [recorder.boundary()]
    for _ in range(3):
        core.advance(4000)  # 12,000 ticks: past what one engine call may step (10,000)
    chunks.append(recorder.finish())
    replayer = Replayer(core.source, Recording.from_chunks(chunks), core.config)
    replayer.seek(12_000)
    assert replayer.mismatch_tick is None and replayer.checked_tick == 12_000
