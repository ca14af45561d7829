"""Rooms: one tissue and the users who act on it together (issue 5, docs/design.md §2).

No sockets, threads or clocks here (Colyseus: the room never touches a transport). A
:class:`Room` is the shell around a :class:`rooms.core.RoomCore`, the deterministic state
machine over the room's input log (:mod:`rooms.inputs`, :mod:`rooms.handlers`): the shell keeps
its members and their connections (:mod:`rooms.members`, :mod:`rooms.clients`), the schedule of
its two clocks (:mod:`rooms.schedule`) and its cycle (:mod:`rooms.cycle`), what is sent
(:mod:`rooms.broadcast`, :mod:`rooms.delta`, :mod:`rooms.watch`) and its figures
(:mod:`rooms.figures`).
:mod:`web` runs each room's cycle and adapts WebSocket connections to clients.
"""

from .admission import Admission
from .clients import Client
from .config import RoomConfig
from .errors import JoinError, RequestError
from .registry import RoomRegistry
from .room import Room
from .sources import RoomSource, lattice_source, phantom_source

__all__ = [
    "Admission",
    "Client",
    "JoinError",
    "RequestError",
    "Room",
    "RoomConfig",
    "RoomRegistry",
    "RoomSource",
    "lattice_source",
    "phantom_source",
]
