"""Who is in a room and how they connect: members, the resume token, the welcome (SPEC §6.1,
§8.2)."""

from __future__ import annotations

import secrets
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

import wire

from .admission import Admission
from .clients import Client
from .errors import JoinError
from .organ_label import organ_label
from .outputs import lock_messages

if TYPE_CHECKING:
    from .room import Room

#: Random bytes in a resume token (SPEC §6.1): 32 URL-safe characters.
RESUME_TOKEN_BYTES = 24


@dataclass
class Member:
    """A user's connection to the room; ``client`` is None while dropped (resumable).
    ``person``: the admission's (rooms.admission), the same on every join of that person."""

    user: int
    name: str
    role: str
    client: Client | None
    person: str = ""
    dropped_at: float | None = None
    #: The secret a reconnecting client shows to take this identity back (SPEC §6.1).
    resume_token: str = field(default_factory=lambda: secrets.token_urlsafe(RESUME_TOKEN_BYTES))
    #: How long this member may stay dropped, s (None: the room's resume_grace_s); a room
    #: restored after a restart gives its members longer, to reconnect (web.keeper).
    grace_s: float | None = None


def returning(members: dict[int, Member], admission: Admission) -> Member | None:
    """The member who is ``admission``'s person: dropped and within its grace period, or still
    connected (a reload, another tab, a reconnect before the server saw the old socket die).
    The admission proves the person, so it resumes as a resume token would (SPEC §6.1), and a
    resume token shown by another person resumes nothing."""
    for member in members.values():
        if member.person == admission.person:
            return member
    return None


def take_back(room: Room, join: wire.Join, admission: Admission) -> Member | None:
    """The member of ``room`` that ``admission``'s person already is, its old connection closed
    (the new one takes the identity, and its grab if any; the old one's leave, queued when its
    socket closes, finds another client on the user and does nothing); None for a newcomer.
    JoinError for a closed room or a protocol it does not speak."""
    if room.closed:
        raise JoinError("unauthorised", "the room is closed", "room_closed")
    if join.protocol not in wire.SUPPORTED_VERSIONS:
        raise JoinError(
            "unsupported_version", f"protocol {join.protocol} is not supported",
            "unsupported_version",
        )  # fmt: skip
    member = returning(room.users, admission)
    if member is not None and member.client is not None and not member.client.closed:
        member.client.close("replaced", "this identity joined again on another connection")
        room.stats.closes[wire.CLOSE_CODES["replaced"]] += 1
    return member


class Welcomes:
    """What every welcome of a room repeats, made once: the geometry, checked and packed, and
    each member's checked entry of ``users`` (a class joining at once would make them n
    times, its entries n² times: docs/performance/abuse.md, the joins)."""

    def __init__(self) -> None:
        self._geometry: tuple[np.ndarray, np.ndarray, wire.WelcomeGeometry] | None = None
        self._entries: dict[int, str] = {}  # by user id: a member's name and role never change

    def geometry(self, rest32: np.ndarray, triangles: np.ndarray) -> wire.WelcomeGeometry:
        """The packed geometry of ``rest32`` and ``triangles`` (made again if they are others)."""
        made = self._geometry
        if made is None or made[0] is not rest32 or made[1] is not triangles:
            made = (rest32, triangles, wire.welcome_geometry(rest32, triangles))
            self._geometry = made
        return made[2]

    def users(self, members: dict[int, Member], me: int) -> str:
        """The welcome's ``users`` for member ``me``: every other member (SPEC §7.1)."""
        entries = self._entries
        if len(entries) > 2 * len(members) + 64:  # members gone: keep only those still here
            self._entries = entries = {u: e for u, e in entries.items() if u in members}
        listed = []
        for user, member in members.items():
            if user == me:
                continue
            entry = entries.get(user)
            if entry is None:
                entry = entries[user] = wire.user_json(
                    wire.User(user=user, name=member.name, role=member.role)
                )
            listed.append(entry)
        return wire.users_json(listed)


def send_welcome(room: Room, client: Client, join: wire.Join, member: Member) -> None:
    """Queue the welcome (SPEC §8.2), a snapshot, and the locks and grabs in force."""
    welcome = wire.Welcome(
        seq=join.seq, client_id=member.user, room=room.id, role=member.role,
        protocol=join.protocol, tick=room.latest.tick, settings=room.core.settings(),
        users=[], resume_token=member.resume_token, organ=organ_label(room.source),
    )  # fmt: skip
    welcomes = room.welcomes
    frame = wire.encode_welcome(
        welcome, geometry=welcomes.geometry(room.rest32, room.core.triangles),
        users_json=welcomes.users(room.users, member.user),
    )  # fmt: skip
    client.send_frame(frame, state=False)
    room.roster.welcomed(client)  # its welcome lists the members as they are now
    room.broadcast.snapshot(client)
    for lease in room.core.leases.leases.values():  # the locks in force (SPEC §7.7)
        for message in lock_messages(lease.user, True, lease.nodes):
            client.send_message(message)
    for user in room.core.users.values():  # the grabs in force (a resumed user's own too)
        if user.grab is not None:
            client.send_message(wire.GrabGranted(
                user=user.user, seq=user.grab.seq, node=user.grab.node, tick=room.core.tick
            ))  # fmt: skip


def leave_now(room: Room, member: Member, reason: str, now: float) -> None:
    """``member``'s connection went, applied at a boundary (:meth:`Room.leave`): "dropped"
    keeps the member for its resume grace (SPEC §6.1); any other ``reason`` takes it out."""
    room.departed_bytes += member.client.bytes_sent if member.client is not None else 0
    member.client = None
    if reason == "dropped" and room.config.resume_grace_s > 0:
        member.dropped_at = now
        room.departed(member.user, "dropped")
        return
    del room.users[member.user]
    room.departed(member.user, "left" if reason == "left" else "disconnected")


def expel_now(room: Room, member: Member, reason: str) -> None:
    """``member`` taken out by an instructor (:meth:`Room.expel`): closed with 4004."""
    if member.client is not None:
        room.departed_bytes += member.client.bytes_sent
        member.client.close("removed", reason)
    del room.users[member.user]
    room.departed(member.user, "removed")


def expire_graces(room: Room, now: float) -> None:
    """The dropped members whose resume grace has run out at ``now`` leave (SPEC §6.1)."""
    for member in list(room.users.values()):
        grace = room.config.resume_grace_s if member.grace_s is None else member.grace_s
        if member.dropped_at is not None and now - member.dropped_at > grace:
            del room.users[member.user]
            room.departed(member.user, "timeout")
