"""A propagation region packed into contiguous arrays, for the fast elastic update.

The region's nodes are scattered through the model's arrays (on the 30×15×30 box, 891 nodes
spread over 324 kB of positions), and the per-node data the update reads (mass, damping,
contact slot, body force) sits in five more arrays, each a cache miss per node. Packing the
region once per topology change, in queue order, followed by its halo (the frozen neighbours
just past the depth, which springs still reach), makes every access of the update sequential
or within a few kilobytes. Each batch gathers positions and velocities in, runs its steps on
the packed arrays, and scatters the region's nodes back.

A per-node gather stays: packed, it beat the model's arrays (32 → 19–21 µs per step on 891
nodes) and no variant tried was faster (the list and figures: docs/performance/engine.md).

Used for elastic models (Model.is_elastic), the product's default; viscoelastic models keep
the general kernels over the model's arrays (tissue.integrators).

A closed hollow organ's pressure (tissue.pressure.EnclosedVolume) can be evaluated inside the
batch, every step (:meth:`PackedRegion.pressure_plan`): the triangles with a corner in the region
are renumbered into the packed arrays (their other corners are neighbours, so in the halo), the
rest of the surface is frozen for the batch and its share of the volume computed once: the
pressure must follow every step, and evaluated between steps each step was a Python round
(docs/performance/engine.md).
"""

from __future__ import annotations

import numba
import numpy as np

from .forces import _JIT, KernelContacts
from .model import Model
from .packed_batch import budget_limit, gather_region, model_kinetic_energy, scatter_region
from .pressure import EnclosedVolume, _pressure_force, _volume
from .stability import EnergyBudget
from .volume_kernels import scatter_elements


