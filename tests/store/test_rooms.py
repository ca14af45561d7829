"""Room records and members round-trip, list by owner and state, and cascade on delete."""

import pytest
from sqlalchemy import insert

from store.checkpoints import Checkpoint, room_checkpoints, save_checkpoint
from store.rooms import (
    CLOSED,
    OPEN,
    MemberRecord,
    RoomRecord,
    add_room,
    delete_room,
    get_room,
    list_rooms,
    replace_members,
    room_members,
    set_room_state,
)
from store.schema import principals


@pytest.fixture
def connection(database):
    with database.engine.begin() as connection:
        for owner in ("alice", "bob"):
            connection.execute(insert(principals).values(
                id=owner, kind="instructor", name=owner, token_hash=owner * 8, created_at=0.0
            ))  # fmt: skip
        yield connection


def _room(room_id: str, owner: str = "alice", **changes) -> RoomRecord:
    values = dict(id=room_id, owner_id=owner, state=OPEN, material=None, options={"depth": 5},
                  source={"kind": "phantom", "name": "liver"}, created_at=1.0,
                  opened_at=1.0)  # fmt: skip
    values.update(changes)
    return RoomRecord(**values)


def test_a_room_record_round_trips(connection):
    record = _room("r1", material={"stiffening": 2.0})
    add_room(connection, record)
    assert get_room(connection, "r1") == record
    assert get_room(connection, "nope") is None


def test_rooms_list_by_owner_and_state(connection):
    add_room(connection, _room("r1"))
    add_room(connection, _room("r2", owner="bob", created_at=2.0))
    add_room(connection, _room("r3", created_at=3.0))
    set_room_state(connection, "r3", CLOSED, 9.0)
    assert [r.id for r in list_rooms(connection)] == ["r1", "r2", "r3"]
    assert [r.id for r in list_rooms(connection, owner_id="alice")] == ["r1", "r3"]
    assert [r.id for r in list_rooms(connection, state=OPEN)] == ["r1", "r2"]
    closed = get_room(connection, "r3")
    assert (closed.state, closed.closed_at) == (CLOSED, 9.0)
    set_room_state(connection, "r3", OPEN, 10.0)
    assert get_room(connection, "r3").opened_at == 10.0


def test_a_rooms_members_are_replaced_as_a_whole(connection):
    add_room(connection, _room("r1"))
    add_room(connection, _room("r2"))
    replace_members(connection, "r2", [MemberRecord("r2", 1, "Cy", "trainee", "inv_9")])
    two = [MemberRecord("r1", 1, "Ana", "trainee", "inv_1"),
           MemberRecord("r1", 2, "Ben", "observer", "inv_2")]  # fmt: skip
    replace_members(connection, "r1", two)
    replace_members(connection, "r1", [MemberRecord("r1", 1, "Ann", "trainee", "inv_1")])
    assert [(m.user, m.name) for m in room_members(connection, "r1")] == [(1, "Ann")]
    replace_members(connection, "r1", [])
    assert room_members(connection, "r1") == []
    assert [m.name for m in room_members(connection, "r2")] == ["Cy"]


def test_only_the_newest_checkpoints_are_kept(connection):
    add_room(connection, _room("r1"))
    for tick in (10, 20, 30, 40):
        save_checkpoint(connection, Checkpoint("r1", tick, f"h{tick}", float(tick), b"x" * tick),
                        keep=3)  # fmt: skip
    assert [c.tick for c in room_checkpoints(connection, "r1")] == [40, 30, 20]
    assert room_checkpoints(connection, "r1")[0].blob == b"x" * 40


def test_deleting_a_room_deletes_what_hangs_on_it(connection):
    add_room(connection, _room("r1"))
    replace_members(connection, "r1", [MemberRecord("r1", 1, "Ana", "trainee", "inv_1")])
    save_checkpoint(connection, Checkpoint("r1", 1, "h", 1.0, b"state"))
    delete_room(connection, "r1")
    assert room_members(connection, "r1") == []
    assert room_checkpoints(connection, "r1") == []
