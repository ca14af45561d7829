"""rooms.members: the welcome's users (SPEC §7.1), made from entries kept per member."""

from __future__ import annotations

from driver import FakeClock, drain, join, make_room, run


def _welcome(client):
    return drain(client)[0].welcome


def test_each_welcome_lists_every_other_member_as_it_is_now():
    clock = FakeClock()
    room = make_room(clock)
    ann = join(room, "ann")
    assert _welcome(ann).users == []
    bo = join(room, "bo", "observer")
    assert [(u.user, u.name, u.role) for u in _welcome(bo).users] == [(ann.user, "ann", "trainee")]
    room.leave(ann)
    run(room, clock, 0.01)
    cy = join(room, "cy", "instructor")
    assert [(u.name, u.role) for u in _welcome(cy).users] == [("bo", "observer")]


def test_a_crowd_that_came_and_went_is_not_listed():
    clock = FakeClock()
    room = make_room(clock, max_users=256)
    crowd = [join(room, f"o{k}", "observer") for k in range(200)]
    for client in crowd[:-1]:
        room.leave(client)
    run(room, clock, 0.01)
    last = join(room, "last", "observer")
    assert [u.name for u in _welcome(last).users] == ["o199"]
