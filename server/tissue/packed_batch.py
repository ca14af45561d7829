"""One packed region batch as one compiled call: gather, the guard's new budget, the steps, and
the scatter back (issue 22: the engine's Python around its kernels).

A batch used to be several rounds of numpy around the step kernel: fancy-indexed gathers and
scatters of the region's rows, the guard's copy of them before the batch, and a budget reset
that evaluated every force over the model's arrays. Measured on the paper box's room of five
drags at depth 5 they cost as much as the steps themselves (docs/performance/engine.md, issue
22). Here the gather and the scatter are loops, the budget's energy is summed from the packed
arrays, and the region's rows go back to the model's arrays only when every step was accepted:
a rejected batch leaves them as they were, so the guard needs no copy (tissue.guard).

The budget's energy repeats tissue.forces.compute_forces' and kinetic_energy's arithmetic in
the same order, and its limit EnergyBudget.reset's without reassociation or fused multiplies,
so the limit is the same to the bit as the one the model's arrays gave (the golden hashes,
tests/tissue/test_golden.py, hold it).
"""

from __future__ import annotations

import math

import numba

from .forces import _JIT

#: EnergyBudget.reset's arithmetic as Python does it: no reassociation, no fused multiply-add.
_EXACT = {"cache": True, "error_model": "numpy", "boundscheck": False, "nogil": True}


@numba.njit(**_EXACT)
def budget_limit(potential, kinetic, terms, growth, floor):
    """tissue.guard's budget limit, J: E0 = potential + kinetic, S0 = |E0| + kinetic + the
    contacts' ``terms`` added in order, limit = E0 + growth·max(0, S0) + floor."""
    energy = potential + kinetic
    scale = abs(energy) + kinetic
    for t in range(terms.size):
        scale += terms[t]
    return energy + growth * max(0.0, scale) + floor


@numba.njit(**_JIT)
def packed_start_energy(
    offset, neighbour, stiffness, rest_length, mass, rest_position, contact_slot,
    contact_force, contact_target, contact_stiffness, position,
):  # fmt: skip
    """The potential energy, J, of the packed region as compute_forces sums it over its nodes:
    per node its springs' quarter shares, then its contact's energy."""
    count = offset.size - 1
    potential = 0.0
    for a in range(count):
        xa = position[a, 0]
        ya = position[a, 1]
        za = position[a, 2]
        node_energy = 0.0
        for e in range(offset[a], offset[a + 1]):
            b = neighbour[e]
            dx = position[b, 0] - xa
            dy = position[b, 1] - ya
            dz = position[b, 2] - za
            length = math.sqrt(dx * dx + dy * dy + dz * dz)
            k = stiffness[e]
            extension = length - rest_length[e]
            node_energy += 0.25 * k * extension * extension
        slot = contact_slot[a]
        if slot >= 0:
            kc = contact_stiffness[slot]
            gx = contact_target[slot, 0] - xa
            gy = contact_target[slot, 1] - ya
            gz = contact_target[slot, 2] - za
            px = contact_force[slot, 0]
            py = contact_force[slot, 1]
            pz = contact_force[slot, 2]
            node_energy += 0.5 * kc * (gx * gx + gy * gy + gz * gz) - (
                px * (xa - rest_position[a, 0])
                + py * (ya - rest_position[a, 1])
                + pz * (za - rest_position[a, 2])
            )
        potential += node_energy
    return potential


@numba.njit(**_JIT)
def model_kinetic_energy(order, velocity, node_mass):
    """kinetic_energy over the model's arrays, J: the same loop, so the same vector sum (the
    packed rows' contiguous loop sums in another order: 1 ulp apart)."""
    total = 0.0
    for idx in range(order.size):
        i = order[idx]
        v2 = velocity[i, 0] ** 2 + velocity[i, 1] ** 2 + velocity[i, 2] ** 2
        total += 0.5 * node_mass[i] * v2
    return total


@numba.njit(**_JIT)
def gather_region(nodes, count, model_position, model_velocity, model_load, with_load,
                  position, velocity, load):  # fmt: skip
    """The region's rows from the model's arrays into the packed ones: positions of the region
    and its halo, velocities and (``with_load``, else zeros) body forces of the region."""
    for p in range(nodes.size):
        i = nodes[p]
        for c in range(3):
            position[p, c] = model_position[i, c]
    for p in range(count):
        i = nodes[p]
        for c in range(3):
            velocity[p, c] = model_velocity[i, c]
            load[p, c] = model_load[i, c] if with_load else 0.0


@numba.njit(**_JIT)
def scatter_region(nodes, count, position, velocity, model_position, model_velocity):
    """The region's rows back into the model's arrays (the halo is never moved)."""
    for p in range(count):
        i = nodes[p]
        for c in range(3):
            model_position[i, c] = position[p, c]
            model_velocity[i, c] = velocity[p, c]


__all__ = [
    "budget_limit", "gather_region", "model_kinetic_energy", "packed_start_energy",
    "scatter_region",
]  # fmt: skip
