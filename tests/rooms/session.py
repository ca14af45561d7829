"""A scripted 10-second session of a room (tests of rooms): three trainees, an instructor and
an observer grab, drag, are refused, change the material, freeze, reset, leave and resume."""

from __future__ import annotations

import math

import numpy as np
from driver import FakeClock, drain, join, make_room, request, top_node

from rooms import Room

CONFIG = {"lock_radius_m": 0.006, "resume_grace_s": 5.0}
SECONDS = 10.0


def run_session(
    *, stall_at: float | None = 2.0, at_boundary=None, on_start=None
) -> tuple[Room, dict[int, str]]:
    """The room after the session, and its state hash at every cycle boundary it passed (the
    last one of each tick, once that tick's inputs are applied). ``stall_at``: the loop stalls
    for 30 ms there, and catches up. ``at_boundary(room, elapsed)`` after every cycle;
    ``on_start(room)`` before anyone joins."""
    clock = FakeClock()
    room = make_room(clock, **CONFIG)
    if on_start is not None:
        on_start(room)
    rest = room.source.model.node_rest_position
    people = {
        "ana": join(room, "ana"), "bo": join(room, "bo"), "cy": join(room, "cy"),
        "teacher": join(room, "teacher", role="instructor"),
        "watcher": join(room, "watcher", role="observer"),
    }  # fmt: skip
    tokens = {name: drain(c)[0].welcome.resume_token for name, c in people.items()}
    nodes = {"ana": top_node(2, 2), "bo": top_node(7, 7), "cy": top_node(2, 7)}
    events = _script(nodes)
    hashes: dict[int, str] = {}
    start, stalled = clock.now, False
    while clock.now - start < SECONDS - 1e-9:
        elapsed = clock.now - start
        while events and events[0][0] <= elapsed + 1e-9:
            _, action = events.pop(0)
            action(room, people, tokens, rest, nodes, elapsed)
        plan = room.plan_cycle(clock.now)
        hashes[room.core.tick] = room.core.state_hash()
        physics = room.physics(plan)
        room.send_due(plan, clock.now)
        clock.now += room.finish_cycle(plan, physics, clock.now)
        if stall_at is not None and not stalled and elapsed >= stall_at:
            clock.now += 0.03
            stalled = True
        for client in people.values():
            drain(client)
        if at_boundary is not None:
            at_boundary(room, elapsed)
    return room, hashes


def _script(nodes):
    def grab(name):
        return lambda room, people, *_: request(room, people[name], "grab", node=nodes[name])

    def drag_all(room, people, tokens, rest, nodes, elapsed):
        for i, name in enumerate(("ana", "bo", "cy")):
            client = people[name]
            if client.closed or room.core.users.get(client.user) is None:
                continue
            if room.core.users[client.user].grab is None:
                continue
            offset = 0.004 * np.array([math.sin(3 * elapsed + i), 0.5, math.cos(2 * elapsed)])
            request(room, client, "drag", target_m=(rest[nodes[name]] + offset).tolist())

    def bad(room, people, *_):
        request(room, people["cy"], "grab", node=0)  # fixed: bad_value
        request(room, people["cy"], "grab", node=100_000)  # no such node
        request(room, people["watcher"], "drag", target_m=[0, 0, 0])  # forbidden

    def refused(room, people, tokens, rest, nodes, elapsed):
        request(room, people["cy"], "grab", node=nodes["ana"] + 1)  # within ana's lease

    def teacher(kind, **fields):
        return lambda room, people, *_: request(room, people["teacher"], kind, **fields)

    def drop(name):
        return lambda room, people, *_: room.leave(people[name], "dropped")

    def resume(name):
        def act(room, people, tokens, *_):
            people[name] = join(room, name, resume_token=tokens[name])

        return act

    def leave(name):
        return lambda room, people, *_: room.leave(people[name], "left")

    material = {"stiffness_n_per_m": [20.0, 10.0, 20.0], "retardation_time_s": 0.0,
                "relaxation_ratio": 0.3, "relaxation_time_s": 0.5, "stiffening": 0.0}  # fmt: skip
    events = [
        (0.1, grab("ana")),
        (0.1, grab("bo")),
        (0.3, grab("cy")),
        (0.5, bad),
        (1.0, refused),
        (3.0, teacher("set_material", material=material)),
        (4.0, teacher("freeze")),
        (4.5, teacher("resume")),
        (5.0, teacher("reset")),
        (5.5, grab("ana")),
        (5.5, grab("bo")),
        (6.0, drop("bo")),
        (7.0, resume("bo")),
        (7.1, grab("bo")),
        (8.0, leave("cy")),
        (9.0, teacher("release_user", user=1)),
    ]
    events += [(0.12 + 0.02 * i, drag_all) for i in range(490)]  # fmt: skip
    return sorted(events, key=lambda event: event[0])
