"""rooms.config: a bad setting is refused by name, with its value."""

import pytest

from rooms.config import RoomConfig


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({"physics_hz": 0}, "physics_hz"),
        ({"send_hz": float("nan")}, "send_hz"),
        ({"depth": 0}, "depth"),
        ({"depth_policy": "deep"}, "depth_policy"),
        ({"max_users": 0}, "max_users"),
        ({"delta_threshold_m": -1e-6}, "delta_threshold_m"),
        ({"observer_threshold_m": float("nan")}, "observer_threshold_m"),
        ({"observer_threshold_m": 1.0}, "observer_threshold_m"),  # past the quantisation box
        ({"force_warning_n": 1.0}, "both or neither"),
        ({"force_warning_n": 3.0, "force_damage_n": 2.0}, "warning_n <= damage_n"),
        ({"task": "suturing"}, "task"),
    ],
)
def test_a_bad_setting_is_refused_by_name(changes, name):
    with pytest.raises(ValueError, match=name):
        RoomConfig(**changes)


def test_the_defaults_hold_and_a_cycle_is_never_longer_than_a_tick():
    config = RoomConfig()
    assert config.observer_threshold_m == 50e-6
    assert RoomConfig(physics_hz=100, cycle_hz=250).cycle_hz == 100
    assert config.ticks_per_cycle == 4


def test_the_send_rate_is_at_most_one_send_a_cycle_and_says_so():
    # A room sends once a cycle at most; a welcome saying 1000 Hz promised frames that never
    # came (SPEC §7.1, issue 16).
    assert RoomConfig(send_hz=1000).send_hz == RoomConfig().cycle_hz == 250
    assert RoomConfig().max_users == 256  # SPEC §3's max_users
