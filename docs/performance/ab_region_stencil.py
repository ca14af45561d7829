"""Session 34's packed region step as a stencil, bit for bit (engine.md, issue 22 row 4).

The room region of ab_region_rsqrt.py (the paper box 30×15×30, 18 neighbours, five drags at
depth 5, ~2,900 active nodes, after 50 cycles; its harness): 20 steps a call of
tissue.region._packed_steps against a stencil form of the same step, alternating in one
process, thread CPU.

The stencil: the region and its halo laid out in their lattice bounding box, positions as three
arrays over its cells (structure of arrays); the region's nodes in lattice order, cut into runs
of consecutive nodes along z that share the same set of lattice neighbours, so that within a
run every neighbour is at one fixed cell offset per slot (contiguous loads, no index array) and
LLVM vectorises the run's loop across nodes, four nodes a vector.

The same doubles: the kernel's row loop is vectorised by LLVM four wide (engine.md, "What the
kernel compiles to"): entry j of a row's first multiple of four entries into lane j mod 4, lane
0 starting from the damping and body force, the lanes reduced as (l0 + l2) + (l1 + l3), the rest
of the row added in order; a row under four entries added in order from the start. Here each
node's entries are put into those slots (a lane's entries one after another, the remainder
after), a missing slot (a shorter row) holding a real neighbour with stiffness 0, whose terms
are exact zeros. The kernel is compiled with ``fastmath={"contract"}`` only: nothing reorders
the sums as written, and the same multiply-adds are fused as in the kernel (each expression is
written in the operand order of the kernel's optimised IR, which decides which product the
backend fuses). The energy is summed per node, then over the nodes in queue order, the kinetic
terms likewise, as the kernel's node loop does; the contacts (a handful of nodes) in a pass of
their own, with the kernel's arithmetic.

Variants: ``stencil``, each run's loop over its nodes (LLVM's vector loop, then its scalar
remainder); ``stencil4``, each run's loop over a multiple of four cells (the padding's lanes
discarded), so no node takes the scalar remainder. Bounds, their doubles wrong:
``bound_stencil4_neither`` and ``bound_kernel_neither``, |r| = r² and the division a
multiplication; ``bound_stencil4_no_force_loop``, the stencil without its force loop.

Prints whether positions, velocities and every step's energy are the kernel's doubles after 20
and after ``LONG`` steps, then the median ns per active node-step, its [min–max], and the
median per-round ratio to the kernel with its range:

    nice .venv/bin/python docs/performance/ab_region_stencil.py 40      # the room: depth 5
    nice .venv/bin/python docs/performance/ab_region_stencil.py 20 12   # deeper regions
"""

import math
import sys
import time
from pathlib import Path

import numba
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ab_region_pairs import (
    _BUFFER,
    KERNEL_SPRINGS,
    compile_variant,
    pair_slots,
    stack_buffer,
)
from ab_region_rsqrt import _DIVISION, _ROOT

from tissue import box_lattice, lattice_node
from tissue.lattice import lattice_offsets
from tissue.region import _packed_steps
from tissue.simulation import Simulation

ROUNDS = int(sys.argv[1]) if len(sys.argv) > 1 else 40
#: The drags' penetration depth (argv[2]; the room's is 5).
DEPTH = int(sys.argv[2]) if len(sys.argv) > 2 else 5
STEPS = 20
LONG = 2000
LANES = 4


@intrinsic
def fma(typingctx, a, b, c):
    """a·b + c rounded once (``llvm.fma.f64``): where the kernel's backend fused one of two
    products into the sum, the one it fused, whatever operand order the IR here ends in."""

    def codegen(context, builder, signature, args):
        double = ir.DoubleType()
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(double, [double] * 3), "llvm.fma.f64"
        )
        return builder.call(fn, args)

    return types.float64(types.float64, types.float64, types.float64), codegen


