"""The input log's written form (rooms.inputs)."""

import dataclasses

import numpy as np
import pytest

import wire
from rooms.inputs import Joined, LeaseExpired, Left, Requested, dumps, loads, on_micrometre_grid


def test_every_kind_of_entry_reads_back_as_written():
    grab = wire.decode_control('{"type":"grab","seq":3,"node":12}', "client")
    log = [Joined(0, 1, "ana", "trainee"), Requested(4, 1, grab), LeaseExpired(8, 1),
           Left(12, 1, "dropped")]  # fmt: skip
    text = dumps(log)
    assert len(text.splitlines()) == 4
    assert loads(text) == log


@pytest.mark.parametrize(
    ("line", "says"),
    [
        ('{"tick": -1, "lease_expired": 1}', "tick"),
        ('{"tick": 0, "left": 1, "reason": "vanished"}', "reason"),
        ('{"tick": 0, "user": 1, "request": {"type": "teleport", "seq": 1}}', "teleport"),
        ('{"tick": 0}', "request"),
        ("not json", "line 2"),
    ],
)
def test_a_bad_line_is_refused_naming_it(line, says):
    text = '{"tick": 0, "joined": 1, "name": "a", "role": "trainee"}\n' + line + "\n"
    with pytest.raises(ValueError, match=says):
        loads(text)


def test_a_drag_target_is_applied_on_the_micrometre_grid():
    drag = wire.Drag(seq=4, target_m=(0.1234567891, -0.0000004, 0.02))
    snapped = on_micrometre_grid(drag)
    assert snapped == wire.Drag(seq=4, target_m=(0.123457, -0.0, 0.02))
    assert on_micrometre_grid(snapped) == snapped  # already on it
    push = wire.Push(seq=5, force_n=(0.1234567891, 0.0, 0.0))
    assert on_micrometre_grid(push) is push


def test_a_drag_on_the_grid_is_what_replace_makes():
    rng = np.random.default_rng(3)
    for seq in range(200):
        target = tuple(float(v) for v in rng.normal(0, 0.1, 3))
        drag = wire.Drag(seq=seq, target_m=target)
        made = on_micrometre_grid(drag)
        grid = tuple(round(v * 1e6) / 1e6 for v in target)
        assert made == dataclasses.replace(drag, target_m=grid) and type(made) is wire.Drag
    ping = wire.Ping(seq=1, time_s=0.5)
    assert on_micrometre_grid(ping) is ping
