"""Who may do what: principals (the operator and the instructors) and a room's invitations
(issue 18 item 3; docs/decisions/access.md).

Functions over a SQLAlchemy connection, like :mod:`store.rooms`: the writer thread calls the
writes, the access service (web.access) the reads. Tokens are never stored, only their
``token_hash`` (store.tokens); a lookup is by that hash.
"""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy import Connection, insert, select, update

from .schema import invitations, principals

OPERATOR, INSTRUCTOR = "operator", "instructor"
PERSONAL, CLASS = "personal", "class"


@dataclass(frozen=True)
class PrincipalRecord:
    id: str
    kind: str  # OPERATOR | INSTRUCTOR
    name: str
    token_hash: str
    created_at: float
    revoked_at: float | None = None


@dataclass(frozen=True)
class InvitationRecord:
    id: str
    room_id: str
    role: str  # "trainee" | "instructor" | "observer"
    kind: str  # PERSONAL | CLASS
    name: str | None  # a personal invitation's person; None for a class link
    token_hash: str
    created_at: float
    expires_at: float | None = None
    revoked_at: float | None = None
    class_id: str | None = None  # the class link a personal invitation was enrolled from


# --- principals ---------------------------------------------------------------------------------


def add_principal(connection: Connection, record: PrincipalRecord) -> None:
    connection.execute(insert(principals).values(**record.__dict__))


def get_principal(connection: Connection, principal_id: str) -> PrincipalRecord | None:
    row = connection.execute(select(principals).where(principals.c.id == principal_id)).first()
    return None if row is None else PrincipalRecord(**row._asdict())


def principal_by_token(connection: Connection, token_hash: str) -> PrincipalRecord | None:
    query = select(principals).where(principals.c.token_hash == token_hash)
    row = connection.execute(query).first()
    return None if row is None else PrincipalRecord(**row._asdict())


def list_principals(connection: Connection, kind: str | None = None) -> list[PrincipalRecord]:
    query = select(principals).order_by(principals.c.created_at, principals.c.id)
    if kind is not None:
        query = query.where(principals.c.kind == kind)
    return [PrincipalRecord(**row._asdict()) for row in connection.execute(query)]


def set_principal_token(connection: Connection, principal_id: str, token_hash: str) -> None:
    """Replace a principal's token (the operator's, when SOFTROOM_ADMIN_TOKEN changes)."""
    table = principals.c
    connection.execute(
        update(principals).where(table.id == principal_id).values(token_hash=token_hash)
    )


def revoke_principal(connection: Connection, principal_id: str, at: float) -> bool:
    """Revoke a principal's token; False if there is none or it was revoked before."""
    table = principals.c
    result = connection.execute(
        update(principals)
        .where((table.id == principal_id) & table.revoked_at.is_(None))
        .values(revoked_at=at)
    )
    return result.rowcount > 0


# --- invitations --------------------------------------------------------------------------------


def add_invitation(connection: Connection, record: InvitationRecord) -> None:
    connection.execute(insert(invitations).values(**record.__dict__))


def get_invitation(connection: Connection, invitation_id: str) -> InvitationRecord | None:
    query = select(invitations).where(invitations.c.id == invitation_id)
    row = connection.execute(query).first()
    return None if row is None else InvitationRecord(**row._asdict())


def invitation_by_token(connection: Connection, token_hash: str) -> InvitationRecord | None:
    query = select(invitations).where(invitations.c.token_hash == token_hash)
    row = connection.execute(query).first()
    return None if row is None else InvitationRecord(**row._asdict())


def room_invitations(connection: Connection, room_id: str) -> list[InvitationRecord]:
    table = invitations.c
    query = select(invitations).where(table.room_id == room_id).order_by(table.created_at, table.id)
    return [InvitationRecord(**row._asdict()) for row in connection.execute(query)]


def revoke_invitation(connection: Connection, invitation_id: str, at: float) -> bool:
    """Revoke an invitation; False if there is none or it was revoked before. A class link's
    revocation stops new enrolments; the personal invitations enrolled from it stay."""
    table = invitations.c
    result = connection.execute(
        update(invitations)
        .where((table.id == invitation_id) & table.revoked_at.is_(None))
        .values(revoked_at=at)
    )
    return result.rowcount > 0


def revoke_room_invitations(connection: Connection, room_id: str, at: float) -> int:
    """Revoke every invitation of a room; how many were still valid."""
    table = invitations.c
    result = connection.execute(
        update(invitations)
        .where((table.room_id == room_id) & table.revoked_at.is_(None))
        .values(revoked_at=at)
    )
    return result.rowcount
