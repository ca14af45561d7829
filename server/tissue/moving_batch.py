"""A call's whole-body batches with the drags moved between them, as one compiled call (#22).

A room's physics call applies its users' drags between its ticks (rooms.core.RoomCore.
step_physics), and each drag is a load change: the advance was split there, and every part paid the
Python of Simulation.advance_ticks, the guard and the banded stepper, several parts a send period
(docs/decisions/moving-batch.md). :func:`moving_batch` runs the parts in one call instead: for each,
the drags' targets written into the contacts' arrays, the contacts' budget terms, the banded batch
(tissue.band_kernels.banded_batch, the budget's energies from its first step), the guard's new limit
and the check of every step against it; the same steps, energies and limits as the split advance.
Compiled without fastmath, stated (not inherited: numba gives a callee that leaves it unset its
caller's flags), so the limit's arithmetic is EnergyBudget.reset's as Python does it and
contact_scale_terms is the one the guard calls; the batch keeps its own fastmath. A part the guard
rejects stops the call: the caller puts the call's start back and takes the split path, whose guard
substeps it (tissue.simulation.Simulation.advance_moving; where it applies, and why:
docs/decisions/moving-batch.md).
"""

from __future__ import annotations

import bisect
import math
from typing import TYPE_CHECKING

import numba
import numpy as np

from .band_plan import planned_batch
from .depth import FixedDepth
from .errors import InvalidArgumentError
from .lifecycle import WHOLE_BODY_SETTLE_CHECK_INTERVAL
from .packed_batch import contact_scale_terms
from .report import StepReport
from .steppers import NO_KEPT, BandedStepper

if TYPE_CHECKING:
    from .simulation import Simulation

_PLAIN = {"cache": True, "error_model": "numpy", "boundscheck": False, "nogil": True,
          "fastmath": False}  # fmt: skip


@numba.njit(**_PLAIN)
def moving_batch(
    plan, position, velocity, dt, part_steps, move_bounds, move_slots, move_targets,
    first_resets, first_terms, first_limit, guarded, growth, floor, row_stiffness, count,
    terms, energies, start, kept_bounds, kept_steps, kept, call_backup, out,
):  # fmt: skip
    """The parts of a call, each ``part_steps[p]`` steps of dt (s) on the whole body by
    ``plan`` (tissue.band_plan.BandPlan), in place; returns whether every step was accepted.

    Before part p > 0 its drags, rows ``move_bounds[p - 1]:move_bounds[p]`` of ``move_slots``
    (contact slots) and ``move_targets`` (m), are written into the plan's contact targets, and
    the guard's budget is reset from that part's start: the ``count`` contacts' scale terms
    into ``terms``, the start's energies from its first step. Part 0 resets it with
    ``first_terms`` when they are given (size ``count``; else it runs against ``first_limit``).
    ``guarded`` False: no step is rejected. The state kept after local step ``kept_steps[k]``
    of part p, k in ``kept_bounds[p]:kept_bounds[p + 1]``, goes into ``kept[k]``
    (tissue.tick_states). ``out``: (the last limit, the last step's energy). Rejected: the
    state is the call's start again (``call_backup``, (2, N, 3)); the contact targets are the
    caller's to put back.
    """
    flat_position = position.reshape(-1)
    flat_velocity = velocity.reshape(-1)
    saved_position = call_backup[0].reshape(-1)
    saved_velocity = call_backup[1].reshape(-1)
    for j in range(flat_position.size):
        saved_position[j] = flat_position[j]
        saved_velocity[j] = flat_velocity[j]
    targets = plan.contacts.contact_target
    no_start = start[:0]
    limit = first_limit
    last = math.nan
    accepted = True
    for part in range(part_steps.size):
        steps = part_steps[part]
        resetting = part > 0 or first_resets
        if part > 0:
            for m in range(move_bounds[part - 1], move_bounds[part]):
                slot = move_slots[m]
                for axis in range(3):
                    targets[slot, axis] = move_targets[m, axis]
            contact = plan.contacts
            contact_scale_terms(
                contact.contact_node, contact.contact_force, targets, contact.contact_stiffness,
                position, row_stiffness, count, terms,
            )  # fmt: skip
        a, b = kept_bounds[part], kept_bounds[part + 1]
        batch_limit = math.inf if resetting or not guarded else limit
        done = planned_batch(
            plan, position, velocity, dt, steps, energies, batch_limit,
            start if resetting else no_start, kept_steps[a:b], a, kept,
        )  # fmt: skip
        if done < steps:
            accepted = False
            break
        if resetting:
            # EnergyBudget.reset after tissue.steppers.BandedStepper.run_resetting, in order.
            energy = start[0] + 0.5 * start[1]
            scale = abs(energy) + start[2]
            for t in range(count):
                scale += first_terms[t] if part == 0 else terms[t]
            limit = energy + growth * max(0.0, scale) + floor
            if guarded:
                for step in range(steps):
                    if not energies[step] <= limit:
                        accepted = False
                        break
            if not accepted:
                break
        last = energies[steps - 1]
    if not accepted:
        for j in range(flat_position.size):
            flat_position[j] = saved_position[j]
            flat_velocity[j] = saved_velocity[j]
    out[0] = limit
    out[1] = last
    return accepted


