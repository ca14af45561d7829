"""wire.quick gives what the field tables' walk gives, or leaves the message to it."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from protocol_vectors import load_vectors
from strategies import messages

import wire
from wire import quick
from wire.codes import MESSAGES
from wire.control import (
    check_message,
    decode_by_tables,
    encode_by_tables,
    from_dict,
    parse_json,
)
from wire.jsonnum import format_number

CONTROL = load_vectors("control.json")
PLAIN_DECODED = sorted(quick._DECODERS)
PLAIN_ENCODED = sorted(quick._ENCODERS)
#: Values a field may hold that the tables refuse or normalise: each must leave the quick path
#: to the walk, or give what the walk gives.
ODD = st.sampled_from([
    None, True, False, -1, -1.0, 0, 0.5, 1, 2**53 + 1, 10**400, math.inf, -math.inf, math.nan,
    -0.0, 1e-7, 1e21, "1", [], [1.0, 2.0], [1.0, 2.0, math.nan], [1e9, 0, 0], (1, 2, 3),
    [True, 0, 0], 4294967295.0, 4294967296.0,
])  # fmt: skip


def _walked(obj: dict, sender: str | None):
    try:
        return decode_by_tables(obj, sender)
    except wire.ProtocolError as error:
        return ("error", error.code, error.seq)


def _encoded(message):
    try:
        return encode_by_tables(message)
    except wire.ProtocolError as error:
        return ("error", error.code)


def test_the_hot_messages_take_the_quick_path():
    assert {"ack", "drag", "push", "ping", "release"} <= set(PLAIN_DECODED)
    assert {"pong", "force", "forces", "lock"} <= set(PLAIN_ENCODED)
    assert "grab" not in PLAIN_DECODED  # one_of: the walk decides
    assert "welcome" not in PLAIN_ENCODED  # strings and objects: the walk


@pytest.mark.parametrize("vector", CONTROL["valid"] + CONTROL["decode_only"] + CONTROL["invalid"],
                         ids=[v["name"] for v in CONTROL["valid"] + CONTROL["decode_only"]
                              + CONTROL["invalid"]])  # fmt: skip
def test_every_vector_decodes_as_the_tables_decode_it(vector):
    text = bytes.fromhex(vector["hex"]) if "hex" in vector else vector["text"]
    try:
        obj = parse_json(text)
    except wire.ProtocolError:
        return  # refused before either path
    found = quick.decode(obj, vector.get("sender"))
    if found is not None:
        assert found == _walked(obj, vector.get("sender"))


@pytest.mark.parametrize("vector", CONTROL["valid"], ids=[v["name"] for v in CONTROL["valid"]])
def test_every_valid_vector_encodes_as_the_tables_encode_it(vector):
    value = vector["value"]
    message = from_dict(value["type"], check_message(value["type"], value))
    text = quick.encode(message)
    assert text is None or text == encode_by_tables(message) == vector["text"]


@settings(max_examples=400, deadline=None)
@given(messages(PLAIN_DECODED), st.data())
def test_a_decoded_message_is_the_tables_message(value, data):
    obj = {k: (float(v) if type(v) is int else v) for k, v in value.items()}  # JSON's doubles
    odd = data.draw(st.booleans()) and len(obj) > 1
    if odd:  # one field made odd
        obj[data.draw(st.sampled_from(sorted(set(obj) - {"type"})))] = data.draw(ODD)
    sender = data.draw(st.sampled_from([None, "client", "server"]))
    found = quick.decode(obj, sender)
    walked = _walked(obj, sender)
    if found is not None:
        assert found == walked and type(found) is type(walked)
    else:  # a plain valid message is never left to the walk
        assert odd or sender not in (None, MESSAGES[value["type"]]["from"]), obj


@settings(max_examples=400, deadline=None)
@given(messages(PLAIN_ENCODED), st.data())
def test_an_encoded_message_is_the_tables_text(value, data):
    message = from_dict(value["type"], check_message(value["type"], value))
    if data.draw(st.booleans()) and value.keys() - {"type"}:
        name = data.draw(st.sampled_from(sorted(value.keys() - {"type"})))
        message = type(message)(**{**vars(message), name: data.draw(ODD)})
    text = quick.encode(message)
    if text is not None:
        assert text == _encoded(message)


@given(st.floats(allow_nan=False, allow_infinity=False) | st.integers(-(2**60), 2**60))
def test_numbers_are_written_as_format_number_writes_them(value):
    assert quick._number_text(float(value)) == format_number(float(value))
