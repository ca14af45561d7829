"""Who may do what (issue 18 item 3; docs/decisions/access.md): the operator, the instructors,
and the invitations that admit a person to one room.

Every token is random (store.tokens) and kept only as its hash. A principal's token (the
operator's or an instructor's) manages rooms over REST and joins a room it may manage as its
instructor; an invitation's token joins one room in one role as one named person. A class link
joins nobody: it enrols a name and answers that person's own invitation.

Reads are synchronous database reads (callers on the event loop run them in a thread, but a
join's admission over SQLite: :attr:`Access.admits_in_line`); writes go through the store's one
writer and answer a Future (``asyncio.wrap_future``).
"""

from __future__ import annotations

import time
import unicodedata
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from rooms import Admission, JoinError, Room
from rooms.members import Member
from store import Database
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
    room_invitations,
    set_principal_token,
)
from store.rooms import get_room
from store.tokens import new_id, new_token, token_hash
from store.writer import Writer

ROLES = ("trainee", "instructor", "observer")
KINDS = (PERSONAL, CLASS)


@dataclass(frozen=True)
class Principal:
    """Who a principal token is: ``kind`` "operator" or "instructor"."""

    id: str
    kind: str
    name: str

    @property
    def is_operator(self) -> bool:
        return self.kind == OPERATOR


@dataclass(frozen=True)
class Issued:
    """A new invitation and its token (shown once: only its hash is kept)."""

    invitation: InvitationRecord
    token: str


class AccessError(Exception):
    """A token refused over REST: ``status`` 401 (unknown), 403 (not for this), 410 (revoked or
    expired), 422 (bad input); ``code`` names it in ``{"detail": {"code", "message"}}``."""

    def __init__(self, status: int, code: str, message: str) -> None:
        super().__init__(message)
        self.status, self.code, self.message = status, code, message


def check_name(name: str, max_bytes: int) -> str:
    """A person's name as shown to the room: trimmed, 1..``max_bytes`` UTF-8 bytes, printable
    (no control or format characters). AccessError 422 otherwise."""
    name = " ".join(str(name).split())
    if not name:
        raise AccessError(422, "bad_value", "the name is empty")
    if len(name.encode("utf-8")) > max_bytes:
        raise AccessError(422, "bad_value", f"the name is over {max_bytes} bytes")
    if any(unicodedata.category(c)[0] == "C" for c in name):
        raise AccessError(422, "bad_value", "the name has control characters")
    return name


def _principal(record: PrincipalRecord) -> Principal:
    return Principal(record.id, record.kind, record.name)


def _when(at: float) -> str:
    return datetime.fromtimestamp(at, UTC).strftime("%Y-%m-%d %H:%M UTC")