class PackedRegion:
    """The nodes of ``order`` and their halo, renumbered 0.. in that order.

    Attributes:
        order: (K,) int32, the region's nodes (model indices), in update order.
        nodes: (K + H,) int32, the region then its halo (model indices).
        offset: (K + 1,) uint64, CSR row pointer over the region's nodes.
        neighbour: (E,) uint32, packed index of each entry's other end.
        stiffness: (E,) float64, N/m. rest_length: (E,) float64, m.
        inverse_mass, mass, damping: (K,) float64: 1/kg, kg, N·s/m.
        contact_slot: (K,) int32, contact slot on each node or −1.
        position, velocity: (K + H, 3) float64 scratch, m and m/s.
        load: (K, 3) float64, N, the body force gathered per batch.
        force: (K, 3) float64 scratch, N.
    """

    def __init__(self, model: Model, order: np.ndarray, contacts: KernelContacts) -> None:
        order = np.ascontiguousarray(order, dtype=np.int32)
        self.order = order
        packed = np.full(model.node_count, -1, np.int64)
        packed[order] = np.arange(order.size)
        entries = [
            np.arange(model.adjacency_offset[i], model.adjacency_offset[i + 1]) for i in order
        ]
        entry = np.concatenate(entries) if entries else np.zeros(0, np.int64)
        counts = np.diff(model.adjacency_offset)[order]
        other = model.adjacency_node[entry]
        halo = np.unique(other[packed[other] < 0])
        volume = _region_volume(model, order)
        if volume is not None:  # the elements' far corners join the halo (frozen, like it)
            corners = volume[1].ravel()
            halo = np.union1d(halo, corners[packed[corners] < 0])
        packed[halo] = order.size + np.arange(halo.size)
        self._packed_index = packed
        self._pressure_plan: PressurePlan | None = None
        self.nodes = np.concatenate([order, halo.astype(np.int32)])
        # Unsigned: numba wraps negative indices of signed ones, which kept the step's loads
        # from being plain loads (0.65x the time per node-step: docs/performance/engine.md).
        self.offset = np.zeros(order.size + 1, np.uint64)
        np.cumsum(counts, out=self.offset[1:])
        self.neighbour = packed[other].astype(np.uint32)
        self.stiffness = np.ascontiguousarray(model.adjacency_stiffness[entry])
        self.rest_length = np.ascontiguousarray(model.adjacency_rest_length[entry])
        self.mass = np.ascontiguousarray(model.node_mass[order])
        self.inverse_mass = np.where(model.node_fixed[order], 0.0, 1.0 / self.mass)
        self.damping = np.ascontiguousarray(model.node_damping[order])
        self.rest_position = np.ascontiguousarray(model.node_rest_position[order])
        self.contact_slot = np.ascontiguousarray(contacts.node_contact[order])
        self.position = np.empty((self.nodes.size, 3))
        self.velocity = np.zeros((self.nodes.size, 3))
        self.load = np.zeros((order.size, 3))
        self.force = np.empty((order.size, 3))
        self._model_mass = model.node_mass
        self.volume = (
            _NO_VOLUME if volume is None
            else _packed_volume(model.volume, volume, packed, order)
        )  # fmt: skip
        self.volume_force = np.zeros((self.nodes.size if volume is not None else 0, 3))
        self._limit = np.empty(2)  # the batch's energy limit in, a reset budget's out

    def pressure_plan(self, enclosed: EnclosedVolume) -> PressurePlan | None:
        """The batch form of ``enclosed`` on this region (module docstring), or None when a
        triangle touching the region has a corner outside the region and its halo (a surface
        whose triangle edges are not springs): then the caller evaluates it between steps."""
        if self._pressure_plan is not None and self._pressure_plan.enclosed is enclosed:
            return self._pressure_plan
        triangles = enclosed.triangles
        local = self._packed_index[triangles]
        touching = ((local >= 0) & (local < self.order.size)).any(axis=1)
        if np.any(local[touching] < 0):
            return None
        self._pressure_plan = PressurePlan(
            enclosed=enclosed,
            triangles=np.ascontiguousarray(local[touching], dtype=np.int32),
            frozen_triangles=np.ascontiguousarray(triangles[~touching], dtype=np.int32),
            skip=np.arange(self.nodes.size) >= self.order.size,
            force=np.zeros((self.nodes.size, 3)),
        )
        return self._pressure_plan

    def run(
        self,
        position: np.ndarray,
        velocity: np.ndarray,
        contacts: KernelContacts,
        dt: float,
        steps: int,
        energy_limit: float,
        energy_out: np.ndarray,
        pressure: PressurePlan | None = None,
        *,
        budget: EnergyBudget | None = None,
        budget_terms: np.ndarray | None = None,
        apply_budget: bool = True,
    ) -> int:
        """``steps`` symplectic Euler steps of dt (s) on the model's ``position``/``velocity``.

        Same contract as tissue.integrators.sweep_in_place (unordered): returns the steps
        completed before the guard's early-out; the arrays passed in are updated in place, and
        only when every step was done (a stopped batch leaves them as they were). With
        ``pressure`` (:meth:`pressure_plan`) the enclosed volume's pressure is evaluated
        every step in place of the body force in ``contacts.node_load``. With ``budget_terms``
        (the contacts' scale terms, tissue.guard), ``budget`` is first reset from the batch's
        start state and its new limit used in place of ``energy_limit`` (with ``apply_budget``;
        else only set, for a simulation without its guard). One compiled call
        (tissue.packed_batch).
        """
        plan = _NO_PRESSURE if pressure is None else pressure
        reset = budget_terms is not None
        limit = self._limit
        limit[0] = energy_limit
        done = _packed_batch(
            self.nodes, self.order, self.order.size, position, velocity, self._model_mass,
            contacts.node_load,
            pressure is None, self.offset, self.neighbour, self.stiffness, self.rest_length,
            self.inverse_mass, self.mass, self.damping, self.rest_position, self.contact_slot,
            self.load, contacts.contact_force, contacts.contact_target,
            contacts.contact_stiffness, contacts.contact_damping, self.position, self.velocity,
            self.force, dt, steps, energy_out, plan.triangles, plan.frozen_triangles,
            plan.rest_volume, plan.bulk_modulus, plan.skip, plan.force, limit, reset,
            apply_budget, budget_terms if reset else _NO_TERMS,
            budget.growth if reset else 0.0, budget.floor if reset else 0.0,
            *self.volume, self.volume_force,
        )  # fmt: skip
        if reset:
            budget.set_limit(limit[1])
        return int(done)


