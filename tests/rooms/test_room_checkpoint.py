"""rooms.checkpoint: a core captured mid-session, written and read back, restores to the same
state hash, and the rest of the session's input log then gives the same hash at every tick;
a blob that is truncated, damaged, of another version, body or room is refused by name."""

import hashlib
import io
import json
import zlib

import numpy as np
import pytest
from driver import SHAPE, FakeClock, join, make_room, request, run, top_node
from session import run_session

from rooms import RoomConfig, lattice_source
from rooms.checkpoint import (
    CHECKSUM_BYTES,
    FORMAT_VERSION,
    MAGIC,
    PREFIX,
    ZLIB_LEVEL,
    CheckpointError,
    CoreSnapshot,
    _records,
    capture,
    decode,
    encode,
    restore,
)
from rooms.inputs import Joined, Requested
from rooms.outputs import Send
from rooms.replay import replay
from wire import decode_control

#: Seconds into the session (tests/rooms/session.py) to capture at: three grabs and their
#: leases after the stall; frozen after a material change; a user dropped; near the end.
CAPTURE_AT = (2.5, 4.2, 6.5, 9.5)
#: Ticks the rest of the log is replayed from each capture (the session's whole remainder would
#: add seconds without adding a case).
WINDOW_TICKS = 500


@pytest.fixture(scope="module")
def session():
    taken = []

    def at_boundary(room, elapsed):
        if len(taken) < len(CAPTURE_AT) and elapsed >= CAPTURE_AT[len(taken)]:
            taken.append((encode(capture(room.core)), len(room.core.log)))

    room, hashes = run_session(at_boundary=at_boundary)
    return room, hashes, taken


def test_the_captures_hold_what_they_claim(session):
    _, _, taken = session
    headers = [decode(blob).header for blob, _ in taken]
    grabbing, frozen, dropped, late = headers
    assert len(grabbing["leases"]) == 3 and all(u["grab"] for u in grabbing["users"][:3])
    assert len(grabbing["leases"][0]["nodes"]) > 1  # the lock radius covers neighbours
    assert frozen["settings"]["frozen"] and frozen["material_applied"]
    assert frozen["settings"]["material"]["relaxation_ratio"] == 0.3
    bo = next(u for u in dropped["users"] if u["name"] == "bo")
    assert bo["grab"] is None and len(dropped["users"]) == 5
    assert len(late["users"]) == 4 and late["tick"] > dropped["tick"] > frozen["tick"]


@pytest.mark.parametrize("index", range(len(CAPTURE_AT)))
def test_the_rest_of_the_log_replays_the_same_from_a_checkpoint(session, index):
    room, live, taken = session
    blob, applied = taken[index]
    snapshot = decode(blob)
    core = restore(room.source, room.config, snapshot)
    assert core.state_hash() == snapshot.state_hash and core.tick == snapshot.tick
    end = min(snapshot.tick + WINDOW_TICKS, room.core.tick)
    rest = [e for e in room.core.log[applied:] if e.tick <= end]
    hashes = {}
    replay(core, rest, end, on_tick=lambda c: hashes.__setitem__(c.tick, c.state_hash()))
    common = [t for t in hashes if t in live]
    assert len(common) >= (end - snapshot.tick) // 5  # the live hashes: one per cycle
    mismatched = [t for t in common if hashes[t] != live[t]]
    assert not mismatched, f"first mismatch at tick {mismatched[:1]}"


def _small_room():
    clock = FakeClock()
    room = make_room(clock, lock_radius_m=0.006)
    ana = join(room, "ana")
    join(room, "teacher", role="instructor")
    request(room, ana, "grab", node=top_node())
    run(room, clock, 0.02)
    request(room, ana, "drag", target_m=[0.02, 0.026, 0.02])
    run(room, clock, 0.02)
    return room, clock, ana


def test_capturing_changes_nothing():
    def hashes(capturing: bool):
        room, clock, ana = _small_room()
        seen = []
        for step in range(10):
            request(room, ana, "drag", target_m=[0.02, 0.026 - step * 2e-4, 0.02])
            each_cycle = (lambda r: capture(r.core)) if capturing else None
            run(room, clock, 0.01, each_cycle=each_cycle)
            seen.append(room.core.state_hash())
        return seen

    assert hashes(True) == hashes(False)


def test_an_uncompressed_blob_reads_back_the_same():
    room, _, _ = _small_room()
    snapshot = capture(room.core)
    assert snapshot.state_hash == room.core.state_hash()  # computed from the snapshot alone
    plain, packed = encode(snapshot, compress=False), encode(snapshot)
    assert len(packed) < len(plain)
    for blob in (plain, packed):
        core = restore(room.source, room.config, decode(blob))
        assert core.state_hash() == room.core.state_hash()