def advance_moving(
    sim: Simulation, ticks: int, tick_s: float, steps: int, moves, keep
) -> StepReport | None:
    """Simulation.advance_moving (see it) of ``steps`` substeps a tick; None, with nothing
    changed that the split advance would not change first, where this path does not apply or
    the guard rejected a step."""
    if not moves or not _applies(sim):
        return None
    offsets = [int(offset) for offset, _, _ in moves]
    if offsets[0] < 1 or offsets[-1] >= ticks or offsets != sorted(offsets):
        raise InvalidArgumentError("moves", offsets, f"ticks in order within (0, {ticks})")
    contacts = sim.contacts
    if any(contacts.get(contact).target is None for _, contact, _ in moves):
        return None
    sim._use_tick_clock(tick_s)
    sim._prepare_batch()  # the first batch's, as advance_ticks does it
    first_terms, sim._pending_budget = sim._pending_budget, None
    # The call's parts, its moves and its kept states as the kernel's index arrays: Python
    # lists and one array each (numpy's small operations cost more than the lists here).
    bounds = sorted(set(offsets))
    starts = [0, *bounds]
    ends = [*bounds, ticks]
    part_steps = [(end - begin) * steps for begin, end in zip(starts, ends, strict=True)]
    move_bounds = [0] + [bisect.bisect_right(offsets, bound) for bound in bounds]
    slots = [contacts.slot(contact) for _, contact, _ in moves]
    kept_offsets = keep.offsets if keep is not None else []
    if kept_offsets and (kept_offsets[0] < 1 or kept_offsets[-1] > ticks):
        raise InvalidArgumentError("keep", kept_offsets, f"ticks of this call, 1 to {ticks}")
    part_of = [bisect.bisect_left(starts, offset) - 1 for offset in kept_offsets]
    kept_steps = [(o - starts[p]) * steps - 1 for o, p in zip(kept_offsets, part_of, strict=True)]
    kept_bounds = [bisect.bisect_left(part_of, part) for part in range(len(starts) + 1)]
    scratch = sim._moving_scratch(max(part_steps))
    targets = np.array([target for _, _, target in moves], dtype=np.float64).reshape(-1, 3)
    stepper = sim._stepper
    kernel = contacts.kernel()
    out = scratch.out
    accepted = moving_batch(
        stepper.plan_for(kernel), sim.state.node_position, sim.state.node_velocity,
        tick_s / steps, np.array(part_steps, np.int64), np.array(move_bounds, np.int64),
        np.array(slots, np.int64), targets, first_terms is not None,
        first_terms if first_terms is not None else scratch.terms[:0], sim._budget.limit(),
        sim.guard, sim._budget.growth, sim._budget.floor, sim._rows[0], len(contacts),
        scratch.terms, sim._energies, scratch.start, np.array(kept_bounds, np.int64),
        np.array(kept_steps, np.int64), keep.buffer if keep is not None else NO_KEPT[2],
        scratch.backup, out,
    )  # fmt: skip
    if not accepted:
        for slot, (_, contact, _) in zip(slots, moves, strict=True):
            kernel.contact_target[slot] = contacts.get(contact).target
        sim._pending_budget = first_terms
        return None
    for (_, contact, _), target in zip(moves, targets, strict=True):
        contacts.moved_in_kernel(contact, target.copy())
    sim._load_seen = contacts.load_version
    sim._budget.set_limit(float(out[0]))
    report = StepReport(dt=tick_s / steps)
    report.batches = len(part_steps) + _settle_checks(sim, ticks, bounds)
    sim._ticks += ticks
    sim.state.time = sim._tick_time(sim._ticks)
    sim.total_steps += ticks * steps
    if keep is not None:
        for index, offset in enumerate(kept_offsets):
            keep.states[index].time = sim._tick_time(sim._ticks - ticks + offset)
    report.steps = ticks * steps
    report.energy = float(out[1])
    report.active_nodes = int(sim._order.size)
    report.regions = sim._region_count()
    report.substep_factor = sim._substep_factor
    return report


def _applies(sim: Simulation) -> bool:
    """Whether a call of sim's may take this path: the whole body banded, at the guard's
    first substep factor, no body force, fixed depths, and no settle check that could let
    nodes go (none lingering, or the queue alone over the whole-body fraction)."""
    sim._refresh_topology()
    if not (sim._banded and type(sim._stepper) is BandedStepper and sim._order.size):
        return False
    if sim._body_force is not None or sim._substep_factor != 1:
        return False
    if not isinstance(sim.depth_policy, FixedDepth):
        return False
    if not sim._lingering_count():
        return True
    fraction = sim.whole_body_fraction
    return fraction is not None and sim._queue.order.size >= fraction * sim.model.free_nodes.size


def _settle_checks(sim: Simulation, ticks: int, bounds: list[int]) -> int:
    """The settle checks of the call's ticks (tissue.schedule: at the first tick at or past
    each due time), which let nothing go here (_applies); returns those that split a part."""
    if not sim._lingering_count():
        return 0
    base, tick_s, inside = sim._ticks, float(sim._tick_s or 0.0), 0
    ends = {*bounds, ticks}
    tick = 1
    while True:
        due = sim._next_settle_check
        # The first tick at or past ``due``: from its estimate, then exactly by _tick_time.
        tick = max(tick, math.ceil((due - sim._tick_origin) / tick_s) - base)
        while tick > 1 and sim._tick_time(base + tick - 1) >= due:
            tick -= 1
        while tick <= ticks and sim._tick_time(base + tick) < due:
            tick += 1
        if tick > ticks:
            return inside
        time = sim._tick_time(base + tick)
        sim._next_settle_check = time + WHOLE_BODY_SETTLE_CHECK_INTERVAL
        inside += tick not in ends
        tick += 1


class MovingScratch:
    """The buffers a call reuses: the contacts' terms, the start's energies, the call's
    backup (2, N, 3) and the result, made once per body (no per-call allocation)."""

    def __init__(self, node_count: int, contacts: int) -> None:
        self.node_count = node_count
        self.terms = np.empty(max(8, 2 * contacts))
        self.start = np.empty(3)
        self.backup = np.empty((2, node_count, 3))
        self.out = np.empty(2)
