"""External loads: pushes (a force vector on a node, the paper's input) and drags (a stiff
virtual coupling from a tool position to a node, what a mouse or haptic device gives).

Every contact reports its reaction: the force the tissue exerts on the tool, N, which is what a
haptic device renders. For a drag it is the coupling force reversed, k_c·(x − target) + c_c·v;
for a push it is the tissue's internal (spring and damping) force on the contacted node, which
tends to −F as the tissue comes to rest.

Contact ids are small integers, never reused within one :class:`Contacts`. One node carries at
most one contact: the room's locks give each contact node to one user, and two loads on one
node are one load (add the vectors).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import InvalidArgumentError, check_non_negative, check_positive
from .forces import KernelContacts
from .model import Model

#: Largest force magnitude a push may apply, N (a named limit; far above any hand's force).
MAX_FORCE = 1000.0
#: Default drag coupling stiffness, as a multiple of the stiffness of the node's own springs.
#: Twice the node's spring sum keeps the tool within a third of the way from node to target at
#: equilibrium while raising the node's ω_max bound by only √2 (tissue.stability).
DRAG_STIFFNESS_FACTOR = 2.0
#: Default drag coupling damping ratio (critical = 1) of the node on its coupling spring.
DRAG_DAMPING_RATIO = 0.5


@dataclass
class Contact:
    """One load on one node.

    Attributes:
        id: the contact's id.
        node: the contacted node index.
        force: (3,) float64, N. Constant applied force (a push); zero for a drag.
        target: (3,) float64, m, or None. The tool position a drag couples the node to.
        stiffness: N/m. Drag coupling stiffness k_c (0 for a push).
        damping: N·s/m. Drag coupling damping c_c (0 for a push).
        depth: penetration depth n of this contact's region, in springs, or None for the
            simulation's depth policy to choose.
    """

    id: int
    node: int
    force: np.ndarray
    target: np.ndarray | None
    stiffness: float
    damping: float
    depth: int | None

    @property
    def kind(self) -> str:
        return "drag" if self.target is not None else "push"


def check_vector(argument: str, value, *, limit: float | None = None) -> np.ndarray:
    """Return ``value`` as a finite (3,) float64 array, with |value| <= limit if given."""
    # Three Python floats (every drag's target) are checked without numpy's per-call cost
    # (docs/performance/server.md, "The physics handoff").
    if type(value) in (tuple, list) and len(value) == 3 and all(type(v) is float for v in value):
        x, y, z = value
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            raise InvalidArgumentError(argument, list(value), "three finite numbers")
        if limit is not None and math.hypot(x, y, z) > limit:
            raise InvalidArgumentError(argument, list(value), f"a magnitude <= {limit}")
        return np.array(value, dtype=np.float64)
    try:
        vector = np.array(value, dtype=np.float64).reshape(3)
    except (TypeError, ValueError):
        raise InvalidArgumentError(argument, value, "three numbers") from None
    if not np.all(np.isfinite(vector)):
        raise InvalidArgumentError(argument, vector.tolist(), "three finite numbers")
    if limit is not None and float(np.linalg.norm(vector)) > limit:
        raise InvalidArgumentError(argument, vector.tolist(), f"a magnitude <= {limit}")
    return vector


def check_depth(argument: str, depth) -> int | None:
    """Return ``depth`` as a non-negative int (or None), else raise."""
    from .propagation import MAX_DEPTH

    if depth is None:
        return None
    if isinstance(depth, bool) or not isinstance(depth, int | np.integer):
        raise InvalidArgumentError(argument, depth, "an integer number of springs, or None")
    if not 0 <= int(depth) <= MAX_DEPTH:
        raise InvalidArgumentError(argument, depth, f"an integer in [0, {MAX_DEPTH}]")
    return int(depth)


class Contacts:
    """The live contacts of one simulation, kept as kernel arrays (KernelContacts).

    ``version`` increases on every change, so a simulation knows when to rebuild its queue
    (contacts added, removed or re-depthed) or only refresh the loads (targets, forces moved).
    """

    def __init__(self, model: Model, *, max_force: float = MAX_FORCE) -> None:
        self.model = model
        self.max_force = check_positive("max_force", max_force)
        self._contacts: dict[int, Contact] = {}
        self._next_id = 1
        self.topology_version = 0
        self.load_version = 0
        self._node_contact = np.full(model.node_count, -1, np.int32)
        self.node_load = np.zeros((model.node_count, 3))
        self._kernel: KernelContacts | None = None
        self._slot: dict[int, int] = {}

    def __len__(self) -> int:
        return len(self._contacts)

    def __iter__(self):
        return iter(list(self._contacts.values()))

    def __contains__(self, contact_id: int) -> bool:
        return contact_id in self._contacts

    def get(self, contact_id: int) -> Contact:
        try:
            return self._contacts[contact_id]
        except KeyError:
            raise InvalidArgumentError("contact_id", contact_id, "a live contact id") from None

    def on_node(self, node: int) -> Contact | None:
        """The contact on ``node``, if any."""
        return next((c for c in self._contacts.values() if c.node == node), None)

    def _check_free_node(self, node) -> int:
        index = self.model.check_node("node", node)
        if self.model.node_fixed[index]:
            raise InvalidArgumentError("node", index, "a free node (this one is fixed)")
        holder = self.on_node(index)
        if holder is not None:
            raise InvalidArgumentError(
                "node", index, f"a node without a contact (contact {holder.id} holds it)"
            )
        return index

    def add_push(self, node, force, *, depth=None) -> int:
        """Apply a constant ``force`` (N) to ``node``; returns the contact id."""
        index = self._check_free_node(node)
        vector = check_vector("force", force, limit=self.max_force)
        return self._add(Contact(0, index, vector, None, 0.0, 0.0, check_depth("depth", depth)))

    def add_drag(self, node, target, *, stiffness=None, damping=None, depth=None) -> int:
        """Couple ``node`` to the tool at ``target`` (m) by a spring of ``stiffness`` (N/m).

        Defaults: stiffness DRAG_STIFFNESS_FACTOR × the sum of the node's spring stiffnesses;
        damping DRAG_DAMPING_RATIO × the critical damping 2·√(k_c·m) of the node on it.
        """
        index = self._check_free_node(node)
        point = check_vector("target", target)
        model = self.model
        if stiffness is None:
            begin, end = model.adjacency_offset[index], model.adjacency_offset[index + 1]
            spring_sum = float(model.adjacency_stiffness[begin:end].sum())
            stiffness = DRAG_STIFFNESS_FACTOR * spring_sum
        stiffness = check_positive("stiffness", stiffness)
        if damping is None:
            damping = DRAG_DAMPING_RATIO * 2.0 * math.sqrt(stiffness * model.node_mass[index])
        damping = check_non_negative("damping", damping)
        return self._add(
            Contact(0, index, np.zeros(3), point, stiffness, damping, check_depth("depth", depth))
        )

    def move(self, contact_id: int, target) -> None:
        """Move a drag's tool to ``target``, m."""
        contact = self.get(contact_id)
        if contact.target is None:
            raise InvalidArgumentError("contact_id", contact_id, "a drag (this is a push)")
        contact.target = check_vector("target", target)
        self._refresh_loads()

    def slot(self, contact_id: int) -> int:
        """The row of ``contact_id`` in the kernel arrays (:meth:`kernel`)."""
        self.kernel()
        self.get(contact_id)
        return self._slot[contact_id]

    def moved_in_kernel(self, contact_id: int, target: np.ndarray) -> None:
        """A drag's tool moved to ``target`` (a checked (3,) float64 array, m) whose kernel row
        a compiled call wrote already (tissue.moving_batch): :meth:`move` less the write."""
        self.get(contact_id).target = target
        self.load_version += 1

    def set_force(self, contact_id: int, force) -> None:
        """Change a push's force, N."""
        contact = self.get(contact_id)
        if contact.target is not None:
            raise InvalidArgumentError("contact_id", contact_id, "a push (this is a drag)")
        contact.force = check_vector("force", force, limit=self.max_force)
        self._refresh_loads()

    def set_depth(self, contact_id: int, depth) -> None:
        contact = self.get(contact_id)
        depth = check_depth("depth", depth)
        if depth != contact.depth:
            contact.depth = depth
            self.topology_version += 1

    def remove(self, contact_id: int) -> Contact:
        """End a contact; returns it."""
        contact = self.get(contact_id)
        del self._contacts[contact_id]
        self._rebuild()
        return contact

    def clear(self) -> None:
        self._contacts.clear()
        self._rebuild()

    def kernel(self) -> KernelContacts:
        """The contacts as kernel arrays (rebuilt only after a change)."""
        if self._kernel is None:
            self._rebuild()
        return self._kernel  # type: ignore[return-value]

    def _add(self, contact: Contact) -> int:
        contact.id = self._next_id
        self._next_id += 1
        self._contacts[contact.id] = contact
        self._rebuild()
        return contact.id

    def _rebuild(self) -> None:
        self._node_contact[self._node_contact >= 0] = -1
        count = max(1, len(self._contacts))
        force = np.zeros((count, 3))
        target = np.zeros((count, 3))
        stiffness = np.zeros(count)
        damping = np.zeros(count)
        node = np.full(count, -1, np.int32)
        self._slot = {}
        for slot, contact in enumerate(self._contacts.values()):
            self._slot[contact.id] = slot
            self._node_contact[contact.node] = slot
            force[slot] = contact.force
            if contact.target is not None:
                target[slot] = contact.target
            stiffness[slot] = contact.stiffness
            damping[slot] = contact.damping
            node[slot] = contact.node
        self._kernel = KernelContacts(
            self._node_contact, force, target, stiffness, damping, self.node_load, node
        )
        self.topology_version += 1
        self.load_version += 1

    def _refresh_loads(self) -> None:
        kernel = self.kernel()
        for contact_id, slot in self._slot.items():
            contact = self._contacts[contact_id]
            kernel.contact_force[slot] = contact.force
            if contact.target is not None:
                kernel.contact_target[slot] = contact.target
        self.load_version += 1
