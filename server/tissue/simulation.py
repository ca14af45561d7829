"""A running tissue: the force propagation model with its region lifecycle and its guard.

:class:`Simulation` owns one model, one state and the live contacts, and advances time. It is
what a room drives: add, move and remove contacts; ``advance_ticks(ticks, tick_s)``; read
positions, reaction forces and ``state_hash()``.

Methods (``method=``):
* ``"propagation"`` (default, the paper's): only the nodes within the penetration depth of some
  contact are simulated, swept in queue order (tissue.propagation, tissue.integrators).
* ``"full"``: every free node, every step (the reference, and for scenes that need it).

Time. A room advances by whole ticks (:meth:`Simulation.advance_ticks`), bit for bit the same
however the ticks are grouped into calls; studies advance by a duration or a number of steps.
The region lifecycle (which nodes are simulated, and by which stepper) is tissue.lifecycle's,
the guard against blow-ups tissue.guard's, the stepping paths tissue.steppers', the states a
call keeps at chosen ticks tissue.tick_states'.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from .contacts import Contact, Contacts
from .depth import DepthPolicy, FixedDepth
from .errors import InvalidArgumentError, check_positive
from .forces import compute_forces, kernel_model, no_contacts
from .guard import MAX_SUBSTEP_FACTOR, GuardedRun
from .integrators import INTEGRATORS
from .lifecycle import (
    SETTLE_CHECK_INTERVAL,
    WHOLE_BODY_FRACTION,
    RegionLifecycle,
)
from .materials import Material
from .model import Model, State
from .moving_batch import MovingScratch, advance_moving
from .propagation import Propagation, PropagationSearch
from .region import PackedRegion
from .report import StepReport, add_report
from .schedule import DEPTH_UPDATE_TICKS, TickSchedule
from .stability import SAFETY, EnergyBudget, NodeBounds, node_bounds, stable_time_step
from .statehash import state_hash
from .steppers import BodyForceStepper, PackedStepper
from .tick_states import TickStates, TickStatesCursor

__all__ = [
    "DEFAULT_DEPTH",
    "MAX_SUBSTEP_FACTOR",
    "SETTLE_CHECK_INTERVAL",
    "WHOLE_BODY_FRACTION",
    "Simulation",
    "StepReport",
]

METHODS = ("propagation", "full")
#: Default penetration depth n, in springs (the paper's Fig. 6 depth-10 case: 891 nodes).
DEFAULT_DEPTH = 10
#: Default settle tolerances: 10 µm (far below a screen pixel on an organ) and 0.1 mm/s.
SETTLE_DISPLACEMENT = 1e-5
SETTLE_VELOCITY = 1e-4
#: Most steps one advance() call may take (a named limit: 1 s of simulated time at 10 kHz).
MAX_STEPS_PER_CALL = 10_000
#: Most steps one run_steps() call may take (benchmarks time long batches of small regions).
MAX_RUN_STEPS = 1_000_000
#: What the simulation holds of its model (:meth:`Simulation._set_model` and the stable step's
#: cache), and the topology seen, which a new model resets: what :meth:`Simulation.keep_model`
#: puts back.
_MODEL_PARTS = ("model", "_kernel", "_rows", "_search", "_force_scratch", "_substep_factor",
                "_raised_ticks", "_topology_seen", "_stable_dt_key", "_stable_dt")  # fmt: skip


class Simulation(TickSchedule, RegionLifecycle, GuardedRun):
    """One tissue model in motion; see the module docstring.

    Args:
        model: the body.
        method: "propagation" (default) or "full".
        integrator: "symplectic_euler" (default), "explicit_euler", "velocity_verlet" or
            "implicit_euler".
        ordered: with "propagation" and symplectic Euler, sweep the nodes one by one in queue
            order (the paper's update, docs/design.md §1) instead of all together. Off by default:
            measured here, the ordered sweep needs a 10× smaller step and damps more slowly
            (tissue.integrators.sweep_in_place, tissue.stability).
        depth: an int (fixed penetration depth n) or a DepthPolicy (e.g. tissue.depth.
            AdaptiveDepth); contacts can also carry their own depth.
        max_dt: s. Largest step to take; default the model's stable step (tissue.stability).
        settle_displacement: m. settle_velocity: m/s. Tolerances of the region lifecycle.
        guard: whether to check every batch (on by default; off only for benchmarks of the
            bare kernel).
        whole_body_fraction: share of the free nodes above which the regions give way to the
            whole body (WHOLE_BODY_FRACTION); None keeps the paper's regions at any size (the
            Fig. 6 benchmark, studies of the region itself).
        bounds: :func:`tissue.stability.node_bounds` of ``model``, if its caller computed it
            elsewhere (a room's builder process: seconds for a 64³ lattice); None computes it.
    """

    def __init__(
        self,
        model: Model,
        *,
        method: str = "propagation",
        integrator: str = "symplectic_euler",
        ordered: bool = False,
        depth: int | DepthPolicy = DEFAULT_DEPTH,
        max_dt: float | None = None,
        settle_displacement: float = SETTLE_DISPLACEMENT,
        settle_velocity: float = SETTLE_VELOCITY,
        guard: bool = True,
        whole_body_fraction: float | None = WHOLE_BODY_FRACTION,
        bounds: NodeBounds | None = None,
    ) -> None:
        if method not in METHODS:
            raise InvalidArgumentError("method", method, " or ".join(METHODS))
        if integrator not in INTEGRATORS:
            raise InvalidArgumentError("integrator", integrator, ", ".join(INTEGRATORS))
        self.method = method
        self.integrator = integrator
        self.ordered = bool(ordered)
        self.depth_policy = _as_policy(depth)
        self._max_dt = None if max_dt is None else check_positive("max_dt", max_dt)
        self.settle_displacement = check_positive("settle_displacement", settle_displacement)
        self.settle_velocity = check_positive("settle_velocity", settle_velocity)
        self.guard = bool(guard)
        self.whole_body_fraction = (
            None if whole_body_fraction is None
            else check_positive("whole_body_fraction", whole_body_fraction)
        )  # fmt: skip
        self._budget = EnergyBudget()
        self._pending_budget: np.ndarray | None = None
        self._energies = np.empty(16)  # the batches' step energies (tissue.guard)
        self._scale_terms = np.empty(8)  # the contacts' budget terms (tissue.guard)
        self._stable_dt_key: tuple | None = None
        self._stable_dt = math.inf
        self._set_model(model, bounds)
        self.state = State.at_rest(model)
        self.contacts = Contacts(model)
        self._active = np.zeros(model.node_count, dtype=bool)
        self._last_depth = np.zeros(model.node_count, np.int32)
        self._queue: Propagation = self._search.search(np.zeros(0, np.int32), np.zeros(0))
        self._order = np.zeros(0, np.int32)
        self._banded = False  # the active set is the whole body, stepped by tissue.bands
        self._band_scratch: np.ndarray | None = None
        self._energy_one = np.empty(1)
        self._stepper = None
        self._region_count_cache: int | None = None
        self._next_settle_check = 0.0
        self._tick_s: float | None = None  # None: the time accumulates (advance, step)
        self._tick_origin = 0.0
        self._ticks = 0
        self._springs = np.zeros(0, np.int32)
        self._topology_seen = -1
        self._load_seen = -1
        self._substep_factor = 1
        self._raised_ticks = 0
        self._depths: dict[int, int] = {}
        self._body_force: Callable[[np.ndarray], np.ndarray] | None = None
        self._body_force_seen = False
        self.total_steps = 0
        #: The states the running advance_ticks call keeps, and which of its ticks (tissue.
        #: tick_states).
        self._keeping = TickStatesCursor()
        self._moving: MovingScratch | None = None  # advance_moving's buffers

    # --- contacts -------------------------------------------------------------------------------

    def add_push(self, node, force, *, depth=None) -> int:
        """Push ``node`` with a constant ``force`` (N); returns the contact id."""
        return self.contacts.add_push(node, force, depth=depth)

    def add_drag(self, node, target, *, stiffness=None, damping=None, depth=None) -> int:
        """Couple ``node`` to a tool at ``target`` (m); returns the contact id."""
        return self.contacts.add_drag(
            node, target, stiffness=stiffness, damping=damping, depth=depth
        )

    def move_drag(self, contact_id: int, target) -> None:
        """Move a drag's tool to ``target``, m."""
        self.contacts.move(contact_id, target)

    def set_force(self, contact_id: int, force) -> None:
        """Change a push's force, N."""
        self.contacts.set_force(contact_id, force)

    def remove_contact(self, contact_id: int) -> Contact:
        """End a contact. Its region lives on until it has settled (module docstring)."""
        return self.contacts.remove(contact_id)

    def reaction_force(self, contact_id: int, state: State | None = None) -> np.ndarray:
        """(3,) float64, N: the force the tissue exerts on the tool of ``contact_id``, in
        ``state`` (default the current one; one kept at a tick, tissue.tick_states).

        A drag: k_c·(x − target) + c_c·v. A push: the tissue's internal force on the node
        (springs and damping), which tends to −F at rest.
        """
        state = self.state if state is None else state
        contact = self.contacts.get(contact_id)
        node = contact.node
        if contact.target is not None:
            # numpy's k·(x − target) + c·v on floats: the same operations in the same order
            # (the same doubles), without its four temporaries (a room reads five each send).
            px, py, pz = state.node_position[node].tolist()
            vx, vy, vz = state.node_velocity[node].tolist()
            tx, ty, tz = contact.target.tolist()
            k, c = contact.stiffness, contact.damping
            fx, fy = k * (px - tx) + c * vx, k * (py - ty) + c * vy
            return np.array((fx, fy, k * (pz - tz) + c * vz))
        force = np.zeros_like(state.node_position)
        compute_forces(
            np.array([node], np.int32),
            state.node_position,
            state.node_velocity,
            state.spring_relaxation_force,
            self._kernel,
            no_contacts(self.model.node_count),
            not self.model.is_elastic,
            force,
        )
        return force[node].copy()

    def set_body_force(self, body_force: Callable[[np.ndarray], np.ndarray] | None) -> None:
        """Add ``body_force(node_position (N, 3) m) -> (N, 3) N`` to every node's force.

        Evaluated before every step, so it should be fast, e.g. a
        hollow organ's tissue.pressure.EnclosedVolume. None removes it.
        """
        self._body_force = body_force
        self._body_force_seen = False
        if self._stepper is not None:
            self._choose_stepper()
        if body_force is None:
            self.contacts.node_load[...] = 0.0
            self.contacts.load_version += 1

    def _apply_body_force(self) -> None:
        if self._body_force is None:
            return
        load = np.asarray(self._body_force(self.state.node_position), dtype=np.float64)
        if load.shape != self.state.node_position.shape or not np.all(np.isfinite(load)):
            raise InvalidArgumentError(
                "body_force", getattr(load, "shape", None), "finite forces of shape (N, 3), N"
            )
        self.contacts.node_load[...] = load
        if not self._body_force_seen:
            # The first evaluation is a load change for the guard's budget; later ones are the
            # body force following the motion, within the budget's scale (see _reset_budget).
            self._body_force_seen = True
            self.contacts.load_version += 1

    # --- settings -------------------------------------------------------------------------------

    def set_material(
        self, material: Material, prepared: tuple[Model, NodeBounds] | None = None
    ) -> None:
        """Change the springs' material at the next step; positions and contacts are kept.
        ``prepared``: ``apply_material(self.model, material)`` and its node bounds, computed
        beforehand (on another thread: rooms.material_changes)."""
        from .builder import apply_material

        if prepared is None:
            self._set_model(apply_material(self.model, material))
        else:
            self._set_model(*prepared)
        self.contacts.model = self.model
        self._topology_seen = -1

    def _set_model(self, model: Model, bounds: NodeBounds | None = None) -> None:
        if bounds is not None and not all(len(row) == model.node_count for row in bounds):
            raise InvalidArgumentError("bounds", "rows of another model", "node_bounds(model)")
        self.model = model
        self._kernel = kernel_model(model)
        self._rows = node_bounds(model) if bounds is None else bounds
        self._search = PropagationSearch(model)
        self._force_scratch = np.empty((model.node_count, 3))
        self._substep_factor = 1
        self._raised_ticks = 0

    def keep_model(self) -> Callable[[], None]:
        """A function that puts back the model in use now and all the simulation made of it
        (kernel, node bounds, search, stable step, the guard's substep factor, the topology
        seen), to undo :meth:`set_material` before the next step with nothing made again: a
        room's material refused by its step-rate check (rooms.handlers)."""
        kept = {name: getattr(self, name) for name in _MODEL_PARTS}
        contacts = self.contacts

        def restore() -> None:
            for name, value in kept.items():
                setattr(self, name, value)
            contacts.model = self.model

        return restore

    def set_depth_policy(self, depth: int | DepthPolicy) -> None:
        """Choose every contact's depth with ``depth`` from the next step on (contacts that
        carry their own depth keep it)."""
        self.depth_policy = _as_policy(depth)
        self._depths = {}
        self._topology_seen = -1

    def reset(self) -> None:
        """Back to the rest state, with no contacts."""
        self.contacts.clear()
        rest = State.at_rest(self.model)
        self.state.assign(rest)
        self._active[:] = False
        self._last_depth[:] = 0
        self._depths = {}
        self._queue = self._search.search(np.zeros(0, np.int32), np.zeros(0))
        self._order = np.zeros(0, np.int32)
        self._springs = np.zeros(0, np.int32)
        self._topology_seen = -1
        self._substep_factor = 1
        self._raised_ticks = 0
        self._pending_budget = None
        self._banded = False
        self._stepper = None
        self._region_count_cache = None
        self._next_settle_check = self.state.time  # the clock went back with the state
        self._tick_s = None  # the next advance_ticks starts its clock at the rest state's time
        self._tick_origin = self.state.time
        self._ticks = 0

    @property
    def max_dt(self) -> float:
        """Largest step the simulation takes, s: max_dt if given, else the stable step.

        Recomputed only when contacts are added or removed (their couplings change the bound).
        """
        key = (self.contacts.topology_version, id(self.model))
        if self._stable_dt_key != key:
            self._stable_dt_key = key
            self._stable_dt = stable_time_step(
                self.model,
                self.contacts.kernel(),
                self._sweep_method(),
                SAFETY,
                self._rows,
            )
        return self._stable_dt if self._max_dt is None else min(self._max_dt, self._stable_dt)

    def _sweep_method(self) -> str:
        """The stability bound's name for how this simulation integrates."""
        if self.method == "propagation" and self.integrator == "symplectic_euler" and self.ordered:
            return "propagation"
        return self.integrator

    # --- what is simulated ----------------------------------------------------------------------

    @property
    def active_nodes(self) -> np.ndarray:
        """(K,) int32: the nodes being simulated, in update order."""
        self._refresh_topology()
        return self._order

    @property
    def active_node_count(self) -> int:
        return int(self.active_nodes.size)

    @property
    def propagation(self) -> Propagation:
        """The current contacts' propagation queue (without lingering nodes)."""
        self._refresh_topology()
        return self._queue

    @property
    def is_settled(self) -> bool:
        """True when nothing is simulated: no contacts and every node back at rest."""
        return self.active_node_count == 0

    def contact_depth(self, contact_id: int) -> int:
        """The penetration depth the contact's region currently has, in springs."""
        self._refresh_topology()
        self.contacts.get(contact_id)
        return self._depths[contact_id]

    def state_hash(self) -> str:
        """A blake2b digest (16 bytes, hex) of everything that influences the simulation's
        future (tissue.statehash): equal digests, equal steps from here on."""
        return state_hash(self)

    # --- time -----------------------------------------------------------------------------------

    def advance_ticks(
        self, ticks: int, tick_s: float, keep: TickStates | None = None
    ) -> StepReport:
        """Advance by ``ticks`` ticks of ``tick_s`` s each: the room's way to advance.

        Each tick is ``ceil(tick_s / max_dt)`` equal substeps. The result is bit for bit that of
        ``ticks`` calls of ``advance_ticks(1, tick_s)``, however the ticks are grouped: the time
        is the tick count times ``tick_s``, and everything done between batches (settle checks,
        adaptive depths, the guard's budget and retries) falls on tick boundaries. Consecutive
        ticks with nothing due between them run as one batch of steps. ``keep``: the state
        after each of its ``offsets`` (ticks of this call, at most ``ticks``) is kept in it
        (tissue.tick_states), which changes nothing of the steps.
        """
        if isinstance(ticks, bool) or not isinstance(ticks, int | np.integer) or ticks < 1:
            raise InvalidArgumentError("ticks", ticks, "a positive integer")
        ticks = int(ticks)
        tick_s = check_positive("tick_s", tick_s)
        if self._substeps("tick_s", tick_s) * ticks > MAX_STEPS_PER_CALL:
            raise InvalidArgumentError(
                "ticks", ticks, f"at most {MAX_STEPS_PER_CALL} steps of {self.max_dt:.3g} s"
            )
        self._use_tick_clock(tick_s)
        keeping = self._keeping
        if keep is not None:
            keeping.start(keep, self.model.node_count, self._ticks, ticks)
        total = StepReport()
        left = ticks
        try:
            while left:
                if self._ticks % DEPTH_UPDATE_TICKS == 0:
                    self._update_adaptive_depths()
                self._prepare_batch()
                steps = self._substeps("tick_s", tick_s)
                span = self._ticks_without_checks(left)
                due = keeping.due()
                if due is not None and not self._keeps_in_batch():
                    span = min(span, due - self._ticks)
                part = self._run_ticks(span, steps, tick_s / steps)
                if span == ticks:  # one batch: its report is the call's
                    total = part
                else:
                    add_report(total, part)
                left -= span
                if keeping.marks:
                    keeping.through(self._ticks, self.state, self._tick_time)
        finally:
            keeping.stop()
        return total

    def advance_moving(
        self,
        ticks: int,
        tick_s: float,
        moves: Sequence[tuple[int, int, tuple[float, float, float]]],
        keep: TickStates | None = None,
    ) -> StepReport | None:
        """:meth:`advance_ticks` with drags moved between its ticks, as one compiled call
        (tissue.moving_batch): ``moves``, (tick from the call's start, inside it; the drag's
        contact; its target, m) in tick order, each applied after that tick as :meth:`move_drag`
        between two calls would, bit for bit. None where that path does not apply (a region,
        a body force, a raised substep factor, adaptive depths, a settle check that may let
        nodes go) or the guard rejected a step: then nothing was advanced or moved, and the
        caller splits the advance at the moves."""
        if isinstance(ticks, bool) or not isinstance(ticks, int | np.integer) or ticks < 1:
            raise InvalidArgumentError("ticks", ticks, "a positive integer")
        tick_s = check_positive("tick_s", tick_s)
        steps = self._substeps("tick_s", tick_s)
        if steps * int(ticks) > MAX_STEPS_PER_CALL:
            return None
        return advance_moving(self, int(ticks), tick_s, steps, moves, keep)

    def _moving_scratch(self, most_steps: int) -> MovingScratch:
        """The buffers of :meth:`advance_moving`, and step energies for ``most_steps``."""
        if self._energies.size < most_steps:
            self._energies = np.empty(most_steps)
        scratch = self._moving
        count = len(self.contacts)
        if (
            scratch is None
            or scratch.node_count != self.model.node_count
            or (scratch.terms.size < count)
        ):
            scratch = self._moving = MovingScratch(self.model.node_count, count)
        return scratch

    def _keeps_in_batch(self) -> bool:
        """Whether the stepper keeps the states inside its batches (else a batch ends at each)."""
        return getattr(self._stepper, "keeps_states", False) and bool(self._order.size)

    def step(self, dt: float) -> StepReport:
        """Advance by dt (s): one step, or equal substeps no longer than :attr:`max_dt`.

        A step above the computed stable step is split before it is taken, not after it has
        gone wrong: an unstable mode can grow for several steps while the energy is still
        within the guard's budget (measured at 4× the stable step), so the guard is the net
        under the bound, not a replacement for it.
        """
        dt = check_positive("dt", dt)
        steps = self._substeps("dt", dt)
        return self._run(steps, dt / steps)

    def advance(self, duration: float) -> StepReport:
        """Advance by ``duration`` (s) in equal steps no longer than :attr:`max_dt`.

        The time accumulates in floating point: a room advances by :meth:`advance_ticks`.
        """
        duration = check_positive("duration", duration)
        steps = self._substeps("duration", duration)
        return self._run(steps, duration / steps)

    def run_steps(self, steps: int, dt: float) -> StepReport:
        """Exactly ``steps`` steps of ``dt`` s, not split by :attr:`max_dt` (the guard still
        substeps a batch it rejects): for benchmarks of the kernels and studies of the step."""
        if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
            raise InvalidArgumentError("steps", steps, "a positive integer")
        if steps > MAX_RUN_STEPS:
            raise InvalidArgumentError("steps", steps, f"at most {MAX_RUN_STEPS}")
        return self._run(int(steps), check_positive("dt", dt))

    def _substeps(self, argument: str, duration: float) -> int:
        self._refresh_topology()
        steps = max(1, math.ceil(duration / self.max_dt - 1e-9))
        if steps > MAX_STEPS_PER_CALL:
            raise InvalidArgumentError(
                argument,
                duration,
                f"at most {MAX_STEPS_PER_CALL} steps of {self.max_dt:.3g} s per call",
            )
        return steps

    def _run(self, steps: int, dt: float) -> StepReport:
        """One call of advance/step/run_steps: ``steps`` steps of dt (s) as one tick, the time
        accumulated in floating point."""
        self._tick_s = None
        self._update_adaptive_depths()
        self._prepare_batch()
        return self._run_ticks(1, steps, dt)

    @property
    def _packed(self) -> PackedRegion | None:
        """The packed region the active set is stepped on, if it is (tissue.region)."""
        stepper = self._stepper
        stepper = stepper.inner if isinstance(stepper, BodyForceStepper) else stepper
        return stepper.region if isinstance(stepper, PackedStepper) else None

    def _pressure_in_batch(self) -> bool:
        """Whether the body force is an enclosed volume's pressure the packed batch evaluates."""
        return isinstance(self._stepper, PackedStepper) and self._stepper.pressure is not None


def _as_policy(depth: int | DepthPolicy) -> DepthPolicy:
    if isinstance(depth, DepthPolicy):
        return depth
    return FixedDepth(depth)
