"""Session 33's packed-step variants (engine.md, issue 22 item 3): bits and thread CPU, A/B.

The paper box's room region of ab_issue22.py (30×15×30, 18 neighbours, five drags at depth 5,
~2,900 active nodes) after 50 cycles; 20 steps a call of tissue.region._packed_steps against
variants of its elastic path (no pressure, volume or budget reset: the room's case), each run
alternating with it in one process. Prints, per variant, whether positions, velocities and the
step energies are the same doubles as the kernel's, then the median ns per active node-step,
its [min–max] and the median ratio to the kernel over the rounds (``ROUNDS``, argv[1]).

* ``copy``: the kernel's elastic path as written in tissue.region (the harness's check).
* ``lanes``: its spring sums with the order LLVM's vectoriser gives them written out: four
  lanes (entry j of a row into lane j mod 4) over the row's first multiple of four entries,
  lane 0 starting from the damping and body force, reduced as (l0 + l2) + (l1 + l3), then the
  rest of the row in order; every operation flagless (the ``exact_*`` intrinsics below), so
  nothing reorders or fuses it.
* ``pairs``: each spring evaluated once: a node's springs to later nodes (in queue order) and to
  the halo evaluated in one vectorised loop into a stack buffer (an alloca: LLVM knows it
  aliases no argument, so the loop that gathers positions can be vectorised), scattered to both
  ends' slots, then the row summed from the slots in the kernel's own loop (the same lanes).
* ``sums_only``: the row's sums from slots that nobody fills: what ``pairs`` costs without its
  square roots and divisions (a bound, not a result: its doubles are wrong).
* ``no_update``: the kernel without its velocity and position pass (a bound, the same).

Last, the divider's own bound: a vectorised loop of a square root and a division per element
over 4,096 contiguous doubles, ns per element (wall time, best of its repeats' medians).

Run from the repository root with the venv (``ROUNDS`` 40 in engine.md):

    .venv/bin/python docs/performance/ab_region_pairs.py 40

The variants are compiled without numba's cache (their source is generated here).
"""

import math
import sys
import time

import numba
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

from tissue import box_lattice, lattice_node
from tissue.forces import _JIT
from tissue.region import _packed_steps
from tissue.simulation import Simulation

ROUNDS = int(sys.argv[1]) if len(sys.argv) > 1 else 40
STEPS = 20
_D = ir.DoubleType()
_V1 = ir.VectorType(_D, 1)
_ZERO = ir.Constant(ir.IntType(32), 0)
_BUFFER = 64


def _binary(op):
    @intrinsic
    def impl(typingctx, a, b):
        def codegen(context, builder, signature, args):
            # A flag of its own (no NaNs: allows no reordering), so numba's fastmath pass,
            # which flags every flagless float operation, leaves it alone.
            return getattr(builder, op)(*args, flags=("nnan",))

        return types.float64(types.float64, types.float64), codegen

    return impl


exact_add = _binary("fadd")
exact_sub = _binary("fsub")
exact_mul = _binary("fmul")
exact_div = _binary("fdiv")


def _call_v1(builder, name, args):
    # On <1 x double>: numba's fastmath pass flags every call that returns a double.
    fn = cgutils.get_or_insert_function(
        builder.module, ir.FunctionType(_V1, [_V1] * len(args)), name + ".v1f64"
    )
    vectors = [builder.insert_element(ir.Constant(_V1, None), a, _ZERO) for a in args]
    return builder.extract_element(builder.call(fn, vectors), _ZERO)


@intrinsic
def exact_fma(typingctx, a, b, c):
    def codegen(context, builder, signature, args):
        return _call_v1(builder, "llvm.fma", args)

    return types.float64(types.float64, types.float64, types.float64), codegen


@intrinsic
def exact_sqrt(typingctx, a):
    def codegen(context, builder, signature, args):
        return _call_v1(builder, "llvm.sqrt", args)

    return types.float64(types.float64), codegen


