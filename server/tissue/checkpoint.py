"""A Simulation's full state as plain arrays, and that state put back (issue 18's checkpoint,
issue 19's replay keyframe).

:func:`capture` copies what decides a simulation's future, the same things its state hash
covers (tissue.statehash): the state, the contacts in their order, the active set in its order,
the propagation queue and the depths it was built with, the nodes' last depths, the guard's
substep factor and budget, the clock, the settle schedule, and whether a topology refresh or a
new budget is due. :func:`restore` puts them into a simulation built on the same model with the
same settings, and rebuilds what is derived from them (the active mask, the incident springs,
the stepper, the packed region, the stable step) the way the region lifecycle does when the
active set changes. From there the restored simulation takes the same steps as the captured
one, bit for bit. A body force is a function: the simulation restored into must have the same
one set (its current loads are captured, though they are re-evaluated before they are read).

A :class:`SimulationCheckpoint` converts to and from a dict of numpy arrays (scalars as 0-d
arrays, no object dtype), so it can be written with ``np.save(..., allow_pickle=False)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from .contacts import Contact
from .errors import TissueError
from .propagation import MAX_DEPTH, Propagation
from .statehash import digest_parts, model_digest

if TYPE_CHECKING:
    from .simulation import Simulation


class CheckpointMismatchError(TissueError):
    """A checkpoint that does not fit the simulation it is restored into (another model, other
    settings, another body force) or whose arrays are not what a capture writes."""


#: Each field's dtype and shape, with N nodes, S springs, C contacts; "" a scalar, "*" any
#: length. The integer arrays keep the simulation's own dtypes, so a restore changes none.
_FIELDS: dict[str, tuple[str, tuple]] = {
    "node_position": ("f8", ("N", 3)),
    "node_velocity": ("f8", ("N", 3)),
    "spring_relaxation_force": ("f8", ("S",)),
    "node_load": ("f8", ("*", 3)),  # (N, 3) with a body force, else (0, 3)
    "order": ("i4", ("*",)),
    "queue_order": ("i4", ("*",)),
    "queue_node_depth": ("i4", ("*",)),
    "queue_layer_start": ("i8", ("*",)),
    "queue_region_label": ("i4", ("*",)),
    "last_depth": ("i4", ("N",)),
    "contact_id": ("i8", ("C",)),
    "contact_node": ("i8", ("C",)),
    "contact_force": ("f8", ("C", 3)),
    "contact_target": ("f8", ("C", 3)),  # NaN for a push
    "contact_stiffness": ("f8", ("C",)),
    "contact_damping": ("f8", ("C",)),
    "contact_depth": ("i8", ("C",)),  # −1: the policy's
    "depth_contact": ("i8", ("*",)),  # the depths the queue was built with, by contact id
    "depth_value": ("i8", ("*",)),
    "time": ("f8", ()),
    "tick_s": ("f8", ()),  # NaN: no tick clock (the time accumulates)
    "tick_origin": ("f8", ()),
    "ticks": ("i8", ()),
    "next_settle_check": ("f8", ()),
    "budget_limit": ("f8", ()),
    "substep_factor": ("i8", ()),
    "raised_ticks": ("i8", ()),  # accepted ticks at a raised substep factor (tissue.guard)
    "next_contact_id": ("i8", ()),
    "total_steps": ("i8", ()),
    "topology_pending": ("b1", ()),
    "load_pending": ("b1", ()),
    "body_force": ("b1", ()),
    "body_force_seen": ("b1", ()),
    "model_digest": ("U", ()),
    "settings": ("U", ()),
}


@dataclass(frozen=True, eq=False)
class SimulationCheckpoint:
    """A simulation's state at one moment (module docstring); fields as in ``_FIELDS``."""

    node_position: np.ndarray
    node_velocity: np.ndarray
    spring_relaxation_force: np.ndarray
    node_load: np.ndarray
    order: np.ndarray
    queue_order: np.ndarray
    queue_node_depth: np.ndarray
    queue_layer_start: np.ndarray
    queue_region_label: np.ndarray
    last_depth: np.ndarray
    contact_id: np.ndarray
    contact_node: np.ndarray
    contact_force: np.ndarray
    contact_target: np.ndarray
    contact_stiffness: np.ndarray
    contact_damping: np.ndarray
    contact_depth: np.ndarray
    depth_contact: np.ndarray
    depth_value: np.ndarray
    time: float
    tick_s: float
    tick_origin: float
    ticks: int
    next_settle_check: float
    budget_limit: float
    substep_factor: int
    raised_ticks: int
    next_contact_id: int
    total_steps: int
    topology_pending: bool
    load_pending: bool
    body_force: bool
    body_force_seen: bool
    model_digest: str
    settings: str

    def as_arrays(self) -> dict[str, np.ndarray]:
        """Every field as an array (scalars 0-d), for ``np.save(..., allow_pickle=False)``."""
        return {f.name: np.asarray(getattr(self, f.name)) for f in fields(self)}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> SimulationCheckpoint:
        """The checkpoint :meth:`as_arrays` gave; CheckpointMismatchError naming the first
        field that is missing, extra or of another dtype or shape."""
        names = set(arrays)
        if names != set(_FIELDS):
            odd = sorted(names ^ set(_FIELDS))
            raise CheckpointMismatchError(f"checkpoint fields: expected {len(_FIELDS)}, odd {odd}")
        values: dict[str, Any] = {}
        for name, (dtype, shape) in _FIELDS.items():
            array = np.asarray(arrays[name])
            if array.dtype.str[1:2] != dtype[0] or (dtype != "U" and array.dtype.str[1:] != dtype):
                raise CheckpointMismatchError(f"{name}: expected dtype {dtype}, got {array.dtype}")
            if array.ndim != len(shape) or any(
                isinstance(want, int) and got != want
                for got, want in zip(array.shape, shape, strict=True)
            ):
                raise CheckpointMismatchError(f"{name}: expected shape {shape}, got {array.shape}")
            values[name] = array.item() if not shape else array
        return cls(**values)


