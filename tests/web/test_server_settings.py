"""web.settings: every server and room setting comes from its SOFTROOM_ variable; a bad value
is refused naming the variable. (Named apart from tests/organs/test_settings.py: test modules
share one namespace.)"""

import dataclasses
import re

import pytest

from rooms import RoomConfig
from web.settings import NOT_FROM_ENVIRONMENT, Settings, room_fields, server_fields

#: The variables the README, the Dockerfile and docker-compose.yml may use: renaming a field
#: renames its variable, so the list is spelled out.
VARIABLES = {
    "SOFTROOM_HOST", "SOFTROOM_PORT", "SOFTROOM_DEMO_ROOM_ID", "SOFTROOM_DEMO_PHANTOM",
    "SOFTROOM_MAX_ROOMS", "SOFTROOM_DATA_DIR", "SOFTROOM_DATABASE_URL", "SOFTROOM_PUBLIC_URL",
    "SOFTROOM_CHECKPOINT_INTERVAL_S", "SOFTROOM_RECORD_HASH_INTERVAL_S",
    "SOFTROOM_RECORD_KEYFRAME_INTERVAL_S", "SOFTROOM_RECORD_MAX_CHUNK_INPUTS",
    "SOFTROOM_CAPTURE_THREAD_MIN_NODES",
    "SOFTROOM_RESTART_GRACE_S", "SOFTROOM_ROOM_IDLE_CLOSE_S",
    "SOFTROOM_MAX_OPEN_ROOMS_PER_INSTRUCTOR", "SOFTROOM_MAX_SERVER_NODES",
    "SOFTROOM_REPLAY_LINGER_S", "SOFTROOM_REPLAY_MAX_LAG_S",
    "SOFTROOM_JOIN_TIMEOUT_S", "SOFTROOM_IDLE_TIMEOUT_S",
    "SOFTROOM_MAX_TEXT_BYTES", "SOFTROOM_MAX_FRAME_BYTES", "SOFTROOM_WS_COMPRESSION",
    "SOFTROOM_MAX_UPLOAD_BYTES", "SOFTROOM_UPLOAD_TIMEOUT_S", "SOFTROOM_UPLOAD_MEMORY_BYTES",
    "SOFTROOM_MAX_LATTICE_NODES", "SOFTROOM_LOG_LEVEL",
    "SOFTROOM_MAX_NAME_BYTES", "SOFTROOM_MAX_ROOM_INVITATIONS", "SOFTROOM_MAX_BATCH_INVITATIONS",
    "SOFTROOM_PHYSICS_HZ", "SOFTROOM_CYCLE_HZ", "SOFTROOM_SEND_HZ", "SOFTROOM_STATS_HZ",
    "SOFTROOM_DEPTH_POLICY", "SOFTROOM_DEPTH", "SOFTROOM_MAX_CATCH_UP_S", "SOFTROOM_TICKS_PER_WAKE",
    "SOFTROOM_LOCK_RADIUS_M", "SOFTROOM_LEASE_TIMEOUT_S", "SOFTROOM_DELTA_THRESHOLD_M",
    "SOFTROOM_OBSERVER_THRESHOLD_M", "SOFTROOM_BOX_MARGIN_M", "SOFTROOM_QUANTISED",
    "SOFTROOM_MAX_USERS", "SOFTROOM_MAX_QUEUE_MESSAGES", "SOFTROOM_TOO_SLOW_S",
    "SOFTROOM_RESUME_GRACE_S", "SOFTROOM_RATE_LIMIT_PER_S", "SOFTROOM_RATE_BURST",
    "SOFTROOM_RATE_STRIKES", "SOFTROOM_BAD_FRAME_STRIKES", "SOFTROOM_IDLE_POLL_S",
    "SOFTROOM_RATE_STRIKE_WINDOW_S", "SOFTROOM_MATERIAL_THREAD_MIN_NODES",
    # hardening (issue 16)
    "SOFTROOM_MESH_MIN_EXTENT_M", "SOFTROOM_MESH_MAX_EXTENT_M", "SOFTROOM_MAX_STEPS_PER_S",
    "SOFTROOM_MAX_CONNECTIONS", "SOFTROOM_MAX_CONNECTIONS_PER_IP",
    "SOFTROOM_HTTP_HEAD_TIMEOUT_S", "SOFTROOM_HTTP_BODY_TIMEOUT_S", "SOFTROOM_HTTP_KEEP_ALIVE_S",
    "SOFTROOM_MAX_HEAD_BYTES", "SOFTROOM_WS_CLOSE_TIMEOUT_S", "SOFTROOM_WS_READ_AHEAD_BYTES",
    "SOFTROOM_JOIN_RATE_PER_S", "SOFTROOM_JOIN_BURST",
    "SOFTROOM_ACCEPT_LAG_S", "SOFTROOM_ACCEPTS_PER_PROBE", "SOFTROOM_ACCEPT_PROBE_S",
    "SOFTROOM_ACCEPT_WAIT_MAX_S", "SOFTROOM_ACCEPTS_PER_PASS", "SOFTROOM_JOINS_PER_PASS",
    "SOFTROOM_ENDS_PER_PASS",
    "SOFTROOM_FULL_COLLECTION_CHECK_S", "SOFTROOM_FULL_COLLECTION_GROWTH",
    "SOFTROOM_FULL_COLLECTION_MIN_OBJECTS", "SOFTROOM_FULL_COLLECTION_WAIT_S",
    "SOFTROOM_BUILD_TIMEOUT_S", "SOFTROOM_BUILD_MEMORY_BYTES", "SOFTROOM_BUILD_CHILD_MIN_NODES",
    "SOFTROOM_MAX_BODY_OVERHEAD_BYTES",
    "SOFTROOM_GRAB_RATE_PER_S", "SOFTROOM_GRAB_BURST", "SOFTROOM_DRAG_RATE_PER_S",
    "SOFTROOM_DRAG_BURST", "SOFTROOM_PING_RATE_PER_S", "SOFTROOM_PING_BURST",
    "SOFTROOM_ALLOWED_ORIGINS", "SOFTROOM_LOG_INTERVAL_S", "SOFTROOM_INLINE_PHYSICS_S",
    "SOFTROOM_SLOW_HANDOFF_S", "SOFTROOM_INLINE_WHEN_SLOW_S", "SOFTROOM_INLINE_SHARE",
    "SOFTROOM_STALE_FRAME_S", "SOFTROOM_ROSTER_INTERVAL_S", "SOFTROOM_MAX_ENGINE_FAILURES",
    "SOFTROOM_MAX_MESSAGES_BEFORE_JOIN",
    # reports (issue 19)
    "SOFTROOM_XAPI_BASE", "SOFTROOM_XAPI_HOMEPAGE",
    # workers (issue 21)
    "SOFTROOM_WORKERS", "SOFTROOM_WORKER_ID", "SOFTROOM_WORKER_URL", "SOFTROOM_INTERNAL_URL",
    "SOFTROOM_WORKER_RESTART_S", "SOFTROOM_FORWARD_TIMEOUT_S",
    # the room directory (issue 21)
    "SOFTROOM_REDIS_URL", "SOFTROOM_LEASE_TTL_S", "SOFTROOM_LEASE_RENEW_S",
    "SOFTROOM_WORKER_PRESENCE_TTL_S", "SOFTROOM_ROOM_SUMMARY_MAX_BYTES",
    # outages of the directory and the database (issue 21 item 6)
    "SOFTROOM_LEASE_MARGIN_S", "SOFTROOM_STORE_OUTAGE_QUEUE_BYTES",
    "SOFTROOM_STORE_CONNECT_TIMEOUT_S", "SOFTROOM_STORE_STATEMENT_TIMEOUT_S",
    "SOFTROOM_STORE_RETRY_S",
}  # fmt: skip
#: A value other than the default for the text fields (numbers and flags are derived).
TEXT_VALUES = {"host": "0.0.0.0", "demo_room_id": "ward", "demo_phantom": "liver",
               "log_level": "debug", "depth_policy": "adaptive", "data_dir": "/var/lib/softroom",
               "allowed_origins": "https://school.example",
               "public_url": "https://sim.example", "xapi_base": "https://sim.example/xapi",
               "xapi_homepage": "https://people.example",
               "database_url": "postgresql+psycopg://softroom@db/softroom",
               "worker_id": "ward-1", "worker_url": "https://sim.example/w/{worker}",
               "internal_url": "http://10.0.0.2:8000",
               "redis_url": "redis://redis:6379/0"}  # fmt: skip


