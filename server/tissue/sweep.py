"""The region update over the model's arrays: symplectic Euler, in place, several steps in one
numba call, in queue order (the paper's sweep) or all nodes together (tissue.integrators)."""

from __future__ import annotations

import numba
import numpy as np

from .forces import (
    _JIT,
    implicitly_coupled_force,
    node_force,
    spring_lengths,
    update_relaxation,
)


def _make_sweep_kernel(general: bool, ordered: bool):
    """The region update, in place, ``steps`` times (see sweep_in_place)."""

    # One long kernel on purpose: an inlined helper made the ordered sweep 9× slower
    # (docs/performance/engine.md, kernel structure).
    def kernel(
        order,
        position,
        velocity,
        relax,
        M,
        C,
        dt,
        steps,
        springs,
        length_scratch,
        energy_limit,
        energy_out,
        force_scratch,
    ):
        relaxing = general and springs.size > 0
        for step in range(steps):
            if relaxing:
                spring_lengths(springs, position, M, length_scratch)
            energy = 0.0
            if ordered:
                # The paper's sweep: each node moves at once, seen by the deeper nodes after it.
                for idx in range(order.size):
                    i = order[idx]
                    fx, fy, fz, en = node_force(i, position, velocity, relax, M, general)
                    fx += C.node_load[i, 0]
                    fy += C.node_load[i, 1]
                    fz += C.node_load[i, 2]
                    slot = C.node_contact[i]
                    h_inv_m = dt * M.node_inverse_mass[i]
                    if slot >= 0:
                        fx, fy, fz, contact_energy = implicitly_coupled_force(
                            fx, fy, fz, i, slot, position, velocity, h_inv_m, dt, M, C
                        )
                        en += contact_energy
                    vx = velocity[i, 0] + h_inv_m * fx
                    vy = velocity[i, 1] + h_inv_m * fy
                    vz = velocity[i, 2] + h_inv_m * fz
                    velocity[i, 0] = vx
                    velocity[i, 1] = vy
                    velocity[i, 2] = vz
                    position[i, 0] += dt * vx
                    position[i, 1] += dt * vy
                    position[i, 2] += dt * vz
                    energy += en + 0.5 * M.node_mass[i] * (vx * vx + vy * vy + vz * vz)
            else:
                # Symplectic Euler over the region: every force from the step's start positions.
                for idx in range(order.size):
                    i = order[idx]
                    fx, fy, fz, en = node_force(i, position, velocity, relax, M, general)
                    fx += C.node_load[i, 0]
                    fy += C.node_load[i, 1]
                    fz += C.node_load[i, 2]
                    slot = C.node_contact[i]
                    if slot >= 0:
                        fx, fy, fz, contact_energy = implicitly_coupled_force(
                            fx,
                            fy,
                            fz,
                            i,
                            slot,
                            position,
                            velocity,
                            dt * M.node_inverse_mass[i],
                            dt,
                            M,
                            C,
                        )
                        en += contact_energy
                    force_scratch[idx, 0] = fx
                    force_scratch[idx, 1] = fy
                    force_scratch[idx, 2] = fz
                    energy += en
                for idx in range(order.size):
                    i = order[idx]
                    h_inv_m = dt * M.node_inverse_mass[i]
                    vx = velocity[i, 0] + h_inv_m * force_scratch[idx, 0]
                    vy = velocity[i, 1] + h_inv_m * force_scratch[idx, 1]
                    vz = velocity[i, 2] + h_inv_m * force_scratch[idx, 2]
                    velocity[i, 0] = vx
                    velocity[i, 1] = vy
                    velocity[i, 2] = vz
                    position[i, 0] += dt * vx
                    position[i, 1] += dt * vy
                    position[i, 2] += dt * vz
                    energy += 0.5 * M.node_mass[i] * (vx * vx + vy * vy + vz * vz)
            if relaxing:
                update_relaxation(springs, length_scratch, position, relax, M, dt)
            energy_out[step] = energy
            if not energy <= energy_limit:
                return step
        return steps

    return numba.njit(**_JIT)(kernel)


_SWEEP_KERNELS = {
    (general, ordered): _make_sweep_kernel(general, ordered)
    for general in (False, True)
    for ordered in (False, True)
}


def sweep_in_place(
    order,
    position,
    velocity,
    relax,
    M,
    C,
    general,
    dt,
    steps,
    springs,
    length_scratch,
    energy_limit,
    energy_out,
    *,
    ordered=False,
    force_scratch=None,
):
    """Run ``steps`` symplectic Euler steps of dt (s) over the nodes of ``order``, in place.

    ``ordered`` True is the paper's sweep (docs/design.md §1): nodes move one at a time in queue
    order (contact nodes, then layer 1, layer 2, ...), so deeper nodes see the shallower ones'
    new positions within the same step. ``ordered`` False computes every force from the step's
    start positions first (plain symplectic Euler over the region). The sweep is the paper's,
    but measured here it needs a step about 10× smaller (tissue.stability.SWEEP_FACTOR) and
    damps more slowly (its node-by-node kicks are not symplectic), so the product default is
    the unordered update; the ordered one is kept, tested and benchmarked as the paper's.

    Stops early, returning the number of steps completed, as soon as a step's energy estimate
    is not <= energy_limit (J): the guard's early-out, which also catches NaN and infinity.
    energy_out[k] receives step k's energy estimate. ``general`` picks the viscoelastic kernel.
    """
    if force_scratch is None or force_scratch.shape[0] < order.size:
        force_scratch = np.empty((order.size, 3))
    return _SWEEP_KERNELS[bool(general), bool(ordered)](
        order,
        position,
        velocity,
        relax,
        M,
        C,
        dt,
        steps,
        springs,
        length_scratch,
        energy_limit,
        energy_out,
        force_scratch,
    )
