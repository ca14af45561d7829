"""rooms.refusals: a rate refusal's kept encoding is exactly wire's (SPEC §4.1, §6.14)."""

import pytest

import wire
from rooms.outputs import clip
from rooms.refusals import rate_limited_text

MESSAGES = ["more than 200 requests per second", "more than 125 drag requests per second",
            "é" * 600]  # fmt: skip


@pytest.mark.parametrize("message", MESSAGES)
@pytest.mark.parametrize("seq", [None, 0, 1, 42, int(wire.LIMITS["max_seq"])])
def test_a_rate_refusal_is_the_canonical_error(seq, message):
    expected = wire.encode_control(wire.Error(seq=seq, code="rate_limited", message=clip(message)))
    assert rate_limited_text(seq, message) == expected
    decoded = wire.decode_control(expected, sender="server")
    assert (decoded.seq, decoded.code) == (seq, "rate_limited")
