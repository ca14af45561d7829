"""Who may do what: principals (the operator and the instructors) and a room's invitations
(issue 18 item 3; docs/decisions/access.md).

Functions over a SQLAlchemy connection, like :mod:`store.rooms`: the writer thread calls the
writes, the access service (web.access) the reads, and a join's read of its token
(:class:`TokenReads`, one per join). Tokens are never stored, only their ``token_hash``
(store.tokens); a lookup is by that hash.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from sqlalchemy import Connection, Engine, Table, bindparam, insert, select, update
from sqlalchemy.exc import DBAPIError, StatementError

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


class TokenReads:
    """Whose token a join's credential is (web.access ``admit``: one lookup per join, a class of
    hundreds at once): the principal or the invitation of that token hash. Each statement is
    compiled once for the engine's dialect and run on the driver's own cursor, so a lookup
    builds no statement and no SQLAlchemy result (docs/performance/abuse.md, "The joins' cost
    per join, session 35"). Nothing is kept between reads: a revocation is seen at once."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self._principal = _ByTokenHash(engine, principals, PrincipalRecord)
        self._invitation = _ByTokenHash(engine, invitations, InvitationRecord)

    def principal(self, token_hash: str) -> PrincipalRecord | None:
        return self._first(token_hash, self._principal)

    def invitation(self, token_hash: str) -> InvitationRecord | None:
        return self._first(token_hash, self._invitation)

    def holder(self, token_hash: str) -> PrincipalRecord | InvitationRecord | None:
        """The principal whose token hash ``token_hash`` is, else the invitation, else None:
        both reads on one connection."""
        return self._first(token_hash, self._principal, self._invitation)

    def _first(self, token_hash: str, *reads: _ByTokenHash):
        dialect = self.engine.dialect
        try:
            connection = self.engine.raw_connection()
        except dialect.loaded_dbapi.Error as error:  # the database away: as Engine.connect says
            raise _wrapped(error, dialect) from error
        try:
            cursor = connection.cursor()
            try:
                for read in reads:
                    record = read.first(cursor, token_hash)
                    if record is not None:
                        return record
                return None
            except dialect.loaded_dbapi.Error as error:
                # As SQLAlchemy's own execution does: a connection lost is not pooled again,
                # and the error is its own (web.app answers its OperationalError with 503).
                lost = dialect.is_disconnect(error, connection, cursor)
                if lost:
                    connection.invalidate(error)
                raise _wrapped(error, dialect, lost) from error
            finally:
                cursor.close()
        finally:
            connection.close()  # back to the pool


def _wrapped(error: Exception, dialect, lost: bool = False) -> StatementError:
    """The driver's ``error`` as SQLAlchemy's own exception of its kind (OperationalError …)."""
    return DBAPIError.instance(None, None, error, dialect.loaded_dbapi.Error,
                               connection_invalidated=lost, dialect=dialect)  # fmt: skip


class _ByTokenHash:
    """``SELECT`` a record's columns ``FROM table WHERE token_hash = ?``, in the dialect's SQL."""

    def __init__(self, engine: Engine, table: Table, record: type) -> None:
        columns = [table.c[field.name] for field in fields(record)]
        statement = select(*columns).where(table.c.token_hash == bindparam("token_hash"))
        compiled = statement.compile(dialect=engine.dialect)
        self.sql, self.positional, self.record = str(compiled), compiled.positional, record

    def first(self, cursor, token_hash: str):
        cursor.execute(self.sql, (token_hash,) if self.positional else {"token_hash": token_hash})
        row = cursor.fetchone()
        return None if row is None else self.record(*row)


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
