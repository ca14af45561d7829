"""web.access: the operator's token, principals, invitations and admissions over a real
database, with an injected clock (issue 18 item 3)."""

import pytest

from rooms import JoinError
from store import Database
from store.rooms import OPEN, RoomRecord, add_room
from store.writer import Writer
from web.access import Access, AccessError, check_name


class Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def clock():
    return Clock()


@pytest.fixture
def access(tmp_path, clock):
    database = Database.sqlite(tmp_path / "softroom.db")
    writer = Writer(database.engine)
    service = Access(database, writer, clock)
    yield service
    writer.close()
    database.close()


def _room(access: Access, room_id: str, owner_id: str) -> None:
    """A room's record (web.keeper writes them), for its invitations to hang on."""
    record = RoomRecord(room_id, owner_id, OPEN, {"kind": "phantom", "name": "liver"}, None, {},
                        access.clock(), access.clock())  # fmt: skip
    access.writer.submit(lambda connection: add_room(connection, record)).result()


def test_the_operator_token_is_made_once_or_taken_from_the_environment(access):
    token = access.ensure_operator(None)
    assert token and access.principal(token).kind == "operator"
    assert access.ensure_operator(None) is None  # printed once, at the first start
    assert access.ensure_operator("from-the-environment") is None
    assert access.principal(token) is None  # replaced
    assert access.principal("from-the-environment").is_operator


def test_instructors_manage_only_their_rooms_and_a_revoked_one_nothing(access):
    access.ensure_operator("admin")
    operator = access.principal("admin")
    alice, alice_token = access.add_instructor("Alice").result()
    bob, _ = access.add_instructor("Bob").result()
    _room(access, "ra", alice.id)
    record = type("R", (), {"owner_id": alice.id})
    assert access.may_manage(operator, record) and access.may_manage(alice, record)
    assert not access.may_manage(bob, record) and not access.may_manage(None, record)
    assert access.admit("ra", "instructor", alice_token).person == alice.id
    assert access.revoke_instructor(alice.id).result()
    assert access.principal(alice_token) is None
    with pytest.raises(JoinError, match="wrong credentials"):
        access.admit("ra", "instructor", alice_token)
    assert not access.revoke_instructor("ins_nobody").result()


def test_admit_names_the_invited_person_and_refuses_each_bad_token(access, clock):
    access.ensure_operator("admin")
    owner = access.principal("admin")
    _room(access, "ra", owner.id)
    _room(access, "rb", owner.id)
    ana = access.invite("ra", "trainee", name="Ana").result()
    admission = access.admit("ra", "trainee", ana.token)
    assert (admission.name, admission.person, admission.role) == ("Ana", ana.invitation.id,
                                                                  "trainee")  # fmt: skip
    refusals = {
        "another room": lambda: access.admit("rb", "trainee", ana.token),
        "for the trainee role": lambda: access.admit("ra", "observer", ana.token),
        "wrong credentials": lambda: access.admit("ra", "trainee", "guess"),
    }
    for expected, attempt in refusals.items():
        with pytest.raises(JoinError, match=expected) as refused:
            attempt()
        assert refused.value.close_code == 4003
    soon = access.invite("ra", "observer", name="Obs", expires_in_s=60).result()
    assert access.admit("ra", "observer", soon.token).role == "observer"
    clock.now += 60
    with pytest.raises(JoinError, match="expired"):
        access.admit("ra", "observer", soon.token)
    access.revoke(ana.invitation.id)  # refused at once, committed or not
    with pytest.raises(JoinError, match="revoked by the instructor"):
        access.admit("ra", "trainee", ana.token)


def test_a_revocation_by_another_worker_refuses_the_next_join(access, clock):
    # Another worker's service on the same database (docs/decisions/workers.md): nothing of a
    # token's read is kept between joins, so the revocation it committed is seen at once.
    access.ensure_operator("admin")
    _room(access, "ra", access.principal("admin").id)
    ana = access.invite("ra", "observer", name="Ana").result()
    bob, bob_token = access.add_instructor("Bob").result()
    _room(access, "rb", bob.id)
    other = Access(access.database, access.writer, clock)
    assert other.admit("ra", "observer", ana.token).person == ana.invitation.id
    assert other.admit("rb", "instructor", bob_token).person == bob.id
    assert access.revoke(ana.invitation.id).result()
    assert access.revoke_instructor(bob.id).result()
    with pytest.raises(JoinError, match="revoked by the instructor"):
        other.admit("ra", "observer", ana.token)
    with pytest.raises(JoinError, match="wrong credentials"):
        other.admit("rb", "instructor", bob_token)


def test_a_class_link_joins_nobody_and_enrols_a_name(access):
    access.ensure_operator("admin")
    _room(access, "ra", access.principal("admin").id)
    link = access.invite("ra", "trainee", kind="class").result()
    with pytest.raises(JoinError, match="class link"):
        access.admit("ra", "trainee", link.token)
    assert access.room_invitation("ra", link.token).kind == "class"
    with pytest.raises(AccessError) as other:
        access.room_invitation("rb", link.token)
    assert other.value.status == 403


@pytest.mark.parametrize("name", ["", "   ", "a\x00b", "x" * 65, "é" * 33])
def test_bad_names_are_refused(name):
    with pytest.raises(AccessError) as refused:
        check_name(name, 64)
    assert refused.value.status == 422


def test_names_are_trimmed():
    assert check_name("  Ana   Lima ", 64) == "Ana Lima"