@intrinsic
def stack_buffer(typingctx):
    arrty = types.Array(types.float64, 1, "C")

    def codegen(context, builder, signature, args):
        data = cgutils.alloca_once(builder, _D, size=_BUFFER)
        ary = make_array(arrty)(context, builder)
        intp = context.get_value_type(types.intp)
        populate_array(
            ary, data=data, shape=[ir.Constant(intp, _BUFFER)],
            strides=[ir.Constant(intp, 8)], itemsize=ir.Constant(intp, 8), meminfo=None,
        )  # fmt: skip
        return ary._getvalue()

    return arrty(), codegen


# The kernel's elastic path (tissue.region._packed_steps), its spring sum and its update pass
# left as {springs} and {update}; SOURCE.format gives each variant.
SOURCE = """
def kernel(offset, neighbour, stiffness, rest_length, inverse_mass, mass, damping,
           rest_position, contact_slot, load, contact_force, contact_target,
           contact_stiffness, contact_damping, position, velocity, force, dt, steps,
           energy_limit, energy_out, late_offset, late_entry, late_rev, late_b, late_rest,
           late_k, slot_scale, slot_ext):
    count = offset.size - 1
    buffer_scale = stack_buffer()
    buffer_ext = stack_buffer()
    for step in range(steps):
        energy = 0.0
        for a in range(count):
            xa = position[a, 0]
            ya = position[a, 1]
            za = position[a, 2]
            d = damping[a]
            fx = load[a, 0] - d * velocity[a, 0]
            fy = load[a, 1] - d * velocity[a, 1]
            fz = load[a, 2] - d * velocity[a, 2]
{springs}
            slot = contact_slot[a]
            if slot >= 0:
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
        for a in range({update}):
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
"""

KERNEL_SPRINGS = """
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
"""

# One entry into lane {lane} (the old vector loop's arithmetic: fma(dz, dz, fma(dy, dy, dx·dx)),
# the energy fma(0.25·ext, k·ext, lane), the force fma(d, scale, lane)).
LANE_ENTRY = """
                b = neighbour[{e}]
                dx = exact_sub(position[b, 0], xa)
                dy = exact_sub(position[b, 1], ya)
                dz = exact_sub(position[b, 2], za)
                length = exact_sqrt(exact_fma(dz, dz, exact_fma(dy, dy, exact_mul(dx, dx))))
                ext = exact_sub(length, rest_length[{e}])
                kext = exact_mul(ext, stiffness[{e}])
                scale = exact_div(kext, length)
                w{lane} = exact_fma(exact_mul(ext, 0.25), kext, w{lane})
                x{lane} = exact_fma(dx, scale, x{lane})
                y{lane} = exact_fma(dy, scale, y{lane})
                z{lane} = exact_fma(dz, scale, z{lane})"""

LANES_SPRINGS = (
    """
            begin = offset[a]
            end = offset[a + 1]
            n = end - begin
            m = begin + (n & ~np.uint64(3) if n >= 4 else np.uint64(0))
            x0, x1, x2, x3 = fx, 0.0, 0.0, 0.0
            y0, y1, y2, y3 = fy, 0.0, 0.0, 0.0
            z0, z1, z2, z3 = fz, 0.0, 0.0, 0.0
            w0, w1, w2, w3 = 0.0, 0.0, 0.0, 0.0
            for e in range(begin, m, 4):"""
    + "".join(LANE_ENTRY.format(e=f"e + {j}", lane=j) for j in range(4))
    + """
            wr = 0.0
            if m > begin:
                fx = exact_add(exact_add(x0, x2), exact_add(x1, x3))
                fy = exact_add(exact_add(y0, y2), exact_add(y1, y3))
                fz = exact_add(exact_add(z0, z2), exact_add(z1, z3))
                wr = exact_add(exact_add(w0, w2), exact_add(w1, w3))
            xr, yr, zr = fx, fy, fz
            for e in range(m, end):"""
    + LANE_ENTRY.format(e="e", lane="r")
    + """
            fx, fy, fz, node_energy = xr, yr, zr, wr
"""
)

