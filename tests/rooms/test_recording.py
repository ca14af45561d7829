"""rooms.recording: a Recorder hands out a chunk with a state hash at the first boundary after
each hash interval of room time and a keyframe every keyframe interval, every input in order
once; a frozen room's requests still come out; a Recording refuses parts that do not fit."""

import dataclasses
import itertools
import math

import pytest
from driver import FakeClock, drain, join, make_room, request, run, top_node

from rooms import checkpoint
from rooms.inputs import Joined, Requested
from rooms.recording import Keyframe, Recorder, Recording, StateMark


def _recorded(seconds: float, **recorder):
    """A room in which one trainee grabs and drags for ``seconds``, recorded from its start:
    the room and the chunks."""
    clock = FakeClock()
    room = make_room(clock)
    recorder = Recorder(room.core, **recorder)
    chunks = [recorder.boundary()]
    ana = join(room, "ana")
    request(room, ana, "grab", node=top_node())
    target = room.source.model.node_rest_position[top_node()]
    room.drags_sent = room.cycles = 0

    def each_cycle(room):
        room.cycles += 1
        if room.cycles % 4 == 0:  # about 60 a second, as a browser sends them
            lift = [0.0, 0.004 * math.sin(5 * clock.now), 0.0]
            request(room, ana, "drag", target_m=(target + lift).tolist())
            room.drags_sent += 1
        drain(ana)
        chunk = recorder.boundary()
        if chunk is not None:
            chunks.append(chunk)

    run(room, clock, seconds, each_cycle=each_cycle)
    return room, recorder, chunks


@pytest.fixture(scope="module")
def recorded():
    return _recorded(2.5, hash_interval_s=0.5, keyframe_interval_s=1.0)


def test_the_first_chunk_holds_the_start(recorded):
    _, _, chunks = recorded
    first = chunks[0]
    assert (first.number, first.first_index, first.inputs, first.end_tick) == (0, 0, (), 0)
    assert first.keyframe is not None and (first.keyframe.tick, first.keyframe.log_index) == (0, 0)
    assert first.marks == (StateMark(0, 0, first.keyframe.snapshot.state_hash),)


def test_a_hash_comes_at_the_first_boundary_after_each_interval(recorded):
    room, recorder, chunks = recorded
    ticks = [c.marks[-1].tick for c in chunks]
    per_cycle = room.config.ticks_per_cycle
    assert recorder.hash_ticks == 500 and len(ticks) == 1 + room.core.tick // 500
    for before, after in itertools.pairwise(ticks):
        assert 500 <= after - before < 500 + per_cycle
    keyframes = [c.keyframe.tick for c in chunks if c.keyframe is not None]
    assert len(keyframes) == 3 and all(b - a >= 1000 for a, b in itertools.pairwise(keyframes))


def test_every_input_comes_out_once_in_order(recorded):
    room, _, chunks = recorded
    inputs = [e for c in chunks for e in c.inputs]
    assert [c.first_index for c in chunks] == [
        sum(len(c.inputs) for c in chunks[:i]) for i in range(len(chunks))
    ]
    assert isinstance(inputs[0], Joined) and inputs[1].message.type == "grab"
    drags = [e for e in inputs if isinstance(e, Requested) and e.message.type == "drag"]
    assert len(drags) == room.drags_sent - len(room.inbox) > 100  # the inbox: for the next cycle
    assert [e.tick for e in inputs] == sorted(e.tick for e in inputs)
    assert room.core.log == []  # drained


def test_a_mark_is_the_core_hash_where_it_was_taken():
    clock = FakeClock()
    room = make_room(clock)
    recorder = Recorder(room.core, hash_interval_s=0.1)
    recorder.boundary()
    join(room, "ana")
    run(room, clock, 0.1)
    chunk = recorder.boundary()
    assert chunk.marks == (StateMark(room.core.tick, 1, room.core.state_hash()),)
    assert recorder.boundary() is None  # not due again


def test_a_frozen_room_still_hands_out_its_requests():
    clock = FakeClock()
    room = make_room(clock)
    recorder = Recorder(room.core, max_chunk_inputs=5)
    recorder.boundary()
    teacher = join(room, "teacher", role="instructor")
    request(room, teacher, "freeze")
    run(room, clock, 0.05)
    tick = room.core.tick
    for seq in range(5):
        request(room, teacher, "set_depth", seq=seq, policy="fixed", depth=1)
    run(room, clock, 0.05)
    chunk = recorder.boundary()
    assert room.core.tick == tick and chunk is not None and len(chunk.inputs) == 7
    assert chunk.keyframe is None


def test_a_snapshot_taken_at_the_boundary_is_the_keyframe():
    clock = FakeClock()
    room = make_room(clock)
    recorder = Recorder(room.core)
    assert recorder.keyframe_due
    snapshot = checkpoint.capture(room.core)
    chunk = recorder.boundary(snapshot)
    assert chunk.keyframe.snapshot is snapshot and not recorder.keyframe_due
    encoded = chunk.keyframe.encode()
    assert encoded == Keyframe(0, 0, encoded.blob)
    assert checkpoint.decode(encoded.blob).state_hash == snapshot.state_hash