def settings_key(sim: Simulation) -> str:
    """The settings a simulation is built with (a checkpoint restores only into the same)."""
    return repr((
        sim.method, sim.integrator, sim.ordered, sim.depth_policy, sim._max_dt,
        sim.settle_displacement, sim.settle_velocity, sim.guard, sim.whole_body_fraction,
    ))  # fmt: skip


def capture(sim: Simulation) -> SimulationCheckpoint:
    """Copies of everything that decides ``sim``'s future (module docstring); ``sim`` is not
    changed (nor refreshed: a pending topology change stays pending, and is restored so)."""
    state, contacts, live = sim.state, sim.contacts, list(sim.contacts)
    depths = sorted(sim._depths.items())
    return SimulationCheckpoint(
        node_position=state.node_position.copy(),
        node_velocity=state.node_velocity.copy(),
        spring_relaxation_force=state.spring_relaxation_force.copy(),
        node_load=contacts.node_load.copy() if sim._body_force is not None else np.zeros((0, 3)),
        order=sim._order.astype(np.int32),
        queue_order=sim._queue.order.astype(np.int32),
        queue_node_depth=sim._queue.node_depth.astype(np.int32),
        queue_layer_start=sim._queue.layer_start.astype(np.int64),
        queue_region_label=sim._queue.region_label.astype(np.int32),
        last_depth=sim._last_depth.astype(np.int32),
        contact_id=np.array([c.id for c in live], np.int64),
        contact_node=np.array([c.node for c in live], np.int64),
        contact_force=np.array([c.force for c in live], np.float64).reshape(-1, 3),
        contact_target=np.array(
            [c.target if c.target is not None else np.full(3, math.nan) for c in live], np.float64
        ).reshape(-1, 3),
        contact_stiffness=np.array([c.stiffness for c in live], np.float64),
        contact_damping=np.array([c.damping for c in live], np.float64),
        contact_depth=np.array([-1 if c.depth is None else c.depth for c in live], np.int64),
        depth_contact=np.array([k for k, _ in depths], np.int64),
        depth_value=np.array([v for _, v in depths], np.int64),
        time=float(state.time),
        tick_s=math.nan if sim._tick_s is None else float(sim._tick_s),
        tick_origin=float(sim._tick_origin),
        ticks=int(sim._ticks),
        next_settle_check=float(sim._next_settle_check),
        budget_limit=float(sim._budget.limit()),
        substep_factor=int(sim._substep_factor),
        raised_ticks=int(sim._raised_ticks),
        next_contact_id=int(contacts._next_id),
        total_steps=int(sim.total_steps),
        topology_pending=contacts.topology_version != sim._topology_seen,
        load_pending=contacts.load_version != sim._load_seen,
        body_force=sim._body_force is not None,
        body_force_seen=bool(sim._body_force_seen),
        model_digest=model_digest(sim.model).hex(),
        settings=settings_key(sim),
    )


