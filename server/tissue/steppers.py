"""The stepping paths behind one interface, :class:`Stepper`, chosen once per active set.

Every path takes ``steps`` steps of dt (s) on the active nodes of a State, in place, and has
the contract of tissue.integrators.sweep_in_place: ``energies[s]`` is step s's energy (J) and
the return value is the number of steps done before one's energy was above ``limit`` or not
finite. :func:`choose_stepper` picks the path when the active set changes (Simulation):

* :class:`BandedStepper`: the whole body of a lattice, by the vectorised bands (tissue.bands);
* :class:`PackedStepper`: a region of an elastic body, packed (tissue.region), with an
  enclosed volume's pressure inside the batch when the region can hold it;
* :class:`SweepStepper`: symplectic Euler over the model's arrays, all nodes at once or in
  queue order (the paper's sweep), viscoelastic models included (tissue.integrators);
* :class:`IntegratorStepper`: any integrator of tissue.integrators.INTEGRATORS, one call a step.

:class:`BodyForceStepper` wraps any of them to evaluate a body force before every step, and
:class:`ImplicitStepper` is the guard's fallback (tissue.guard).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

import numpy as np

from .band_kernels import restore_state
from .band_plan import BandPlan, planned_batch
from .bands import spring_bands
from .forces import KernelContacts, kernel_model
from .implicit import implicit_euler_step
from .integrators import INTEGRATORS, incident_springs
from .model import Model, State
from .pressure import EnclosedVolume
from .region import PackedRegion, PressurePlan
from .sweep import sweep_in_place


class Stepper(Protocol):
    def run(
        self,
        state: State,
        contacts: KernelContacts,
        dt: float,
        steps: int,
        limit: float,
        energies: np.ndarray,
    ) -> int:
        """``steps`` steps of dt on ``state`` in place; see the module docstring."""
        ...


class BandedStepper:
    """The whole body by tissue.band_kernels (a lattice whose bands hold every spring), with
    ``scratch`` of SpringBands.scratch_shape. Transactional, as PackedStepper: a batch is one
    compiled call (tissue.band_kernels.banded_batch, its arrays unboxed as one tissue.band_plan.
    BandPlan) that keeps its own copy of the state and
    puts it back when a step is rejected; :meth:`run_resetting` takes the start state's
    energies for the guard's new budget in the same call."""

    transactional = True
    #: Keeps the states a TickStates wants inside the batch (``kept``, tissue.guard._kept_in).
    keeps_states = True

    def __init__(self, model: Model, order: np.ndarray, scratch: np.ndarray) -> None:
        self.kernel = kernel_model(model)
        self.bands = spring_bands(model).kernel_arrays()
        self.order = order
        self.scratch = scratch
        self.backup = np.empty((2, model.node_count, 3))
        self.start = np.empty(3)  # the start state's energies, J (banded_batch)
        # Its arrays in one structref, for the contacts' arrays it was made with (band_plan).
        self._plan: BandPlan | None = None
        self._plan_contacts: KernelContacts | None = None

    def run(self, state, contacts, dt, steps, limit, energies, kept=None) -> int:
        return self._batch(state, contacts, dt, steps, limit, energies, _NO_START, kept)

    def run_resetting(
        self, state, contacts, dt, steps, budget, terms, guarded, energies, kept=None
    ) -> int:
        """:meth:`run` after ``budget`` is reset from the start state with the contacts' scale
        ``terms`` (tissue.guard's arithmetic, in its order); its new limit applies when
        ``guarded``: the steps run against no limit, and the batch stops, state put back, at
        the first whose energy the new limit rejects (the same steps, the same energies; a
        state kept after it is kept again when its step is redone)."""
        done = self._batch(state, contacts, dt, steps, math.inf, energies, self.start, kept)
        potential, twice_kinetic, kinetic = self.start.tolist()
        energy = potential + 0.5 * twice_kinetic  # as the banded step of dt = 0 returned it
        scale = abs(energy) + kinetic
        for term in terms.tolist():
            scale += term
        budget.reset(energy, scale)
        if guarded:
            limit = budget.limit()
            for step in range(done):
                if not energies[step] <= limit:
                    restore_state(self.backup, state.node_position, state.node_velocity)
                    return step
        return done

    def plan_for(self, contacts: KernelContacts) -> BandPlan:
        """The plan of this stepper's arrays with ``contacts`` (made again only when the
        contacts' arrays are rebuilt: a contact came or went)."""
        if contacts is not self._plan_contacts or self._plan is None:
            self._plan = BandPlan(
                self.kernel, contacts, self.bands, self.scratch, self.backup, self.order
            )
            self._plan_contacts = contacts
        return self._plan

    def _batch(self, state, contacts, dt, steps, limit, energies, start, kept) -> int:
        kept_steps, first_kept, kept_states = NO_KEPT if kept is None else kept
        return int(planned_batch(
            self.plan_for(contacts), state.node_position, state.node_velocity, dt, steps,
            energies, limit, start, kept_steps, first_kept, kept_states,
        ))  # fmt: skip


