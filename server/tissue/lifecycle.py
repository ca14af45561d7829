"""The region lifecycle: which nodes are simulated, in which order, and by which stepper.

The simulated ("active") set is the propagation queue of the current contacts plus every node
that left the queue but has not yet settled (its displacement from rest under
``settle_displacement`` and its speed under ``settle_velocity``). Settle checks group those
lingering nodes into connected components and let a component go only when every node in it has
settled; then its nodes are put exactly at rest. Hence the invariant this module keeps:

    every node outside the active set is exactly at its rest position, at rest.

It holds at the start (the rest state), for nodes past the depth (never moved), and for nodes
let go (snapped to rest, within tolerance). So when a region moves, shrinks, splits or its force
ends, no node is left frozen away from rest at its edge. When the active set changes, the
stepper that steps it is chosen once (tissue.steppers.choose_stepper).
"""

from __future__ import annotations

import numpy as np

from .bands import spring_bands
from .contacts import Contact
from .depth import FixedDepth
from .integrators import incident_springs
from .propagation import _label_regions
from .steppers import Stepper, choose_stepper

#: Simulated time between settle checks of the lingering nodes, s: they are let go this much
#: later at most, still simulated meanwhile (figures: docs/performance/engine.md).
SETTLE_CHECK_INTERVAL = 0.01
#: The same while the whole body is active, when letting nodes go saves nothing until the
#: active set falls back under WHOLE_BODY_FRACTION (docs/performance/engine.md).
WHOLE_BODY_SETTLE_CHECK_INTERVAL = 0.05
#: Share of the free nodes above which the propagation regions give way to the whole body,
#: where the banded step costs less than the region (docs/performance/engine.md). The switch
#: changes no physics: the nodes past the depth join at rest, as lingering nodes.
WHOLE_BODY_FRACTION = 0.4


class RegionLifecycle:
    """The lifecycle's part of Simulation (a mixin: it reads the simulation's model, contacts
    and state)."""

    _stepper: Stepper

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
        self._raised_ticks = 0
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
        self._springs = (
            incident_springs(self.model, self._order)
            if self.model.has_relaxation or self.integrator == "implicit_euler"
            else np.zeros(0, np.int32)
        )
        self._choose_stepper()

    def _choose_stepper(self) -> None:
        """Pick the stepping path of the active set (once per active set or body force)."""
        self._stepper = choose_stepper(
            self.model,
            self._order,
            self._springs,
            self.contacts.kernel(),
            banded_scratch=self._band_scratch_for() if self._banded else None,
            integrator=self.integrator,
            ordered=self.ordered and self.method == "propagation",
            guard=self.guard,
            body_force=self._body_force,
            apply_body_force=self._apply_body_force,
        )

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
        self.state.node_position[gone] = self.model.node_rest_position[gone]
        self.state.node_velocity[gone] = 0.0
        if self.model.has_relaxation:
            touching = incident_springs(self.model, gone)
            still = self._active.copy()
            still[gone] = False
            keep = (
                still[self.model.spring_node[touching, 0]]
                | still[self.model.spring_node[touching, 1]]
            )
            self.state.spring_relaxation_force[touching[~keep]] = 0.0
        self._set_order(np.concatenate([self._queue.order, lingering[~release]]))
        self._load_seen = -1

    def _region_count(self) -> int:
        """Connected regions of the active set, labelled once per active set (labelling the
        whole body costs a noticeable share of a cycle: docs/performance/engine.md)."""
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