def test_a_capture_is_hashed_once_for_its_write_its_blob_and_its_mark(monkeypatch):
    import rooms.checkpoint as module

    room, _, _ = _small_room()
    snapshot = capture(room.core)
    hashed = []
    real_hash = module.snapshot_hash
    monkeypatch.setattr(module, "snapshot_hash", lambda s: hashed.append(s) or real_hash(s))
    first = snapshot.state_hash
    blob = encode(snapshot)
    assert snapshot.state_hash == first == decode(blob).state_hash == room.core.state_hash()
    assert hashed == [snapshot]


def _one_stream(arrays: dict, compress: bool) -> bytes:
    """The array section as a single write_array stream, deflated in one call."""
    records = io.BytesIO()
    for array in arrays.values():
        np.lib.format.write_array(records, np.asarray(array), allow_pickle=False)
    raw = records.getvalue()
    return zlib.compress(raw, ZLIB_LEVEL) if compress else raw


@pytest.mark.parametrize("compress", [True, False])
def test_a_blob_holds_the_bytes_of_one_write_array_stream(compress):
    room, _, _ = _small_room()
    snapshot = capture(room.core)
    blob = encode(snapshot, compress=compress)
    _, _, _, header_bytes, array_bytes = PREFIX.unpack_from(blob)
    start = PREFIX.size + header_bytes
    assert blob[start : start + array_bytes] == _one_stream(snapshot.arrays, compress)
    rng = np.random.default_rng(7)  # views fed in pieces, past write_array's 16 MiB buffer
    large = {
        "a": rng.standard_normal((700_000, 3)),
        "b": np.arange(3, dtype=np.int32),
        "c": np.zeros((0, 3)),
        "d": np.asfortranarray(rng.standard_normal((40, 3))),
    }
    pieces = [piece for array in large.values() for piece in _records(array)]
    deflate = zlib.compressobj(ZLIB_LEVEL)
    deflated = b"".join([*(deflate.compress(piece) for piece in pieces), deflate.flush()])
    assert deflated == _one_stream(large, True)
    assert b"".join(bytes(piece) for piece in pieces) == _one_stream(large, False)


def test_a_prepared_core_has_its_bodys_digests_taken(monkeypatch):
    import rooms.checkpoint as module
    from tissue import statehash

    monkeypatch.setattr(module, "_fingerprints", type(module._fingerprints)())
    monkeypatch.setattr(statehash, "_model_digests", type(statehash._model_digests)())
    room, _, _ = _small_room()
    assert module.prepare(room.core).state_hash == room.core.state_hash()
    assert room.core.source.model in module._fingerprints
    assert room.core.sim.model in statehash._model_digests


def test_a_restored_core_keeps_the_leases_and_answers_as_the_original():
    room, _, _ = _small_room()
    original = room.core
    restored = restore(room.source, room.config, decode(encode(capture(original))))
    assert restored.active_nodes == original.active_nodes and not restored.at_rest
    text = json.dumps({"type": "grab", "seq": 3, "node": top_node() + 1})  # within ana's lease
    entries = [Joined(original.tick, original.next_user, "bo", "trainee")]
    entries.append(Requested(original.tick, original.next_user, decode_control(text, "client")))
    answers = []
    for core in (original, restored):
        core.take_outputs()
        for entry in entries:
            core.apply(entry)
        answers.append(core.take_outputs())
    assert answers[0] == answers[1]
    kinds = [type(m).__name__ if not isinstance(m, Send) else m.message.type for m in answers[1]]
    assert kinds == ["Arrived", "grab_refused", "error"]
    assert restored.state_hash() == original.state_hash()


@pytest.fixture(scope="module")
def blob():
    room, _, _ = _small_room()
    return room, encode(capture(room.core))


def _refused(code, blob, source=None, config=None):
    return _refused_snapshot(code, decode(blob), source, config)


def _refused_snapshot(code, snapshot, source=None, config=None):
    with pytest.raises(CheckpointError) as caught:
        restore(source or lattice_source(SHAPE), config or RoomConfig(lock_radius_m=0.006),
                snapshot)  # fmt: skip
    assert caught.value.code == code, caught.value
    return caught.value.message


def test_a_truncated_blob_is_refused_at_every_cut(blob):
    _, whole = blob
    header_bytes = PREFIX.unpack_from(whole)[3]
    cuts = [0, 4, len(MAGIC), 10, PREFIX.size, PREFIX.size + header_bytes // 2,
            PREFIX.size + header_bytes + 5, len(whole) // 2, len(whole) - CHECKSUM_BYTES,
            len(whole) - 1]  # fmt: skip
    for cut in cuts:
        with pytest.raises(CheckpointError) as caught:
            decode(whole[:cut])
        assert caught.value.code == "checkpoint_corrupt", cut
    with pytest.raises(CheckpointError, match="truncated"):
        decode(whole[:-1])