def _other_value(name, default):
    """A valid value other than ``default``, as text for the environment."""
    if isinstance(default, bool):
        return str(not default).lower()
    if isinstance(default, int):
        return str(default - 1 if name == "max_users" else default + 1)  # at SPEC's limit
    if isinstance(default, float):
        return repr(default * 2 if default else 0.001)
    if default is None:  # delta_threshold_m: a distance
        return "0.001"
    return TEXT_VALUES[name]


def test_the_variables_are_the_field_names():
    names = set(server_fields()) | set(room_fields())
    assert {"SOFTROOM_" + name.upper() for name in names} == VARIABLES


def test_every_room_field_but_the_organs_and_the_creators_comes_from_the_environment():
    every = {f.name for f in dataclasses.fields(RoomConfig)}
    per_room = {"material", "force_warning_n", "force_damage_n", "task"}
    assert set(room_fields()) == every - per_room
    assert set(NOT_FROM_ENVIRONMENT) == per_room


@pytest.mark.parametrize("name", sorted(room_fields()))
def test_each_room_field_is_set_from_its_variable(name):
    default = getattr(RoomConfig(), name)
    raw = _other_value(name, default)
    settings = Settings.from_env({"SOFTROOM_" + name.upper(): raw})
    value = getattr(settings.room, name)
    assert value != default and str(value).lower() == raw
    assert settings.room_config() == settings.room


