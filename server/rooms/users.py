"""A room's users as its core knows them: identity, role and grab (the shell keeps the
connection, :mod:`rooms.room`)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Grab:
    """A user's hold on the organ: request ``seq``, contact ``node``, engine contact id."""

    seq: int
    node: int
    contact: int
    mode: str = "drag"  # or "push"


@dataclass
class User:
    """User ``user`` (``name``, ``role``) and its grab, if any."""

    user: int
    name: str
    role: str
    grab: Grab | None = None
    #: The tick its join was applied at (0: not known, a user restored from a checkpoint).
    joined_tick: int = 0
