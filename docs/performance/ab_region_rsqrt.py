"""Session 34's packed-step variants that change the doubles (engine.md, issue 22 row 4).

The room region of ab_region_pairs.py (the paper box 30×15×30, 18 neighbours, five drags at
depth 5, ~2,900 active nodes, after 50 cycles); 20 steps a call of tissue.region._packed_steps
against variants of its spring loop, alternating in one process (that script's harness and
kernel source). Each variant replaces the square root and the division by 1/|r| from a
single-precision estimate (``np.float32(1) / np.sqrt(np.float32(r²))``, which LLVM lowers to
``vrsqrtps`` and a single-precision Newton step under the kernels' fastmath) refined in double:

* ``copy``: the kernel's own loop (the harness's check: the same doubles);
* ``rsqrt2``: two Newton steps in double, as tissue.band_kernels does; |r| = r²·(1/|r|),
  s = k·(|r| − L)·(1/|r|);
* ``rsqrt1``: one Newton step;
* ``rsqrt0``: none (the estimate alone: a bound on the cost, its precision single);
* ``pardiv``: the square root and a division k/r² side by side instead of one after the other,
  s = (|r| − L)·|r|·(k/r²) (the chain shorter by a division, one more rounding);
* ``once``: each spring evaluated once, from its end earlier in queue order (or its region end,
  for a spring to the halo): a node's later springs in one vectorised loop, their scale kept in
  a stack buffer and each force subtracted from the other end's row of a scratch (N, 3), which
  that node adds to its own sums and clears when its turn comes (a spring's two forces are
  exact negatives; the energy counts an inner spring ½·k·ext² once, a halo spring ¼ as before).

Then bounds, whose doubles are wrong (what a part of the loop costs in place):

* ``nodiv``: the kernel with its division a multiplication;
* ``nosqrt``: with |r| = r² (no square root);
* ``neither``: both;
* ``once_no_scatter``: ``once`` without its scatter to the other ends;
* ``gather_only``: the row loop only gathers the neighbours' positions and sums the differences;
* ``empty``: no row loop (the per-node work and the velocity pass).

Prints, per variant and bound: the median ns per active node-step, its [min–max], the median
per-round ratio to the kernel and its range; then the precision: the largest relative error of
1/|r| over the region's springs (against 1/np.sqrt in double), and after ``LONG`` steps from
the same state the largest position difference from the kernel's, over the largest
displacement from rest (the drags held where they are), and the last step's energy against
the kernel's.

    nice .venv/bin/python docs/performance/ab_region_rsqrt.py 40

``--dump DIR`` instead writes the region's arrays for docs/performance/region_gather.c.
"""

import math
import sys
import time
from pathlib import Path

import numba
import numpy as np

DUMP = sys.argv[2] if len(sys.argv) > 2 and sys.argv[1] == "--dump" else None
if DUMP is not None:
    del sys.argv[1:]  # ab_region_pairs reads its rounds from argv[1] when imported
sys.path.insert(0, str(Path(__file__).resolve().parent))
from ab_region_pairs import KERNEL_SPRINGS, compile_variant, pair_slots  # noqa: E402

from tissue import box_lattice, lattice_node  # noqa: E402
from tissue.forces import _JIT  # noqa: E402
from tissue.region import _packed_steps  # noqa: E402
from tissue.simulation import Simulation  # noqa: E402

ROUNDS = int(sys.argv[1]) if len(sys.argv) > 1 and DUMP is None else 40
STEPS = 20
LONG = 2000

ROOT_LOOP = """
            node_energy = 0.0
            for e in range(offset[a], offset[a + 1]):
                b = neighbour[e]
                dx = position[b, 0] - xa
                dy = position[b, 1] - ya
                dz = position[b, 2] - za
                squared = dx * dx + dy * dy + dz * dz
                inverse = np.float64(np.float32(1.0) / np.sqrt(np.float32(squared)))
{newton}
                k = stiffness[e]
                extension = squared * inverse - rest_length[e]
                node_energy += 0.25 * k * extension * extension
                scale = k * extension * inverse
                fx += scale * dx
                fy += scale * dy
                fz += scale * dz
"""
NEWTON = "                inverse = inverse * (1.5 - 0.5 * squared * inverse * inverse)\n"

