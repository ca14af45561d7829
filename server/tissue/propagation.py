"""Force propagation: the multi-source breadth-first search that builds the update queue.

docs/design.md §1: an external force on a node spreads outward layer by layer over the spring
graph; a
breadth-first search from the contacted nodes builds a queue ordered by depth, each node once,
stopping at the penetration depth n. Nodes past n are not simulated.

With several contacts (several users), every contact node enters the head of one queue, then
every region's layer 1, then layer 2, ...: equal depth means equal priority across regions.
Regions that overlap (or touch) are one joint region: a node reached from two contacts is
visited once, at its smallest depth.

Depth counts springs over the model's adjacency: on a lattice, the 6-, 18- or 26-neighbourhood
it was built with (tissue.lattice); on a mesh, its edges. Fixed nodes are never entered: a force
does not propagate through the body's attachment.

Contacts may ask for different depths (adaptive depth, tissue.depth). A node is then in the
region when some contact c reaches it within its own depth n_c; found by one search whose
sources start staggered (contact c enters at level max(n) − n_c), after which a second search
from all contacts, restricted to that set, orders it by layer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .errors import InvalidArgumentError
from .forces import _JIT
from .model import Model

#: Deepest penetration depth the engine accepts, in springs.
MAX_DEPTH = 1000


@dataclass(frozen=True, eq=False)
class Propagation:
    """The update queue of a set of contacts.

    Attributes:
        order: (K,) int32. Node indices in queue order: every contact node, then layer 1, ...
        node_depth: (K,) int32. Layer of each queued node (0 for contact nodes), ascending.
        layer_start: (L + 1,) int64. order[layer_start[d] : layer_start[d + 1]] is layer d.
        region_label: (K,) int32. Which region (connected component) each queued node is in,
            numbered 0.. in order of first appearance in the queue.
    """

    order: np.ndarray
    node_depth: np.ndarray
    layer_start: np.ndarray
    region_label: np.ndarray

    @property
    def node_count(self) -> int:
        return int(self.order.size)

    @property
    def region_count(self) -> int:
        return int(self.region_label.max()) + 1 if self.region_label.size else 0

    def region_sizes(self) -> np.ndarray:
        """(R,) int64: nodes in each region."""
        return np.bincount(self.region_label, minlength=self.region_count)


@numba.njit(**_JIT)
def _bfs(offset, neighbour, blocked, sources, start_level, max_level, allowed, level_out, queue):
    """Level-synchronous BFS; returns the number of nodes queued.

    Source s enters at level start_level[s]; a node is queued at the first level it is reached,
    and expanded only while its level < max_level. ``allowed`` (bool per node) restricts the
    search when its first entry is set, otherwise every unblocked node is allowed. level_out
    must be −1 for every node on entry; queued nodes are left with their level, so the caller
    resets them afterwards (cost proportional to the region, not the model).
    """
    restrict = allowed.size > 0
    count = 0
    head = 0
    order = np.argsort(start_level, kind="mergesort")
    next_source = 0
    level = 0
    while True:
        while next_source < sources.size and start_level[order[next_source]] == level:
            s = sources[order[next_source]]
            next_source += 1
            if level_out[s] < 0:
                level_out[s] = level
                queue[count] = s
                count += 1
        tail = count
        if head == tail and next_source >= sources.size:
            break
        if level < max_level:
            while head < tail:
                i = queue[head]
                head += 1
                for e in range(offset[i], offset[i + 1]):
                    j = neighbour[e]
                    if level_out[j] < 0 and not blocked[j] and (not restrict or allowed[j]):
                        level_out[j] = level + 1
                        queue[count] = j
                        count += 1
        else:
            head = tail
        level += 1
        if level > max_level and next_source >= sources.size:
            break
    return count


@numba.njit(**_JIT)
def _label_regions(offset, neighbour, order, in_region, label_scratch, labels_out):
    """Connected components of the queued set, labelled in queue order."""
    count = order.size
    stack = np.empty(count, np.int32)
    next_label = 0
    for idx in range(count):
        start = order[idx]
        if label_scratch[start] >= 0:
            continue
        label_scratch[start] = next_label
        top = 0
        stack[top] = start
        top += 1
        while top > 0:
            top -= 1
            i = stack[top]
            for e in range(offset[i], offset[i + 1]):
                j = neighbour[e]
                if in_region[j] and label_scratch[j] < 0:
                    label_scratch[j] = next_label
                    stack[top] = j
                    top += 1
        next_label += 1
    for idx in range(count):
        labels_out[idx] = label_scratch[order[idx]]
        label_scratch[order[idx]] = -1


class PropagationSearch:
    """Builds :class:`Propagation` queues on one model, reusing its scratch arrays.

    Scratch arrays are kept between calls and reset in time proportional to the region, so a
    queue of 891 nodes costs microseconds on a model of any size.
    """

    def __init__(self, model: Model) -> None:
        self.model = model
        self._level = np.full(model.node_count, -1, np.int32)
        self._label = np.full(model.node_count, -1, np.int32)
        self._member = np.zeros(model.node_count, dtype=bool)
        self._queue = np.empty(model.node_count, np.int32)
        self._none = np.zeros(0, dtype=bool)

    def search(self, contact_node: np.ndarray, contact_depth: np.ndarray) -> Propagation:
        """The queue for contacts on ``contact_node`` with penetration depths ``contact_depth``.

        Args:
            contact_node: (C,) int, node indices (may repeat: one node, several forces).
            contact_depth: (C,) int, depth n of each contact, 0 <= n <= MAX_DEPTH.
        """
        model = self.model
        nodes = np.asarray(contact_node, dtype=np.int64).ravel()
        depths = np.asarray(contact_depth, dtype=np.int64).ravel()
        if nodes.shape != depths.shape:
            raise InvalidArgumentError("contact_depth", depths.shape, f"shape {nodes.shape}")
        if nodes.size and (nodes.min() < 0 or nodes.max() >= model.node_count):
            bad = int(nodes[(nodes < 0) | (nodes >= model.node_count)][0])
            raise InvalidArgumentError("contact_node", bad, f"in [0, {model.node_count})")
        if depths.size and (depths.min() < 0 or depths.max() > MAX_DEPTH):
            bad = int(depths[(depths < 0) | (depths > MAX_DEPTH)][0])
            raise InvalidArgumentError("depth", bad, f"an integer in [0, {MAX_DEPTH}]")
        free = ~model.node_fixed[nodes]
        nodes, depths = nodes[free].astype(np.int32), depths[free]
        if nodes.size == 0:
            empty = np.zeros(0, np.int32)
            return Propagation(empty, empty, np.zeros(1, np.int64), empty)

        offset, neighbour = model.adjacency_offset, model.adjacency_node
        deepest = int(depths.max())
        if np.all(depths == deepest):
            count = _bfs(
                offset,
                neighbour,
                model.node_fixed,
                nodes,
                np.zeros(nodes.size, np.int64),
                deepest,
                self._none,
                self._level,
                self._queue,
            )
        else:
            reach = _bfs(
                offset,
                neighbour,
                model.node_fixed,
                nodes,
                deepest - depths,
                deepest,
                self._none,
                self._level,
                self._queue,
            )
            members = self._queue[:reach].copy()
            self._level[members] = -1
            self._member[members] = True
            count = _bfs(
                offset,
                neighbour,
                model.node_fixed,
                nodes,
                np.zeros(nodes.size, np.int64),
                MAX_DEPTH,
                self._member,
                self._level,
                self._queue,
            )
            self._member[members] = False
        order = self._queue[:count].copy()
        node_depth = self._level[order].copy()
        self._level[order] = -1
        layer_start = np.searchsorted(node_depth, np.arange(int(node_depth[-1]) + 2)).astype(
            np.int64
        )
        labels = np.empty(count, np.int32)
        self._member[order] = True
        _label_regions(offset, neighbour, order, self._member, self._label, labels)
        self._member[order] = False
        return Propagation(order, node_depth, layer_start, labels)


def propagate(model: Model, contact_node, depth) -> Propagation:
    """One-off :meth:`PropagationSearch.search`; ``depth`` is an int or one per contact."""
    nodes = np.atleast_1d(np.asarray(contact_node))
    depths = np.broadcast_to(np.asarray(depth), nodes.shape)
    return PropagationSearch(model).search(nodes, depths)


def half_space_count(depth: int) -> int:
    """N(n) = (n+1)(2n²+4n+3)/3: nodes within n axis steps of a surface node of a half-space
    lattice with 6 neighbours (docs/design.md §1; 891 at n = 10)."""
    n = int(depth)
    return (n + 1) * (2 * n * n + 4 * n + 3) // 3
