"""The guard: every batch of steps is checked against an energy budget (tissue.stability).

A batch that produces NaN, infinity or an energy blow-up is discarded (the active nodes are
restored from a copy) and redone up to the tick that failed; that tick is redone with twice as
many substeps, up to MAX_SUBSTEP_FACTOR, and past that with implicit Euler. A raised substep
factor is halved after RELAX_TICKS ticks accepted at it (and reset when the model, material or
contacts change), so one rejection does not keep the step small for good. Redoing exactly the
ticks before the failing one, and relaxing only on tick boundaries counted by the guard, keeps
the result independent of how the ticks were grouped into calls (Simulation.advance_ticks).
"""

from __future__ import annotations

import math

import numpy as np

from .band_kernels import run_banded_steps
from .forces import compute_forces, kinetic_energy
from .packed_batch import contact_scale_terms
from .report import StepReport
from .stability import EnergyBudget
from .steppers import BodyForceStepper, ImplicitStepper
from .tick_states import TickStatesCursor

#: Most substeps per step the guard tries before falling back to implicit Euler.
MAX_SUBSTEP_FACTOR = 16
#: Ticks accepted at a raised substep factor before the guard tries half as many substeps.
RELAX_TICKS = 50


class GuardedRun:
    """The guard's part of Simulation (a mixin: it reads the simulation's state, active set
    and stepper)."""

    _budget: EnergyBudget
    #: The contacts' scale terms of a budget the next packed batch resets, or None.
    _pending_budget: np.ndarray | None
    _energies: np.ndarray
    _scale_terms: np.ndarray  # the contacts' scale terms of the last reset (a reused buffer)
    _substep_factor: int
    _raised_ticks: int
    _keeping: TickStatesCursor
    _ticks: int

    def _run_guarded(self, ticks: int, steps: int, dt: float, report: StepReport) -> None:
        """``ticks`` ticks of ``steps`` steps of dt, as that many guarded ticks one by one
        would run them: a rejected batch is redone up to the tick that failed, which is then
        substepped on its own: the grouping of the ticks changes nothing."""
        time_before = self.state.time
        # The states kept inside this run's batches (tissue.tick_states), as ticks from its
        # start: the one at its end is the caller's, after the settle check.
        keeping = self._keeping
        first = keeping.next
        marks: list[int] = []
        if keeping.marks and self._keeps_in_batch():
            marks = keeping.within(self._ticks, ticks)
        passed = 0
        while ticks:
            factor = self._substep_factor
            span = ticks if factor == 1 else min(ticks, RELAX_TICKS - self._raised_ticks)
            per_tick = steps * factor
            # A transactional stepper leaves the state as it was when it stops: no copy.
            backup = None if getattr(self._stepper, "transactional", False) else self._backup()
            kept = self._kept_in(marks, first, passed, span, per_tick) if marks else None
            energy, done = self._run_batch(span * per_tick, dt / factor, kept)
            report.batches += 1
            if done == span * per_tick:
                report.energy = energy
                self._count_raised_ticks(span)
                ticks -= span
                passed += span
                continue
            if backup is not None:
                self._restore(backup)
            good = done // per_tick
            if good:  # the same steps from the same state: accepted again
                kept = self._kept_in(marks, first, passed, good, per_tick) if marks else None
                report.energy, _ = self._run_batch(good * per_tick, dt / factor, kept)
                report.batches += 1
                self._count_raised_ticks(good)
            self._substep_rejected_tick(steps, dt, report)
            ticks -= good + 1
            passed += good + 1
            if passed in marks:  # that tick ended outside a batch: its state is the live one
                keeping.tick_states.keep(first + marks.index(passed), self.state)
        self.state.time = time_before

    def _kept_in(self, marks: list[int], first: int, passed: int, span: int, per_tick: int):
        """The states a batch of ``span`` ticks from tick ``passed`` of the run keeps: (the
        steps after which, from the batch's start, the index of the first in the TickStates,
        its buffer), or None."""
        if not marks:
            return None
        inside = [(i, m) for i, m in enumerate(marks) if passed < m <= passed + span]
        if not inside:
            return None
        steps = np.array([(m - passed) * per_tick - 1 for _, m in inside], dtype=np.int64)
        return steps, first + inside[0][0], self._keeping.tick_states.buffer

    def _count_raised_ticks(self, accepted: int) -> None:
        """``accepted`` ticks passed at the current factor: halve a raised factor after
        RELAX_TICKS of them."""
        if self._substep_factor == 1:
            return
        self._raised_ticks += accepted
        if self._raised_ticks >= RELAX_TICKS:
            self._substep_factor //= 2
            self._raised_ticks = 0

    def _substep_rejected_tick(self, steps: int, dt: float, report: StepReport) -> None:
        """One tick whose batch at the current substep factor was rejected: double the factor
        until it is accepted, past MAX_SUBSTEP_FACTOR fall back to implicit Euler."""
        backup = self._backup()
        while True:
            report.rejected += 1
            factor = self._substep_factor
            if factor >= MAX_SUBSTEP_FACTOR:
                report.fell_back = True
                report.energy = self._run_implicit(steps, dt)
                if not self._budget.accepts(report.energy):
                    # Even implicit Euler could not bring it back (a state already excited by
                    # earlier accepted steps): hold the region where it was, at rest, rather
                    # than let the blow-up out.
                    self._restore(backup)
                    self.state.node_velocity[self._order] = 0.0
                    report.held = True
                return
            factor *= 2
            self._substep_factor = factor
            self._raised_ticks = 0
            energy, done = self._run_batch(steps * factor, dt / factor)
            report.batches += 1
            if done == steps * factor:
                report.energy = energy
                return
            self._restore(backup)

    def _run_batch(self, steps: int, dt: float, kept=None) -> tuple[float, int]:
        """``steps`` steps of dt on the active set by the chosen stepper; returns the last
        step's energy and the steps done before the guard's limit stopped it. ``kept``: the
        states the batch keeps (:meth:`_kept_in`; a stepper that ``keeps_states``)."""
        energies = self._energies
        if energies.size < steps:
            energies = self._energies = np.empty(steps)
        terms, self._pending_budget = self._pending_budget, None
        contacts = self.contacts.kernel()
        stepper, state = self._stepper, self.state
        if terms is not None:  # the budget reset from this batch's start, in the same call
            budget, guarded = self._budget, self.guard
            if kept is None:
                done = stepper.run_resetting(
                    state, contacts, dt, steps, budget, terms, guarded, energies
                )
            else:
                done = stepper.run_resetting(
                    state, contacts, dt, steps, budget, terms, guarded, energies, kept
                )
        else:
            limit = self._budget.limit() if self.guard else math.inf
            if kept is None:
                done = stepper.run(state, contacts, dt, steps, limit, energies)
            else:
                done = stepper.run(state, contacts, dt, steps, limit, energies, kept)
        return (float(energies[done - 1]) if done else math.nan), done

    def _run_implicit(self, steps: int, dt: float) -> float:
        energies = np.empty(steps)
        stepper = ImplicitStepper(self.model, self._order, self._springs)
        if self._body_force is not None:  # the loads may date from the last budget
            stepper = BodyForceStepper(stepper, self._apply_body_force)
        stepper.run(self.state, self.contacts.kernel(), dt, steps, math.inf, energies)
        return float(energies[-1])

    def _backup(self):
        nodes = self._order
        if self._banded:  # the whole body: plain copies beat gathering every free node
            return (
                None,
                self.state.node_position.copy(),
                self.state.node_velocity.copy(),
                self.state.spring_relaxation_force[self._springs].copy(),
            )
        return (
            nodes,
            self.state.node_position[nodes].copy(),
            self.state.node_velocity[nodes].copy(),
            self.state.spring_relaxation_force[self._springs].copy(),
        )

    def _restore(self, backup) -> None:
        nodes, position, velocity, relaxation = backup
        if nodes is None:
            nodes = slice(None)
        self.state.node_position[nodes] = position
        self.state.node_velocity[nodes] = velocity
        self.state.spring_relaxation_force[self._springs] = relaxation

    def _reset_budget(self) -> None:
        if not self._order.size:
            self._budget.reset(None)
            return
        if getattr(self._stepper, "transactional", False) and self._body_force is None:
            # The packed batch sums the energy itself (tissue.packed_batch): only the contacts'
            # terms here, the budget set by the next batch.
            self._pending_budget = self._contact_scale_terms()
            return
        nodes = self._order
        contacts = self.contacts.kernel()
        kinetic = kinetic_energy(nodes, self.state.node_velocity, self._kernel)
        if self._banded:
            # A banded step of dt = 0 leaves the state as it is and returns its energy, faster
            # than compute_forces on the whole body (docs/performance/engine.md).
            run_banded_steps(
                self.model, self.state, contacts, 0.0, 1, math.inf, self._energy_one,
                self._band_scratch_for(),
            )  # fmt: skip
            energy = float(self._energy_one[0])
        else:
            potential = compute_forces(
                nodes,
                self.state.node_position,
                self.state.node_velocity,
                self.state.spring_relaxation_force,
                self._kernel,
                contacts,
                not self.model.is_elastic,
                self._force_scratch,
            )
            energy = float(potential + kinetic)
        scale = abs(energy) + float(kinetic)
        for term in self._contact_scale_terms().tolist():
            scale += term
        if self._body_force is not None:
            load = self.contacts.node_load[nodes]
            local_stiffness = np.maximum(self._rows[0][nodes] / 2.0, 1e-12)
            scale += 10.0 * float(np.sum(np.sum(load * load, axis=1) / local_stiffness))
        self._budget.reset(energy, scale)

    def _contact_scale_terms(self) -> np.ndarray:
        """Each contact's share of the budget's energy scale, J, in the contacts' order: a
        push's 10·|F|²/k_local, a drag's k_c·|target − x|² (a view of a buffer the next reset
        overwrites: one compiled call, no per-tick allocation, docs/performance/engine.md)."""
        count = len(self.contacts)
        terms = self._scale_terms
        if terms.size < count:
            terms = self._scale_terms = np.empty(2 * count)
        kernel = self.contacts.kernel()
        contact_scale_terms(
            kernel.contact_node, kernel.contact_force, kernel.contact_target,
            kernel.contact_stiffness, self.state.node_position, self._rows[0], count, terms,
        )  # fmt: skip
        return terms[:count]