@pytest.mark.parametrize("name", sorted(server_fields()))
def test_each_server_field_is_set_from_its_variable(name):
    default = getattr(Settings(), name)
    raw = _other_value(name, default)
    value = getattr(Settings.from_env({"SOFTROOM_" + name.upper(): raw}), name)
    assert value != default and str(value).lower() == raw


def test_none_and_flags_read_as_people_write_them():
    env = {"SOFTROOM_DELTA_THRESHOLD_M": "none", "SOFTROOM_QUANTISED": "No",
           "SOFTROOM_WS_COMPRESSION": "1"}  # fmt: skip
    settings = Settings.from_env(env)
    assert settings.room.delta_threshold_m is None and settings.room.quantised is False
    assert settings.ws_compression is True


@pytest.mark.parametrize(
    ("variable", "raw", "says"),
    [
        ("SOFTROOM_SEND_HZ", "fast", "expected float"),
        ("SOFTROOM_DEPTH", "5.5", "expected int"),
        ("SOFTROOM_QUANTISED", "maybe", "expected bool"),
        ("SOFTROOM_PORT", "http", "expected int"),
        ("SOFTROOM_DELTA_THRESHOLD_M", "half", "expected float or none"),
        ("SOFTROOM_DEPTH", "0", "depth: expected an integer in 1..64"),  # RoomConfig's check
        ("SOFTROOM_DEPTH_POLICY", "deep", "depth_policy: expected one of"),
        ("SOFTROOM_PHYSICS_HZ", "-1", "physics_hz: expected a rate"),
        ("SOFTROOM_LEASE_TTL_S", "0", "expected a positive number"),
        ("SOFTROOM_LEASE_RENEW_S", "5", "expected less than SOFTROOM_LEASE_TTL_S"),
        ("SOFTROOM_MAX_MESSAGES_BEFORE_JOIN", "0", "expected a count >= 1"),
    ],
)
def test_a_bad_value_is_refused_naming_its_variable(variable, raw, says):
    with pytest.raises(ValueError, match=f"^{variable}: .*{says}"):
        Settings.from_env({variable: raw})