class PackedStepper:
    """A region of an elastic body on its packed arrays (tissue.region). Transactional: a
    stopped batch leaves the state as it was, so the guard keeps no copy (tissue.guard); and
    :meth:`run_resetting` resets the guard's budget in the same compiled call."""

    transactional = True

    def __init__(self, region: PackedRegion, pressure: PressurePlan | None = None) -> None:
        self.region = region
        self.pressure = pressure

    def run(self, state, contacts, dt, steps, limit, energies) -> int:
        return self.region.run(
            state.node_position, state.node_velocity, contacts, dt, steps, limit, energies,
            pressure=self.pressure,
        )  # fmt: skip

    def run_resetting(self, state, contacts, dt, steps, budget, terms, guarded, energies) -> int:
        """:meth:`run` after ``budget`` is reset from the start state with the contacts' scale
        ``terms`` (tissue.guard); its new limit applies when ``guarded``."""
        return self.region.run(
            state.node_position, state.node_velocity, contacts, dt, steps, math.inf, energies,
            pressure=self.pressure, budget=budget, budget_terms=terms, apply_budget=guarded,
        )  # fmt: skip


class SweepStepper:
    """Symplectic Euler over the model's arrays (tissue.integrators.sweep_in_place)."""

    def __init__(self, model: Model, order, springs, *, ordered: bool) -> None:
        self.kernel = kernel_model(model)
        self.general = not model.is_elastic
        self.order = order
        self.springs = springs
        self.ordered = ordered
        self.lengths = np.empty(model.spring_count)
        self.forces = np.empty((model.node_count, 3))

    def run(self, state, contacts, dt, steps, limit, energies) -> int:
        return sweep_in_place(
            self.order, state.node_position, state.node_velocity, state.spring_relaxation_force,
            self.kernel, contacts, self.general, dt, steps, self.springs, self.lengths, limit,
            energies, ordered=self.ordered, force_scratch=self.forces,
        )  # fmt: skip


class IntegratorStepper:
    """An integrator of the common signature (tissue.integrators), one call per step, between
    ``state`` and a scratch State; ``guard`` False keeps going past the limit."""

    def __init__(self, model: Model, integrator: str, order, springs, *, guard: bool) -> None:
        self.model = model
        self.integrate = INTEGRATORS[integrator]
        self.order = order
        self.springs = springs
        self.guard = guard
        self.scratch = State.at_rest(model)

    def run(self, state, contacts, dt, steps, limit, energies) -> int:
        current, other = _pair(state, self.scratch, self.order)
        done = steps
        for step in range(steps):
            energy = self.integrate(
                self.model, current, other, contacts, dt, self.order, springs=self.springs
            )
            energies[step] = energy
            current, other = other, current
            if self.guard and not (math.isfinite(energy) and energy <= limit):
                done = step
                break
        _settle_into(state, current, self.order)
        return done