class Access:
    """The access service over ``database`` (read) and ``writer`` (write); ``clock`` wall
    seconds (invitations expire on it)."""

    def __init__(
        self, database: Database, writer: Writer, clock: Callable[[], float] = time.time
    ) -> None:
        self.database, self.writer, self.clock = database, writer, clock
        self._tokens = TokenReads(database.engine)  # the reads of a token, one per join
        #: Whether a join's :meth:`admit` runs on the event loop itself: over SQLite (WAL: a
        #: read never waits for the writer) its reads cost less than the hop to a thread and
        #: back; a database server's answer crosses the network (docs/performance/abuse.md,
        #: "The joins' cost per join, session 35").
        self.admits_in_line = database.is_sqlite
        #: Ids revoked by this process, refused at once, before the writer has committed them.
        self._revoked: set[str] = set()
        #: Who admits to rooms with rules of their own, asked first: (room, role, token) →
        #: an Admission, None (not theirs to say), or JoinError (web.replays: replay rooms).
        self.admitters: list[Callable[[str, str, str], Admission | None]] = []

    def _read(self, read: Callable[[Any], Any]) -> Any:
        with self.database.engine.connect() as connection:
            return read(connection)

    # --- principals -----------------------------------------------------------------------------

    def ensure_operator(self, admin_token: str | None) -> str | None:
        """The operator's token: ``admin_token`` (SOFTROOM_ADMIN_TOKEN) replaces any older one;
        without it, the first start creates one and answers it, to print once; else None."""
        operators = self._read(lambda c: list_principals(c, OPERATOR))
        if admin_token:
            digest = token_hash(admin_token)
            if not operators:
                self._add_operator(digest)
            elif operators[0].token_hash != digest:
                operator_id = operators[0].id
                self.writer.submit(lambda c: set_principal_token(c, operator_id, digest)).result()
            return None
        if operators:
            return None
        token = new_token()
        self._add_operator(token_hash(token))
        return token

    def operator(self) -> Principal:
        """The operator (there is one once :meth:`ensure_operator` ran)."""
        return _principal(self._read(lambda c: list_principals(c, OPERATOR))[0])

    def _add_operator(self, digest: str) -> None:
        record = PrincipalRecord(new_id("op"), OPERATOR, "operator", digest, self.clock())
        self.writer.submit(lambda connection: add_principal(connection, record)).result()

    def principal(self, token: str | None) -> Principal | None:
        """Whose principal token ``token`` is; None if it is none (or was revoked)."""
        if not token:
            return None
        return self._valid_principal(self._tokens.principal(token_hash(token)))

    def _valid_principal(self, record: PrincipalRecord | None) -> Principal | None:
        if record is None or record.revoked_at is not None or record.id in self._revoked:
            return None
        return _principal(record)

    def revoked(self, principal_id: str) -> bool:
        """Whether the principal ``principal_id`` was revoked (or is none), by this process or
        in the store."""
        if principal_id in self._revoked:
            return True
        record = self._read(lambda c: get_principal(c, principal_id))
        return record is None or record.revoked_at is not None

    def add_instructor(self, name: str) -> Future:
        """A new instructor named ``name``: a Future of (Principal, its token, shown once)."""
        token = new_token()
        record = PrincipalRecord(new_id("ins"), INSTRUCTOR, name, token_hash(token), self.clock())

        def write(connection) -> tuple[Principal, str]:
            add_principal(connection, record)
            return _principal(record), token

        return self.writer.submit(write)

    def instructors(self) -> list[PrincipalRecord]:
        return self._read(lambda c: list_principals(c, INSTRUCTOR))

    def revoke_instructor(self, principal_id: str) -> Future:
        """A Future of whether an instructor's token was revoked (False: none such)."""
        record = self._read(lambda c: get_principal(c, principal_id))
        if record is None or record.kind != INSTRUCTOR:
            done: Future = Future()
            done.set_result(False)
            return done
        self._revoked.add(principal_id)
        return self.writer.submit(lambda c: revoke_principal(c, principal_id, self.clock()))

    @staticmethod
    def may_manage(principal: Principal | None, room: Any) -> bool:
        """Whether ``principal`` manages ``room`` (anything with an ``owner_id``: a RoomRecord,
        a Room): the operator every room, an instructor the rooms it owns."""
        if principal is None:
            return False
        return principal.is_operator or getattr(room, "owner_id", None) == principal.id

    # --- invitations ----------------------------------------------------------------------------

    def invite(
        self, room_id: str, role: str, kind: str = PERSONAL, name: str | None = None,
        expires_in_s: float | None = None, class_id: str | None = None,
    ) -> Future:  # fmt: skip
        """A new invitation to ``room_id``: a Future of :class:`Issued`."""
        if role not in ROLES or kind not in KINDS:
            raise AccessError(422, "bad_value", f"role {role!r} or kind {kind!r} is not known")
        if kind == PERSONAL and not name:
            raise AccessError(422, "bad_value", "a personal invitation needs the person's name")
        now = self.clock()
        token = new_token()
        record = InvitationRecord(
            id=new_id("inv"), room_id=room_id, role=role, kind=kind,
            name=name if kind == PERSONAL else (name or None), token_hash=token_hash(token),
            created_at=now, expires_at=None if expires_in_s is None else now + expires_in_s,
            class_id=class_id,
        )  # fmt: skip

        def write(connection) -> Issued:
            add_invitation(connection, record)
            return Issued(record, token)

        return self.writer.submit(write)

    def invitations(self, room_id: str) -> list[InvitationRecord]:
        return self._read(lambda c: room_invitations(c, room_id))

    def invitation(self, invitation_id: str) -> InvitationRecord | None:
        return self._read(lambda c: get_invitation(c, invitation_id))

    def revoke(self, invitation_id: str) -> Future:
        """A Future of whether the invitation was revoked now (False: revoked before)."""
        self._revoked.add(invitation_id)
        return self.writer.submit(lambda c: revoke_invitation(c, invitation_id, self.clock()))

    def room_invitation(self, room_id: str, token: str | None) -> InvitationRecord:
        """The valid invitation of ``room_id`` whose token ``token`` is; AccessError (401
        unknown, 410 revoked or expired, 403 another room's) otherwise."""
        record = self._tokens.invitation(token_hash(token)) if token else None
        return self._valid_invitation(room_id, record)

    def _valid_invitation(self, room_id: str, record: InvitationRecord | None) -> InvitationRecord:
        if record is None:
            raise AccessError(401, "unauthorised", "these credentials are not valid")
        if record.revoked_at is not None or record.id in self._revoked:
            raise AccessError(410, "revoked", "this invitation was revoked by the instructor")
        if record.expires_at is not None and self.clock() >= record.expires_at:
            expired = f"this invitation expired ({_when(record.expires_at)})"
            raise AccessError(410, "expired", expired)
        if record.room_id != room_id:
            raise AccessError(403, "forbidden", "this invitation is for another room")
        return record

    def attach(self, room: Room) -> None:
        """Revoke the invitation of anyone an instructor removes from ``room`` (so the
        removed person's link no longer joins); a principal removed is only closed."""

        def revoke(member: Member) -> None:
            if member.person.startswith("inv_"):
                self.revoke(member.person)

        room.on_removed = revoke

    # --- joins ----------------------------------------------------------------------------------

    def admit(self, room_id: str, role: str, token: str) -> Admission:
        """Who a join of ``room_id`` as ``role`` with ``token`` admits: the person of a personal
        invitation, or a principal who may manage the room (as its instructor). Raises
        JoinError ``unauthorised`` (close 4003) with the reason in its message."""
        for admitter in self.admitters:
            admission = admitter(room_id, role, token)
            if admission is not None:
                return admission
        # One read for both kinds of token (store.access.TokenReads).
        holder = self._tokens.holder(token_hash(token)) if token else None
        if isinstance(holder, PrincipalRecord):
            principal = self._valid_principal(holder)
            if principal is not None:
                return self._admit_principal(room_id, role, principal)
            holder = None  # a revoked principal's token: as unknown
        try:
            record = self._valid_invitation(room_id, holder)
        except AccessError as refused:
            message = refused.message
            if refused.status == 401:
                message = "wrong credentials for this room and role"
            raise JoinError("unauthorised", message, "unauthorised") from None
        if record.kind == CLASS:
            raise JoinError("unauthorised", "this is a class link: enrol with your name to get "
                            "your own link", "unauthorised")  # fmt: skip
        if record.role != role:
            raise JoinError("unauthorised", f"this invitation is for the {record.role} role, "
                            f"not {role}", "unauthorised")  # fmt: skip
        return Admission(record.name or "?", record.id, record.role)

    def _admit_principal(self, room_id: str, role: str, principal: Principal) -> Admission:
        room = self._read(lambda c: get_room(c, room_id))
        if not principal.is_operator and not self.may_manage(principal, room):
            raise JoinError("unauthorised", f"{principal.name} does not own this room",
                            "unauthorised")  # fmt: skip
        if role != "instructor":
            message = f"an {principal.kind}'s own token joins as the room's instructor"
            raise JoinError("unauthorised", message, "unauthorised")
        return Admission(principal.name, principal.id, "instructor")