def checkpoint_hash(checkpoint: SimulationCheckpoint) -> str:
    """The state hash of the simulation ``checkpoint`` was captured from, computed from the
    checkpoint alone (tissue.statehash.digest_parts), so off the thread that captured it."""
    cp = checkpoint
    depths = dict(zip(cp.depth_contact.tolist(), cp.depth_value.tolist(), strict=True))
    contacts = [
        (i, node, depth, depths.get(i, -1), force, target, stiffness, damping)
        for i, node, depth, force, target, stiffness, damping in zip(
            cp.contact_id.tolist(), cp.contact_node.tolist(), cp.contact_depth.tolist(),
            cp.contact_force, cp.contact_target, cp.contact_stiffness.tolist(),
            cp.contact_damping.tolist(), strict=True,
        )
    ]  # fmt: skip
    return digest_parts(
        bytes.fromhex(cp.model_digest),
        (cp.node_position, cp.node_velocity, cp.spring_relaxation_force, cp.order,
         cp.queue_order, cp.queue_node_depth, cp.last_depth),
        contacts,
        (cp.next_contact_id, len(contacts), cp.substep_factor, cp.raised_ticks, cp.ticks),
        (cp.topology_pending, cp.load_pending, cp.body_force, cp.body_force_seen),
        (cp.time, cp.tick_s, cp.tick_origin, cp.next_settle_check,
         math.nan if cp.load_pending else cp.budget_limit),
    )  # fmt: skip


def restore(sim: Simulation, checkpoint: SimulationCheckpoint) -> None:
    """Put ``checkpoint`` into ``sim``, a simulation of the same model (material included) with
    the same settings and body force. CheckpointMismatchError, before anything is changed,
    when it does not fit. The state's arrays are written in place (a room's broadcast holds
    them)."""
    _check_fits(sim, checkpoint)
    cp = checkpoint
    state, contacts = sim.state, sim.contacts
    state.node_position[...] = cp.node_position
    state.node_velocity[...] = cp.node_velocity
    state.spring_relaxation_force[...] = cp.spring_relaxation_force
    state.time = cp.time
    contacts._contacts = {
        int(i): Contact(
            int(i), int(node), force.copy(), None if np.isnan(target[0]) else target.copy(),
            float(stiffness), float(damping), None if depth < 0 else int(depth),
        )
        for i, node, force, target, stiffness, damping, depth in zip(
            cp.contact_id, cp.contact_node, cp.contact_force, cp.contact_target,
            cp.contact_stiffness, cp.contact_damping, cp.contact_depth, strict=True,
        )
    }  # fmt: skip
    contacts._next_id = cp.next_contact_id
    contacts._rebuild()
    if cp.body_force:
        contacts.node_load[...] = cp.node_load
    sim._depths = {int(k): int(v) for k, v in zip(cp.depth_contact, cp.depth_value, strict=True)}
    sim._last_depth[...] = cp.last_depth
    sim._queue = Propagation(
        cp.queue_order.copy(), cp.queue_node_depth.copy(), cp.queue_layer_start.copy(),
        cp.queue_region_label.copy(),
    )  # fmt: skip
    sim._set_order(cp.order.copy())  # the active mask, springs, stepper: as the lifecycle does
    sim._stable_dt_key = None
    sim._substep_factor = cp.substep_factor
    sim._raised_ticks = cp.raised_ticks
    sim._tick_s = None if math.isnan(cp.tick_s) else cp.tick_s
    sim._tick_origin = cp.tick_origin
    sim._ticks = cp.ticks
    sim._next_settle_check = cp.next_settle_check
    sim._budget.set_limit(cp.budget_limit)
    sim._body_force_seen = cp.body_force_seen
    sim.total_steps = cp.total_steps
    sim._topology_seen = -1 if cp.topology_pending else contacts.topology_version
    sim._load_seen = -1 if cp.load_pending else contacts.load_version