def test_a_snapshot_of_another_tick_is_refused():
    clock = FakeClock()
    room = make_room(clock)
    snapshot = checkpoint.capture(room.core)
    recorder = Recorder(room.core)
    run(room, clock, 0.02)
    with pytest.raises(ValueError, match="snapshot of tick 0 at tick"):
        recorder.boundary(snapshot)
    with pytest.raises(ValueError, match="snapshot of tick 0 at tick"):
        recorder.finish(snapshot)


def test_a_snapshot_taken_as_the_room_ends_is_the_last_mark():
    clock = FakeClock()
    room = make_room(clock)
    recorder = Recorder(room.core)
    recorder.boundary()
    join(room, "ana")
    snapshot = checkpoint.capture(room.core)
    last = recorder.finish(snapshot)
    assert last.marked[-1].snapshot is snapshot
    assert last.marks[-1] == StateMark(room.core.tick, 1, room.core.state_hash())


def test_a_finished_recording_takes_no_more():
    clock = FakeClock()
    room = make_room(clock)
    recorder = Recorder(room.core)
    recorder.boundary()
    join(room, "ana")
    last = recorder.finish()
    assert last.final and last.number == 1 and len(last.inputs) == 1
    assert last.marks[-1].log_index == 1 and not recorder.keyframe_due
    again = Recorder(room.core)
    again.boundary()
    assert again.finish().marks == ()  # nothing since its last mark: no second one there
    for call in (recorder.boundary, recorder.finish):
        with pytest.raises(ValueError, match="finished"):
            call()


@pytest.mark.parametrize(
    "settings, message",
    [({"hash_interval_s": 0}, "hash_interval_s"),
     ({"keyframe_interval_s": -1.0}, "keyframe_interval_s"),
     ({"max_chunk_inputs": 0}, "max_chunk_inputs")],
)  # fmt: skip
def test_bad_settings_are_refused(settings, message):
    room = make_room(FakeClock())
    with pytest.raises(ValueError, match=message):
        Recorder(room.core, **settings)


def test_chunks_put_together_make_the_recording(recorded):
    _, _, chunks = recorded
    whole = Recording.from_chunks(chunks)
    assert not whole.complete and whole.end_tick == chunks[-1].end_tick
    assert len(whole.inputs) == chunks[-1].end_index
    assert [k.tick for k in whole.keyframes] == [c.keyframe.tick for c in chunks if c.keyframe]
    with pytest.raises(ValueError, match=r"chunk 2 .* where chunk 1"):
        Recording.from_chunks([chunks[0], *chunks[2:]])
    with pytest.raises(ValueError, match="first keyframe"):
        Recording.from_chunks(chunks[1:])


def test_a_recording_whose_parts_do_not_fit_is_refused(recorded):
    _, _, chunks = recorded
    whole = Recording.from_chunks(chunks)
    late = StateMark(whole.end_tick + 1, 0, "0" * 32)
    cases = [
        ({"keyframes": whole.keyframes[1:]}, "keyframe at its start tick"),
        ({"end_tick": -1}, "before start tick"),
        ({"hashes": [*whole.hashes, late]}, r"hash .* outside the recording"),
        ({"hashes": whole.hashes[::-1]}, "out of order"),
        ({"inputs": whole.inputs[::-1]}, "input 1 at tick"),
    ]
    for changes, message in cases:
        with pytest.raises(ValueError, match=message):
            dataclasses.replace(whole, **changes)


def test_capture_due_says_whether_the_next_boundary_captures(monkeypatch):
    # web.keeper captures first, off the event loop, when it does (rooms.recording).
    captured = []
    real = checkpoint.capture
    monkeypatch.setattr(checkpoint, "capture", lambda core: captured.append(1) or real(core))
    clock = FakeClock()
    room = make_room(clock)
    recorder = Recorder(room.core, hash_interval_s=0.05, keyframe_interval_s=10.0)
    ana = join(room, "ana")
    request(room, ana, "grab", node=top_node())
    seen = []
    for _ in range(60):
        due, captured[:] = recorder.capture_due, []
        recorder.boundary()
        seen.append((due, bool(captured)))
        room.run_cycle()
        drain(ana)
    assert all(due == took for due, took in seen)
    assert (True, True) in seen and (False, False) in seen


def test_quiet_says_whether_the_next_boundary_hands_out_nothing():
    # web.keeper asks only this on most cycles; a hash due and a full log each end the quiet.
    clock = FakeClock()
    room = make_room(clock)
    recorder = Recorder(room.core, hash_interval_s=0.2, keyframe_interval_s=10.0,
                        max_chunk_inputs=3)  # fmt: skip
    ana = join(room, "ana")
    request(room, ana, "grab", node=top_node())
    target = room.source.model.node_rest_position[top_node()]
    seen = []
    for cycle in range(120):
        if cycle % 3 == 0 and cycle < 40:  # a burst of drags: the log fills before a hash
            lifted = target.copy()
            lifted[1] += 1e-4 * cycle
            request(room, ana, "drag", target_m=lifted.tolist())
        quiet, full = recorder.quiet, len(room.core.log) >= 3
        seen.append((quiet, recorder.boundary() is None, full))
        room.run_cycle()
        drain(ana)
    assert all(quiet == nothing for quiet, nothing, _ in seen)
    assert {(True, True), (False, False)} <= {(q, n) for q, n, _ in seen}
    assert any(not quiet and full for quiet, _, full in seen)  # a chunk for its inputs alone
    recorder.finish()
    assert not recorder.quiet  # its boundary refuses: not quiet
