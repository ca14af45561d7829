"""Principals and invitations: round-trip, look-up by token hash, list, revoke (issue 18)."""

import pytest

from store.access import (
    CLASS,
    INSTRUCTOR,
    OPERATOR,
    PERSONAL,
    InvitationRecord,
    PrincipalRecord,
    TokenReads,
    add_invitation,
    add_principal,
    get_invitation,
    get_principal,
    list_principals,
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


def test_principals_by_kind_token_and_revocation(connection):
    assert [p.id for p in list_principals(connection)] == ["op_1", "ins_1"]
    assert [p.id for p in list_principals(connection, INSTRUCTOR)] == ["ins_1"]
    set_principal_token(connection, "op_1", "d" * 64)
    assert get_principal(connection, "op_1").token_hash == "d" * 64
    assert revoke_principal(connection, "ins_1", 9.0)
    assert not revoke_principal(connection, "ins_1", 10.0)  # once
    assert get_principal(connection, "ins_1").revoked_at == 9.0


def test_invitations_round_trip_list_by_room_and_revoke(connection):
    first = _invitation("inv_a", expires_at=100.0)
    add_invitation(connection, first)
    add_invitation(connection, _invitation("inv_b", kind=CLASS, name=None, role="observer"))
    add_invitation(connection, _invitation("inv_c", room="r2"))
    assert get_invitation(connection, "inv_a") == first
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


def test_token_reads_find_whose_a_token_hash_is_and_see_a_revocation_at_once(database):
    doctor = PrincipalRecord("ins_1", INSTRUCTOR, "Dr Who", "b" * 64, 2.0)
    invited = _invitation("inv_a", expires_at=100.0)
    with database.engine.begin() as connection:
        add_principal(connection, doctor)
        add_room(connection, RoomRecord("r1", "ins_1", OPEN, {}, None, {}, 1.0, 1.0))
        add_invitation(connection, invited)
    reads = TokenReads(database.engine)
    assert reads.holder(doctor.token_hash) == doctor == reads.principal(doctor.token_hash)
    assert reads.holder(invited.token_hash) == invited == reads.invitation(invited.token_hash)
    assert reads.principal(invited.token_hash) is None
    assert reads.invitation(doctor.token_hash) is None
    assert reads.holder("c" * 64) is None
    with database.engine.begin() as connection:  # as the writer thread revokes
        revoke_invitation(connection, "inv_a", 5.0)
        revoke_principal(connection, "ins_1", 6.0)
    assert reads.holder(invited.token_hash).revoked_at == 5.0  # read again: nothing kept
    assert reads.holder(doctor.token_hash).revoked_at == 6.0
