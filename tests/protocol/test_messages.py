"""wire.messages: one dataclass per message type, with exactly its table's fields (SPEC §6, §7)."""

from __future__ import annotations

import dataclasses

import pytest

import wire
from wire.codes import OBJECTS
from wire.control import message_fields
from wire.messages import MESSAGE_CLASSES
from wire.objects import OBJECT_CLASSES


@pytest.mark.parametrize("type_name", sorted(MESSAGE_CLASSES))
def test_dataclass_fields_match_the_table(type_name):
    names = [f.name for f in dataclasses.fields(MESSAGE_CLASSES[type_name])]
    assert names == [spec["name"] for spec in message_fields(type_name)]


@pytest.mark.parametrize("object_name", sorted(OBJECT_CLASSES))
def test_object_fields_match_the_table(object_name):
    names = [f.name for f in dataclasses.fields(OBJECT_CLASSES[object_name])]
    assert names == [spec["name"] for spec in OBJECTS[object_name]]


def test_every_type_has_a_class_and_messages_are_frozen():
    assert set(MESSAGE_CLASSES) == set(wire.codes.MESSAGES)
    with pytest.raises(dataclasses.FrozenInstanceError):
        wire.Release(seq=1).seq = 2
