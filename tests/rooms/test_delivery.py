"""rooms.delivery: the core's outputs delivered to a room's clients, driving the functions."""

from __future__ import annotations

from driver import FakeClock, drain, join, joined, make_room, messages, run

import wire
from rooms.delivery import apply_input, deliver, tell_roster
from rooms.inputs import Left
from rooms.outputs import Send


def a_room_of_three():
    clock = FakeClock()
    room = make_room(clock, roster_interval_s=10.0)  # only an event or a call flushes it
    clients = [join(room, name) for name in ("ana", "ben", "cy")]
    run(room, clock, 0.05)
    tell_roster(room, clock())
    for client in clients:
        drain(client)
    return room, clients


def test_a_message_to_one_user_reaches_only_that_user_and_an_error_is_counted():
    room, (ana, ben, cy) = a_room_of_three()
    deliver(room, Send(wire.Error(seq=3, code="bad_value", message="no"), to=ben.user))
    assert [m.code for m in messages(drain(ben), "error")] == ["bad_value"]
    assert drain(ana) == [] and drain(cy) == []
    assert room.stats.errors["bad_value"] == 1


def test_a_message_to_everyone_skips_the_excluded_user():
    room, (ana, ben, cy) = a_room_of_three()
    frozen = wire.RoomChanged(user=ana.user, seq=1, change="freeze", tick=room.tick,
                              settings=room.core.settings())  # fmt: skip
    deliver(room, Send(frozen, exclude=ana.user))
    assert drain(ana) == []
    assert [len(messages(drain(c), "room_changed")) for c in (ben, cy)] == [1, 1]


def test_a_pending_roster_goes_out_before_an_event_to_everyone():
    room, (ana, ben, _cy) = a_room_of_three()
    dee = join(room, "dee")  # pending in the roster: the interval is long
    assert room.roster.pending
    deliver(room, Send(wire.GrabEnded(user=dee.user, reason="released", tick=room.tick)))
    items = drain(ana)
    kinds = [m.type for m in items if hasattr(m, "type")]
    assert kinds == ["roster", "grab_ended"]
    assert [u.name for u in joined(items)] == ["dee"]
    tell_roster(room, room.clock())  # nothing left to tell
    assert messages(drain(ben), "roster") and not messages(drain(ben), "roster")


def test_an_applied_leave_takes_the_user_out_of_the_core_and_is_told_by_the_roster():
    room, (ana, _ben, cy) = a_room_of_three()
    del room.users[cy.user]
    apply_input(room, Left(room.tick, cy.user, "left"))
    assert cy.user not in room.core.users
    tell_roster(room, room.clock())
    departures = [g for m in messages(drain(ana), "roster") for g in m.left]
    assert [(g.user, g.reason) for g in departures] == [(cy.user, "left")]
