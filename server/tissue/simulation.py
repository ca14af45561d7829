"""A running tissue: the force propagation model with its region lifecycle and its guard.

:class:`Simulation` owns one model, one state and the live contacts, and advances time. It is
what a room drives: add, move and remove contacts; ``advance(duration)``; read positions and
reaction forces.

Methods (``method=``):
* ``"propagation"`` (default, the paper's): only the nodes within the penetration depth of some
  contact are simulated, swept in queue order (tissue.propagation, tissue.integrators).
* ``"full"``: every free node, every step (the reference, and for scenes that need it).

Region lifecycle. The simulated ("active") set is the propagation queue of the current contacts
plus every node that left the queue but has not yet settled (its displacement from rest under
``settle_displacement`` and its speed under ``settle_velocity``). Settle checks group those
lingering nodes into connected components and let a component go only when every node in it has
settled; then its nodes are put exactly at rest. Hence the invariant this module keeps:

    every node outside the active set is exactly at its rest position, at rest.

It holds at the start (the rest state), for nodes past the depth (never moved), and for nodes
let go (snapped to rest, within tolerance). So when a region moves, shrinks, splits or its force
ends, no node is left frozen away from rest at its edge: released tissue keeps simulating until
it has recovered its shape, and a frozen node is one at rest. Tests check both.

Guard (tissue.stability). Each batch of steps is checked against an energy budget; a batch that
produces NaN, infinity or an energy blow-up is discarded (the state is restored from a copy of
the active nodes) and redone with twice as many substeps, up to MAX_SUBSTEP_FACTOR; past that
the batch is run with implicit Euler. The report of every call says what happened, and the
substep factor stays raised until the model, material or contacts change.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .bands import run_banded_steps, spring_bands
from .contacts import Contact, Contacts
from .depth import DepthPolicy, FixedDepth
from .errors import InvalidArgumentError, check_positive
from .forces import compute_forces, kernel_model, kinetic_energy, no_contacts
from .implicit import implicit_euler_step
from .integrators import INTEGRATORS, incident_springs, sweep_in_place
from .materials import Material
from .model import Model, State
from .pressure import EnclosedVolume
from .propagation import Propagation, PropagationSearch, _label_regions
from .region import PackedRegion
from .stability import SAFETY, EnergyBudget, node_bounds, stable_time_step
from .statehash import state_hash

METHODS = ("propagation", "full")
#: Default penetration depth n, in springs (the paper's Fig. 6 depth-10 case: 891 nodes).
DEFAULT_DEPTH = 10
#: Default settle tolerances: 10 µm (far below a screen pixel on an organ) and 0.1 mm/s.
SETTLE_DISPLACEMENT = 1e-5
SETTLE_VELOCITY = 1e-4
#: Most substeps per step the guard tries before falling back to implicit Euler.
MAX_SUBSTEP_FACTOR = 16
#: Ticks between adaptive-depth updates in advance_ticks, counted from the tick clock's start
#: so that the schedule does not depend on how the ticks are grouped into calls.
DEPTH_UPDATE_TICKS = 4
#: Most steps one advance() call may take (a named limit: 1 s of simulated time at 10 kHz).
MAX_STEPS_PER_CALL = 10_000
#: Simulated time between settle checks of the lingering nodes, s: they are let go this much
#: later at most (still simulated meanwhile, so nothing is frozen away from rest); on the
#: whole 30×15×30 body a check took 0.63 ms, a quarter of a 4 ms cycle's physics (2.6 ms).
SETTLE_CHECK_INTERVAL = 0.01
#: The same while the whole body is active: letting nodes go then saves nothing until the
#: active set falls back under WHOLE_BODY_FRACTION, and each check of ~12k nodes costs 0.63 ms.
WHOLE_BODY_SETTLE_CHECK_INTERVAL = 0.05
#: Share of the free nodes above which the propagation regions give way to the whole body.
#: On a lattice the banded whole-body step (tissue.bands) costs ~24 ns per node and the packed
#: region update ~68 ns per active node (30×15×30, 18 neighbours, bench/engine.py), so a
#: region of more than ~35 % of the body costs more than the whole body; ten drags at depth
#: 10 merge into a region of 69 % of the free nodes, and 9 steps of it took 5.0 ms as a region,
#: 2.6 ms as the whole body. 0.4 leaves a margin for the whole body's
#: settle checks. The switch changes no physics the region would compute (every node the
#: region holds is still simulated) and adds the nodes past the depth, at rest, as lingering
#: nodes: the lifecycle lets them go when they have settled, like any other.
WHOLE_BODY_FRACTION = 0.4


@dataclass
class StepReport:
    """What one :meth:`Simulation.advance` or :meth:`Simulation.step` call did.

    Attributes:
        steps: time steps taken (after any guard substepping).
        dt: the step used, s.
        active_nodes: nodes simulated in the last step.
        regions: connected regions among them.
        rejected: batches the guard discarded and redid.
        substep_factor: the guard's current substep multiplier (1 when all is well).
        fell_back: whether the guard had to use implicit Euler.
        held: whether even that failed and the region was held still at its last good state.
        energy: the last step's energy estimate, J.
    """

    steps: int = 0
    dt: float = 0.0
    active_nodes: int = 0
    regions: int = 0
    rejected: int = 0
    substep_factor: int = 1
    fell_back: bool = False
    held: bool = False
    energy: float = 0.0


class Simulation:
    """One tissue model in motion; see the module docstring.

    Args:
        model: the body.
        method: "propagation" (default) or "full".
        integrator: "symplectic_euler" (default), "explicit_euler", "velocity_verlet" or
            "implicit_euler".
        ordered: with "propagation" and symplectic Euler, sweep the nodes one by one in queue
            order (the paper's update, DESIGN §1) instead of all together. Off by default:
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
        self._stable_dt_key: tuple | None = None
        self._stable_dt = math.inf
        self._set_model(model)
        self.state = State.at_rest(model)
        self._scratch = State.at_rest(model)
        self.contacts = Contacts(model)
        self._active = np.zeros(model.node_count, dtype=bool)
        self._last_depth = np.zeros(model.node_count, np.int32)
        self._queue: Propagation = self._search.search(np.zeros(0, np.int32), np.zeros(0))
        self._order = np.zeros(0, np.int32)
        self._packed: PackedRegion | None = None
        self._banded = False  # the active set is the whole body, stepped by tissue.bands
        self._band_scratch: np.ndarray | None = None
        self._energy_one = np.empty(1)
        self._region_count_cache: int | None = None
        self._next_settle_check = 0.0
        self._tick_s: float | None = None  # None: the time accumulates (advance, step)
        self._tick_origin = 0.0
        self._ticks = 0
        self._springs = np.zeros(0, np.int32)
        self._topology_seen = -1
        self._load_seen = -1
        self._substep_factor = 1
        self._depths: dict[int, int] = {}
        self._body_force: Callable[[np.ndarray], np.ndarray] | None = None
        self._body_force_seen = False
        self.total_steps = 0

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

    def reaction_force(self, contact_id: int) -> np.ndarray:
        """(3,) float64, N: the force the tissue exerts on the tool of ``contact_id``.

        A drag: k_c·(x − target) + c_c·v. A push: the tissue's internal force on the node
        (springs and damping), which tends to −F at rest.
        """
        contact = self.contacts.get(contact_id)
        node = contact.node
        x = self.state.node_position[node]
        v = self.state.node_velocity[node]
        if contact.target is not None:
            return contact.stiffness * (x - contact.target) + contact.damping * v
        force = np.zeros_like(self.state.node_position)
        compute_forces(
            np.array([node], np.int32),
            self.state.node_position,
            self.state.node_velocity,
            self.state.spring_relaxation_force,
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

    def set_material(self, material: Material) -> None:
        """Change the springs' material at the next step; positions and contacts are kept."""
        from .builder import apply_material

        self._set_model(apply_material(self.model, material))
        self.contacts.model = self.model
        self._topology_seen = -1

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
        self._scratch.assign(rest)
        self._active[:] = False
        self._queue = self._search.search(np.zeros(0, np.int32), np.zeros(0))
        self._order = np.zeros(0, np.int32)
        self._springs = np.zeros(0, np.int32)
        self._topology_seen = -1
        self._substep_factor = 1
        self._banded = False
        self._packed = None
        self._region_count_cache = None
        self._next_settle_check = self.state.time  # the clock went back with the state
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

    def advance_ticks(self, ticks: int, tick_s: float) -> StepReport:
        """Advance by ``ticks`` ticks of ``tick_s`` s each: the room's way to advance.

        Each tick is ``ceil(tick_s / max_dt)`` equal substeps. The result is bit for bit that of
        ``ticks`` calls of ``advance_ticks(1, tick_s)``, however the ticks are grouped: the time
        is the tick count times ``tick_s``, and everything done between batches (settle checks,
        adaptive depths, the guard's budget and retries) falls on tick boundaries. Consecutive
        ticks with nothing due between them run as one batch of steps.
        """
        if isinstance(ticks, bool) or not isinstance(ticks, int | np.integer) or ticks < 1:
            raise InvalidArgumentError("ticks", ticks, "a positive integer")
        ticks = int(ticks)
        tick_s = check_positive("tick_s", tick_s)
        self._use_tick_clock(tick_s)
        total = StepReport()
        left = ticks
        while left:
            if self._ticks % DEPTH_UPDATE_TICKS == 0:
                self._update_adaptive_depths()
            self._prepare_batch()
            steps = self._substeps("tick_s", tick_s)
            if steps * ticks > MAX_STEPS_PER_CALL:
                raise InvalidArgumentError(
                    "ticks", ticks, f"at most {MAX_STEPS_PER_CALL} steps of {self.max_dt:.3g} s"
                )
            span = self._ticks_without_checks(left)
            _add_report(total, self._run_ticks(span, steps, tick_s / steps))
            left -= span
        return total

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
        if steps > MAX_STEPS_PER_CALL:
            raise InvalidArgumentError("steps", steps, f"at most {MAX_STEPS_PER_CALL}")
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

    def _use_tick_clock(self, tick_s: float) -> None:
        if self._tick_s != tick_s:
            self._tick_s = tick_s
            self._tick_origin = self.state.time
            self._ticks = 0

    def _tick_time(self, ticks: int) -> float:
        return self._tick_origin + ticks * self._tick_s

    def _ticks_without_checks(self, most: int) -> int:
        """How many of the next ``most`` ticks can run as one batch: up to the first tick
        that ends with a settle check or starts with an adaptive-depth update."""
        span = most
        if not isinstance(self.depth_policy, FixedDepth):
            span = min(span, DEPTH_UPDATE_TICKS - self._ticks % DEPTH_UPDATE_TICKS)
        if self._order.size and self._lingering_count():
            for tick in range(1, span):
                if self._tick_time(self._ticks + tick) >= self._next_settle_check:
                    return tick
        return span

    def _prepare_batch(self) -> None:
        """What a batch needs first: the current topology and, if the loads changed, a new
        energy budget (a body force is evaluated for it)."""
        self._refresh_topology()
        if self._body_force is not None and not self._body_force_seen:
            self._apply_body_force()
        if self.contacts.load_version != self._load_seen:
            if self._body_force is not None:
                self._apply_body_force()
            self._load_seen = self.contacts.load_version
            self._reset_budget()

    def _run_ticks(self, ticks: int, steps: int, dt: float) -> StepReport:
        report = StepReport(dt=dt)
        if self._order.size and self._body_force is not None and self._pressure_plan() is None:
            # A body force evaluated between the steps: the guard judges each step on its own
            # (its budget does not follow the force's work over a tick).
            self._run_guarded(ticks * steps, 1, dt, report)
        elif self._order.size:
            self._run_guarded(ticks, steps, dt, report)
        if self._tick_s is None:
            self.state.time += steps * dt
        else:
            self._ticks += ticks
            self.state.time = self._tick_time(self._ticks)
        self.total_steps += ticks * steps
        if (
            self._order.size
            and self._lingering_count()
            and self.state.time >= self._next_settle_check
        ):
            interval = WHOLE_BODY_SETTLE_CHECK_INTERVAL if self._banded else SETTLE_CHECK_INTERVAL
            self._next_settle_check = self.state.time + interval
            self._let_settled_go()
        report.steps = ticks * steps * (1 if report.fell_back else self._substep_factor)
        report.active_nodes = int(self._order.size)
        report.regions = self._region_count()
        report.substep_factor = self._substep_factor
        return report

    def _run_guarded(self, ticks: int, steps: int, dt: float, report: StepReport) -> None:
        """``ticks`` ticks of ``steps`` steps of dt, as that many guarded ticks one by one
        would run them: a rejected batch is redone up to the tick that failed, which is then
        substepped on its own: the grouping of the ticks changes nothing."""
        time_before = self.state.time
        while ticks:
            factor = self._substep_factor
            per_tick = steps * factor
            backup = self._backup()
            energy, done = self._run_batch(ticks * per_tick, dt / factor)
            if done == ticks * per_tick:
                report.energy = energy
                break
            self._restore(backup)
            good = done // per_tick
            if good:  # the same steps from the same state: accepted again
                report.energy, _ = self._run_batch(good * per_tick, dt / factor)
            self._substep_rejected_tick(steps, dt, report)
            ticks -= good + 1
        self.state.time = time_before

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
            energy, done = self._run_batch(steps * factor, dt / factor)
            if done == steps * factor:
                report.energy = energy
                return
            self._restore(backup)

    def _run_batch(self, steps: int, dt: float) -> tuple[float, int]:
        """``steps`` steps of dt on the active set; returns the last step's energy and the
        steps done before the guard's limit stopped it."""
        limit = self._budget.limit() if self.guard else math.inf
        energies = np.empty(steps)
        plan = self._pressure_plan()
        if self._body_force is not None and plan is None:
            done = self._steps_between_body_forces(steps, dt, limit, energies)
        else:
            done = self._run_kernel(steps, dt, limit, energies, plan)
        return float(energies[max(done - 1, 0)]) if done else math.nan, done

    def _steps_between_body_forces(self, steps, dt, limit, energies) -> int:
        """The steps one at a time, the body force evaluated before each (held constant over
        more, a stiff one such as tissue.pressure's lags into instability)."""
        for step in range(steps):
            self._apply_body_force()
            if self._run_kernel(1, dt, limit, energies[step : step + 1], None) < 1:
                return step
        return steps

    def _run_kernel(self, steps, dt, limit, energies, plan) -> int:
        ordered = self.ordered and self.method == "propagation"
        if self._banded:
            return run_banded_steps(
                self.model, self.state, self.contacts.kernel(), dt, steps, limit, energies,
                self._band_scratch_for(),
            )  # fmt: skip
        if self.integrator == "symplectic_euler" and self._packed is not None and not ordered:
            return self._packed.run(
                self.state.node_position,
                self.state.node_velocity,
                self.contacts.kernel(),
                dt,
                steps,
                limit,
                energies,
                pressure=plan,
            )
        if self.integrator == "symplectic_euler":
            return sweep_in_place(
                self._order,
                self.state.node_position,
                self.state.node_velocity,
                self.state.spring_relaxation_force,
                self._kernel,
                self.contacts.kernel(),
                not self.model.is_elastic,
                dt,
                steps,
                self._springs,
                self._length_scratch,
                limit,
                energies,
                ordered=ordered,
                force_scratch=self._force_scratch,
            )
        integrate = INTEGRATORS[self.integrator]
        nodes = self._order
        self._scratch.node_position[nodes] = self.state.node_position[nodes]
        self._scratch.node_velocity[nodes] = self.state.node_velocity[nodes]
        current, other = self.state, self._scratch
        for step in range(steps):
            energies[step] = integrate(
                self.model, current, other, self.contacts.kernel(), dt, nodes, springs=self._springs
            )
            current, other = other, current
            if self.guard and not (math.isfinite(energies[step]) and energies[step] <= limit):
                self._adopt(current)
                return step
        self._adopt(current)
        return steps

    def _pressure_plan(self):
        """The packed region's plan of an enclosed volume's pressure, or None (no such body
        force, or one the region cannot hold: then it is evaluated between the steps)."""
        if self._packed is None or not self._pressure_in_batch():
            return None
        return self._packed.pressure_plan(self._body_force)

    def _pressure_in_batch(self) -> bool:
        """Whether the body force is an enclosed volume's pressure the packed kernel evaluates."""
        return (
            isinstance(self._body_force, EnclosedVolume)
            and self.model.is_elastic
            and self.integrator == "symplectic_euler"
            and not (self.ordered and self.method == "propagation")
        )

    def _adopt(self, latest: State) -> None:
        if latest is not self.state:
            self.state, self._scratch = latest, self.state

    def _run_implicit(self, steps: int, dt: float) -> float:
        nodes = self._order
        self._scratch.node_position[nodes] = self.state.node_position[nodes]
        self._scratch.node_velocity[nodes] = self.state.node_velocity[nodes]
        current, other = self.state, self._scratch
        energy = 0.0
        for _ in range(steps):
            energy = implicit_euler_step(
                self.model, current, other, self.contacts.kernel(), dt, nodes, springs=self._springs
            )
            if not math.isfinite(energy):
                # Even the implicit step failed: hold the body still rather than let NaN out.
                other.node_position[nodes] = current.node_position[nodes]
                other.node_velocity[nodes] = 0.0
            current, other = other, current
        self._adopt(current)
        return energy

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
        nodes = self._order
        contacts = self.contacts.kernel()
        kinetic = kinetic_energy(nodes, self.state.node_velocity, self._kernel)
        if self._banded:
            # A banded step of dt = 0 leaves the state as it is and returns its energy, with
            # the accounting of compute_forces, in 0.50 ms against its 0.84 on the whole
            # 30×15×30 body (the loads change every cycle a tool moves, so this runs that often).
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
        for contact in self.contacts:
            node = contact.node
            local_stiffness = max(self._rows[0][node] / 2.0, 1e-12)
            if contact.target is None:
                scale += 10.0 * float(contact.force @ contact.force) / local_stiffness
            else:
                gap = contact.target - self.state.node_position[node]
                scale += contact.stiffness * float(gap @ gap)
        load = self.contacts.node_load[nodes]
        if self._body_force is not None:
            local_stiffness = np.maximum(self._rows[0][nodes] / 2.0, 1e-12)
            scale += 10.0 * float(np.sum(np.sum(load * load, axis=1) / local_stiffness))
        self._budget.reset(energy, scale)

    # --- topology -------------------------------------------------------------------------------

    def _set_model(self, model: Model) -> None:
        self.model = model
        self._kernel = kernel_model(model)
        self._rows = node_bounds(model)
        self._search = PropagationSearch(model)
        self._length_scratch = np.empty(model.spring_count)
        self._force_scratch = np.empty((model.node_count, 3))
        self._substep_factor = 1

    def _contact_depths(self) -> dict[int, int]:
        return {
            c.id: (
                c.depth if c.depth is not None else self._depths.get(c.id, self._policy_depth(c))
            )
            for c in self.contacts
        }

    def _policy_depth(self, contact: Contact) -> int:
        return int(self.depth_policy.depth_for(self._contact_force_magnitude(contact)))

    def _contact_force_magnitude(self, contact: Contact) -> float:
        if contact.target is None:
            return float(np.linalg.norm(contact.force))
        gap = contact.target - self.state.node_position[contact.node]
        return float(contact.stiffness * np.linalg.norm(gap))

    def _update_adaptive_depths(self) -> None:
        """Re-choose policy depths from the contacts' current forces (with hysteresis)."""
        if isinstance(self.depth_policy, FixedDepth):
            return
        changed = False
        for contact in self.contacts:
            if contact.depth is not None or contact.id not in self._depths:
                continue
            magnitude = self._contact_force_magnitude(contact)
            current = self._depths[contact.id]
            wanted = int(self.depth_policy.depth_for(magnitude))
            # Deepen at once; shrink only when the force is clearly below the threshold, so a
            # force hovering at a boundary does not rebuild the queue every tick.
            if wanted > current or int(self.depth_policy.depth_for(1.25 * magnitude)) < current:
                self._depths[contact.id] = wanted
                changed = True
        if changed:
            self._topology_seen = -1

    def _refresh_topology(self) -> None:
        if self.contacts.topology_version == self._topology_seen:
            return
        self._topology_seen = self.contacts.topology_version
        self._substep_factor = 1
        if self.method == "full":
            self._queue = self._search.search(np.zeros(0, np.int32), np.zeros(0))
            self._set_order(self.model.free_nodes)
            self._load_seen = -1
            return
        depths = self._contact_depths()
        self._depths = depths
        live = list(self.contacts)
        nodes = np.array([c.node for c in live], np.int32)
        self._queue = self._search.search(nodes, np.array([depths[c.id] for c in live]))
        in_queue = np.zeros(self.model.node_count, dtype=bool)
        in_queue[self._queue.order] = True
        lingering = np.flatnonzero(self._active & ~in_queue).astype(np.int32)
        lingering = lingering[np.argsort(self._last_depth[lingering], kind="stable")]
        self._last_depth[self._queue.order] = self._queue.node_depth
        order = np.concatenate([self._queue.order, lingering])
        free = self.model.free_nodes
        fraction = self.whole_body_fraction
        if fraction is not None and self._can_band() and order.size >= fraction * free.size:
            outside = np.ones(self.model.node_count, dtype=bool)
            outside[order] = False
            order = np.concatenate([order, free[outside[free]]])
        self._set_order(order)
        self._load_seen = -1

    def _band_scratch_for(self) -> np.ndarray:
        shape = spring_bands(self.model).scratch_shape
        if self._band_scratch is None or self._band_scratch.shape != shape:
            self._band_scratch = np.empty(shape)
        return self._band_scratch

    def _can_band(self) -> bool:
        """Whether the whole body can be stepped by the banded kernel (tissue.bands)."""
        return (
            self.model.is_elastic
            and self.integrator == "symplectic_euler"
            and not (self.ordered and self.method == "propagation")
            and spring_bands(self.model).complete
        )

    def _set_order(self, order: np.ndarray) -> None:
        self._region_count_cache = None
        self._active[:] = False
        self._active[order] = True
        self._order = np.ascontiguousarray(order, dtype=np.int32)
        self._banded = self._order.size == self.model.free_nodes.size and self._can_band()
        self._packed = (
            PackedRegion(self.model, self._order, self.contacts.kernel())
            if self.model.is_elastic and self.integrator == "symplectic_euler" and not self._banded
            else None
        )
        self._springs = (
            incident_springs(self.model, self._order)
            if self.model.has_relaxation or self.integrator == "implicit_euler"
            else np.zeros(0, np.int32)
        )
        if self.integrator == "implicit_euler" and not self._springs.size:
            self._springs = incident_springs(self.model, self._order)

    def _lingering_count(self) -> int:
        return int(self._order.size - self._queue.order.size)

    def _let_settled_go(self) -> None:
        """Drop every lingering component whose nodes have all settled (module docstring).

        Not while the queue alone is over the whole-body fraction: the body is active as a
        whole then, and the nodes past the queue (at rest when they joined, and barely moving
        in a room's 4 ms cycles) would be let go at once, dropping the body back to a region
        until the next topology change.
        """
        fraction = self.whole_body_fraction
        if (
            self._banded
            and fraction is not None
            and self._queue.order.size >= fraction * self.model.free_nodes.size
        ):
            return
        lingering = self._order[self._queue.order.size :]
        state = self.state
        displacement = state.node_position[lingering] - self.model.node_rest_position[lingering]
        settled = (np.max(np.abs(displacement), axis=1) < self.settle_displacement) & (
            np.max(np.abs(state.node_velocity[lingering]), axis=1) < self.settle_velocity
        )
        if not np.any(settled):
            return
        mask = np.zeros(self.model.node_count, dtype=bool)
        mask[lingering] = True
        labels = np.empty(lingering.size, np.int32)
        scratch = np.full(self.model.node_count, -1, np.int32)
        _label_regions(
            self.model.adjacency_offset, self.model.adjacency_node, lingering, mask, scratch, labels
        )
        unsettled_labels = np.unique(labels[~settled])
        release = ~np.isin(labels, unsettled_labels)
        if not np.any(release):
            return
        gone = lingering[release]
        for buffer in (self.state, self._scratch):
            buffer.node_position[gone] = self.model.node_rest_position[gone]
            buffer.node_velocity[gone] = 0.0
        if self.model.has_relaxation:
            touching = incident_springs(self.model, gone)
            still = self._active.copy()
            still[gone] = False
            keep = (
                still[self.model.spring_node[touching, 0]]
                | still[self.model.spring_node[touching, 1]]
            )
            for buffer in (self.state, self._scratch):
                buffer.spring_relaxation_force[touching[~keep]] = 0.0
        self._set_order(np.concatenate([self._queue.order, lingering[~release]]))
        self._load_seen = -1

    def _region_count(self) -> int:
        """Connected regions of the active set, labelled once per active set: on the whole
        30×15×30 body labelling took 0.34 ms, an eighth of a 4 ms cycle's physics."""
        if self._region_count_cache is None:
            self._region_count_cache = self._count_regions()
        return self._region_count_cache

    def _count_regions(self) -> int:
        if not self._order.size:
            return 0
        if self._order.size == self._queue.order.size:
            return self._queue.region_count
        labels = np.empty(self._order.size, np.int32)
        scratch = np.full(self.model.node_count, -1, np.int32)
        _label_regions(
            self.model.adjacency_offset,
            self.model.adjacency_node,
            self._order,
            self._active,
            scratch,
            labels,
        )
        return int(labels.max()) + 1


def _as_policy(depth: int | DepthPolicy) -> DepthPolicy:
    if isinstance(depth, DepthPolicy):
        return depth
    return FixedDepth(depth)


def _add_report(total: StepReport, part: StepReport) -> None:
    total.steps += part.steps
    total.dt = part.dt
    total.rejected += part.rejected
    total.fell_back |= part.fell_back
    total.held |= part.held
    total.energy = part.energy
    total.active_nodes, total.regions = part.active_nodes, part.regions
    total.substep_factor = part.substep_factor
