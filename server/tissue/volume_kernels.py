"""The volume term's kernels (tissue.volume): its force where the body steps, in
tissue.forces.node_force's gather, the banded whole-body step (tissue.bands) and the packed
region scatter (tissue.region)."""

from __future__ import annotations

import numba
import numpy as np

# Every kernel's options (tissue.forces imports this module, so they live here). nogil: the
# server runs steps in a worker thread while its event loop serves sockets.
_JIT = {
    "cache": True,
    "fastmath": True,
    "error_model": "numpy",
    "boundscheck": False,
    "nogil": True,
}


@numba.njit(inline="always", **_JIT)
def volume_force(i, e, position, M):
    """Volume element e's force on its node i, N, and i's share of its energy, J:
    −κ(ΔV/V0)·∂V/∂x_i and W_e / (nodes of e) (tissue.volume)."""
    total = 0.0
    gx = 0.0
    gy = 0.0
    gz = 0.0
    for t in range(M.volume_tet_offset[e], M.volume_tet_offset[e + 1]):
        a = M.volume_tet_node[t, 0]
        b = M.volume_tet_node[t, 1]
        c = M.volume_tet_node[t, 2]
        d = M.volume_tet_node[t, 3]
        ux = position[b, 0] - position[a, 0]
        uy = position[b, 1] - position[a, 1]
        uz = position[b, 2] - position[a, 2]
        vx = position[c, 0] - position[a, 0]
        vy = position[c, 1] - position[a, 1]
        vz = position[c, 2] - position[a, 2]
        wx = position[d, 0] - position[a, 0]
        wy = position[d, 1] - position[a, 1]
        wz = position[d, 2] - position[a, 2]
        bx = vy * wz - vz * wy
        by = vz * wx - vx * wz
        bz = vx * wy - vy * wx
        total += ux * bx + uy * by + uz * bz
        if i == b:
            gx += bx
            gy += by
            gz += bz
        elif i == c:
            gx += wy * uz - wz * uy
            gy += wz * ux - wx * uz
            gz += wx * uy - wy * ux
        elif i == d:
            gx += uy * vz - uz * vy
            gy += uz * vx - ux * vz
            gz += ux * vy - uy * vx
        elif i == a:
            gx -= bx + (wy * uz - wz * uy) + (uy * vz - uz * vy)
            gy -= by + (wz * ux - wx * uz) + (uz * vx - ux * vz)
            gz -= bz + (wx * uy - wy * ux) + (ux * vy - uy * vx)
    v0 = M.volume_rest[e]
    change = total / 6.0 - v0
    pressure = M.volume_modulus[e] * change / v0
    scale = -pressure / 6.0
    return scale * gx, scale * gy, scale * gz, 0.5 * pressure * change * M.volume_node_share[e]


#: The Kuhn tets of a cell as (b, c) local corners of the positive tet (0, b, c, 7), corner
#: k = dx·4 + dy·2 + dz (KUHN_TETS, each odd permutation's b and c swapped).
CELL_B = np.array([4, 5, 6, 2, 1, 3])
CELL_C = np.array([6, 4, 2, 3, 5, 1])


@numba.njit(**_JIT)
def scatter_cell_forces(first, last, px, py, pz, fx, fy, fz, cell_node, rest_volume, modulus,
                        free_share):  # fmt: skip
    """:func:`scatter_volume_forces` for lattice cells (``cell_node`` (E, 8)): one pass, the
    eight corners' gradients summed before one scatter each (6x fewer scatters than per tet)."""
    r = np.zeros((8, 3))
    g = np.zeros((8, 3))
    energy = 0.0
    for e in range(first, last):
        kappa = modulus[e]
        if kappa == 0.0:
            continue
        n0 = cell_node[e, 0]
        for k in range(1, 8):
            n = cell_node[e, k]
            r[k, 0] = px[n] - px[n0]
            r[k, 1] = py[n] - py[n0]
            r[k, 2] = pz[n] - pz[n0]
            g[k, 0] = 0.0
            g[k, 1] = 0.0
            g[k, 2] = 0.0
        dx = r[7, 0]
        dy = r[7, 1]
        dz = r[7, 2]
        six = 0.0
        for t in range(6):
            b = CELL_B[t]
            c = CELL_C[t]
            ux = r[b, 0]
            uy = r[b, 1]
            uz = r[b, 2]
            vx = r[c, 0]
            vy = r[c, 1]
            vz = r[c, 2]
            bx = vy * dz - vz * dy
            by = vz * dx - vx * dz
            bz = vx * dy - vy * dx
            six += ux * bx + uy * by + uz * bz
            g[b, 0] += bx
            g[b, 1] += by
            g[b, 2] += bz
            g[c, 0] += dy * uz - dz * uy
            g[c, 1] += dz * ux - dx * uz
            g[c, 2] += dx * uy - dy * ux
            g[7, 0] += uy * vz - uz * vy
            g[7, 1] += uz * vx - ux * vz
            g[7, 2] += ux * vy - uy * vx
        v0 = rest_volume[e]
        change = six / 6.0 - v0
        pressure = kappa * change / v0
        energy += 0.5 * pressure * change * free_share[e]
        scale = -pressure / 6.0
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for k in range(1, 8):
            n = cell_node[e, k]
            fx[n] += scale * g[k, 0]
            fy[n] += scale * g[k, 1]
            fz[n] += scale * g[k, 2]
            sx += g[k, 0]
            sy += g[k, 1]
            sz += g[k, 2]
        fx[n0] -= scale * sx
        fy[n0] -= scale * sy
        fz[n0] -= scale * sz
    return energy


