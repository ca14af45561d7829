"""Who a join admits: a person's name, identity and role, as the access service (web.access)
resolved them from the join's credentials (issue 18 item 3; docs/decisions/access.md).

The room trusts an admission: it checks no secret itself. One person is one identity in a
room: a join of a person who is already a member takes that member back (SPEC §6.1, like a
resume token), so a reload or a second tab never makes a second user.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Admission:
    """``name`` (from the invitation or the principal, never the join's own), ``person`` (the
    invitation's or the principal's id) and ``role``."""

    name: str
    person: str
    role: str