def test_overrides_win_over_the_environment_and_none_leaves_a_field():
    env = {"SOFTROOM_PORT": "9000", "SOFTROOM_SEND_HZ": "60"}
    settings = Settings.from_env(env, port=8123, send_hz=None, depth=7)
    assert (settings.port, settings.room.send_hz, settings.room.depth) == (8123, 60.0, 7)
    with pytest.raises(TypeError, match="no setting 'sendhz'"):
        Settings.from_env({}, sendhz=60)


def test_a_room_config_is_the_room_defaults_with_its_changes():
    settings = Settings(room=RoomConfig(send_hz=20.0))
    config = settings.room_config(depth=3, physics_hz=None)
    assert (config.depth, config.send_hz, config.physics_hz) == (3, 20.0, 1000.0)


def test_docker_compose_sets_only_settings_the_server_reads():
    # docker-compose.yml cannot run here (no Docker engine): its variables are checked instead.
    from pathlib import Path

    compose = (Path(__file__).parents[2] / "docker-compose.yml").read_text()
    named = set(re.findall(r"^\s+(SOFTROOM_[A-Z_]+):", compose, flags=re.MULTILINE))
    assert named, "docker-compose.yml sets no SOFTROOM_ variable"
    # The operator's token is a secret, read by web.access, never a setting.
    assert named - {"SOFTROOM_ADMIN_TOKEN"} <= VARIABLES
    assert "SOFTROOM_DATA_DIR" in named and "/api/health" in compose


@pytest.mark.parametrize(
    "variable, value",
    [("SOFTROOM_RECORD_HASH_INTERVAL_S", "0"), ("SOFTROOM_RECORD_KEYFRAME_INTERVAL_S", "-1"),
     ("SOFTROOM_RECORD_MAX_CHUNK_INPUTS", "0")],
)  # fmt: skip
def test_a_recording_interval_must_be_positive(variable, value):
    with pytest.raises(ValueError, match=variable):
        Settings.from_env({variable: value})


@pytest.mark.parametrize("variable", ["SOFTROOM_REPLAY_LINGER_S", "SOFTROOM_REPLAY_MAX_LAG_S"])
def test_a_replay_setting_must_not_be_negative(variable):
    with pytest.raises(ValueError, match=variable):
        Settings.from_env({variable: "-0.5"})


@pytest.mark.parametrize(
    "variable, value",
    [("SOFTROOM_FULL_COLLECTION_CHECK_S", "0"), ("SOFTROOM_FULL_COLLECTION_GROWTH", "0"),
     ("SOFTROOM_FULL_COLLECTION_MIN_OBJECTS", "-1"), ("SOFTROOM_FULL_COLLECTION_WAIT_S", "-1")],
)  # fmt: skip
def test_a_full_collection_setting_out_of_range_is_refused(variable, value):
    with pytest.raises(ValueError, match=variable):
        Settings.from_env({variable: value})


def test_the_full_collection_policy_is_the_settings():
    settings = Settings(full_collection_wait_s=5.0, full_collection_min_objects=7)
    policy = settings.full_collection_policy()
    assert (policy.wait_s, policy.min_objects, policy.growth, policy.check_s) == (5.0, 7, 0.25, 1.0)


@pytest.mark.parametrize(
    "variable, value",
    [("SOFTROOM_INLINE_PHYSICS_S", "-1"), ("SOFTROOM_SLOW_HANDOFF_S", "-0.1"),
     ("SOFTROOM_INLINE_WHEN_SLOW_S", "-1"), ("SOFTROOM_INLINE_SHARE", "1.5")],
)  # fmt: skip
def test_a_physics_placement_setting_out_of_range_is_refused(variable, value):
    with pytest.raises(ValueError, match=variable):
        Settings.from_env({variable: value})


def test_the_physics_placement_is_the_settings():
    limits = Settings(slow_handoff_s=0.01, inline_share=0.5).physics_placement()
    got = (limits.inline_s, limits.slow_handoff_s, limits.slow_call_s, limits.share)
    assert got == (1e-4, 0.01, 3e-3, 0.5)
