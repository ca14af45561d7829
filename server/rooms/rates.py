"""A person's request rates in a room: the token buckets of SPEC §6.14, kept across its
connections; and a connection's strikes, its refusals counted over a window.

The buckets belong to the person, not to the connection: a client closed for rate (4000) that
joins again finds them as its last connection left them. Per connection, a storm of grabs and
releases that rejoined each time it was closed got a full grab burst with every connection, many
times the grab rate in all (docs/performance/abuse.md, the grabs and the flood). What a room
keeps is bounded: a person's buckets are forgotten once no connection holds them and they have
refilled, since full buckets are what a newcomer gets.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Collection
from typing import TYPE_CHECKING

from .config import RoomConfig

if TYPE_CHECKING:
    from .members import Member


class TokenBucket:
    """``rate`` requests per second, bursts up to ``burst``; ``now`` s on the room's clock."""

    def __init__(self, rate: float, burst: float, now: float) -> None:
        self.rate, self.burst = float(rate), float(burst)
        self.tokens, self.updated = float(burst), now

    def take(self, now: float) -> bool:
        # Once or twice per request: as min(burst, ...) without the call (the same for a NaN).
        tokens = self.tokens + (now - self.updated) * self.rate
        if not tokens < self.burst:
            tokens = self.burst
        self.updated = now
        if tokens >= 1.0:
            self.tokens = tokens - 1.0
            return True
        self.tokens = tokens
        return False

    def full_at(self, now: float) -> bool:
        """Whether it would hold its whole burst at ``now``."""
        return self.tokens + (now - self.updated) * self.rate >= self.burst

    def wait_s(self, now: float) -> float:
        """Seconds from ``now`` until it holds a token (0 if it does; inf at a rate of 0), a
        little over: read at ``now`` plus exactly that, rounding could leave it just short."""
        missing = 1.0 - min(self.burst, self.tokens + (now - self.updated) * self.rate)
        if missing <= 0:
            return 0.0
        return missing / self.rate + _WAIT_MARGIN_S if self.rate > 0 else math.inf


#: Added to a bucket's wait: above a clock's rounding at any uptime, far below a token's time.
_WAIT_MARGIN_S = 1e-6

#: The request kinds rate-limited apart (SPEC §6.14): the bucket each request type takes from.
REQUEST_KINDS = {"grab": "grab", "release": "grab", "drag": "drag", "push": "drag", "ping": "ping"}


def kind_buckets(config: RoomConfig, now: float) -> dict[str, TokenBucket]:
    """One bucket per request kind, with the room's limits."""
    return {
        kind: TokenBucket(
            getattr(config, f"{kind}_rate_per_s"), getattr(config, f"{kind}_burst"), now
        )
        for kind in set(REQUEST_KINDS.values())
    }


class Rates:
    """One person's buckets: every request's, and its kind's."""

    def __init__(self, config: RoomConfig, now: float) -> None:
        self.config = config
        self.bucket = TokenBucket(config.rate_limit_per_s, config.rate_burst, now)
        self.kind_buckets = kind_buckets(config, now)
        #: A grab passed and no release since: the release that ends it takes no grab token.
        self.grab_open = False

    def over(self, message_type: str, now: float) -> str | None:
        """None if a ``message_type`` request may go on now (its tokens taken), else the limit
        it is over. The release of a grab that passed takes no token: refused, it would leave
        the grab held, and the room simulating it, until a token came back (docs/performance/
        abuse.md, the grabs and the flood); there is one such release per grab let through."""
        if message_type == "release" and self.grab_open:
            self.grab_open = False
            return None
        if not self.bucket.take(now):
            return f"more than {self.config.rate_limit_per_s:g} requests per second"
        kind = REQUEST_KINDS.get(message_type)
        if kind is not None and not self.kind_buckets[kind].take(now):
            rate = getattr(self.config, f"{kind}_rate_per_s")
            return f"more than {rate:g} {kind} requests per second"
        if kind == "grab":
            self.grab_open = message_type == "grab"
        return None

    def wait_s(self, message_type: str, now: float) -> float:
        """Seconds from ``now`` until a ``message_type`` request finds a token in each bucket it
        takes from (0 if it would now)."""
        kind = REQUEST_KINDS.get(message_type)
        wait = self.bucket.wait_s(now)
        return wait if kind is None else max(wait, self.kind_buckets[kind].wait_s(now))

    def full_at(self, now: float) -> bool:
        buckets = [self.bucket, *self.kind_buckets.values()]
        return all(bucket.full_at(now) for bucket in buckets)


