"""Who may act on the organ (SPEC §6.1, §6.2): an instructor grabs and pulls to demonstrate,
under the same leases, refusals and limits as a trainee, and everyone is told whose tool it is;
an observer may not grab. The assessment lists the instructor's grasps under its role and never
as a trainee's attempt (docs/decisions/demonstration-grab.md)."""

from driver import FakeClock, drain, join, make_room, messages, request, run, top_node

from rooms.handlers import ROLE_REQUESTS, TRAINEE_REQUESTS


def test_an_instructor_may_send_every_request_a_trainee_may_and_an_observer_none():
    assert ROLE_REQUESTS["instructor"] >= TRAINEE_REQUESTS
    assert ROLE_REQUESTS["observer"] == frozenset()


def test_an_instructors_grab_pulls_the_organ_holds_its_lease_and_names_its_holder():
    clock = FakeClock()
    room = make_room(clock, lock_radius_m=0.006)
    teacher = join(room, "Dr Grey", role="instructor")
    ana = join(room, "Ana")
    for client in (teacher, ana):
        drain(client)
    node = top_node()
    request(room, teacher, "grab", seq=3, node=node)
    run(room, clock, 0.01)
    [granted] = messages(drain(teacher), "grab_granted")
    assert (granted.user, granted.node, granted.seq) == (teacher.user, node, 3)
    locks = messages(drain(ana), "lock")
    assert locks and all(lock.user == teacher.user and lock.held for lock in locks)
    assert node in {n for lock in locks for n in lock.nodes}
    x, y, z = room.source.model.node_rest_position[node].tolist()
    request(room, teacher, "drag", seq=4, target_m=[x, y + 0.01, z])
    run(room, clock, 0.3)
    assert room.core.sim.state.node_position[node, 1] - y > 0.002  # pulled up: the demonstration
    request(room, ana, "grab", seq=9, node=node + 1)  # within the instructor's lease
    run(room, clock, 0.01)
    ana_items = drain(ana)
    [refused] = messages(ana_items, "grab_refused")
    assert refused.code == "node_locked" and refused.holder == teacher.user
    assert "Dr Grey" in messages(ana_items, "error")[0].message
    request(room, teacher, "release", seq=5)
    run(room, clock, 0.01)
    assert [e.reason for e in messages(drain(teacher), "grab_ended")] == ["released"]
    assert room.core.users[teacher.user].grab is None


def test_an_instructors_grab_is_refused_as_a_trainees_is():
    clock = FakeClock()
    room = make_room(clock)
    teacher = join(room, "Dr Grey", role="instructor")
    drain(teacher)
    request(room, teacher, "grab", seq=2, node=0)  # the attachment (the bottom face)
    run(room, clock, 0.01)
    [error] = messages(drain(teacher), "error")
    assert (error.code, error.seq) == ("bad_value", 2) and "fixed" in error.message
    request(room, teacher, "freeze", seq=3)
    run(room, clock, 0.01)
    request(room, teacher, "grab", seq=4, node=top_node())
    run(room, clock, 0.01)
    [refused] = messages(drain(teacher), "grab_refused")
    assert (refused.code, refused.seq) == ("frozen", 4)


def test_an_observer_may_not_grab_and_holds_nothing():
    clock = FakeClock()
    room = make_room(clock)
    olu = join(room, "Olu", role="observer")
    drain(olu)
    request(room, olu, "grab", seq=6, node=top_node())
    run(room, clock, 0.01)
    [error] = messages(drain(olu), "error")
    assert (error.code, error.seq) == ("forbidden", 6)
    assert room.core.users[olu.user].grab is None and room.stats.errors["forbidden"] == 1


def test_the_assessment_lists_the_demonstration_under_its_role_and_scores_no_attempt():
    clock = FakeClock()
    room = make_room(clock, lock_radius_m=0.006)
    teacher = join(room, "Dr Grey", role="instructor")
    ana = join(room, "Ana")
    request(room, teacher, "set_assessment", seq=2, force_limits={"warning_n": 0.3,
            "damage_n": 0.6}, task="retraction")  # fmt: skip
    run(room, clock, 0.02)
    rest = room.source.model.node_rest_position
    node = top_node(2, 2)
    request(room, teacher, "grab", seq=3, node=node)
    for step in range(1, 100):
        lift = min(step, 50) * 4e-4  # up to 2 cm: past both limits
        request(room, teacher, "drag", seq=10 + step, target_m=(rest[node] + [0, lift, 0]).tolist())
        run(room, clock, 0.02)
    request(room, teacher, "release", seq=200)
    run(room, clock, 0.1)
    result = room.core.assessor.result()
    users = {u["name"]: u for u in result["trainees"]}
    assert users["Ana"]["role"] == "trainee" and users["Ana"]["metrics"]["grasps"] == 0
    demo = users["Dr Grey"]
    assert demo["role"] == "instructor" and demo["metrics"]["grasps"] == 1
    assert demo["attempts"] == []  # a demonstration is no attempt at the task
    assert demo["metrics"]["peak_force_n"] > 0.6
    assert {b["user"] for b in result["breaches"]} == {teacher.user}  # told as the instructor's
    assert ana.user in room.core.users
