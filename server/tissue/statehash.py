"""A digest of everything in a Simulation that influences its future (Simulation.state_hash).

Two simulations of the same model with equal digests take the same steps from here on, bit for
bit: the digest covers the state (positions, velocities, the materials' internal forces), the
material, the contacts, the active set in its order, the propagation queue and the depths it
was built with, the guard (its substep factor, its budget, whether a reset is pending), the
clock (time, tick count) and the settle schedule. What is derived from these (packed regions,
bands, scratch buffers, the body force's current loads) is left out. Arrays are hashed by their
bytes in a fixed dtype, so the digest is the same in every process (docs/performance/engine.md
says when results, and so digests, depend on the CPU and the numba version).
"""

from __future__ import annotations

import hashlib
import math
import weakref
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .model import Model

if TYPE_CHECKING:
    from .simulation import Simulation

#: Bytes of the blake2b digest.
DIGEST_SIZE = 16

_model_digests: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def state_hash(sim: Simulation) -> str:
    """The hex digest of ``sim`` (module docstring)."""
    state = sim.state
    contacts = [
        (c.id, c.node, -1 if c.depth is None else c.depth, sim._depths.get(c.id, -1),
         c.force, c.target if c.target is not None else np.full(3, math.nan), c.stiffness,
         c.damping)
        for c in sim.contacts
    ]  # fmt: skip
    pending = (
        sim.contacts.topology_version != sim._topology_seen,
        sim.contacts.load_version != sim._load_seen,
        sim._body_force is not None,
        sim._body_force_seen,
    )
    return digest_parts(
        model_digest(sim.model),
        (state.node_position, state.node_velocity, state.spring_relaxation_force, sim._order,
         sim._queue.order, sim._queue.node_depth, sim._last_depth),
        contacts,
        (sim.contacts._next_id, len(contacts), sim._substep_factor, sim._raised_ticks,
         sim._ticks),
        pending,
        (state.time, math.nan if sim._tick_s is None else sim._tick_s, sim._tick_origin,
         sim._next_settle_check, math.nan if pending[1] else sim._budget.limit()),
    )  # fmt: skip


def digest_parts(
    model: bytes,
    arrays: Sequence[np.ndarray],
    contacts: Sequence[tuple],
    counters: Sequence[int],
    pending: Sequence[bool],
    clock: Sequence[float],
) -> str:
    """The digest of a simulation given as its parts (state_hash gathers them from a
    simulation, tissue.checkpoint from a checkpoint): the model's digest; the state, the active
    set, the queue and the last depths; per contact (id, node, own depth or −1, queue depth or
    −1, force, target or NaN, stiffness, damping); the counters (next contact id, contacts,
    substep factor, ticks at a raised factor, ticks); what is pending (a topology refresh, a
    budget, a body force, its first evaluation); the clock (time, tick or NaN, tick origin,
    next settle check, budget limit or NaN while a new one is pending)."""
    digest = hashlib.blake2b(digest_size=DIGEST_SIZE)
    digest.update(model)
    _arrays(digest, *arrays)
    for id_, node, depth, queue_depth, force, target, stiffness, damping in contacts:
        _arrays(digest, np.array([id_, node, depth, queue_depth]))
        _arrays(digest, force, target, np.array([stiffness, damping]))
    _arrays(digest, np.array(counters), np.array(pending), np.array(clock))
    return digest.hexdigest()


def model_digest(model: Model) -> bytes:
    """The digest of the model's geometry and material (cached: a Model is not changed in
    place; Simulation.set_material makes a new one)."""
    cached = _model_digests.get(model)
    if cached is None:
        digest = hashlib.blake2b(digest_size=DIGEST_SIZE)
        _arrays(
            digest,
            model.node_rest_position,
            model.node_mass,
            model.node_damping,
            model.node_fixed,
            model.spring_node,
            model.spring_rest_length,
            model.spring_stiffness,
            model.spring_damping,
            model.spring_relaxation_stiffness,
            model.spring_relaxation_time,
            model.spring_stiffening,
        )
        cached = digest.digest()
        _model_digests[model] = cached
    return cached


def _arrays(digest, *arrays: np.ndarray) -> None:
    for array in arrays:
        array = np.asarray(array)
        kind = {"f": np.float64, "b": np.bool_}.get(array.dtype.kind, np.int64)
        fixed = np.ascontiguousarray(array, dtype=kind)
        digest.update(f"{fixed.dtype.str}{fixed.shape}".encode())
        # Its buffer, not a copy: hashlib hashes it with the GIL released (tobytes() held it
        # for a copy of each array: tens of ms on a 64³ body; docs/performance/abuse.md).
        digest.update(_buffer(fixed))


def _buffer(array: np.ndarray) -> memoryview:
    """A C-contiguous array's bytes as a flat view (the bytes tobytes() would copy)."""
    return array.reshape(-1).data.cast("B") if array.size else memoryview(b"")