class Strikes:
    """A connection's refusals for rate over a window (SPEC §6.14): over once more than
    ``limit`` fall within ``window_s``. Counted over time, not in a row: a request let through
    between refusals does not end them, so a client sending faster than its rates is closed
    however its requests interleave, and a connection's answered refusals are bounded
    (docs/decisions/rate-strikes.md).

    And until when its reads are held after a refusal (:meth:`hold`, :meth:`held_s`): the
    transport reads its next request once the refused one's tokens are back, so a stormer is
    held back by its own socket's flow control instead of being read and refused at its own
    rate (docs/decisions/stormer-reads-held.md)."""

    def __init__(self, limit: int, window_s: float) -> None:
        self.limit, self.window_s = int(limit), float(window_s)
        self._times: deque[float] = deque(maxlen=self.limit + 1)  # the last limit + 1
        self._held_until: float | None = None
        self._run_start: float | None = None  # when the holds in a row began
        self._hold_end = self._hold_length = 0.0

    def __len__(self) -> int:
        """Refusals counted (at most ``limit + 1``: older ones no longer matter)."""
        return len(self._times)

    def strike(self, now: float) -> bool:
        """Count a refusal at ``now``; True once more than ``limit`` fell within ``window_s``."""
        self._times.append(now)
        return len(self._times) > self.limit and now - self._times[0] < self.window_s

    def hold(self, now: float, wait_s: float) -> bool:
        """Hold the connection's reads ``wait_s`` from ``now``: a refused request's tokens
        come back then. At most ``window_s``, so that a connection is read again within a
        window whatever its rates (a rate of 0 would hold it for ever). True once it has been
        held for more than ``window_s`` in a row (a refusal within a hold's length of the last
        hold's end goes on with it): a client sending past a bucket that refills more slowly
        than the strikes count (grabs) is closed too, not kept at that bucket's rate."""
        wait = min(wait_s, self.window_s)
        if self._run_start is None or now - self._hold_end > self._hold_length:
            self._run_start = now
        self._hold_end, self._hold_length = now + wait, wait
        if self._held_until is None or now + wait > self._held_until:
            self._held_until = now + wait
        return now - self._run_start > self.window_s

    @property
    def holding(self) -> bool:
        """Whether a hold waits to be spent (:meth:`held_s`): a check per request, so cheap."""
        return self._held_until is not None

    def held_s(self, now: float) -> float:
        """Seconds from ``now`` that the connection's reads are held (0 if they are not); the
        hold is then spent: the transport waits them once."""
        if self._held_until is None:
            return 0.0
        held, self._held_until = self._held_until - now, None
        return max(held, 0.0)


class RateLedger:
    """The room's :class:`Rates` by person (the admission's, rooms.admission)."""

    def __init__(self, config: RoomConfig) -> None:
        self.config = config
        self._by_person: dict[str, Rates] = {}

    def __len__(self) -> int:
        return len(self._by_person)

    def rates_for(self, member: Member, members: Collection[Member], now: float) -> Rates:
        """``member``'s person's buckets as its last connection left them, or full ones for a
        newcomer; ``members``: the room's, ``member`` among them (those with a connection keep
        theirs)."""
        if len(self._by_person) >= len(members):  # some may be of persons gone: look
            self._forget_rested(members, now)
        person = _person(member)
        rates = self._by_person.get(person)
        if rates is None:
            rates = self._by_person[person] = Rates(self.config, now)
        return rates

    def _forget_rested(self, members: Collection[Member], now: float) -> None:
        connected = {_person(m) for m in members if m.client is not None}
        rested = [person for person, rates in self._by_person.items()
                  if person not in connected and rates.full_at(now)]  # fmt: skip
        for person in rested:  # full buckets are what a newcomer gets: nothing to keep
            del self._by_person[person]


def _person(member: Member) -> str:
    # A member of a test or a replay may have no person: it is then its own.
    return member.person or f"user {member.user}"
