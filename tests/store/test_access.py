"""Principals and invitations: round-trip, look-up by token hash, list, revoke (issue 18)."""

import pytest

from store.access import (
    CLASS,
    INSTRUCTOR,
    OPERATOR,
    PERSONAL,
    InvitationRecord,
    PrincipalRecord,
    add_invitation,
    add_principal,
    get_invitation,
    get_principal,
    invitation_by_token,
    list_principals,
    principal_by_token,
    revoke_invitation,
    revoke_principal,
    revoke_room_invitations,
    room_invitations,
    set_principal_token,
)
from store.rooms import OPEN, RoomRecord, add_room, delete_room


@pytest.fixture
def connection(database):
    with database.engine.begin() as connection:
        add_principal(connection, PrincipalRecord("op_1", OPERATOR, "operator", "a" * 64, 1.0))
        add_principal(connection, PrincipalRecord("ins_1", INSTRUCTOR, "Dr Who", "b" * 64, 2.0))
        for room_id in ("r1", "r2"):
            add_room(connection, RoomRecord(room_id, "ins_1", OPEN, {}, None, {}, 1.0, 1.0))
        yield connection


def _invitation(id_: str, room: str = "r1", **changes) -> InvitationRecord:
    values = dict(id=id_, room_id=room, role="trainee", kind=PERSONAL, name="Ana",
                  token_hash=id_.ljust(64, "0"), created_at=3.0)  # fmt: skip
    values.update(changes)
    return InvitationRecord(**values)


def test_principals_by_token_hash_kind_and_revocation(connection):
    assert principal_by_token(connection, "b" * 64).name == "Dr Who"
    assert principal_by_token(connection, "c" * 64) is None
    assert [p.id for p in list_principals(connection)] == ["op_1", "ins_1"]
    assert [p.id for p in list_principals(connection, INSTRUCTOR)] == ["ins_1"]
    set_principal_token(connection, "op_1", "d" * 64)
    assert principal_by_token(connection, "d" * 64).id == "op_1"
    assert revoke_principal(connection, "ins_1", 9.0)
    assert not revoke_principal(connection, "ins_1", 10.0)  # once
    assert get_principal(connection, "ins_1").revoked_at == 9.0


def test_invitations_round_trip_list_by_room_and_revoke(connection):
    first = _invitation("inv_a", expires_at=100.0)
    add_invitation(connection, first)
    add_invitation(connection, _invitation("inv_b", kind=CLASS, name=None, role="observer"))
    add_invitation(connection, _invitation("inv_c", room="r2"))
    assert get_invitation(connection, "inv_a") == first
    assert invitation_by_token(connection, first.token_hash) == first
    assert [i.id for i in room_invitations(connection, "r1")] == ["inv_a", "inv_b"]
    assert revoke_invitation(connection, "inv_a", 5.0)
    assert not revoke_invitation(connection, "inv_a", 6.0)
    assert get_invitation(connection, "inv_a").revoked_at == 5.0
    assert revoke_room_invitations(connection, "r1", 7.0) == 1  # inv_b; inv_a was already
    assert get_invitation(connection, "inv_c").revoked_at is None


def test_a_class_links_revocation_keeps_the_enrolled(connection):
    add_invitation(connection, _invitation("inv_k", kind=CLASS, name=None))
    add_invitation(connection, _invitation("inv_p", class_id="inv_k"))
    revoke_invitation(connection, "inv_k", 5.0)
    assert get_invitation(connection, "inv_p").revoked_at is None


def test_a_rooms_invitations_go_with_it(connection):
    add_invitation(connection, _invitation("inv_a"))
    delete_room(connection, "r1")
    assert get_invitation(connection, "inv_a") is None
