"""Who is in a room and how they connect: members, the resume token, the welcome (SPEC §6.1,
§8.2)."""

from __future__ import annotations

import hashlib
import hmac
import secrets
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import wire

from .clients import Client
from .outputs import lock_messages

if TYPE_CHECKING:
    from .room import Room

#: Random bytes in a resume token (SPEC §6.1): 32 URL-safe characters.
RESUME_TOKEN_BYTES = 24


@dataclass
class Member:
    """A user's connection to the room; ``client`` is None while dropped (resumable)."""

    user: int
    name: str
    role: str
    client: Client | None
    dropped_at: float | None = None
    #: The secret a reconnecting client shows to take this identity back (SPEC §6.1). The
    #: store keeps only its hash (web.keeper), so a member restored after a restart knows the
    #: hash alone until the client shows the token again (Room.join puts it back).
    resume_token: str = field(default_factory=lambda: secrets.token_urlsafe(RESUME_TOKEN_BYTES))
    resume_token_hash: str = ""
    #: How long this member may stay dropped, s (None: the room's resume_grace_s); a room
    #: restored after a restart gives its members longer, to reconnect (web.keeper).
    grace_s: float | None = None
    #: Who this is beyond the connection: the invitation (or account) the member joined with.
    person: str | None = None

    def __post_init__(self) -> None:
        if not self.resume_token_hash:
            self.resume_token_hash = resume_token_hash(self.resume_token)


def resume_token_hash(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8", "replace")).hexdigest()


def resumable(members: dict[int, Member], join: wire.Join) -> Member | None:
    """The user whose resume token the join shows, of the same role (SPEC §6.1): dropped
    and within its grace period, or still connected (a reconnect before the server saw the
    old socket die). A name alone never resumes: anyone may choose any name."""
    if join.resume_token is None:
        return None
    shown = resume_token_hash(join.resume_token).encode()
    for member in members.values():
        held = member.resume_token_hash.encode()
        if hmac.compare_digest(held, shown) and member.role == join.role:
            return member
    return None


def send_welcome(room: Room, client: Client, join: wire.Join, member: Member) -> None:
    """Queue the welcome (SPEC §8.2), a snapshot, and the locks and grabs in force."""
    welcome = wire.Welcome(
        seq=join.seq, client_id=member.user, room=room.id, role=member.role,
        protocol=join.protocol, tick=room.latest.tick, settings=room.core.settings(),
        users=[wire.User(user=u.user, name=u.name, role=u.role)
               for u in room.users.values() if u.user != member.user],
        resume_token=member.resume_token,
    )  # fmt: skip
    triangles = room.core.triangles
    client.send_frame(wire.encode_welcome(welcome, room.rest32, triangles), state=False)
    room.broadcast.snapshot(client)
    for lease in room.core.leases.leases.values():  # the locks in force (SPEC §7.7)
        for message in lock_messages(lease.user, True, lease.nodes):
            client.send_message(message)
    for user in room.core.users.values():  # the grabs in force (a resumed user's own too)
        if user.grab is not None:
            client.send_message(wire.GrabGranted(
                user=user.user, seq=user.grab.seq, node=user.grab.node, tick=room.core.tick
            ))  # fmt: skip
