"""A leased room's writes carry its fence: an older fence than the room's is refused with
FencedOut in its own transaction (nothing of it lands), a newer one becomes the room's, and an
unleased write (no fence) is never checked."""

import pytest
from sqlalchemy import insert

from store import FencedOut
from store.checkpoints import Checkpoint, room_checkpoints, save_checkpoint
from store.fencing import room_fence, set_fence
from store.recordings import (
    ChunkRecord,
    SessionRecord,
    add_chunk,
    finish_session,
    get_session,
    load_recording,
    start_session,
)
from store.rooms import OPEN, RoomRecord, add_room
from store.schema import principals


@pytest.fixture
def engine(database):
    with database.engine.begin() as connection:
        connection.execute(insert(principals).values(
            id="alice", kind="instructor", name="alice", token_hash="a" * 64, created_at=0.0
        ))  # fmt: skip
        add_room(connection, RoomRecord(
            id="r1", owner_id="alice", state=OPEN, source={"kind": "phantom"}, material=None,
            options={}, created_at=1.0, opened_at=1.0,
        ))  # fmt: skip
    return database.engine


def _checkpoint(tick: int) -> Checkpoint:
    return Checkpoint("r1", tick, f"h{tick}", float(tick), b"state")


def test_a_room_never_leased_has_no_fence_and_takes_unfenced_writes(engine):
    with engine.begin() as connection:
        assert room_fence(connection, "r1") is None
        save_checkpoint(connection, _checkpoint(1))
        assert room_fence(connection, "r1") is None
        assert room_fence(connection, "no-such-room") is None


def test_a_write_with_an_older_fence_is_refused_and_leaves_nothing(engine):
    with engine.begin() as connection:
        save_checkpoint(connection, _checkpoint(1), fence=3)
        set_fence(connection, "r1", 4)  # another worker claimed the room
    refusal = pytest.raises(FencedOut, match=r"fence 3 refused.*fence 4")
    with refusal as refused, engine.begin() as connection:
        save_checkpoint(connection, _checkpoint(2), fence=3)
    assert (refused.value.room_id, refused.value.fence, refused.value.current) == ("r1", 3, 4)
    with engine.begin() as connection:
        assert [c.tick for c in room_checkpoints(connection, "r1")] == [1]
        assert room_fence(connection, "r1") == 4


def test_the_current_fence_writes_and_a_newer_one_becomes_the_rooms(engine):
    with engine.begin() as connection:
        set_fence(connection, "r1", 4)
        save_checkpoint(connection, _checkpoint(1), fence=4)
        save_checkpoint(connection, _checkpoint(2), fence=6)
        assert room_fence(connection, "r1") == 6
        with pytest.raises(FencedOut):
            set_fence(connection, "r1", 5)
        assert [c.tick for c in room_checkpoints(connection, "r1")] == [2, 1]


def test_a_fence_beyond_32_bits_is_kept(engine):
    fence = 1_800_000_000_000_000  # Redis fences are floored at its clock in microseconds
    with engine.begin() as connection:
        set_fence(connection, "r1", fence)
        assert room_fence(connection, "r1") == fence


def _session() -> SessionRecord:
    return SessionRecord(
        id="s-1", room_id="r1", owner_id="alice", source={"kind": "phantom"}, material=None,
        options={}, engine="test", started_at=1.0, start_tick=0, end_tick=0,
    )  # fmt: skip


def _chunk(number: int) -> ChunkRecord:
    return ChunkRecord("s-1", number, number, number + 1, number + 1, b"inputs")


def test_recording_writes_of_an_older_lease_are_refused(engine):
    with engine.begin() as connection:
        start_session(connection, _session(), fence=2)
        add_chunk(connection, _chunk(0), fence=2)
        set_fence(connection, "r1", 3)
    for write in (
        lambda c: add_chunk(c, _chunk(1), fence=2),
        lambda c: finish_session(c, "s-1", 9.0, None, fence=2),
        lambda c: start_session(c, SessionRecord(**{**_session().__dict__, "id": "s-2"}), fence=2),
    ):
        with pytest.raises(FencedOut), engine.begin() as connection:
            write(connection)
    with engine.begin() as connection:
        _record, recording = load_recording(connection, "s-1")
        assert len(recording.inputs) == 1
        assert not get_session(connection, "s-1").complete
        assert get_session(connection, "s-2") is None
        add_chunk(connection, _chunk(1), fence=3)
        finish_session(connection, "s-1", 9.0, None, fence=3)
        assert get_session(connection, "s-1").complete