PARALLEL_DIVISION = """
            node_energy = 0.0
            for e in range(offset[a], offset[a + 1]):
                b = neighbour[e]
                dx = position[b, 0] - xa
                dy = position[b, 1] - ya
                dz = position[b, 2] - za
                squared = dx * dx + dy * dy + dz * dz
                length = np.sqrt(squared)
                k = stiffness[e]
                q = k / squared
                extension = length - rest_length[e]
                node_energy += 0.25 * k * extension * extension
                scale = extension * length * q
                fx += scale * dx
                fy += scale * dy
                fz += scale * dz
"""
GATHER_ONLY = """
            node_energy = 0.0
            for e in range(offset[a], offset[a + 1]):
                b = neighbour[e]
                fx += position[b, 0] - xa
                fy += position[b, 1] - ya
                fz += position[b, 2] - za
"""
# The scratch of the other ends' forces is the harness's zeroed slot_scale, read flat (3b + c).
SPRINGS_ONCE = """
            fx += slot_scale[3 * a]
            fy += slot_scale[3 * a + 1]
            fz += slot_scale[3 * a + 2]
            slot_scale[3 * a] = 0.0
            slot_scale[3 * a + 1] = 0.0
            slot_scale[3 * a + 2] = 0.0
            node_energy = 0.0
            j0 = late_offset[a]
            late = late_offset[a + 1] - j0
            for j in range(late):
                b = late_b[j0 + j]
                dx = position[b, 0] - xa
                dy = position[b, 1] - ya
                dz = position[b, 2] - za
                length = np.sqrt(dx * dx + dy * dy + dz * dz)
                k = late_k[j0 + j]
                extension = length - late_rest[j0 + j]
                weight = 0.5 if b < count else 0.25
                node_energy += weight * k * extension * extension
                scale = k * extension / length
                buffer_scale[j] = scale
                fx += scale * dx
                fy += scale * dy
                fz += scale * dz
"""
ONCE_SCATTER = """
            for j in range(late):
                b = late_b[j0 + j]
                if b < count:
                    scale = buffer_scale[j]
                    slot_scale[3 * b] -= scale * (position[b, 0] - xa)
                    slot_scale[3 * b + 1] -= scale * (position[b, 1] - ya)
                    slot_scale[3 * b + 2] -= scale * (position[b, 2] - za)
"""
_ROOT = "length = np.sqrt(dx * dx + dy * dy + dz * dz)"
_DIVISION = "scale = k * extension / length"
VARIANTS = {
    "copy": KERNEL_SPRINGS,
    "rsqrt2": ROOT_LOOP.format(newton=NEWTON * 2),
    "rsqrt1": ROOT_LOOP.format(newton=NEWTON),
    "rsqrt0": ROOT_LOOP.format(newton=""),
    "pardiv": PARALLEL_DIVISION,
    "once": SPRINGS_ONCE + ONCE_SCATTER,
    "once_no_scatter": SPRINGS_ONCE,
    "nodiv": KERNEL_SPRINGS.replace(_DIVISION, "scale = k * extension * length"),
    "nosqrt": KERNEL_SPRINGS.replace(_ROOT, "length = dx * dx + dy * dy + dz * dz"),
    "neither": KERNEL_SPRINGS.replace(_ROOT, "length = dx * dx + dy * dy + dz * dz").replace(
        _DIVISION, "scale = k * extension * length"
    ),
    "gather_only": GATHER_ONLY,
    "empty": "\n            node_energy = 0.0\n",
}
assert all(v != KERNEL_SPRINGS for n, v in VARIANTS.items() if n != "copy")


def _inverse_kernel(newton: int):
    @numba.njit(**{**_JIT, "cache": False})
    def inverse(squared, out):
        for i in range(squared.size):
            r2 = squared[i]
            y = np.float64(np.float32(1.0) / np.sqrt(np.float32(r2)))
            for _ in range(newton):
                y = y * (1.5 - 0.5 * r2 * y * y)
            out[i] = y

    return inverse


def room_region():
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
    return model, sim


def dump(sim, folder: str) -> None:
    """The region's CSR rows and positions as raw arrays, and their sizes in meta.txt."""
    region = sim._packed
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    position = np.ascontiguousarray(sim.state.node_position[region.nodes])
    (out / "meta.txt").write_text(
        f"{region.order.size} {position.shape[0]} {region.neighbour.size}\n"
    )
    region.offset.astype(np.uint64).tofile(out / "offset.bin")
    region.neighbour.astype(np.uint32).tofile(out / "neighbour.bin")
    region.stiffness.tofile(out / "stiffness.bin")
    region.rest_length.tofile(out / "rest_length.bin")
    position.tofile(out / "position.bin")


def main() -> None:
    model, sim = room_region()
    if DUMP is not None:
        dump(sim, DUMP)
        return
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

    def kernel(position, velocity, force, energies, steps=STEPS):
        _packed_steps(*common, position, velocity, force, 1e-3, steps, math.inf, energies,
                      *none)  # fmt: skip

    def variant(fn):
        def run(position, velocity, force, energies, steps=STEPS):
            fn(*common, position, velocity, force, 1e-3, steps, math.inf, energies, *slots)

        return run

    def fresh(steps=STEPS):
        return (start_position.copy(), start_velocity.copy(), np.empty_like(region.force),
                np.empty(steps))  # fmt: skip

    runs = {"kernel": kernel}
    for name, springs in VARIANTS.items():
        runs[name] = variant(compile_variant(springs, "count"))
    states = {name: fresh() for name in runs}
    for name, run in runs.items():
        run(*states[name])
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

    rows = np.repeat(np.arange(active), np.diff(region.offset.astype(np.int64)))
    d = start_position[region.neighbour] - start_position[rows]
    squared = np.einsum("ij,ij->i", d, d)
    exact = 1.0 / np.sqrt(squared)
    got = np.empty_like(squared)
    for newton in (0, 1, 2):
        _inverse_kernel(newton)(squared, got)
        error = np.abs(got / exact - 1.0).max()
        print(f"1/|r| with {newton} Newton steps: largest relative error {error:.2e}")

    rest = model.node_rest_position[region.nodes[:active]]
    long_states = {name: fresh(LONG) for name in runs}
    for name, run in runs.items():
        run(*long_states[name], steps=LONG)
    reference = long_states["kernel"][0][:active]
    peak = np.linalg.norm(reference - rest, axis=1).max()
    for name in runs:
        position = long_states[name][0][:active]
        same = np.array_equal(position.view(np.int64), reference.view(np.int64))
        gap = np.linalg.norm(position - reference, axis=1).max()
        energy = long_states[name][3][-1] / long_states["kernel"][3][-1] - 1.0
        print(f"{name} after {LONG} steps: {'the same doubles' if same else 'differs'}, "
              f"largest position gap {gap:.2e} m = {gap / peak:.2e} of the peak displacement "
              f"{peak:.2e} m; last step energy relative gap {energy:.1e}")  # fmt: skip


if __name__ == "__main__":
    main()