PAIRS_EVALUATE = """
            j0 = late_offset[a]
            late = late_offset[a + 1] - j0
            for j in range(late):
                b = late_b[j0 + j]
                dx = exact_sub(position[b, 0], xa)
                dy = exact_sub(position[b, 1], ya)
                dz = exact_sub(position[b, 2], za)
                length = exact_sqrt(exact_fma(dz, dz, exact_fma(dy, dy, exact_mul(dx, dx))))
                ext = exact_sub(length, late_rest[j0 + j])
                buffer_scale[j] = exact_div(exact_mul(ext, late_k[j0 + j]), length)
                buffer_ext[j] = ext
            for j in range(late):
                e = late_entry[j0 + j]
                r = late_rev[j0 + j]
                slot_scale[e] = buffer_scale[j]
                slot_ext[e] = buffer_ext[j]
                slot_scale[r] = buffer_scale[j]
                slot_ext[r] = buffer_ext[j]
"""

PAIRS_SUM = """
            node_energy = 0.0
            for e in range(offset[a], offset[a + 1]):
                b = neighbour[e]
                dx = position[b, 0] - xa
                dy = position[b, 1] - ya
                dz = position[b, 2] - za
                scale = slot_scale[e]
                ext = slot_ext[e]
                node_energy += exact_mul(ext, 0.25) * exact_mul(ext, stiffness[e])
                fx += scale * dx
                fy += scale * dy
                fz += scale * dz
"""

VARIANTS = {
    "copy": (KERNEL_SPRINGS, "count"),
    "lanes": (LANES_SPRINGS, "count"),
    "pairs": (PAIRS_EVALUATE + PAIRS_SUM, "count"),
    "sums_only": (PAIRS_SUM, "count"),
    "no_update": (KERNEL_SPRINGS, "0"),
}


@numba.njit(**{**_JIT, "cache": False})
def _root_and_divide(squares, numerators, out):
    for i in range(squares.size):
        out[i] = numerators[i] / np.sqrt(squares[i])


def divider_bound() -> float:
    """ns per element of :func:`_root_and_divide` (LLVM emits vsqrtpd and vdivpd for it)."""
    rng = np.random.default_rng(0)
    squares, numerators, out = rng.random(4096) + 1.0, rng.random(4096), np.empty(4096)
    _root_and_divide(squares, numerators, out)
    medians = []
    for _ in range(5):
        samples = []
        for _ in range(100):
            t = time.perf_counter()
            _root_and_divide(squares, numerators, out)
            samples.append(time.perf_counter() - t)
        medians.append(np.median(samples) / squares.size * 1e9)
    return float(min(medians))


def compile_variant(springs: str, update: str):
    scope = {"np": np, "stack_buffer": stack_buffer, "exact_add": exact_add,
             "exact_sub": exact_sub, "exact_mul": exact_mul, "exact_div": exact_div,
             "exact_fma": exact_fma, "exact_sqrt": exact_sqrt}  # fmt: skip
    exec(SOURCE.format(springs=springs, update=update), scope)
    return numba.njit(**{**_JIT, "cache": False})(scope["kernel"])


def pair_slots(region):
    """Each entry's other end's entry (``rev``, the dummy slot E for the halo), and per node
    its entries to later nodes and the halo (CSR), with their far end, rest length, stiffness."""
    count = region.order.size
    neighbour = region.neighbour.astype(np.int64)
    entries = neighbour.size
    rows = np.repeat(np.arange(count), np.diff(region.offset.astype(np.int64)))
    keys = rows * region.nodes.size + neighbour
    sorter = np.argsort(keys)
    rev = np.full(entries, entries, np.int64)
    inner = neighbour < count
    rev[inner] = sorter[np.searchsorted(keys, neighbour[inner] * region.nodes.size + rows[inner],
                                        sorter=sorter)]  # fmt: skip
    late = np.nonzero(neighbour > rows)[0]
    late_offset = np.zeros(count + 1, np.uint64)
    np.cumsum(np.bincount(rows[late], minlength=count), out=late_offset[1:])
    assert np.diff(late_offset).max() <= _BUFFER
    return (
        late_offset, late.astype(np.uint32), rev[late].astype(np.uint32),
        region.neighbour[late], region.rest_length[late], region.stiffness[late],
        np.zeros(entries + 1), np.zeros(entries + 1),
    )  # fmt: skip


