"""A room's tissue and users as a pure state machine over its input log (issue 17).

:class:`RoomCore` holds what decides the room's future: the simulation, the users and their
grabs, the leases, the room-wide settings and the tick. It changes only through
:meth:`RoomCore.apply` (an entry of :mod:`rooms.inputs`, applied at its tick) and
:meth:`RoomCore.advance` (whole ticks of physics), and says what it did as :data:`Output`
items for the shell to deliver. No clock, no thread, no socket: the same starting state and the
same log give the same :meth:`RoomCore.state_hash` at every tick, however the ticks were
grouped into calls (docs/decisions/room-core.md).

The room's shell (:mod:`rooms.room`) owns everything that hangs on wall time or connections:
which connection is a user's, resume tokens, rates, frames and their numbering.
"""

from __future__ import annotations

import hashlib
import logging
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

import tissue
import wire
from tissue.contacts import check_vector
from tissue.report import add_report
from tissue.simulation import Simulation, StepReport
from tissue.tick_states import TickStates

from .assessment import SAMPLE_TICKS, Assessor
from .config import RoomConfig, depth_policy
from .errors import RequestError
from .handlers import HANDLERS, ROLE_REQUESTS
from .inputs import Input, Joined, LeaseExpired, Left, Requested
from .limits import default_limits
from .locks import LeaseTable
from .materials import material_to_wire
from .outputs import Arrived, Departed, Output, Send, clip, lock_messages
from .sources import RoomSource
from .users import User

log = logging.getLogger("softroom.rooms")


