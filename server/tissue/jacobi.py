"""The per-node (Jacobi) kernels behind explicit Euler, symplectic Euler and velocity Verlet over
a node list: every force from the step's start state, each node written once
(tissue.integrators gives them their one signature).
"""

from __future__ import annotations

import numba
import numpy as np

from . import parallelism
from .forces import _JIT, contact_force, implicitly_coupled_force, node_force

# Each kernel is made by a factory with ``general`` (viscoelastic or elastic springs) and
# ``parallel`` frozen into the compiled code, calls node_force directly and writes out the
# body-force and contact block itself: a run-time flag or one more level of inlined helper made
# these loops several times slower (docs/performance/engine.md, kernel structure).

SYMPLECTIC, EXPLICIT = 0, 1
#: Nodes per partial energy sum of the kernels from PARALLEL_MIN_NODES nodes on, serial or
#: parallel: the sums are added in block order, so the energy (and the guard's decision) is the
#: same on any number of threads.
ENERGY_BLOCK_NODES = 4096


def _make_euler_kernel(scheme: int, general: bool, parallel: bool):
    """Explicit or symplectic Euler over ``nodes``, reading state_in, writing state_out."""
    loop = numba.prange if parallel else range
    blocked_from = parallelism.PARALLEL_MIN_NODES  # where the parallel kernel may be used
    symplectic = scheme == SYMPLECTIC

    def kernel(nodes, pos_in, vel_in, relax, pos_out, vel_out, M, C, dt):
        block = ENERGY_BLOCK_NODES if nodes.size >= blocked_from else max(nodes.size, 1)
        partial = np.zeros((nodes.size + block - 1) // block)
        for b in loop(partial.size):
            part = 0.0
            for idx in range(b * block, min(nodes.size, (b + 1) * block)):
                i = nodes[idx]
                fx, fy, fz, en = node_force(i, pos_in, vel_in, relax, M, general)
                fx += C.node_load[i, 0]
                fy += C.node_load[i, 1]
                fz += C.node_load[i, 2]
                slot = C.node_contact[i]
                h_inv_m = dt * M.node_inverse_mass[i]
                if slot >= 0 and symplectic:  # the coupling taken implicitly (implicit_coupling)
                    fx, fy, fz, contact_energy = implicitly_coupled_force(
                        fx, fy, fz, i, slot, pos_in, vel_in, h_inv_m, dt, M, C
                    )
                    en += contact_energy
                elif slot >= 0:
                    cx, cy, cz, contact_energy = contact_force(i, slot, pos_in, vel_in, M, C)
                    fx += cx
                    fy += cy
                    fz += cz
                    en += contact_energy
                vx = vel_in[i, 0] + h_inv_m * fx
                vy = vel_in[i, 1] + h_inv_m * fy
                vz = vel_in[i, 2] + h_inv_m * fz
                if symplectic:
                    pos_out[i, 0] = pos_in[i, 0] + dt * vx
                    pos_out[i, 1] = pos_in[i, 1] + dt * vy
                    pos_out[i, 2] = pos_in[i, 2] + dt * vz
                else:
                    pos_out[i, 0] = pos_in[i, 0] + dt * vel_in[i, 0]
                    pos_out[i, 1] = pos_in[i, 1] + dt * vel_in[i, 1]
                    pos_out[i, 2] = pos_in[i, 2] + dt * vel_in[i, 2]
                vel_out[i, 0] = vx
                vel_out[i, 1] = vy
                vel_out[i, 2] = vz
                part += en + 0.5 * M.node_mass[i] * (vx * vx + vy * vy + vz * vz)
            partial[b] = part
        energy = 0.0
        for b in range(partial.size):  # in a fixed order: the same sum on any thread count
            energy += partial[b]
        return energy

    return numba.njit(parallel=parallel, **_JIT)(kernel)


def _make_verlet_kernel(general: bool, parallel: bool):
    """Velocity Verlet: drift every node (half kick + drift), then kick every node."""
    loop = numba.prange if parallel else range
    blocked_from = parallelism.PARALLEL_MIN_NODES  # where the parallel kernel may be used

    def kernel(nodes, pos_in, vel_in, relax, pos_out, vel_out, M, C, dt):
        block = ENERGY_BLOCK_NODES if nodes.size >= blocked_from else max(nodes.size, 1)
        partial = np.zeros((nodes.size + block - 1) // block)
        for b in loop(partial.size):
            part = 0.0
            for idx in range(b * block, min(nodes.size, (b + 1) * block)):
                i = nodes[idx]
                fx, fy, fz, en = node_force(i, pos_in, vel_in, relax, M, general)
                fx += C.node_load[i, 0]
                fy += C.node_load[i, 1]
                fz += C.node_load[i, 2]
                slot = C.node_contact[i]
                if slot >= 0:
                    cx, cy, cz, contact_energy = contact_force(i, slot, pos_in, vel_in, M, C)
                    fx += cx
                    fy += cy
                    fz += cz
                    en += contact_energy
                half_h_inv_m = 0.5 * dt * M.node_inverse_mass[i]
                vx = vel_in[i, 0] + half_h_inv_m * fx
                vy = vel_in[i, 1] + half_h_inv_m * fy
                vz = vel_in[i, 2] + half_h_inv_m * fz
                vel_out[i, 0] = vx
                vel_out[i, 1] = vy
                vel_out[i, 2] = vz
                pos_out[i, 0] = pos_in[i, 0] + dt * vx
                pos_out[i, 1] = pos_in[i, 1] + dt * vy
                pos_out[i, 2] = pos_in[i, 2] + dt * vz
                part += en
            partial[b] = part
        energy = 0.0
        for b in range(partial.size):  # in a fixed order: the same sum on any thread count
            energy += partial[b]
        partial[:] = 0.0
        for b in loop(partial.size):
            part = 0.0
            for idx in range(b * block, min(nodes.size, (b + 1) * block)):
                i = nodes[idx]
                fx, fy, fz, _ = node_force(i, pos_out, vel_out, relax, M, general)
                fx += C.node_load[i, 0]
                fy += C.node_load[i, 1]
                fz += C.node_load[i, 2]
                slot = C.node_contact[i]
                if slot >= 0:
                    cx, cy, cz, contact_energy = contact_force(i, slot, pos_out, vel_out, M, C)
                    fx += cx
                    fy += cy
                    fz += cz
                half_h_inv_m = 0.5 * dt * M.node_inverse_mass[i]
                vx = vel_out[i, 0] + half_h_inv_m * fx
                vy = vel_out[i, 1] + half_h_inv_m * fy
                vz = vel_out[i, 2] + half_h_inv_m * fz
                vel_out[i, 0] = vx
                vel_out[i, 1] = vy
                vel_out[i, 2] = vz
                part += 0.5 * M.node_mass[i] * (vx * vx + vy * vy + vz * vz)
            partial[b] = part
        kinetic = 0.0
        for b in range(partial.size):  # in a fixed order: the same sum on any thread count
            kinetic += partial[b]
        return energy + kinetic

    return numba.njit(parallel=parallel, **_JIT)(kernel)


JACOBI_KERNELS = {
    (method, general, parallel): (
        _make_verlet_kernel(general, parallel)
        if method == "velocity_verlet"
        else _make_euler_kernel(
            SYMPLECTIC if method == "symplectic_euler" else EXPLICIT, general, parallel
        )
    )
    for method in ("explicit_euler", "symplectic_euler", "velocity_verlet")
    for general in (False, True)
    for parallel in (False, True)
}
