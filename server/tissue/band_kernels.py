"""The banded whole-body step: symplectic Euler over the springs' bands (tissue.bands).

Within a band both ends of every spring are contiguous runs of the node arrays, so the spring
loop is a stencil that LLVM vectorises (four springs per AVX2 instruction), where the
per-spring gather/scatter loop of tissue.integrators._whole_body_symplectic stays scalar.

How the kernel is shaped (each choice, and what did not help, measured in
docs/performance/engine.md; 0.58 → 0.33 ms per step on 30×15×30, 18 neighbours):

* positions and forces copied to structure-of-arrays scratch (the (N, 3) rows do not vectorise);
* 1/|r| from a single-precision estimate refined by two Newton steps (no sqrt or division);
* unsigned indices (numba's wraparound of signed ones hid the contiguous accesses from LLVM);
* no array slices passed to helpers, and one plain call per loop variant (``_make_band_loop``);
* bands of offset >= ``DIRECT_MIN_OFFSET`` subtract each force from the upper end in the
  same loop, in chunks no longer than the offset; smaller offsets use a second pass;
* nodes in blocks of ``BLOCK_NODES`` lower ends, each block integrated while in cache;
* a uniform band reads a presence flag per slot instead of three per-slot arrays;
* steps in a row keep the positions in scratch (banded_steps).
"""

from __future__ import annotations

import numba
import numpy as np

from .bands import BLOCK_NODES, spring_bands
from .forces import _JIT, implicit_coupling, kernel_model
from .model import Model
from .packed_batch import model_kinetic_energy
from .volume_kernels import banded_volume_forces

#: Smallest offset whose band subtracts each force from the upper end in the same loop, in
#: chunks of at most ``offset`` springs so the two ends' ranges never overlap (LLVM checks
#: that at run time and vectorises); shorter chunks were slower (docs/performance/engine.md).
DIRECT_MIN_OFFSET = 256


def _make_band_loop(uniform: bool, direct: bool):
    """The spring loop over ``count`` slots of one band from lower end ``base``, with
    ``uniform`` and ``direct`` frozen into the code: as run-time branches inside the loop they
    stopped LLVM from vectorising it (docs/performance/engine.md). Adds each spring's force to
    the lower end; ``direct`` subtracts it from the upper end in the loop (the ends' ranges must
    not overlap), otherwise leaves it in ``t*`` for ``_subtract_upper``. Returns the energy, J.

    1/|r| is a single-precision estimate refined by two Newton steps in double precision
    (relative error ~1e-16): a square root and a division kept the loop waiting on the divider.
    """

    def loop(
        px, py, pz, fx, fy, fz, tx, ty, tz, node_free, presence, stiffness, rest_length,
        energy_weight, band_stiffness, band_rest_length, base, o, slot, count,
    ):  # fmt: skip
        energy = 0.0
        for u in range(count):
            a = base + u
            b = a + o
            dx = px[b] - px[a]
            dy = py[b] - py[a]
            dz = pz[b] - pz[a]
            squared = dx * dx + dy * dy + dz * dz
            inverse = np.float64(np.float32(1.0) / np.sqrt(np.float32(squared)))
            inverse = inverse * (1.5 - 0.5 * squared * inverse * inverse)
            inverse = inverse * (1.5 - 0.5 * squared * inverse * inverse)
            if uniform:
                k = presence[slot + u] * band_stiffness
                extension = squared * inverse - band_rest_length
                weight = 0.25 * (node_free[a] + node_free[b]) * k
            else:
                k = stiffness[slot + u]
                extension = squared * inverse - rest_length[slot + u]
                weight = energy_weight[slot + u]
            energy += weight * extension * extension
            scale = k * extension * inverse
            fx[a] += scale * dx
            fy[a] += scale * dy
            fz[a] += scale * dz
            if direct:
                fx[b] -= scale * dx
                fy[b] -= scale * dy
                fz[b] -= scale * dz
            else:
                tx[u] = scale * dx
                ty[u] = scale * dy
                tz[u] = scale * dz
        return energy

    return numba.njit(**_JIT)(loop)


_loop_per_slot = _make_band_loop(uniform=False, direct=False)
_loop_per_slot_direct = _make_band_loop(uniform=False, direct=True)
_loop_uniform = _make_band_loop(uniform=True, direct=False)
_loop_uniform_direct = _make_band_loop(uniform=True, direct=True)


@numba.njit(**_JIT)
def _subtract_upper(fx, fy, fz, tx, ty, tz, base, o, count):
    for u in range(count):
        b = base + u + o
        fx[b] -= tx[u]
        fy[b] -= ty[u]
        fz[b] -= tz[u]