@numba.njit(**_JIT)
def _packed_steps(
    offset,
    neighbour,
    stiffness,
    rest_length,
    inverse_mass,
    mass,
    damping,
    rest_position,
    contact_slot,
    load,
    contact_force,
    contact_target,
    contact_stiffness,
    contact_damping,
    position,
    velocity,
    force,
    dt,
    steps,
    energy_limit,
    energy_out,
    pressure_triangles,
    frozen_volume,
    rest_volume,
    bulk_modulus,
    pressure_skip,
    pressure_force,
    limit,
    reset,
    apply_budget,
    kinetic,
    budget_terms,
    growth,
    floor,
    volume_cell_node,
    volume_tet_offset,
    volume_tet_node,
    volume_rest,
    volume_modulus,
    volume_share,
    volume_force,
):
    """Symplectic Euler on the packed region: forces from the step's start, then the update.

    One long function on purpose: inlined helpers made such loops 5–8× slower
    (docs/performance/engine.md, kernel structure).

    The physics of tissue.forces.node_force's elastic path plus contact_force, written out on
    the packed arrays with the same energy bookkeeping, so the guard behaves the same. With
    ``pressure_triangles`` (A, 3) packed indices, the pressure of tissue.pressure on a volume of
    ``frozen_volume`` (m³) plus theirs, rest ``rest_volume`` (m³), modulus ``bulk_modulus`` (Pa),
    is added each step as a body force is (no energy term, as for ``load``).

    With ``reset``, the guard's new budget (tissue.packed_batch.budget_limit) is set into
    ``limit[1]`` from the first step's potential energy and the start's ``kinetic`` (J), and
    applied with ``apply_budget``; each node's energy is summed apart first, as
    compute_forces sums it, so the limit is the one the model's arrays give, to the bit.

    The volume term (tissue.volume; ``volume_*``: its elements touching the region in packed
    indices, by cells where ``volume_cell_node`` has a row per element, ``volume_share`` the
    region's share of each one's energy) is scattered into ``volume_force`` (K + H, 3) first;
    the halo's rows are never read.
    """
    count = offset.size - 1
    for step in range(steps):
        energy = 0.0
        if volume_rest.size:
            volume_force[:, :] = 0.0
            energy += scatter_elements(
                0, volume_rest.size, position[:, 0], position[:, 1], position[:, 2],
                volume_force[:, 0], volume_force[:, 1], volume_force[:, 2], volume_cell_node,
                volume_tet_offset, volume_tet_node, volume_rest, volume_modulus, volume_share,
            )  # fmt: skip
        if pressure_triangles.shape[0]:
            _packed_pressure(
                pressure_triangles, position, frozen_volume, rest_volume, bulk_modulus,
                pressure_skip, pressure_force,
            )  # fmt: skip
        for a in range(count):
            xa = position[a, 0]
            ya = position[a, 1]
            za = position[a, 2]
            d = damping[a]
            fx = load[a, 0] - d * velocity[a, 0]
            fy = load[a, 1] - d * velocity[a, 1]
            fz = load[a, 2] - d * velocity[a, 2]
            if pressure_triangles.shape[0]:
                fx += pressure_force[a, 0]
                fy += pressure_force[a, 1]
                fz += pressure_force[a, 2]
            if volume_rest.size:
                fx += volume_force[a, 0]
                fy += volume_force[a, 1]
                fz += volume_force[a, 2]
            node_energy = 0.0
            for e in range(offset[a], offset[a + 1]):
                b = neighbour[e]
                dx = position[b, 0] - xa
                dy = position[b, 1] - ya
                dz = position[b, 2] - za
                length = np.sqrt(dx * dx + dy * dy + dz * dz)
                k = stiffness[e]
                extension = length - rest_length[e]
                node_energy += 0.25 * k * extension * extension
                scale = k * extension / length
                fx += scale * dx
                fy += scale * dy
                fz += scale * dz
            slot = contact_slot[a]
            if slot >= 0:
                # The coupling taken implicitly, as forces.implicit_coupling does (the same
                # arithmetic, inline: this kernel reads the packed arrays, not KernelContacts).
                kc = contact_stiffness[slot]
                cc = contact_damping[slot]
                gx = contact_target[slot, 0] - xa
                gy = contact_target[slot, 1] - ya
                gz = contact_target[slot, 2] - za
                px = contact_force[slot, 0]
                py = contact_force[slot, 1]
                pz = contact_force[slot, 2]
                fx += px + kc * gx
                fy += py + kc * gy
                fz += pz + kc * gz
                h_inv_m = dt * inverse_mass[a]
                if h_inv_m != 0.0:
                    scale = 1.0 / (1.0 + h_inv_m * (cc + dt * kc))
                    back = (scale - 1.0) / h_inv_m
                    fx = scale * fx + back * velocity[a, 0]
                    fy = scale * fy + back * velocity[a, 1]
                    fz = scale * fz + back * velocity[a, 2]
                node_energy += 0.5 * kc * (gx * gx + gy * gy + gz * gz) - (
                    px * (xa - rest_position[a, 0])
                    + py * (ya - rest_position[a, 1])
                    + pz * (za - rest_position[a, 2])
                )
            energy += node_energy
            force[a, 0] = fx
            force[a, 1] = fy
            force[a, 2] = fz
        if reset and step == 0:
            limit[1] = budget_limit(energy, kinetic, budget_terms, growth, floor)
            if apply_budget:
                energy_limit = limit[1]
        for a in range(count):
            h_inv_m = dt * inverse_mass[a]
            vx = velocity[a, 0] + h_inv_m * force[a, 0]
            vy = velocity[a, 1] + h_inv_m * force[a, 1]
            vz = velocity[a, 2] + h_inv_m * force[a, 2]
            velocity[a, 0] = vx
            velocity[a, 1] = vy
            velocity[a, 2] = vz
            position[a, 0] += dt * vx
            position[a, 1] += dt * vy
            position[a, 2] += dt * vz
            energy += 0.5 * mass[a] * (vx * vx + vy * vy + vz * vz)
        energy_out[step] = energy
        if not energy <= energy_limit:
            return step
    return steps


