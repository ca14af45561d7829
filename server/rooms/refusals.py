"""The answer to a request refused for rate, encoded once per limit (SPEC §6.14).

A flooding client's requests are nearly all refused, and SPEC §6.14 answers each with `error`
`rate_limited`: encoding each answer through wire (validating and dumping the message) cost more
than decoding the request (docs/performance/abuse.md). The answer differs only by the request's
``seq``, so its canonical text (SPEC §4.1) is kept per limit's message, split where ``seq`` goes.
:func:`over_rate` is the check itself, which the transport may make from a frame's head before
decoding it (web.frame_head), and the room makes for a request that did not come that way.
"""

from __future__ import annotations

import functools
from collections import Counter

import wire

from .clients import Client
from .outputs import clip

#: Distinct limit messages kept: a few per room configuration (rooms.clients.Client.allowed).
CACHED_MESSAGES = 64


@functools.lru_cache(maxsize=CACHED_MESSAGES)
def _around_seq(message: str) -> tuple[str, str]:
    text = wire.encode_control(wire.Error(seq=1, code="rate_limited", message=clip(message)))
    head, marker, tail = text.partition('"seq":1,')
    if not marker or head != '{"type":"error",':
        raise AssertionError(f"an error's canonical form changed: {text}")
    return head + '"seq":', "," + tail


def rate_limited_text(seq: int | None, message: str) -> str:
    """``wire.encode_control(wire.Error(seq=seq, code="rate_limited", message=clip(message)))``,
    without encoding it again: ``seq`` a request's (a u32, checked by the decoder) or None."""
    head, tail = _around_seq(message)
    return f"{head}{'null' if seq is None else int(seq)}{tail}"


def over_rate(client: Client, kind: str, seq: int | None, now: float, errors: Counter) -> bool:
    """Whether ``client``'s request of type ``kind`` is over its rate limits (SPEC §6.14): if so
    answered ``rate_limited`` (``seq`` the request's), or closed 4000 once more than
    ``rate_strikes`` were refused within ``rate_strike_window_s`` or its reads were held for
    longer than that in a row, and counted in ``errors``, the connection's reads held until the
    request's tokens are back (rooms.rates.Strikes.hold); if not, its tokens are taken."""
    over = client.allowed(kind, now)
    if over is None:
        return False
    errors["rate_limited"] += 1
    if client.rate_strikes.strike(now):
        client.close("protocol_error", "rate limit exceeded")
    else:
        client.send_text(rate_limited_text(seq, over))
        # The transport reads its next request once these tokens are back (web.socket).
        if client.rate_strikes.hold(now, client.rates.wait_s(kind, now)):
            client.close("protocol_error", "rate limit exceeded")
    return True