@numba.njit(**_JIT)
def banded_symplectic_step(
    pos_in, vel_in, pos_out, vel_out, M, C, offset, lo, length, slot_start, uniform,
    band_stiffness, band_rest_length, presence, stiffness, rest_length, energy_weight,
    node_free, max_offset, scratch, block, dt, positions_in_scratch=False, start_out=None,
):  # fmt: skip
    """One symplectic Euler step of every node of an elastic model whose springs are all in
    bands, forces from ``pos_in`` (m) and ``vel_in`` (m/s): the physics and the energy of
    tissue.integrators._whole_body_symplectic. Fixed nodes keep their position and velocity.

    ``scratch``: SpringBands.scratch_shape float64 (positions, forces, per-block spring forces,
    structure of arrays); the step leaves its new positions in its first three rows, so a
    following step on the same arrays may pass ``positions_in_scratch`` and skip copying them
    in (banded_steps). Returns the energy, J, counted as the other kernels count it (half a
    spring per free end, kinetic energy and contacts of free nodes). Indices are unsigned
    because numba's wraparound of negative signed indices hid the contiguous accesses from LLVM.
    With ``start_out`` (2+,), the start state's potential energy and its sum of m·v² (free
    nodes) go into its first two: the energy a step of dt = 0 returns is ``[0] + 0.5·[1]``,
    which the guard's budget reset needs (banded_batch). One long function on purpose: a helper
    per block stage with slices cost ~300 ns a call and stopped the vector loops
    (docs/performance/engine.md).
    """
    node_count = pos_in.shape[0]
    px = scratch[0]
    py = scratch[1]
    pz = scratch[2]
    fx = scratch[3]
    fy = scratch[4]
    fz = scratch[5]
    tx = scratch[6]
    ty = scratch[7]
    tz = scratch[8]
    # The (N, 3) arrays are read flat with unsigned indices: [i, c] is far slower
    # (docs/performance/engine.md).
    position_in = pos_in.reshape(-1)
    velocity_in = vel_in.reshape(-1)
    position_out = pos_out.reshape(-1)
    velocity_out = vel_out.reshape(-1)
    load = C.node_load.reshape(-1)
    one = np.uint64(1)
    two = np.uint64(2)
    three = np.uint64(3)
    energy = 0.0
    kinetic = 0.0
    start_kinetic = 0.0
    ready = 0  # nodes [0, ready) are copied into p* and have f* zeroed
    element_next = 0
    for first in range(0, node_count, block):
        last = min(first + block, node_count)
        needed = min(node_count, last + max_offset)
        if positions_in_scratch:
            for i in range(np.uint64(ready), np.uint64(needed)):
                fx[i] = 0.0
                fy[i] = 0.0
                fz[i] = 0.0
        else:
            for i in range(np.uint64(ready), np.uint64(needed)):
                j = three * i
                px[i] = position_in[j]
                py[i] = position_in[j + one]
                pz[i] = position_in[j + two]
                fx[i] = 0.0
                fy[i] = 0.0
                fz[i] = 0.0
        ready = needed
        for band in range(offset.size):
            a0 = max(first, lo[band])
            a1 = min(last, lo[band] + length[band])
            if a1 <= a0:
                continue
            o = np.uint64(offset[band])
            direct = offset[band] >= DIRECT_MIN_OFFSET
            chunk = min(offset[band], a1 - a0) if direct else a1 - a0
            for c0 in range(a0, a1, chunk):
                base = np.uint64(c0)
                slot = np.uint64(slot_start[band] + c0 - lo[band])
                count = np.uint64(min(c0 + chunk, a1) - c0)
                k = band_stiffness[band]
                rest = band_rest_length[band]
                # One call per variant: a variable holding either function makes numba call
                # through a function pointer (docs/performance/engine.md).
                if uniform[band] and direct:
                    energy += _loop_uniform_direct(
                        px, py, pz, fx, fy, fz, tx, ty, tz, node_free, presence, stiffness,
                        rest_length, energy_weight, k, rest, base, o, slot, count,
                    )  # fmt: skip
                elif uniform[band]:
                    energy += _loop_uniform(
                        px, py, pz, fx, fy, fz, tx, ty, tz, node_free, presence, stiffness,
                        rest_length, energy_weight, k, rest, base, o, slot, count,
                    )  # fmt: skip
                elif direct:
                    energy += _loop_per_slot_direct(
                        px, py, pz, fx, fy, fz, tx, ty, tz, node_free, presence, stiffness,
                        rest_length, energy_weight, k, rest, base, o, slot, count,
                    )  # fmt: skip
                else:
                    energy += _loop_per_slot(
                        px, py, pz, fx, fy, fz, tx, ty, tz, node_free, presence, stiffness,
                        rest_length, energy_weight, k, rest, base, o, slot, count,
                    )  # fmt: skip
                if not direct:
                    _subtract_upper(fx, fy, fz, tx, ty, tz, base, o, count)
        if M.volume_rest.size:  # by smallest node, as springs by lower end (tissue.volume)
            volume_energy, element_next = banded_volume_forces(
                element_next, last, px, py, pz, fx, fy, fz, M
            )
            energy += volume_energy
        # Nodes [first, last) now hold every spring (and volume) force: springs to lower nodes
        # were added by earlier blocks, springs to higher ones by this block.
        for slot_index in range(C.contact_node.size):
            i = C.contact_node[slot_index]
            if i < first or i >= last or C.node_contact[i] != slot_index or node_free[i] == 0.0:
                continue
            kc = C.contact_stiffness[slot_index]
            gx = C.contact_target[slot_index, 0] - px[i]
            gy = C.contact_target[slot_index, 1] - py[i]
            gz = C.contact_target[slot_index, 2] - pz[i]
            qx = C.contact_force[slot_index, 0]
            qy = C.contact_force[slot_index, 1]
            qz = C.contact_force[slot_index, 2]
            # The coupling taken implicitly (forces.implicit_coupling) on the node's whole
            # force, which the update below forms as fx + load − d·v: so fx becomes the
            # implicit force less those two.
            d = M.node_damping[i]
            rx = fx[i] + qx + kc * gx + C.node_load[i, 0] - d * vel_in[i, 0]
            ry = fy[i] + qy + kc * gy + C.node_load[i, 1] - d * vel_in[i, 1]
            rz = fz[i] + qz + kc * gz + C.node_load[i, 2] - d * vel_in[i, 2]
            rx, ry, rz = implicit_coupling(
                rx, ry, rz, vel_in[i, 0], vel_in[i, 1], vel_in[i, 2], slot_index,
                dt * M.node_inverse_mass[i], dt, C,
            )  # fmt: skip
            fx[i] = rx - C.node_load[i, 0] + d * vel_in[i, 0]
            fy[i] = ry - C.node_load[i, 1] + d * vel_in[i, 1]
            fz[i] = rz - C.node_load[i, 2] + d * vel_in[i, 2]
            energy += 0.5 * kc * (gx * gx + gy * gy + gz * gz) - (
                qx * (px[i] - M.node_rest_position[i, 0])
                + qy * (py[i] - M.node_rest_position[i, 1])
                + qz * (pz[i] - M.node_rest_position[i, 2])
            )
        for i in range(np.uint64(first), np.uint64(last)):
            j = three * i
            d = M.node_damping[i]
            h_inv_m = dt * M.node_inverse_mass[i]
            vx = velocity_in[j] + h_inv_m * (fx[i] + load[j] - d * velocity_in[j])
            vy = velocity_in[j + one] + h_inv_m * (fy[i] + load[j + one] - d * velocity_in[j + one])
            vz = velocity_in[j + two] + h_inv_m * (fz[i] + load[j + two] - d * velocity_in[j + two])
            moving = dt * node_free[i]
            if start_out is not None:  # pruned when not given (numba's dead branch pruning)
                ux = velocity_in[j]
                uy = velocity_in[j + one]
                uz = velocity_in[j + two]
                start_kinetic += node_free[i] * M.node_mass[i] * (ux * ux + uy * uy + uz * uz)
            velocity_out[j] = vx
            velocity_out[j + one] = vy
            velocity_out[j + two] = vz
            # Node i is never read again this step (later blocks read from ``last`` on), so
            # its scratch row takes the new position for the next step.
            x = px[i] + moving * vx
            y = py[i] + moving * vy
            z = pz[i] + moving * vz
            position_out[j] = x
            position_out[j + one] = y
            position_out[j + two] = z
            px[i] = x
            py[i] = y
            pz[i] = z
            kinetic += node_free[i] * M.node_mass[i] * (vx * vx + vy * vy + vz * vz)
    if start_out is not None:
        start_out[0] = energy
        start_out[1] = start_kinetic
    return energy + 0.5 * kinetic


