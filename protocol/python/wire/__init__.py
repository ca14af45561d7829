"""softroom's wire protocol, Python codec (SPEC.md in ``protocol/``): sans-I/O, bytes in and
messages out. It imports nothing from the server (docs/design.md §3).

Text frames (SPEC §4–7): :func:`encode_control` / :func:`decode_control` with the dataclasses of
:mod:`wire.messages` (the objects they carry: :mod:`wire.objects`). Binary frames (SPEC §8):
:func:`encode_welcome`, :func:`encode_snapshot`, :func:`encode_delta` and
:func:`decode_binary`; without a full decode, :func:`read_frame_header`,
:func:`read_node` and :func:`renumber_frame` (:mod:`wire.layout`). Every rejected input raises
:class:`ProtocolError`, whose ``code`` names an error of ``codes.json`` (SPEC §9).
"""

from .codes import CLOSE_CODES, ERRORS, LIMITS, PROTOCOL_VERSION, SUPPORTED_VERSIONS
from .control import (
    decode_control,
    encode_control,
    from_dict,
    object_from_dict,
    object_to_dict,
    to_dict,
)
from .errors import ProtocolError
from .frames import (
    Box,
    StateFrame,
    decode_binary,
    encode_delta,
    encode_quantised_delta,
    encode_snapshot,
)
from .layout import StateHeader, WelcomeHeader, read_frame_header, read_node, renumber_frame
from .messages import *  # noqa: F403  (the message classes)
from .messages import MESSAGE_CLASSES
from .objects import *  # noqa: F403  (the objects they carry)
from .schema import Bounds, field_bounds
from .welcome import (
    WelcomeFrame,
    WelcomeGeometry,
    departure_json,
    encode_welcome,
    roster_text,
    user_json,
    users_json,
    welcome_geometry,
)

__all__ = [
    "CLOSE_CODES",
    "ERRORS",
    "LIMITS",
    "MESSAGE_CLASSES",
    "PROTOCOL_VERSION",
    "SUPPORTED_VERSIONS",
    "Bounds",
    "Box",
    "ProtocolError",
    "StateFrame",
    "StateHeader",
    "WelcomeFrame",
    "WelcomeGeometry",
    "WelcomeHeader",
    "decode_binary",
    "decode_control",
    "departure_json",
    "encode_control",
    "encode_delta",
    "encode_quantised_delta",
    "encode_snapshot",
    "encode_welcome",
    "field_bounds",
    "from_dict",
    "object_from_dict",
    "object_to_dict",
    "read_frame_header",
    "read_node",
    "renumber_frame",
    "roster_text",
    "to_dict",
    "user_json",
    "users_json",
    "welcome_geometry",
]
