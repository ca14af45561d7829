"""rooms.roster: the changes of membership told coalesced (SPEC §7.5), driving the room."""

from __future__ import annotations

import pytest
from driver import FakeClock, drain, join, joined, left, make_room, messages, request, run, top_node

import wire
from rooms.roster import Roster, roster_messages, roster_texts

MAX_ITEMS = wire.LIMITS["max_roster_items"]


def test_a_class_joining_at_once_costs_each_member_a_roster_per_interval_not_one_per_join():
    clock = FakeClock()
    room = make_room(clock, max_users=256, roster_interval_s=0.25)
    crowd = []
    for k in range(200):  # 20 joins every 50 ms of the fake clock
        crowd.append(join(room, f"o{k}", "observer"))
        if k % 20 == 19:
            run(room, clock, 0.05)
    run(room, clock, 0.3)
    first = drain(crowd[0])
    rosters = messages(first, "roster")
    assert len(rosters) <= 5 + 199 // MAX_ITEMS  # one a flush: 0.55 s of joins, 0.25 s apart
    assert [u.name for u in joined(first)] == [f"o{k}" for k in range(1, 200)]
    for k, client in enumerate(crowd[1:], start=1):  # told what came after its welcome
        items = drain(client)
        users = {u.name for u in items[0].welcome.users} | {u.name for u in joined(items)}
        assert users == {f"o{j}" for j in range(200)} - {f"o{k}"}


def test_leaves_are_told_once_each_and_a_roster_comes_before_an_event_naming_its_user():
    clock = FakeClock()
    room = make_room(clock, roster_interval_s=1.0)  # only an event flushes it here
    watcher, ana = join(room, "w", "observer"), join(room, "ana")
    drain(watcher)
    request(room, ana, "grab", node=top_node())
    run(room, clock, 0.05)
    items = drain(watcher)
    kinds = [getattr(m, "type", None) for m in items if getattr(m, "type", None)]
    assert kinds.index("roster") < kinds.index("grab_granted")
    assert [u.name for u in joined(items)] == ["ana"]
    room.leave(ana)
    run(room, clock, 0.05)
    items = drain(watcher)  # the grab's end, at once; the leave waits for the interval
    run(room, clock, 1.0)
    items += drain(watcher)
    assert [(g.user, g.reason) for g in left(items)] == [(ana.user, "left")]
    assert kinds_of(items).index("grab_ended") < kinds_of(items).index("roster")


def kinds_of(items):
    return [m.type for m in items if hasattr(m, "type")]


def test_a_user_who_came_and_went_within_one_span_is_joined_then_left():
    changes = [wire.User(user=4, name="Di", role="trainee"), wire.Departure(user=4, reason="left")]
    assert roster_messages(changes) == [wire.Roster(joined=[changes[0]], left=[changes[1]])]
    backwards = [changes[1], wire.User(user=5, name="Ed", role="observer")]
    assert [(len(m.joined), len(m.left)) for m in roster_messages(backwards)] == [(0, 1), (1, 0)]


def test_a_long_span_is_cut_into_messages_the_protocol_carries():
    users = [wire.User(user=k, name="x" * 64, role="observer") for k in range(1, 2 * MAX_ITEMS + 2)]
    made = roster_messages(users)
    assert [len(m.joined) for m in made] == [MAX_ITEMS, MAX_ITEMS, 1]
    for message in made:  # each fits a text frame (SPEC §1.3)
        assert wire.decode_control(wire.encode_control(message), "server") == message


@pytest.mark.parametrize("interval", [-1.0, float("nan")])
def test_a_bad_interval_is_refused_by_name(interval):
    with pytest.raises(ValueError, match="roster_interval_s"):
        Roster(interval, 0.0)


def test_the_texts_are_the_messages_canonical_texts():
    changes = [wire.User(user=2, name="Bo", role="observer"), wire.Departure(user=1, reason="left")]
    assert roster_texts(changes) == [wire.encode_control(m) for m in roster_messages(changes)]
