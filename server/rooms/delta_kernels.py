"""The compiled loops of the delta (rooms.delta): a share's wire values, a client's delta,
and the row copy and comparison of a reused delta, each the same bytes as the numpy form it
replaced (tests/rooms/test_delta_kernels.py; docs/performance/server.md, the send kernels)."""

from __future__ import annotations

import numba
import numpy as np

_QMAX = 65535


@numba.njit(cache=True, nogil=True, boundscheck=False)
def quantise_share(
    position, rest, rest32, minimum, step, quantise, previous_held, compare, value, held, q,
    changed,
):  # fmt: skip
    """One share's wire values in one pass, with the decoder's arithmetic (SPEC §8.4); returns
    (in_box, changed count).

    ``value`` (N, 3) float32 gets the displacements (m) from ``rest`` (float64; ``rest32`` its
    float32 copy); with ``quantise``, ``q`` (uint16) their grid indices on the box (``minimum``,
    ``step``, (3,) float64 m) and ``held`` what a client holds after applying them, rest32 +
    (minimum + q·step) in float32; outside the box (in_box False) or without ``quantise``, held
    is rest32 + value. ``changed[:count]`` gets the nodes whose held differs from
    ``previous_held`` (when ``compare``). The same bytes as a numpy form (the module's tests
    compare them), several times faster (docs/performance/server.md, the send kernels).
    """
    n = position.shape[0]
    in_box = quantise
    for i in range(n):
        for a in range(3):
            v = np.float32(position[i, a] - rest[i, a])
            value[i, a] = v
            if in_box:
                g = np.floor((np.float64(v) - minimum[a]) / step[a] + 0.5)
                if not 0.0 <= g <= _QMAX:  # NaN too
                    in_box = False
                else:
                    q[i, a] = np.uint16(g)
    count = 0
    for i in range(n):
        differs = False
        for a in range(3):
            if in_box:
                h = rest32[i, a] + np.float32(minimum[a] + np.float64(q[i, a]) * step[a])
            else:
                h = rest32[i, a] + value[i, a]
            held[i, a] = h
            if compare and h != previous_held[i, a]:
                differs = True
        if differs:
            changed[count] = i
            count += 1
    return in_box, count


@numba.njit(cache=True, nogil=True, boundscheck=False)
def collect_delta(changed, shared_held, held, touched, threshold, source, index_out, values_out):
    """One client's delta in one pass; returns its node count k.

    Marks in ``touched`` each node of ``changed`` whose shared value (N, 3) float32 differs
    from what the client holds (``held``) by more than ``threshold`` (m) on some axis; then, for
    every touched node in increasing order, writes its index to ``index_out[:k]``, its wire
    value (row of ``source``: (N, 3) uint16 quantised, or float32 displacements, m) to
    ``values_out[:k]``, and updates ``held`` to the shared value.
    One pass instead of numpy's gathers and fancy indexing (docs/performance/server.md, the send
    kernels).
    """
    for i in range(changed.size):
        node = changed[i]
        for axis in range(3):
            if abs(shared_held[node, axis] - held[node, axis]) > threshold:
                touched[node] = True
                break
    count = 0
    for node in range(touched.size):
        if touched[node]:
            index_out[count] = node
            for axis in range(3):
                values_out[count, axis] = source[node, axis]
                held[node, axis] = shared_held[node, axis]
            count += 1
    return count


# The event loop calls these two between sends: holding the GIL through a call this short
# spares it waiting to take the GIL back from the physics thread.
@numba.njit(cache=True, boundscheck=False)
def copy_rows(target, source, rows):
    """``target[rows] = source[rows]`` for (N, 3) arrays and (k,) row indices, bit for bit."""
    for i in range(rows.size):
        row = rows[i]
        for axis in range(3):
            target[row, axis] = source[row, axis]


@numba.njit(cache=True, boundscheck=False)
def same_values(a, b):
    """``np.array_equal(a, b)`` for two (N, 3) arrays (by value: NaN differs, -0.0 is 0.0),
    stopping at the first difference, without numpy's temporary array."""
    if a.shape != b.shape:
        return False
    for i in range(a.shape[0]):
        for axis in range(3):
            if a[i, axis] != b[i, axis]:
                return False
    return True
