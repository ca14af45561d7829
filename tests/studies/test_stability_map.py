"""studies.stability on a small box: the map's shape, the engine's bound on it, implicit Euler."""

import io

import numpy as np
import pytest

from studies.common import Progress
from studies.stability import (
    critical_steps,
    exact_critical_step,
    is_stable,
    small_box,
    stability_map,
)

STIFFNESS = (1.0, 30.0, 1000.0)
STEPS_DT = tuple(np.geomspace(1e-5, 3e-2, 8))


@pytest.fixture(scope="module")
def maps():
    progress = Progress(100, "test", stream=io.StringIO())
    return {
        method: stability_map(method, STIFFNESS, STEPS_DT, 0.0, 80, progress, skip=False)
        for method in ("symplectic_euler", "velocity_verlet", "implicit_euler", "ordered")
    }


@pytest.mark.parametrize("method", ["symplectic_euler", "velocity_verlet", "ordered"])
def test_explicit_maps_are_stable_below_a_step_that_shrinks_with_stiffness(maps, method):
    grid, bounds, exact = maps[method]
    for row in grid:
        assert row[0], "the smallest step is stable"
        first_failure = np.flatnonzero(~row)
        assert first_failure.size, "the largest step fails"
        assert not row[first_failure[0] :].any(), "stable, then unstable: one boundary"
    critical = critical_steps(grid, STEPS_DT)
    assert critical[0] > critical[1] > critical[2]
    # The engine's stable step lies in the stable region, within the grid's resolution.
    for bound, measured in zip(bounds, critical, strict=True):
        assert bound <= measured * 3.2  # one grid step is a factor 3.0
        assert bound > measured / 30
    # The exact critical step lies above the engine's and between the measured grid points.
    if method != "ordered":
        for bound, limit, measured in zip(bounds, exact, critical, strict=True):
            # 80 steps cannot see a slow growth just above the limit: a grid point 1.5× past.
            assert bound < limit < measured * 3.0 and measured < 1.5 * limit


@pytest.mark.parametrize(
    ("method", "damping_rate", "steps"),
    [
        ("symplectic_euler", 20.0, 2000),
        ("velocity_verlet", 20.0, 2000),
        ("explicit_euler", 200.0, 6000),
    ],
)
def test_exact_critical_step_is_where_the_long_run_turns_unstable(method, damping_rate, steps):
    # Explicit Euler grows slowly past its limit (energy × 1 + 0.4·γ²/ω² per step at 1.2×):
    # more damping and a longer run, to show it.
    model = small_box(30.0, damping_rate)
    limit = exact_critical_step(model, method, damping_rate)
    past = 1.2 if method == "explicit_euler" else 1.05
    assert is_stable(model, method, 0.97 * limit, steps)
    assert not is_stable(model, method, past * limit, steps)


def test_the_paper_sweep_fails_before_symplectic_euler(maps):
    ordered = critical_steps(maps["ordered"][0], STEPS_DT)
    symplectic = critical_steps(maps["symplectic_euler"][0], STEPS_DT)
    assert all(o <= s for o, s in zip(ordered, symplectic, strict=True))
    assert sum(o < s for o, s in zip(ordered, symplectic, strict=True)) >= 2


def test_implicit_euler_stays_stable_where_symplectic_fails(maps):
    implicit, _, _ = maps["implicit_euler"]
    symplectic, _, _ = maps["symplectic_euler"]
    assert implicit.all()
    assert (~symplectic).sum() >= 6
    model = small_box(1000.0, 0.0)
    assert not is_stable(model, "symplectic_euler", 1e-3, 80)
    assert is_stable(model, "implicit_euler", 1e-3, 80)