class ImplicitStepper:
    """Implicit Euler (tissue.implicit), the guard's fallback; a step whose energy is not
    finite holds the nodes still instead."""

    def __init__(self, model: Model, order, springs) -> None:
        self.model = model
        self.order = order
        # Every spring touching the nodes: the system matrix is built from these, so with none
        # (an elastic body keeps no spring list) the step would not be implicit at all.
        self.springs = springs if springs.size else incident_springs(model, order)
        self.scratch = State.at_rest(model)

    def run(self, state, contacts, dt, steps, limit, energies) -> int:
        current, other = _pair(state, self.scratch, self.order)
        nodes = self.order
        for step in range(steps):
            energies[step] = implicit_euler_step(
                self.model, current, other, contacts, dt, nodes, springs=self.springs
            )
            if not math.isfinite(energies[step]):
                other.node_position[nodes] = current.node_position[nodes]
                other.node_velocity[nodes] = 0.0
            current, other = other, current
        _settle_into(state, current, self.order)
        return steps


class BodyForceStepper:
    """``inner`` one step at a time, ``apply_body_force()`` before each (a body force held
    constant over several steps, a stiff one such as tissue.pressure's lags into instability)."""

    def __init__(self, inner: Stepper, apply_body_force: Callable[[], None]) -> None:
        self.inner = inner
        self.apply_body_force = apply_body_force

    def run(self, state, contacts, dt, steps, limit, energies) -> int:
        for step in range(steps):
            self.apply_body_force()
            if self.inner.run(state, contacts, dt, 1, limit, energies[step : step + 1]) < 1:
                return step
        return steps


def _pair(state: State, scratch: State, nodes) -> tuple[State, State]:
    scratch.node_position[nodes] = state.node_position[nodes]
    scratch.node_velocity[nodes] = state.node_velocity[nodes]
    scratch.spring_relaxation_force[...] = state.spring_relaxation_force
    return state, scratch


def _settle_into(state: State, latest: State, nodes) -> None:
    if latest is not state:
        state.node_position[nodes] = latest.node_position[nodes]
        state.node_velocity[nodes] = latest.node_velocity[nodes]
        state.spring_relaxation_force[...] = latest.spring_relaxation_force


def choose_stepper(
    model: Model,
    order: np.ndarray,
    springs: np.ndarray,
    contacts: KernelContacts,
    *,
    banded_scratch: np.ndarray | None,
    integrator: str,
    ordered: bool,
    guard: bool,
    body_force: Callable | None,
    apply_body_force: Callable[[], None],
) -> Stepper:
    """The path for the active nodes ``order`` (module docstring): banded when given its
    scratch (the whole body of a complete lattice), else packed for an elastic body stepped
    all together by symplectic Euler, else the sweep, else the integrator; wrapped to evaluate
    ``body_force`` between steps unless the packed batch evaluates it (an enclosed volume)."""
    symplectic = integrator == "symplectic_euler"
    stepper: Stepper
    if banded_scratch is not None:
        stepper = BandedStepper(model, order, banded_scratch)
    elif symplectic and model.is_elastic and not ordered:
        region = PackedRegion(model, order, contacts)
        plan = region.pressure_plan(body_force) if isinstance(body_force, EnclosedVolume) else None
        stepper = PackedStepper(region, plan)
        if plan is not None:
            return stepper
    elif symplectic:
        stepper = SweepStepper(model, order, springs, ordered=ordered)
    else:
        stepper = IntegratorStepper(model, integrator, order, springs, guard=guard)
    return stepper if body_force is None else BodyForceStepper(stepper, apply_body_force)


_NO_START = np.zeros(0)
#: No states kept in a banded batch (its kept steps, first index, buffer: tissue.tick_states).
NO_KEPT = (np.zeros(0, np.int64), 0, np.zeros((0, 2, 0, 3)))