def test_a_damaged_blob_is_refused_by_its_checksum(blob):
    _, whole = blob
    header_bytes = PREFIX.unpack_from(whole)[3]
    for where in (PREFIX.size + 3, PREFIX.size + header_bytes + 40, len(whole) - 2):
        damaged = bytearray(whole)
        damaged[where] ^= 0x10
        with pytest.raises(CheckpointError, match="checksum") as caught:
            decode(bytes(damaged))
        assert caught.value.code == "checkpoint_corrupt"
    for junk in (b"", b"hello", bytes(200), b"PK\x03\x04" + bytes(100)):
        with pytest.raises(CheckpointError, match="not a softroom checkpoint"):
            decode(junk)


def test_a_blob_of_another_format_version_is_refused(blob):
    _, whole = blob
    newer = bytearray(whole)
    newer[len(MAGIC) : len(MAGIC) + 2] = (FORMAT_VERSION + 1).to_bytes(2, "little")
    with pytest.raises(CheckpointError, match=f"format version {FORMAT_VERSION + 1}") as caught:
        decode(bytes(newer))
    assert caught.value.code == "checkpoint_version"


def test_a_blob_of_another_body_or_room_is_refused(blob):
    _, whole = blob
    _refused("checkpoint_model", whole, source=lattice_source((10, 6, 11)))
    message = _refused("checkpoint_model", whole, source=lattice_source(SHAPE, spacing_m=0.005))
    assert "600 nodes" in message  # the same counts, another shape
    message = _refused("checkpoint_config", whole, config=RoomConfig(physics_hz=500.0))
    assert "physics_hz" in message


def _rewritten(room, change_header=None, change_arrays=None):
    """The room's checkpoint with its header or arrays changed, framed with a valid checksum
    (encode would not write it: its state hash needs a whole snapshot)."""
    snapshot = capture(room.core)
    header = {**json.loads(json.dumps(snapshot.header)), "state_hash": snapshot.state_hash}
    arrays = dict(snapshot.arrays)
    if change_header:
        change_header(header)
    if change_arrays:
        change_arrays(arrays)
    records = io.BytesIO()
    for array in arrays.values():
        np.lib.format.write_array(records, array)
    raw = records.getvalue()
    return _framed({**header, "arrays": list(arrays), "array_bytes": len(raw)}, raw)


def test_a_restore_that_reaches_another_state_than_recorded_is_refused(blob):
    room, whole = blob
    snapshot = decode(whole)
    free = int(np.flatnonzero(~room.source.model.node_fixed)[-1])
    arrays = {k: v.copy() for k, v in snapshot.arrays.items()}
    arrays["node_velocity"][free, 1] += 1e-3  # damaged after its hash was taken
    message = _refused_snapshot("checkpoint_hash", CoreSnapshot(snapshot.header, arrays))
    assert snapshot.state_hash in message
    header = {**snapshot.header, "state_hash": "0" * 32}
    _refused_snapshot("checkpoint_hash", CoreSnapshot(header, snapshot.arrays))


def test_a_header_or_arrays_a_capture_does_not_write_are_refused(blob):
    room, _ = blob

    def admin(header):
        header["users"][0]["role"] = "admin"

    _refused("checkpoint_corrupt", _rewritten(room, admin))
    _refused("checkpoint_corrupt", _rewritten(room, lambda h: h.pop("leases")))
    _refused("checkpoint_corrupt", _rewritten(room, lambda h: h["settings"].update(depth=-3)))
    _refused("checkpoint_corrupt", _rewritten(room, None, lambda a: a.pop("order")))


def _framed(header: dict, records: bytes) -> bytes:
    """A blob around ``records`` as encode frames it, with a valid checksum."""
    text = json.dumps(header).encode()
    body = PREFIX.pack(MAGIC, FORMAT_VERSION, 0, len(text), len(records)) + text + records
    return body + hashlib.blake2b(body, digest_size=CHECKSUM_BYTES).digest()


def test_a_pickled_array_is_never_unpickled(blob):
    room, _ = blob
    records = io.BytesIO()
    np.lib.format.write_array(records, np.array([{"x": 1}], dtype=object), allow_pickle=True)
    raw = records.getvalue()
    header = {**capture(room.core).header, "state_hash": "0" * 32, "arrays": ["evil"],
              "array_bytes": len(raw)}  # fmt: skip
    with pytest.raises(CheckpointError, match="object arrays are refused"):
        decode(_framed(header, raw))
    long = {**header, "arrays": ["a", "b"]}  # names more records than there are
    with pytest.raises(CheckpointError) as caught:
        decode(_framed(long, raw))
    assert caught.value.code == "checkpoint_corrupt"