@numba.njit(**_JIT)
def scatter_volume_forces(first, last, px, py, pz, fx, fy, fz, tet_offset, tet_node,
                          rest_volume, modulus, free_share):  # fmt: skip
    """Adds each element e in [first, last)'s force −κ(ΔV/V0)·∂V/∂x_i (N) to its nodes'
    (fx, fy, fz), positions (px, py, pz) in m; returns Σ W_e · free_share_e, J."""
    energy = 0.0
    for e in range(first, last):
        kappa = modulus[e]
        if kappa == 0.0:
            continue
        total = 0.0
        for t in range(tet_offset[e], tet_offset[e + 1]):
            a = tet_node[t, 0]
            b = tet_node[t, 1]
            c = tet_node[t, 2]
            d = tet_node[t, 3]
            ux = px[b] - px[a]
            uy = py[b] - py[a]
            uz = pz[b] - pz[a]
            vx = px[c] - px[a]
            vy = py[c] - py[a]
            vz = pz[c] - pz[a]
            wx = px[d] - px[a]
            wy = py[d] - py[a]
            wz = pz[d] - pz[a]
            total += ux * (vy * wz - vz * wy) + uy * (vz * wx - vx * wz) + uz * (vx * wy - vy * wx)
        v0 = rest_volume[e]
        change = total / 6.0 - v0
        pressure = kappa * change / v0
        energy += 0.5 * pressure * change * free_share[e]
        scale = -pressure / 6.0
        for t in range(tet_offset[e], tet_offset[e + 1]):
            a = tet_node[t, 0]
            b = tet_node[t, 1]
            c = tet_node[t, 2]
            d = tet_node[t, 3]
            ux = px[b] - px[a]
            uy = py[b] - py[a]
            uz = pz[b] - pz[a]
            vx = px[c] - px[a]
            vy = py[c] - py[a]
            vz = pz[c] - pz[a]
            wx = px[d] - px[a]
            wy = py[d] - py[a]
            wz = pz[d] - pz[a]
            # ∂V/∂b = (c−a)×(d−a)/6, ∂V/∂c = (d−a)×(b−a)/6, ∂V/∂d = (b−a)×(c−a)/6, a: minus all.
            bx = scale * (vy * wz - vz * wy)
            by = scale * (vz * wx - vx * wz)
            bz = scale * (vx * wy - vy * wx)
            cx = scale * (wy * uz - wz * uy)
            cy = scale * (wz * ux - wx * uz)
            cz = scale * (wx * uy - wy * ux)
            dx = scale * (uy * vz - uz * vy)
            dy = scale * (uz * vx - ux * vz)
            dz = scale * (ux * vy - uy * vx)
            fx[b] += bx
            fy[b] += by
            fz[b] += bz
            fx[c] += cx
            fy[c] += cy
            fz[c] += cz
            fx[d] += dx
            fy[d] += dy
            fz[d] += dz
            fx[a] -= bx + cx + dx
            fy[a] -= by + cy + dy
            fz[a] -= bz + cz + dz
    return energy


@numba.njit(**_JIT)
def banded_volume_forces(element_next, last, px, py, pz, fx, fy, fz, M):
    """tissue.bands' block: :func:`scatter_volume_forces` over the elements from
    ``element_next`` whose smallest node is below ``last`` (elements are sorted by it, as
    springs by lower end): (energy J, the next element)."""
    first = element_next
    while element_next < M.volume_rest.size and M.volume_min_node[element_next] < last:
        element_next += 1
    energy = scatter_elements(
        first, element_next, px, py, pz, fx, fy, fz, M.volume_cell_node, M.volume_tet_offset,
        M.volume_tet_node, M.volume_rest, M.volume_modulus, M.volume_free_share,
    )  # fmt: skip
    return energy, element_next


@numba.njit(**_JIT)
def scatter_elements(first, last, px, py, pz, fx, fy, fz, cell_node, tet_offset, tet_node,
                     rest_volume, modulus, free_share):  # fmt: skip
    """The elements [first, last)'s forces and energy: by cells where ``cell_node`` has a row
    per element, else by tets."""
    if cell_node.shape[0] == rest_volume.size:
        return scatter_cell_forces(
            first, last, px, py, pz, fx, fy, fz, cell_node, rest_volume, modulus, free_share
        )
    return scatter_volume_forces(
        first, last, px, py, pz, fx, fy, fz, tet_offset, tet_node, rest_volume, modulus,
        free_share,
    )  # fmt: skip
