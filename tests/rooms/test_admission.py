"""Room.join with an Admission: names and roles come from it, one person is one identity, and
an expelled or removed person is out (issue 18 item 3)."""

from driver import FakeClock, drain, join, left, make_room, request, run

import wire
from rooms import Admission
from rooms.inputs import Left
from wire import CLOSE_CODES


def test_the_admission_names_the_user_not_the_join():
    room = make_room(FakeClock())
    message = wire.Join(seq=1, room=room.id, role="trainee", credentials="x",
                        protocol=wire.PROTOCOL_VERSION, client="I am the teacher")  # fmt: skip
    client = room.join(message, Admission("Ana Lima", "inv_1", "trainee"))
    assert client.name == "Ana Lima" and room.users[client.user].person == "inv_1"
    assert drain(client)[0].welcome.role == "trainee"


def test_a_person_joining_again_takes_the_member_back_and_closes_the_old_tab():
    clock = FakeClock()
    room = make_room(clock)
    first = join(room, "ana")
    second = join(room, "ana")  # the same person, another tab, no resume token
    assert second.user == first.user and len(room.users) == 1
    assert first.closed.code == CLOSE_CODES["replaced"]
    room.leave(second, "dropped")
    run(room, clock, 0.1)
    third = join(room, "ana")  # a reload after a drop
    assert third.user == first.user


def test_expel_closes_the_person_and_the_log_says_removed():
    clock = FakeClock()
    room = make_room(clock)
    teacher, ana = join(room, "t", role="instructor"), join(room, "ana")
    assert room.expel("trainee:ana", "invitation revoked")
    assert not room.expel("nobody", "x")
    run(room, clock, room.config.roster_interval_s + 0.01)
    assert ana.closed.code == CLOSE_CODES["removed"] and ana.closed.reason == "invitation revoked"
    assert ana.user not in room.users and ana.user not in room.core.users
    assert [m.reason for m in left(drain(teacher))] == ["removed"]
    assert Left(room.core.log[-1].tick, ana.user, "removed") == room.core.log[-1]


def test_remove_user_calls_on_removed_with_the_member():
    clock = FakeClock()
    room = make_room(clock)
    removed = []
    room.on_removed = removed.append
    teacher, ana = join(room, "t", role="instructor"), join(room, "ana")
    request(room, teacher, "remove_user", user=ana.user)
    run(room, clock, 0.01)
    assert [(m.user, m.person) for m in removed] == [(ana.user, "trainee:ana")]