def _check_fits(sim: Simulation, cp: SimulationCheckpoint) -> None:
    model = sim.model
    if cp.model_digest != model_digest(model).hex():
        raise CheckpointMismatchError(
            f"checkpoint of another model or material (digest {cp.model_digest[:12]}…,"
            f" this simulation's {model_digest(model).hex()[:12]}…)"
        )
    if cp.settings != settings_key(sim):
        raise CheckpointMismatchError(
            f"checkpoint of a simulation with other settings: {cp.settings},"
            f" this one {settings_key(sim)}"
        )
    if cp.body_force != (sim._body_force is not None):
        raise CheckpointMismatchError(
            f"checkpoint {'with' if cp.body_force else 'without'} a body force, this simulation"
            f" {'has one' if sim._body_force is not None else 'has none'}"
        )
    if cp.body_force and cp.node_load.shape != (model.node_count, 3):
        raise CheckpointMismatchError(f"node_load: expected ({model.node_count}, 3)")
    n, s, c = model.node_count, model.spring_count, cp.contact_id.size
    sizes = {"N": n, "S": s, "C": c}
    for name, (_, shape) in _FIELDS.items():
        want = tuple(sizes.get(d, d) for d in shape)
        got = np.shape(getattr(cp, name))
        if any(w != "*" and g != w for g, w in zip(got, want, strict=True)):
            raise CheckpointMismatchError(f"{name}: expected shape {want}, got {got}")
    _check_indices(model, cp)


def _check_indices(model, cp: SimulationCheckpoint) -> None:
    """Node indices in range and contacts on distinct free nodes (an index out of range would
    be read by a numba kernel unchecked)."""
    n = model.node_count
    for name in ("order", "queue_order", "contact_node"):
        nodes = getattr(cp, name)
        if nodes.size and (nodes.min() < 0 or nodes.max() >= n):
            raise CheckpointMismatchError(f"{name}: node indices outside [0, {n})")
    if np.unique(cp.order).size != cp.order.size:
        raise CheckpointMismatchError("order: a node appears twice in the active set")
    nodes = cp.contact_node
    if np.unique(nodes).size != nodes.size or np.any(model.node_fixed[nodes]):
        raise CheckpointMismatchError("contact_node: contacts on a fixed node or sharing one")
    ids = cp.contact_id
    if ids.size and (np.unique(ids).size != ids.size or ids.max() >= cp.next_contact_id):
        raise CheckpointMismatchError("contact_id: repeated ids, or ids at or past the next id")
    queue = cp.queue_order.size
    if cp.queue_node_depth.size != queue or cp.queue_region_label.size != queue:
        raise CheckpointMismatchError("queue: its order, depths and labels differ in length")
    if cp.depth_contact.size != cp.depth_value.size:
        raise CheckpointMismatchError("depth_contact: one depth per contact id expected")
    depth = cp.contact_depth
    if depth.size and (depth.min() < -1 or depth.max() > MAX_DEPTH):
        raise CheckpointMismatchError(f"contact_depth: expected -1 or 0..{MAX_DEPTH}")
    if cp.substep_factor < 1 or cp.ticks < 0 or cp.raised_ticks < 0:
        raise CheckpointMismatchError("substep_factor / raised_ticks / ticks: out of range")