@numba.njit(**_JIT)
def _packed_batch(
    nodes, order, count, model_position, model_velocity, model_mass, model_load, with_load,
    offset, neighbour,
    stiffness, rest_length, inverse_mass, mass, damping, rest_position, contact_slot, load,
    contact_force, contact_target, contact_stiffness, contact_damping, position, velocity,
    force, dt, steps, energy_out, pressure_triangles, frozen_triangles, rest_volume,
    bulk_modulus, pressure_skip, pressure_force, limit, reset, apply_budget, budget_terms, growth,
    floor, volume_cell_node, volume_tet_offset, volume_tet_node, volume_rest, volume_modulus,
    volume_share, volume_force,
):  # fmt: skip
    """PackedRegion.run's batch (tissue.packed_batch): gather, the steps (with ``reset`` the
    budget's new limit into ``limit[1]``, with ``apply_budget`` used in place of ``limit[0]``),
    and the scatter when all were done."""
    gather_region(nodes, count, model_position, model_velocity, model_load, with_load,
                  position, velocity, load)  # fmt: skip
    kinetic = model_kinetic_energy(order, model_velocity, model_mass) if reset else 0.0
    frozen_volume = 0.0
    if pressure_triangles.shape[0]:
        frozen_volume = _volume(frozen_triangles, model_position)
    done = _packed_steps(
        offset, neighbour, stiffness, rest_length, inverse_mass, mass, damping, rest_position,
        contact_slot, load, contact_force, contact_target, contact_stiffness, contact_damping,
        position, velocity, force, dt, steps, limit[0], energy_out, pressure_triangles,
        frozen_volume, rest_volume, bulk_modulus, pressure_skip, pressure_force, limit, reset,
        apply_budget, kinetic, budget_terms, growth, floor, volume_cell_node, volume_tet_offset,
        volume_tet_node, volume_rest, volume_modulus, volume_share, volume_force,
    )  # fmt: skip
    if done == steps:
        scatter_region(nodes, count, position, velocity, model_position, model_velocity)
    return done