@numba.njit(**_JIT)
def banded_steps(
    position, velocity, M, C, offset, lo, length, slot_start, uniform, band_stiffness,
    band_rest_length, presence, stiffness, rest_length, energy_weight, node_free, max_offset,
    scratch, block, dt, steps, energy_limit, energy_out,
):  # fmt: skip
    """``steps`` banded symplectic Euler steps of dt (s), in place on ``position`` (m) and
    ``velocity`` (m/s) (safe: a block's nodes are read into scratch before they are written).
    The contract of tissue.integrators.sweep_in_place: ``energy_out[s]`` is step s's energy,
    J; returns the steps done before one's energy exceeded ``energy_limit`` (or was NaN)."""
    for step in range(steps):
        energy = banded_symplectic_step(
            position, velocity, position, velocity, M, C, offset, lo, length, slot_start,
            uniform, band_stiffness, band_rest_length, presence, stiffness, rest_length,
            energy_weight, node_free, max_offset, scratch, block, dt, step > 0,
        )  # fmt: skip
        energy_out[step] = energy
        if not energy <= energy_limit:
            return step
    return steps


def run_banded_steps(model: Model, state, contacts, dt: float, steps: int, energy_limit: float,
                     energy_out: np.ndarray, scratch: np.ndarray) -> int:  # fmt: skip
    """:func:`banded_steps` on a State, for a model whose bands are complete."""
    bands = spring_bands(model)
    return int(
        banded_steps(
            state.node_position,
            state.node_velocity,
            kernel_model(model),
            contacts,
            *bands.kernel_arrays(),
            scratch,
            BLOCK_NODES,
            dt,
            steps,
            energy_limit,
            energy_out,
        )
    )


