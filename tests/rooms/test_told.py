"""What a replay's watchers are told: the difference between two states of a real core, in the
order a live room sends it."""

import dataclasses

from driver import FakeClock, drain, join, make_room, request, top_node

import wire
from rooms.told import Told, changes, settings_change


def kinds(messages) -> list[str]:
    return [m.type for m in messages]


def test_a_user_who_comes_and_grabs_is_announced_then_its_lock_and_grab():
    clock = FakeClock()
    room = make_room(clock, lock_radius_m=0.006)
    before = Told.of(room.core)
    ana = join(room, "ana")
    request(room, ana, "grab", node=top_node())
    room.run_cycle()
    after = Told.of(room.core)
    sent = changes(before, after, tick=room.core.tick)
    assert kinds(sent) == ["roster", "lock", "grab_granted"]
    assert sent[0] == wire.Roster(joined=[wire.User(user=1, name="ana", role="trainee")])
    assert sent[2].node == top_node() and sent[2].seq == 7 and sent[2].tick == room.core.tick
    live = [m for m in drain(ana) if getattr(m, "type", None) == "lock"]
    assert sent[1].nodes == live[0].nodes  # the nodes the live room locked


def test_a_user_who_leaves_holding_a_grab_ends_it_then_its_lock_then_leaves():
    clock = FakeClock()
    room = make_room(clock, lock_radius_m=0.006)
    ana = join(room, "ana")
    request(room, ana, "grab", node=top_node())
    room.run_cycle()
    before = Told.of(room.core)
    room.leave(ana, "left")
    room.run_cycle()
    sent = changes(before, Told.of(room.core), tick=5)
    assert kinds(sent) == ["grab_ended", "lock", "roster"]
    assert sent[0] == wire.GrabEnded(user=1, reason="released", tick=5)
    assert sent[1].held is False
    assert sent[2] == wire.Roster(left=[wire.Departure(user=1, reason="left")])


def test_a_grab_moved_to_another_node_is_granted_again_without_an_end():
    clock = FakeClock()
    room = make_room(clock)
    ana = join(room, "ana")
    request(room, ana, "grab", node=top_node())
    room.run_cycle()
    before = Told.of(room.core)
    request(room, ana, "grab", seq=8, node=top_node(2, 2))
    room.run_cycle()
    sent = changes(before, Told.of(room.core), tick=9)
    assert [(m.type, getattr(m, "node", None)) for m in sent if m.type.startswith("grab")] == [
        ("grab_granted", top_node(2, 2))
    ]


def test_nothing_changed_says_nothing_and_in_force_is_what_a_newcomer_gets():
    clock = FakeClock()
    room = make_room(clock, lock_radius_m=0.006)
    ana = join(room, "ana")
    request(room, ana, "grab", node=top_node())
    room.run_cycle()
    told = Told.of(room.core)
    assert changes(told, Told.of(room.core), tick=3) == []
    assert kinds(told.in_force(3)) == ["lock", "grab_granted"]
    assert told.wire_users() == [wire.User(user=1, name="ana", role="trainee")]


def test_a_settings_change_is_a_room_changed_from_no_one_naming_what_changed():
    clock = FakeClock()
    room = make_room(clock)
    teacher = join(room, "teacher", role="instructor")
    before = Told.of(room.core)
    request(room, teacher, "freeze")
    room.run_cycle()
    sent = changes(before, Told.of(room.core), tick=4)
    assert kinds(sent) == ["room_changed"]
    changed = sent[0]
    assert (changed.user, changed.seq, changed.change, changed.tick) == (0, 0, "freeze", 4)
    assert changed.settings.frozen


def test_each_settings_difference_has_its_name():
    settings = Told.of(make_room(FakeClock()).core).settings
    frozen = dataclasses.replace(settings, frozen=True)
    assert settings_change(settings, settings) is None
    assert settings_change(settings, frozen) == "freeze"
    assert settings_change(frozen, settings) == "resume"
    assert settings_change(settings, dataclasses.replace(settings, depth=2)) == "depth"
    material = dataclasses.replace(settings.material, stiffening=0.5)
    assert settings_change(settings, dataclasses.replace(settings, material=material)) == "material"