def main() -> None:
    shape = (30, 15, 30)
    model = box_lattice(shape, neighbours=18)
    lift = np.array([0.0, 0.003, 0.0])
    sim = Simulation(model, depth=5)
    grabs = [lattice_node(shape, x, 14, z) for x, z in ((5, 5), (5, 24), (24, 5), (24, 24),
                                                          (15, 15))]  # fmt: skip
    drags = [sim.add_drag(n, model.node_rest_position[n] + lift) for n in grabs]
    for k in range(50):
        for d, n in zip(drags, grabs, strict=True):
            sim.move_drag(d, model.node_rest_position[n] + lift * (1 + 0.5 * np.sin(k / 10)))
        sim.advance_ticks(4, 1e-3)
    region = sim._packed
    contacts = sim.contacts.kernel()
    active = region.order.size
    start_position = sim.state.node_position[region.nodes]
    start_velocity = np.zeros_like(region.velocity)
    start_velocity[:active] = sim.state.node_velocity[region.order]
    common = (
        region.offset, region.neighbour, region.stiffness, region.rest_length,
        region.inverse_mass, region.mass, region.damping, region.rest_position,
        region.contact_slot, region.load, contacts.contact_force, contacts.contact_target,
        contacts.contact_stiffness, contacts.contact_damping,
    )  # fmt: skip
    slots = pair_slots(region)
    none = (np.zeros((0, 3), np.int32), 0.0, 1.0, 0.0, np.zeros(0, bool), np.zeros((0, 3)),
            np.empty(2), False, False, 0.0, np.zeros(0), 0.0, 0.0, *region.volume,
            region.volume_force)  # fmt: skip

    def kernel(position, velocity, force, energies):
        _packed_steps(*common, position, velocity, force, 1e-3, STEPS, math.inf, energies,
                      *none)  # fmt: skip

    def variant(fn):
        def run(position, velocity, force, energies):
            fn(*common, position, velocity, force, 1e-3, STEPS, math.inf, energies, *slots)

        return run

    def fresh():
        return (start_position.copy(), start_velocity.copy(), np.empty_like(region.force),
                np.empty(STEPS))  # fmt: skip

    runs = {"kernel": kernel} | {n: variant(compile_variant(*v)) for n, v in VARIANTS.items()}
    states = {name: fresh() for name in runs}
    for name, run in runs.items():
        run(*states[name])
    reference = states["kernel"]
    for name in VARIANTS:
        got = states[name]
        same = all(
            np.array_equal(a[:active].view(np.int64), b[:active].view(np.int64))
            for a, b in ((reference[0], got[0]), (reference[1], got[1]), (reference[3], got[3]))
        )
        print(f"{name}: {'the same doubles' if same else 'differs'}")
    times = {name: [] for name in runs}
    for _ in range(ROUNDS):
        for name, run in runs.items():
            state = states[name]
            state[0][...] = start_position
            state[1][...] = start_velocity
            t = time.thread_time()
            run(*state)
            times[name].append(time.thread_time() - t)
    base = np.array(times["kernel"])
    for name, samples in times.items():
        ns = np.array(samples) / STEPS / active * 1e9
        ratio = np.array(samples) / base
        print(f"{name}: {np.median(ns):.1f} ns [{ns.min():.1f}-{ns.max():.1f}], "
              f"ratio {np.median(ratio):.2f} [{ratio.min():.2f}-{ratio.max():.2f}]")  # fmt: skip
    print(f"square root and division, vectorised: {divider_bound():.2f} ns per element")


if __name__ == "__main__":
    main()