@numba.njit(**_JIT)
def banded_batch(
    position, velocity, M, C, offset, lo, length, slot_start, uniform, band_stiffness,
    band_rest_length, presence, stiffness, rest_length, energy_weight, node_free, max_offset,
    scratch, block, dt, steps, energy_out, limit, start, backup, order, kept_steps,
    first_kept, kept,
):  # fmt: skip
    """The whole body's guarded batch as one compiled call (tissue.steppers.BandedStepper):
    :func:`banded_steps` against ``limit``, the state first copied into ``backup`` (2, N, 3)
    and put back from it when a step was rejected. With ``start`` (3,), the start state's
    potential energy and sum of m·v² (banded_symplectic_step's ``start_out``, from the first
    step) and its kinetic energy over ``order`` go there, for the guard's new budget (the
    energies tissue.guard took from a step of dt = 0 and kinetic_energy; its arithmetic stays
    in Python: see tissue.packed_batch.contact_scale_terms). After step ``kept_steps[k]``
    (increasing) the position and velocity go into ``kept[first_kept + k]`` (tissue.
    tick_states): the steps run in runs between them, the same steps as one run."""
    flat_position = position.reshape(-1)
    flat_velocity = velocity.reshape(-1)
    saved_position = backup[0].reshape(-1)
    saved_velocity = backup[1].reshape(-1)
    for j in range(flat_position.size):
        saved_position[j] = flat_position[j]
        saved_velocity[j] = flat_velocity[j]
    done = 0
    mark = 0
    if start.size and steps:  # the first step apart, to take the start's energies from it
        start[2] = model_kinetic_energy(order, velocity, M.node_mass)
        energy = banded_symplectic_step(
            position, velocity, position, velocity, M, C, offset, lo, length, slot_start,
            uniform, band_stiffness, band_rest_length, presence, stiffness, rest_length,
            energy_weight, node_free, max_offset, scratch, block, dt, False, start,
        )  # fmt: skip
        energy_out[0] = energy
        done = 1 if energy <= limit else 0
        if done == 1 and mark < kept_steps.size and kept_steps[mark] == 0:
            _keep_state(kept[first_kept + mark], flat_position, flat_velocity)
            mark += 1
    if done == 1 or not start.size:
        while done < steps:
            stop = steps if mark >= kept_steps.size else kept_steps[mark] + 1
            ran = banded_steps(
                position, velocity, M, C, offset, lo, length, slot_start, uniform,
                band_stiffness, band_rest_length, presence, stiffness, rest_length,
                energy_weight, node_free, max_offset, scratch, block, dt, stop - done, limit,
                energy_out[done:],
            )  # fmt: skip
            done += ran
            if done < stop:
                break
            if mark < kept_steps.size:
                _keep_state(kept[first_kept + mark], flat_position, flat_velocity)
                mark += 1
    if done < steps:
        restore_state(backup, position, velocity)
    return done


@numba.njit(**_JIT)
def _keep_state(kept, flat_position, flat_velocity):
    """``kept`` (2, N, 3) from the flat position and velocity."""
    kept_position = kept[0].reshape(-1)
    kept_velocity = kept[1].reshape(-1)
    for j in range(flat_position.size):
        kept_position[j] = flat_position[j]
        kept_velocity[j] = flat_velocity[j]


@numba.njit(**_JIT)
def restore_state(backup, position, velocity):
    """``position`` and ``velocity`` (N, 3) back from ``backup`` (2, N, 3)."""
    flat_position = position.reshape(-1)
    flat_velocity = velocity.reshape(-1)
    saved_position = backup[0].reshape(-1)
    saved_velocity = backup[1].reshape(-1)
    for j in range(flat_position.size):
        flat_position[j] = saved_position[j]
        flat_velocity[j] = saved_velocity[j]