def stencil_layout(model, region, pad=False):
    """The region's stencil arrays (module docstring), or raise if a row is not the lattice's.

    Returns a dict: ``cell`` (K + H,) each packed node's cell; ``lattice`` (K,) the packed index
    of each region node in lattice order; ``queue`` (K,) the lattice-order index of each queue
    position; runs (``run_cell``, ``run_node``, ``run_length``, ``run_class``);
    ``class_offset`` (C, S) each class's cell offset per slot; ``stiffness``, ``rest_length``
    (S, K) per slot and node; ``depth``, ``remainder``: the slots' shape; ``box``: the cells'
    shape and ``low`` its lattice corner, ``margin`` the cells before it.

    With ``pad``, each run's loop covers a multiple of four cells (``run_span``), so that LLVM's
    vector loop covers it all: the cells past a run's end compute into the stack buffer and are
    not stored; the per-node arrays hold room for them (``node`` (K,): each lattice-order
    node's index there; stiffness 0), and the cells a margin either side."""
    nx, ny, nz = model.metadata["lattice_shape"]
    count = region.order.size
    coords = np.stack(np.unravel_index(region.nodes, (nx, ny, nz)), axis=1)
    low = coords.min(axis=0)
    box = coords.max(axis=0) - low + 1
    cell = np.ravel_multi_index((coords - low).T, box)
    half = lattice_offsets(model.metadata["neighbours"])
    directions = np.concatenate([half, -half])
    model_step = (directions[:, 0] * ny + directions[:, 1]) * nz + directions[:, 2]
    directions = directions[np.argsort(model_step)]
    model_step = np.sort(model_step)
    cell_step = (directions[:, 0] * box[1] + directions[:, 1]) * box[2] + directions[:, 2]
    lattice = np.argsort(region.order, kind="stable")
    rows = []
    for p in lattice:
        node = region.order[p]
        inside = np.all((coords[p] + directions >= 0) & (coords[p] + directions < (nx, ny, nz)),
                        axis=1)  # fmt: skip
        start, end = int(region.offset[p]), int(region.offset[p + 1])
        row = region.nodes[region.neighbour[start:end]]
        if not np.array_equal(row, node + model_step[inside]):
            raise ValueError(f"node {node}'s springs are not its lattice neighbours")
        rows.append((np.flatnonzero(inside), start))
    counts = np.array([r[0].size for r in rows])
    vector = np.where(counts >= LANES, counts & ~(LANES - 1), 0)
    depth = int(max(np.max(vector // LANES), np.max(np.where(counts < LANES, counts, 0))))
    remainder = int(np.max(np.where(counts >= LANES, counts - vector, 0)))
    slots = LANES * depth + remainder
    stiffness = np.zeros((slots, count))
    rest_length = np.ones((slots, count))
    keys = []
    for n, ((present, start), c, v) in enumerate(zip(rows, counts, vector, strict=True)):
        if c < LANES:
            slot_of = [LANES * d for d in range(c)]  # all in lane 0, in order
        else:
            slot_of = [LANES * (j // LANES) + j % LANES for j in range(v)]
            slot_of += [LANES * depth + r for r in range(c - v)]
        offsets = np.full(slots, cell_step[present[0]])  # a real neighbour, stiffness 0
        for j, s in enumerate(slot_of):
            offsets[s] = cell_step[present[j]]
            stiffness[s, n] = region.stiffness[start + j]
            rest_length[s, n] = region.rest_length[start + j]
        keys.append(tuple(offsets))
    classes = {key: i for i, key in enumerate(dict.fromkeys(keys))}
    node_class = np.array([classes[k] for k in keys])
    node_cell = cell[lattice]
    breaks = np.flatnonzero((np.diff(node_cell) != 1) | (np.diff(node_class) != 0)) + 1
    starts = np.concatenate([[0], breaks])
    lengths = np.diff(np.concatenate([starts, [count]]))
    assert lengths.max() <= _BUFFER, "a run longer than the stack buffers"
    spans = (lengths + LANES - 1) // LANES * LANES if pad else lengths
    run_node = np.concatenate([[0], np.cumsum(spans)[:-1]])
    node = np.repeat(run_node - starts, lengths) + np.arange(count)
    size = int(spans.sum())
    margin = int(np.abs(cell_step).max()) + LANES if pad else 0
    padded_stiffness = np.zeros((slots, size))
    padded_stiffness[:, node] = stiffness
    padded_rest = np.ones((slots, size))
    padded_rest[:, node] = rest_length
    queue = np.empty(count, np.int64)
    queue[lattice] = node
    cell = cell + margin
    node_cell = node_cell + margin
    return {
        "cell": cell, "lattice": lattice, "queue": queue.astype(np.uint64),
        "node_cell": node_cell.astype(np.uint64),
        # Unsigned, the offsets wrapping: numba wraps negative signed indices, which keeps
        # the loads from being plain loads (tissue.region).
        "run_cell": node_cell[starts].astype(np.uint64), "run_node": run_node.astype(np.uint64),
        "run_length": lengths.astype(np.uint64), "run_span": spans.astype(np.uint64),
        "node": node, "size": size, "margin": margin,
        "run_class": node_class[starts].astype(np.uint64),
        "class_offset": np.array(list(classes), np.int64).reshape(len(classes), slots).astype(
            np.uint64),
        "stiffness": padded_stiffness, "rest_length": padded_rest, "depth": depth,
        "remainder": remainder, "box": box, "low": low,
    }  # fmt: skip


ENTRY = """
                b = a + o{s}
                dx = px[b] - xa
                dy = py[b] - ya
                dz = pz[b] - za
                length = np.sqrt(fma(dz, dz, fma(dy, dy, dx * dx)))
                extension = length - rest_length[{s}, n]
                w = extension * stiffness[{s}, n]
                ae = extension * 0.25 * w + ae
                scale = w / length
                ax = scale * dx + ax
                ay = scale * dy + ay
                az = scale * dz + az"""

SOURCE = """
def stencil_steps(
    run_cell, run_node, run_length, run_span, run_class, class_offset, stiffness, rest_length,
    px, py, pz, vx, vy, vz, lx, ly, lz, damping, inverse_mass, mass, node_cell, queue, contact_node,
    contact_slot, contact_rest, contact_force, contact_target, contact_stiffness,
    contact_damping, fx, fy, fz, ne, half, zeros, dt, steps, energy_limit, energy_out,
):
    zero = zeros[0]
    count = queue.size
    bx = stack_buffer()
    by = stack_buffer()
    bz = stack_buffer()
    be = stack_buffer()
    for step in range(steps):
        for r in range(run_cell.size):
            c0 = run_cell[r]
            n0 = run_node[r]
            k = run_class[r]
{offsets}
            for i in range(run_span[r]):
                a = c0 + i
                n = n0 + i
                xa = px[a]
                ya = py[a]
                za = pz[a]
                d = damping[n]
                ax = lx[n] - vx[n] * d
                ay = ly[n] - vy[n] * d
                az = lz[n] - vz[n] * d
                ae = zero
{lane0}
                sx = ax
                sy = ay
                sz = az
                se = ae
                ax = zero
                ay = zero
                az = zero
                ae = zero
{lane2}
                sx = sx + ax
                sy = sy + ay
                sz = sz + az
                se = se + ae
                ax = zero
                ay = zero
                az = zero
                ae = zero
{lane1}
                tx = ax
                ty = ay
                tz = az
                te = ae
                ax = zero
                ay = zero
                az = zero
                ae = zero
{lane3}
                ax = sx + (tx + ax)
                ay = sy + (ty + ay)
                az = sz + (tz + az)
                ae = se + (te + ae)
{rest}
                bx[i] = ax
                by[i] = ay
                bz[i] = az
                be[i] = ae
            for i in range(run_length[r]):
                n = n0 + i
                fx[n] = bx[i]
                fy[n] = by[i]
                fz[n] = bz[i]
                ne[n] = be[i]
        for m in range(contact_node.size):
            n = contact_node[m]
            slot = contact_slot[m]
            a = node_cell[n]
            xa = px[a]
            ya = py[a]
            za = pz[a]
            kc = contact_stiffness[slot]
            cc = contact_damping[slot]
            gx = contact_target[slot, 0] - xa
            gy = contact_target[slot, 1] - ya
            gz = contact_target[slot, 2] - za
            qx = contact_force[slot, 0]
            qy = contact_force[slot, 1]
            qz = contact_force[slot, 2]
            ax = gx * kc + fx[n] + qx
            ay = gy * kc + fy[n] + qy
            az = gz * kc + fz[n] + qz
            h = inverse_mass[n] * dt
            if h != 0.0:
                scale = 1.0 / ((cc + kc * dt) * h + 1.0)
                back = (scale + -1.0) / h
                ax = fma(back, vx[n], scale * ax)
                ay = fma(back, vy[n], scale * ay)
                az = fma(back, vz[n], scale * az)
            fx[n] = ax
            fy[n] = ay
            fz[n] = az
            e = kc * 0.5 * fma(gz, gz, fma(gy, gy, gx * gx)) + ne[n]
            ne[n] = e - fma(
                za - contact_rest[m, 2], qz,
                fma(ya - contact_rest[m, 1], qy, (xa - contact_rest[m, 0]) * qx),
            )
        energy = 0.0
        for q in range(count):
            energy = energy + ne[queue[q]]
        for r in range(run_cell.size):
            c0 = run_cell[r]
            n0 = run_node[r]
            for i in range(run_length[r]):
                a = c0 + i
                n = n0 + i
                h = inverse_mass[n] * dt
                ux = fx[n] * h + vx[n]
                uy = fy[n] * h + vy[n]
                uz = fz[n] * h + vz[n]
                vx[n] = ux
                vy[n] = uy
                vz[n] = uz
                px[a] = ux * dt + px[a]
                py[a] = uy * dt + py[a]
                pz[a] = uz * dt + pz[a]
                half[n] = fma(uz, uz, fma(uy, uy, ux * ux)) * 0.5
        for q in range(count):
            n = queue[q]
            energy = half[n] * mass[n] + energy
        energy_out[step] = energy
        if not energy <= energy_limit:
            return step
    return steps
"""


def compile_stencil(depth: int, remainder: int, bound: bool = False):
    """The stencil kernel for slots of ``depth`` × four lanes and ``remainder``; with ``bound``,
    |r| = r² and the division a multiplication (its doubles wrong: what the rest costs)."""
    entry = ENTRY
    if bound:
        entry = entry.replace("np.sqrt(", "(").replace("w / length", "w * length")

    def lane(first):
        return "".join(entry.format(s=LANES * d + first) for d in range(depth))

    slots = LANES * depth + remainder
    source = SOURCE.format(
        offsets="\n".join(f"            o{s} = class_offset[k, {s}]" for s in range(slots)),
        lane0=lane(0), lane1=lane(1), lane2=lane(2), lane3=lane(3),
        rest="".join(entry.format(s=LANES * depth + r) for r in range(remainder)),
    )  # fmt: skip
    scope = {"np": np, "stack_buffer": stack_buffer, "fma": fma}
    exec(source, scope)
    flags = {"fastmath": {"contract"}, "error_model": "numpy", "boundscheck": False}
    return numba.njit(nogil=True, **flags)(scope["stencil_steps"])


def room_region(depth=DEPTH):
    """ab_region_rsqrt.room_region at ``depth``: the room's five drags after 50 cycles."""
    shape = (30, 15, 30)
    model = box_lattice(shape, neighbours=18)
    lift = np.array([0.0, 0.003, 0.0])
    sim = Simulation(model, depth=depth, whole_body_fraction=None)
    grabs = [lattice_node(shape, x, 14, z) for x, z in ((5, 5), (5, 24), (24, 5), (24, 24),
                                                          (15, 15))]  # fmt: skip
    drags = [sim.add_drag(n, model.node_rest_position[n] + lift) for n in grabs]
    for k in range(50):
        for d, n in zip(drags, grabs, strict=True):
            sim.move_drag(d, model.node_rest_position[n] + lift * (1 + 0.5 * np.sin(k / 10)))
        sim.advance_ticks(4, 1e-3)
    return model, sim


class Stencil:
    """The stencil step on one region (its layout, arrays and kernel), from a packed start."""

    def __init__(self, model, region, contacts, pad, bound=False):
        self.layout = layout = stencil_layout(model, region, pad)
        self.active = region.order.size
        lattice = layout["lattice"]
        node = layout["node"]

        def spread(values, fill=0.0):
            out = np.full(layout["size"], fill)
            out[node] = values
            return out

        box_cells = int(np.prod(layout["box"]))
        nx, ny, nz = model.metadata["lattice_shape"]
        grid = np.stack(np.unravel_index(np.arange(box_cells), tuple(layout["box"])), axis=1)
        rest = model.node_rest_position[np.ravel_multi_index((grid + layout["low"]).T,
                                                             (nx, ny, nz))]  # fmt: skip
        margin = layout["margin"]
        # Cells outside the box only feed the padding's discarded lanes: far and distinct.
        self.rest = 1e3 + np.arange(box_cells + 2 * margin, dtype=np.float64)[:, None] * (1, 2, 3)
        self.rest[margin : margin + box_cells] = rest
        contact = np.flatnonzero(region.contact_slot[lattice] >= 0)
        self.fixed = (
            layout["run_cell"],
            layout["run_node"],
            layout["run_length"],
            layout["run_span"],
            layout["run_class"],
            layout["class_offset"],
            layout["stiffness"],
            layout["rest_length"],
        )
        self.per_node = (
            spread(region.load[lattice, 0]), spread(region.load[lattice, 1]),
            spread(region.load[lattice, 2]), spread(region.damping[lattice]),
            spread(region.inverse_mass[lattice]), spread(region.mass[lattice]),
            spread(layout["node_cell"]).astype(np.uint64), layout["queue"],
            node[contact].astype(np.uint64), region.contact_slot[lattice][contact].astype(np.int64),
            np.ascontiguousarray(region.rest_position[lattice][contact]), contacts.contact_force,
            contacts.contact_target, contacts.contact_stiffness, contacts.contact_damping,
        )  # fmt: skip
        self.kernel = compile_stencil(layout["depth"], layout["remainder"], bound)
        self.spread = spread

    def state(self, position, velocity, steps):
        """The stencil's arrays from a packed ``position`` (K + H, 3) and ``velocity`` (K, 3)."""
        layout = self.layout
        cells = self.rest.copy()
        cells[layout["cell"]] = position
        v = velocity[layout["lattice"]]
        size = layout["size"]
        return (
            [np.ascontiguousarray(cells[:, c]) for c in range(3)]
            + [self.spread(v[:, c]) for c in range(3)]
            + [np.empty(size) for _ in range(5)] + [np.zeros(1), np.empty(steps)]
        )  # fmt: skip

    def run(self, state, dt, steps, limit=math.inf):
        px, py, pz, vx, vy, vz, fx, fy, fz, ne, half, zeros, energies = state
        return self.kernel(*self.fixed, px, py, pz, vx, vy, vz, *self.per_node, fx, fy, fz, ne,
                           half, zeros, dt, steps, limit, energies)  # fmt: skip

    def packed(self, state):
        """(positions (K, 3), velocities (K, 3)) in the region's queue order."""
        layout = self.layout
        position = np.stack(state[0:3], axis=1)[layout["cell"][: self.active]]
        velocity = np.empty((self.active, 3))
        velocity[layout["lattice"]] = np.stack(state[3:6], axis=1)[layout["node"]]
        return position, velocity


def main() -> None:
    model, sim = room_region()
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
    none = (np.zeros((0, 3), np.int32), 0.0, 1.0, 0.0, np.zeros(0, bool), np.zeros((0, 3)),
            np.empty(2), False, False, 0.0, np.zeros(0), 0.0, 0.0, *region.volume,
            region.volume_force)  # fmt: skip
    assert region.volume[3].size == 0, "the room has no volume term"

    def kernel(state, steps=STEPS):
        position, velocity, force, energies = state
        _packed_steps(*common, position, velocity, force, 1e-3, steps, math.inf, energies,
                      *none)  # fmt: skip

    def kernel_state(steps=STEPS):
        return [start_position.copy(), start_velocity.copy(), np.empty_like(region.force),
                np.empty(steps)]  # fmt: skip

    variants = {"stencil": Stencil(model, region, contacts, pad=False),
                "stencil4": Stencil(model, region, contacts, pad=True)}  # fmt: skip
    # Bounds, their doubles wrong: the stencil and the kernel with |r| = r² and no division,
    # and the stencil without its force loop (its runs' spans zero: the other passes' cost).
    no_force = Stencil(model, region, contacts, pad=True)
    no_force.fixed = (*no_force.fixed[:3], np.zeros_like(no_force.fixed[3]), *no_force.fixed[4:])
    bounds = {"bound_stencil4_neither": Stencil(model, region, contacts, pad=True, bound=True),
              "bound_kernel_neither": None, "bound_stencil4_no_force_loop": no_force}  # fmt: skip
    for name, st in variants.items():
        layout = st.layout
        print(f"{name}: active {active}, halo {region.nodes.size - active}, box "
              f"{tuple(int(b) for b in layout['box'])}, runs {layout['run_cell'].size} "
              f"(mean {active / layout['run_cell'].size:.1f} nodes, {layout['size']} lanes), "
              f"classes {layout['class_offset'].shape[0]}, slots {layout['depth']}x{LANES}"
              f"+{layout['remainder']}")  # fmt: skip
        for steps in (STEPS, LONG):
            k, s = kernel_state(steps), st.state(start_position, start_velocity, steps)
            kernel(k, steps)
            st.run(s, 1e-3, steps)
            position, velocity = st.packed(s)
            same = [
                np.array_equal(a.view(np.int64), b.view(np.int64))
                for a, b in ((position, k[0][:active]), (velocity, k[1][:active]), (s[-1], k[3]))
            ]
            gap = np.abs(position - k[0][:active]).max()
            print(f"  after {steps} steps, the kernel's doubles (positions, velocities, "
                  f"energies): {same}; largest position gap {gap:.2e} m")  # fmt: skip

    runs = {"kernel": (kernel, kernel_state)}
    neither = compile_variant(
        KERNEL_SPRINGS.replace(_ROOT, "length = dx * dx + dy * dy + dz * dz").replace(
            _DIVISION, "scale = k * extension * length"
        ),
        "count",
    )
    slots = pair_slots(region)

    def kernel_neither(state):
        position, velocity, force, energies = state
        neither(*common, position, velocity, force, 1e-3, STEPS, math.inf, energies, *slots)

    for name, st in {**variants, **bounds}.items():
        if st is None:
            runs[name] = (kernel_neither, kernel_state)
            continue
        runs[name] = (
            lambda state, st=st: st.run(state, 1e-3, STEPS),
            lambda st=st: st.state(start_position, start_velocity, STEPS),
        )
    times = {name: [] for name in runs}
    for run, fresh in runs.values():  # compiled before the rounds
        run(fresh())
    for _ in range(ROUNDS):
        for name, (run, fresh) in runs.items():
            state = fresh()
            t = time.thread_time()
            run(state)
            times[name].append(time.thread_time() - t)
    base = np.array(times["kernel"])
    for name, samples in times.items():
        ns = np.array(samples) / STEPS / active * 1e9
        ratio = np.array(samples) / base
        print(f"{name}: {np.median(ns):.1f} ns [{ns.min():.1f}-{ns.max():.1f}], "
              f"ratio {np.median(ratio):.2f} [{ratio.min():.2f}-{ratio.max():.2f}]")  # fmt: skip


if __name__ == "__main__":
    main()