@numba.njit(**_JIT)
def _packed_pressure(triangles, position, frozen_volume, rest_volume, bulk_modulus, skip, out):
    """tissue.pressure's force (N) over ``triangles`` (packed indices) on the nodes ``skip``
    leaves out (the halo: frozen), the volume being theirs plus ``frozen_volume`` (m³)."""
    volume = frozen_volume + _volume(triangles, position)
    pressure = -bulk_modulus * (volume - rest_volume) / rest_volume
    _pressure_force(triangles, position, pressure, skip, out)


class PressurePlan:
    """An EnclosedVolume on one PackedRegion (PackedRegion.pressure_plan).

    Attributes:
        triangles: (A, 3) int32, the triangles touching the region, in packed indices.
        frozen_triangles: (F, 3) int32, the others, in model indices (frozen for a batch).
        rest_volume: V0, m³; bulk_modulus: K, Pa (the EnclosedVolume's).
        skip: (K + H,) bool, the halo (frozen: no force).
        force: (K + H, 3) float64 scratch, N.
    """

    def __init__(self, enclosed, triangles, frozen_triangles, skip, force) -> None:
        self.enclosed = enclosed
        self.triangles = triangles
        self.frozen_triangles = frozen_triangles
        self.skip = skip
        self.rest_volume = float(enclosed.rest_volume)
        self.bulk_modulus = float(enclosed.bulk_modulus)
        self.force = force


class _NoPressure:
    triangles = np.zeros((0, 3), np.int32)
    frozen_triangles = np.zeros((0, 3), np.int32)
    rest_volume = 1.0
    bulk_modulus = 0.0
    skip = np.zeros(0, bool)
    force = np.zeros((0, 3))


_NO_PRESSURE = _NoPressure()
_NO_VOLUME = (np.zeros((0, 8), np.int32), np.zeros(1, np.int64), np.zeros((0, 4), np.int32),
              np.zeros(0), np.zeros(0), np.zeros(0))  # fmt: skip


def _region_volume(model: Model, order: np.ndarray):
    """The active volume elements with a node in ``order``: (their indices, (T, 4) their tets'
    model nodes, (T,) each tet's element among them), or None."""
    volume = model.volume
    if volume is None or not volume.is_active or order.size == 0:
        return None
    starts = volume.node_offset[order]
    counts = volume.node_offset[order + 1] - starts
    picks = np.repeat(starts - np.cumsum(counts) + counts, counts) + np.arange(counts.sum())
    elements = np.unique(volume.node_element[picks])
    elements = elements[volume.modulus[elements] > 0.0]
    if elements.size == 0:
        return None
    tet_counts = volume.tet_offset[elements + 1] - volume.tet_offset[elements]
    first = np.repeat(volume.tet_offset[elements] - np.cumsum(tet_counts) + tet_counts, tet_counts)
    tets = first + np.arange(tet_counts.sum())
    return elements, volume.tet_node[tets], np.repeat(np.arange(elements.size), tet_counts)


def _packed_volume(volume, region_volume, packed: np.ndarray, order: np.ndarray) -> tuple:
    """The packed kernel's volume arrays (see _packed_steps) from :func:`_region_volume`:
    tet offsets, tets in packed indices, rest volumes, moduli and the region's energy shares
    (its distinct nodes in each element over the element's nodes)."""
    elements, tets, tet_element = region_volume
    local = packed[tets]
    pairs = np.unique(np.stack([np.repeat(tet_element, 4), local.ravel()], axis=1), axis=0)
    inside = np.bincount(pairs[:, 0], pairs[:, 1] < order.size, elements.size)
    share = inside / np.bincount(pairs[:, 0], minlength=elements.size)
    offset = np.searchsorted(tet_element, np.arange(elements.size + 1)).astype(np.int64)
    cells = volume.cell_node
    cell_node = packed[cells[elements]] if cells.shape[0] else np.zeros((0, 8), np.int64)
    return (
        np.ascontiguousarray(cell_node, np.int32), offset, np.ascontiguousarray(local, np.int32),
        volume.rest_volume[elements], volume.modulus[elements], share,
    )  # fmt: skip


_NO_TERMS = np.zeros(0)
