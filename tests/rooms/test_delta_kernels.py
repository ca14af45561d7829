"""rooms.delta_kernels: each kernel gives the bytes of the numpy form it replaced, inside and
outside the box, with NaN and -0.0."""

import numpy as np

from rooms.delta import Quantiser
from rooms.delta_kernels import copy_rows, same_values


def _numpy_share(quantiser, position, previous_held):
    """The numpy form Quantiser.shared replaced: (value, held, quantised or None, changed)."""
    value = (position - quantiser.rest).astype(np.float32)
    q = np.floor((value.astype(np.float64) - quantiser._min) / quantiser._step + 0.5)
    if q.min(initial=0) < 0 or q.max(initial=0) > 65535:
        value_hat, quantised = value, None
    else:
        value_hat = (quantiser._min + q * quantiser._step).astype(np.float32)
        quantised = q.astype(np.uint16)
    held = quantiser.rest32 + value_hat
    changed = None
    if previous_held is not None:
        changed = np.flatnonzero(np.any(held != previous_held, axis=1))
    return value, held, quantised, changed


def test_shares_are_the_numpy_forms_bytes_inside_and_outside_the_box():
    rng = np.random.default_rng(3)
    rest = rng.random((500, 3)) * 0.03
    quantiser = Quantiser(rest, 0.01)
    previous = None
    for scale in (1e-4, 1e-3, 0.02, 1e-4):  # the third leaves the ±1 cm box
        position = rest + rng.normal(0.0, scale, rest.shape)
        position[::7] = rest[::7]  # some nodes at rest: unchanged between shares
        expected = _numpy_share(quantiser, position, previous)
        shared = quantiser.shared(1, 0.001, position)
        np.testing.assert_array_equal(shared.value, expected[0])
        np.testing.assert_array_equal(shared.held, expected[1])
        assert (shared.box is None) == (expected[2] is None) == (scale == 0.02)
        if expected[2] is not None:
            np.testing.assert_array_equal(shared.quantised, expected[2])
        if previous is None:
            assert quantiser._changes[-1][1] is None  # nothing to compare the first with
        else:
            np.testing.assert_array_equal(quantiser._changes[-1][1], expected[3])
        previous = expected[1]


def test_the_kernels_of_a_reused_delta_are_numpys_forms():
    rng = np.random.default_rng(8)
    source = rng.normal(0, 1, (40, 3)).astype(np.float32)
    for rows in (np.array([], np.uint32), np.array([0, 7, 39], np.uint32), np.arange(40)):
        target, expected = (rng.normal(0, 1, (40, 3)).astype(np.float32),) * 2
        target, expected = target.copy(), target.copy()
        copy_rows(target, source, rows)
        expected[rows] = source[rows]
        assert target.tobytes() == expected.tobytes()
    same = source.copy()
    cases = [same, source + 1e-7, np.where(source > 0, source, np.float32(np.nan))]
    signed = source.copy()
    signed[3, 1], same[3, 1] = np.float32(-0.0), np.float32(0.0)
    cases += [signed, source[:39]]
    for other in cases:
        assert same_values(same, other) == np.array_equal(same, other)
    nan = np.full((4, 3), np.nan, np.float32)
    assert not same_values(nan, nan.copy())