class RoomCore:
    """One room's deterministic state; see the module docstring."""

    def __init__(
        self,
        source: RoomSource,
        config: RoomConfig | None = None,
        material: tissue.Material | None = None,
        *,
        log: list[Input] | None = None,
    ) -> None:
        self.source = source
        self.config = config or RoomConfig()
        model = source.model
        self.node_count = model.node_count
        self.triangles = np.asarray(source.triangles, dtype=np.uint32).reshape(-1, 3)
        self.sim = Simulation(
            model, depth=depth_policy(self.config.depth_policy, self.config.depth),
            bounds=source.bounds,
        )  # fmt: skip
        self.depth_policy, self.depth = self.config.depth_policy, int(self.config.depth)
        self.force_limits = configured_limits(self.config, source)
        self.task = self.config.task
        if material is not None:
            self.sim.set_material(material)
        meta = self.sim.model.metadata.get("material")
        self.material = meta if isinstance(meta, tissue.Material) else material or tissue.Material()
        if source.body_force is not None:
            self.sim.set_body_force(source.body_force)
        self.tick_s = 1.0 / self.config.physics_hz
        self.check_step_rate("the room's material")
        self.tick = 0
        self.active_nodes = 0  # simulated after the last physics (the simulation's own figure)
        self.frozen = False
        self.users: dict[int, User] = {}
        self.next_user = 1
        rest = model.node_rest_position
        self.leases = LeaseTable(rest, self.config.lock_radius_m, self.config.lease_timeout_s)
        #: What was applied, in order, when given a list to keep it in (a live room's inputs
        #: would otherwise grow without bound; recording them is the recorder's, issue 19).
        self.log = log
        self.outputs: list[Output] = []
        #: Sampled at every multiple of SAMPLE_TICKS the physics reaches (rooms.assessment).
        self.assessor: Assessor | None = None
        self._kept: TickStates | None = None  # the states kept for its samples (step_physics)
        self._kept_model: tissue.Model | None = None  # the model they were made for

    # --- inputs ---------------------------------------------------------------------------------

    def apply(self, entry: Input) -> None:
        """Apply one input at the current tick; a refused request is answered, never raised.

        Raises ValueError for an entry stamped with another tick (a log applied out of order).
        """
        if entry.tick != self.tick:
            raise ValueError(f"input for tick {entry.tick} applied at tick {self.tick}")
        if self.log is not None:
            self.log.append(entry)
        if isinstance(entry, Joined):
            self._join(entry)
        elif isinstance(entry, Left):
            self._leave(entry)
        elif isinstance(entry, LeaseExpired):
            user = self.users.get(entry.user)
            if user is not None:
                self.end_grab(user, "expired")
            else:
                self.leases.release(entry.user)
        else:
            self._request(entry)

    def _join(self, entry: Joined) -> None:
        if entry.user < self.next_user or entry.role not in ROLE_REQUESTS:
            raise ValueError(f"join of user {entry.user} ({entry.role}): not a new user")
        self.next_user = entry.user + 1
        self.users[entry.user] = User(entry.user, entry.name, entry.role, joined_tick=entry.tick)
        self.outputs.append(Arrived(wire.User(user=entry.user, name=entry.name, role=entry.role)))

    def _leave(self, entry: Left) -> None:
        user = self.users.get(entry.user)
        if user is None:
            return
        self.end_grab(user, "released")
        if entry.reason != "dropped":
            del self.users[entry.user]
            self.outputs.append(Departed(wire.Departure(user=entry.user, reason=entry.reason)))

    def _request(self, entry: Requested) -> None:
        message = entry.message
        seq = getattr(message, "seq", None)
        user = self.users.get(entry.user)
        try:
            if user is None:
                raise RequestError("no_such_user", f"no user {entry.user} in this room")
            if message.type not in ROLE_REQUESTS[user.role]:
                raise RequestError("forbidden", f"a {user.role} may not send {message.type}")
            HANDLERS[message.type](self, user, message)
        except RequestError as error:
            self.error(entry.user, seq, error.code, error.message)
        except (tissue.TissueError, ValueError) as error:
            self.error(entry.user, seq, "bad_value", str(error))
        except Exception as error:  # never let one request stop the room
            log.exception("request %r of user %d failed", message, entry.user)
            self.error(entry.user, seq, "internal", type(error).__name__)

    def error(self, user: int, seq: int | None, code: str, message: str) -> None:
        self.outputs.append(Send(wire.Error(seq=seq, code=code, message=clip(message)), to=user))

    def take_outputs(self) -> list[Output]:
        outputs, self.outputs = self.outputs, []
        return outputs

    # --- what inputs change ---------------------------------------------------------------------

    def end_grab(self, user: User, reason: str | None) -> None:
        """End ``user``'s grab and lease; tell everyone (``reason`` None: replaced, no event)."""
        grab, user.grab = user.grab, None
        if grab is None:
            return
        self.sim.remove_contact(grab.contact)
        lease = self.leases.release(user.user)
        if reason is not None:
            ended = wire.GrabEnded(user=user.user, reason=reason, tick=self.tick)
            self.outputs.append(Send(ended))
        if lease is not None:
            self.outputs.extend(Send(m) for m in lock_messages(user.user, False, lease.nodes))

    def room_changed(self, user: User, seq: int, change: str) -> None:
        """A room-wide change, at this tick, which every client is told before any frame of it."""
        self.outputs.append(Send(wire.RoomChanged(
            user=user.user, seq=seq, change=change, tick=self.tick, settings=self.settings()
        )))  # fmt: skip

    def expired_leases(self) -> list[int]:
        """Users whose lease saw no activity for ``lease_timeout_s`` of room time (the shell
        applies a :class:`rooms.inputs.LeaseExpired` for each)."""
        return self.leases.expired(self.time_s)

    # --- physics --------------------------------------------------------------------------------

    @property
    def at_rest(self) -> bool:
        """No grab in force and nothing simulated after the last physics: a tick then changes
        nothing of the tissue, and the shell may stop running cycles (an idle room, issue 18).
        The core still steps every tick it is given: which ticks a call skipped would depend on
        how the ticks were grouped."""
        return self.active_nodes == 0 and all(u.grab is None for u in self.users.values())

    def check_step_rate(self, what: str) -> None:
        """RequestError ``bad_value`` if the engine's stable step needs more steps per simulated
        second than ``config.max_steps_per_s``: a stiff material or a long retardation time
        shrinks the step until the room cannot keep time, or its ticks exceed what one call
        may step (docs/decisions/hardening.md)."""
        step = self.sim.max_dt
        substeps = math.ceil(self.tick_s / step - 1e-9) if step > 0 else math.inf
        rate = substeps / self.tick_s
        if not rate <= self.config.max_steps_per_s:
            raise RequestError(
                "bad_value",
                f"{what} needs a stable step of {step:.3g} s, {rate:.3g} engine steps per "
                f"simulated second; this server allows {self.config.max_steps_per_s:g} "
                "(setting SOFTROOM_MAX_STEPS_PER_S): choose a softer or less viscous material",
            )

    def step_physics(self, ticks: int, moves: Sequence[Move] = ()) -> tissue.simulation.StepReport:
        """Advance the tissue ``ticks`` ticks; :meth:`commit_ticks` then moves the clock. Apart
        so that a worker thread may run this while the shell reads the core; only the
        simulation is touched here, and the assessor, which samples at every multiple of
        SAMPLE_TICKS, from the state the advance kept at that tick (tissue.tick_states, not
        split there: docs/decisions/states-kept-in-the-batch.md). ``moves``: drags
        (:meth:`move_of`) applied between these ticks at their own, in order, after that
        tick's sample, as :meth:`apply` would have there (docs/decisions/drags-in-the-call.md).
        The advance is split at each, which the engine's result does not depend on
        (tissue.Simulation.advance_ticks)."""
        assessor, sim = self.assessor, self.sim
        if assessor is None and not moves:
            return sim.advance_ticks(ticks, self.tick_s)
        tick, end = self.tick, self.tick + ticks
        _check_moves(moves, tick, end)
        if moves:
            report = self._step_in_one_call(ticks, moves)
            if report is not None:
                return report
        total = tissue.simulation.StepReport()
        kept = self._tick_states() if assessor is not None else None
        most = kept.capacity if kept is not None else 0
        at = 0
        while tick < end:
            stop = moves[at].entry.tick if at < len(moves) else end
            # The samples up to ``stop``: those inside it from the states the advance keeps,
            # the one at ``stop`` (if any) from the live state (tissue.tick_states).
            first = (tick // SAMPLE_TICKS + 1) * SAMPLE_TICKS
            inside = range(first, stop, SAMPLE_TICKS) if assessor is not None else range(0)
            if len(inside) > most:  # no more than it can keep: split there
                stop = inside[most]
                inside = inside[:most]
            if kept is not None and inside:
                kept.want([sample - tick for sample in inside])
                part = sim.advance_ticks(stop - tick, self.tick_s, kept)
                for index, sample in enumerate(inside):
                    assessor.sample(self, sample, kept.states[index])  # type: ignore[union-attr]
            else:
                part = sim.advance_ticks(stop - tick, self.tick_s)
            if stop - tick == ticks:  # one advance: its report is the call's
                total = part
            else:
                add_report(total, part)
            tick = stop
            if assessor is not None and tick % SAMPLE_TICKS == 0:
                assessor.sample(self, tick)
            while at < len(moves) and moves[at].entry.tick == tick:
                sim.move_drag(moves[at].contact, moves[at].target)
                at += 1
        return total

    def _step_in_one_call(self, ticks: int, moves: Sequence[Move]) -> StepReport | None:
        """:meth:`step_physics` with its drags moved inside one compiled call
        (tissue.Simulation.advance_moving: the Python of a split advance, paid per drag;
        docs/decisions/moving-batch.md), the samples inside it from the states it
        keeps; None where the engine cannot (then nothing was advanced: split the call)."""
        assessor, sim, tick = self.assessor, self.sim, self.tick
        end = tick + ticks
        first = (tick // SAMPLE_TICKS + 1) * SAMPLE_TICKS
        inside = range(first, end, SAMPLE_TICKS) if assessor is not None else range(0)
        kept = self._tick_states() if inside else None
        if inside and (kept is None or len(inside) > kept.capacity):
            return None
        if kept is not None:
            kept.want([sample - tick for sample in inside])
        drags = {move.contact: sim.contacts.get(move.contact) for move in moves}
        before = {contact: drag.target for contact, drag in drags.items()}
        report = sim.advance_moving(
            ticks, self.tick_s, [(m.entry.tick - tick, m.contact, m.target) for m in moves], kept
        )  # fmt: skip
        if report is None:
            return None
        if inside:  # a sample reads a drag's target: the one in force at its tick
            after = {contact: drag.target for contact, drag in drags.items()}
            at = 0
            try:
                for index, sample in enumerate(inside):
                    while at < len(moves) and moves[at].entry.tick < sample:
                        before[moves[at].contact] = np.array(moves[at].target)
                        at += 1
                    for contact, drag in drags.items():
                        drag.target = before[contact]
                    assessor.sample(self, sample, kept.states[index])  # type: ignore[union-attr]
            finally:
                for contact, drag in drags.items():
                    drag.target = after[contact]
        if assessor is not None and end % SAMPLE_TICKS == 0:
            assessor.sample(self, end)
        return report

    def _tick_states(self) -> TickStates | None:
        """The states the physics keeps for the assessor's samples (made once per model's
        shape; None for a body too large to keep one: its advance is split at each sample)."""
        kept, model = self._kept, self.sim.model
        if kept is None or self._kept_model is not model:
            if kept is None or not kept.fits(model):
                kept = self._kept = TickStates(model)
            self._kept_model = model
        return kept if kept.capacity else None

    def move_of(self, entry: Requested) -> Move | None:
        """``entry`` as a move of its user's drag tool, if applying it does only that: a drag
        from a user of this room whose grab is a drag, to a valid target (so its whole effect
        on the engine may come inside a physics call, :meth:`step_physics`); None for anything
        else (a refusal, a grab changing mode), which must be applied at a boundary."""
        message, user = entry.message, self.users.get(entry.user)
        if not isinstance(message, wire.Drag) or user is None or user.grab is None:
            return None
        if user.grab.mode != "drag" or "drag" not in ROLE_REQUESTS[user.role]:
            return None
        try:
            target = check_vector("target", message.target_m)
        except (tissue.TissueError, ValueError):
            return None
        # Three floats: the physics thread checks them with math, not numpy's slower path
        # (docs/performance/server.md, session 32).
        return Move(entry, user.grab.contact, tuple(target.tolist()))

    def commit_ticks(
        self, ticks: int, report: tissue.simulation.StepReport, moves: Sequence[Move] = ()
    ) -> None:
        """The ticks :meth:`step_physics` advanced are the core's; its ``moves`` are applied at
        their ticks: logged, and their leases touched, as :meth:`apply` does."""
        end = self.tick + ticks
        _check_moves(moves, self.tick, end)
        for move in moves:
            self.tick = move.entry.tick
            if self.log is not None:
                self.log.append(move.entry)
            self.leases.touch(move.entry.user, self.time_s)
        self.tick = end
        self.active_nodes = report.active_nodes

    def advance(self, ticks: int) -> tissue.simulation.StepReport:
        """Whole ticks of physics (none while frozen)."""
        if self.frozen:
            return tissue.simulation.StepReport()
        report = self.step_physics(ticks)
        self.commit_ticks(ticks, report)
        return report

    @property
    def time_s(self) -> float:
        """The room's clock: simulated time, s."""
        return self.tick * self.tick_s

    def contacts(self) -> list[tuple[int, int]]:
        """(user, engine contact) of every grab in force."""
        return [(u.user, u.grab.contact) for u in self.users.values() if u.grab is not None]

    # --- what it is -----------------------------------------------------------------------------

    def settings(self) -> wire.Settings:
        return wire.Settings(
            physics_hz=float(self.config.physics_hz), send_hz=float(self.config.send_hz),
            frozen=self.frozen, depth_policy=self.depth_policy, depth=self.depth,
            material=material_to_wire(self.material), force_limits=self.force_limits,
            task=self.task,
        )  # fmt: skip

    def state_hash(self) -> str:
        """A digest of everything that decides the room's future (module docstring)."""
        users = [(u.user, u.name, u.role, u.grab) for u in self.users.values()]
        leases = [(x.user, x.contact, x.touched_s, x.nodes) for x in self.leases.leases.values()]
        settings = wire.object_to_dict(self.settings(), "settings")
        return core_hash(self.sim.state_hash(), self.tick, self.next_user, settings, users, leases)


class Move(NamedTuple):
    """A drag applied inside a physics call (RoomCore.move_of): its log entry, whose tick it
    applies at, and what it does, the drag ``contact``'s tool moved to ``target``, m."""

    entry: Requested
    contact: int
    target: tuple[float, float, float]


def _check_moves(moves: Sequence[Move], start: int, end: int) -> None:
    """ValueError unless ``moves`` fall strictly between ticks ``start`` and ``end``, in order
    (at ``start`` a drag is applied as any input; at ``end``, after the call's forces)."""
    ticks = [move.entry.tick for move in moves]
    if ticks and not (start < ticks[0] and ticks[-1] < end and ticks == sorted(ticks)):
        raise ValueError(f"moves at ticks {ticks}: expected in order within ({start}, {end})")


def core_hash(
    sim_hash: str, tick: int, next_user: int, settings: dict, users: list, leases: list
) -> str:
    """RoomCore.state_hash from its parts (rooms.checkpoint computes it from a snapshot's):
    the simulation's hash, the tick, the next user id, the settings' wire form, (user, name,
    role, grab or None) per user and (user, contact, touched_s, nodes) per lease, in order."""
    digest = hashlib.blake2b(digest_size=16)
    digest.update(sim_hash.encode())
    digest.update(repr((tick, settings["frozen"], next_user)).encode())
    digest.update(settings["depth_policy"].encode())
    digest.update(repr((settings["depth"], settings)).encode())
    for user, name, role, grab in users:
        held = None if grab is None else (grab.seq, grab.node, grab.contact, grab.mode)
        digest.update(repr((user, name, role, held)).encode())
    for user, contact, touched_s, nodes in leases:
        digest.update(repr((user, contact, touched_s)).encode())
        digest.update(np.ascontiguousarray(nodes, dtype=np.int64).tobytes())
    return digest.hexdigest()


def configured_limits(config: RoomConfig, source: RoomSource) -> wire.ForceLimits:
    """The room's force limits when it is made: its config's, else its organ's."""
    if config.force_warning_n is None or config.force_damage_n is None:
        limits = default_limits(source)
        return wire.ForceLimits(warning_n=limits.warning_n, damage_n=limits.damage_n)
    return wire.ForceLimits(
        warning_n=float(config.force_warning_n), damage_n=float(config.force_damage_n)
    )
