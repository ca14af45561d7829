"""The answer to a request refused for rate, encoded once per limit (SPEC §6.14).

A flooding client's requests are nearly all refused, and SPEC §6.14 answers each with `error`
`rate_limited`: encoding each answer through wire (validating and dumping the message) cost more
than decoding the request (docs/performance/abuse.md). The answer differs only by the request's
``seq``, so its canonical text (SPEC §4.1) is kept per limit's message, split where ``seq`` goes.
"""

from __future__ import annotations

import functools

import wire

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
