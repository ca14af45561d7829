"""wire.welcome: the binary welcome frame (SPEC §8.2)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import wire

SETTINGS = wire.Settings(
    physics_hz=1000.0,
    send_hz=30.0,
    frozen=False,
    depth_policy="fixed",
    depth=10,
    material=wire.Material(
        stiffness_n_per_m=(10.0, 10.0, 10.0),
        retardation_time_s=0.0,
        relaxation_ratio=0.0,
        relaxation_time_s=0.1,
        stiffening=0.0,
    ),
    force_limits=wire.ForceLimits(warning_n=2.0, damage_n=5.0),
    task="",
)
WELCOME = wire.Welcome(
    seq=1,
    client_id=3,
    room="r",
    role="trainee",
    protocol=wire.PROTOCOL_VERSION,
    tick=0,
    settings=SETTINGS,
    users=[wire.User(user=1, name="Bo", role="observer")],
    resume_token="q3V9-aZ_0kLm8xYt2WcR7e",
    organ=wire.Organ(name="Paper box", kind="box"),
)


def test_welcome_round_trip():
    rest = np.random.default_rng(3).normal(size=(10, 3)).astype(np.float32)
    triangle = np.array([[0, 1, 2], [2, 3, 9]], dtype=np.uint32)
    frame = wire.decode_binary(wire.encode_welcome(WELCOME, rest, triangle))
    assert frame.welcome == WELCOME
    np.testing.assert_array_equal(frame.rest_position, rest)
    np.testing.assert_array_equal(frame.triangle, triangle)


@pytest.mark.parametrize(
    ("rest", "triangle", "code"),
    [
        (np.zeros((2, 3)), [[0, 1, 2]], "index_out_of_range"),
        (np.zeros((3, 3)), [[0, 1]], "bad_count"),
        (np.zeros((3, 3)), [[0.0, 1.0, 2.0]], "bad_count"),
        (np.zeros((0, 3)), [], "bad_count"),
        (np.full((3, 3), np.inf), [[0, 1, 2]], "not_finite"),
    ],
)
def test_encode_welcome_checks_its_input(rest, triangle, code):
    with pytest.raises(wire.ProtocolError) as raised:
        wire.encode_welcome(WELCOME, rest, triangle)
    assert raised.value.code == code


def test_a_welcome_with_flags_is_refused():
    frame = bytearray(wire.encode_welcome(WELCOME, np.zeros((3, 3)), [[0, 1, 2]]))
    frame[4] = 1  # the flags word (SPEC §8.1)
    with pytest.raises(wire.ProtocolError) as raised:
        wire.decode_binary(bytes(frame))
    assert raised.value.code == "bad_header"


def test_the_welcome_json_is_the_canonical_text_of_the_whole_message():
    from dataclasses import replace

    from wire.control import _dump, check_message, to_dict
    from wire.welcome import welcome_json

    users = [wire.User(user=n, name=f"Zoë 外科 {n}", role="trainee") for n in range(40)]
    many = replace(WELCOME, users=users)
    for welcome in (WELCOME, many, many, replace(WELCOME, users=[])):  # kept entries, then none
        assert welcome_json(welcome) == _dump(check_message("welcome", to_dict(welcome)))


@pytest.mark.parametrize(
    ("users", "code"),
    [
        ([wire.User(user=1, name="", role="trainee")], "bad_value"),
        ([wire.User(user=1, name="Bo", role="surgeon")], "bad_value"),
        ([wire.User(user=n, name="Bo", role="trainee") for n in range(257)], "too_large"),
    ],
)
def test_a_welcome_with_a_bad_user_is_refused(users, code):
    from dataclasses import replace

    with pytest.raises(wire.ProtocolError) as raised:
        wire.encode_welcome(replace(WELCOME, users=users), np.zeros((3, 3)), [[0, 1, 2]])
    assert raised.value.code == code


def test_a_welcome_from_its_shared_parts_is_the_same_frame():
    rest = np.random.default_rng(5).normal(size=(10, 3)).astype(np.float32)
    triangle = np.array([[0, 1, 2], [2, 3, 9]], dtype=np.uint32)
    geometry = wire.welcome_geometry(rest, triangle)
    users = wire.users_json([wire.user_json(user) for user in WELCOME.users])
    shared = wire.encode_welcome(
        dataclasses.replace(WELCOME, users=[]), geometry=geometry, users_json=users
    )
    assert shared == wire.encode_welcome(WELCOME, rest, triangle)


def test_a_welcome_with_bad_settings_is_refused_with_its_seq_though_settings_are_kept():
    rest, triangle = np.zeros((3, 3)), [[0, 1, 2]]
    wire.encode_welcome(WELCOME, rest, triangle)  # the good settings kept
    bad = dataclasses.replace(SETTINGS, send_hz=-1.0)
    with pytest.raises(wire.ProtocolError) as raised:
        wire.encode_welcome(dataclasses.replace(WELCOME, seq=9, settings=bad), rest, triangle)
    assert (raised.value.code, raised.value.seq) == ("bad_value", 9)


def test_too_many_users_entries_are_refused():
    entry = wire.user_json(wire.User(user=1, name="Bo", role="observer"))
    with pytest.raises(wire.ProtocolError) as raised:
        wire.users_json([entry] * (wire.LIMITS["max_users"] + 1))
    assert raised.value.code == "too_large"


def test_a_roster_from_checked_entries_is_its_canonical_text():
    joined = [wire.User(user=2, name="Zoë 外科", role="observer")]
    left = [wire.Departure(user=1, reason="timeout")]
    text = wire.roster_text(
        [wire.user_json(u) for u in joined], [wire.departure_json(g) for g in left]
    )
    assert text == wire.encode_control(wire.Roster(joined=joined, left=left))
    with pytest.raises(wire.ProtocolError) as raised:
        wire.departure_json(wire.Departure(user=1, reason="bored"))
    assert raised.value.code == "bad_value"
    with pytest.raises(wire.ProtocolError):
        wire.roster_text([], [wire.departure_json(left[0])] * (wire.LIMITS["max_roster_items"] + 1))
