"""Leases: a grab holds its contact node, and the nodes near it, exclusively (docs/design.md §2).

The paper's follow-up (J. Med. Syst.) keeps a shared tissue consistent with token control; here
each grab takes a lease on its contact node and every node within ``radius`` (rest distance) of
it. A second user's grab on a leased node is refused, naming the holder. A lease ends when its
user releases, disconnects or is removed, when it sees no activity for ``timeout_s``, when an
instructor overrides it, or on a reset. Every change is reported as a ``lock`` event (SPEC §7.7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass
class Lease:
    """``user`` holds ``nodes`` (sorted) around ``contact``; last active at ``touched_s``."""

    user: int
    contact: int
    nodes: np.ndarray
    touched_s: float


class LeaseTable:
    """Who holds which nodes. ``rest_position`` (N, 3) m; ``radius`` m; ``timeout_s`` s."""

    def __init__(self, rest_position: np.ndarray, radius: float, timeout_s: float) -> None:
        self.node_count = len(rest_position)
        self.radius = float(radius)
        self.timeout_s = float(timeout_s)
        self._tree = cKDTree(rest_position) if self.radius > 0 else None
        self._rest = rest_position
        self.holder = np.full(self.node_count, -1, dtype=np.int64)  # user id per node, −1 free
        self.leases: dict[int, Lease] = {}

    def nodes_around(self, contact: int) -> np.ndarray:
        """Sorted nodes a lease on ``contact`` covers."""
        if self._tree is None:
            return np.array([contact], dtype=np.int64)
        found = self._tree.query_ball_point(self._rest[contact], self.radius)
        return np.unique(np.asarray([contact, *found], dtype=np.int64))

    def conflict(self, user: int, contact: int) -> int | None:
        """The user holding a node a lease of ``user`` on ``contact`` would need, else None."""
        holders = self.holder[self.nodes_around(contact)]
        others = holders[(holders >= 0) & (holders != user)]
        return int(others[0]) if others.size else None

    def acquire(self, user: int, contact: int, now_s: float) -> Lease:
        """Lease ``contact`` (and its radius) to ``user``; call :meth:`conflict` first."""
        self.release(user)
        nodes = self.nodes_around(contact)
        self.holder[nodes] = user
        lease = Lease(user, contact, nodes, now_s)
        self.leases[user] = lease
        return lease

    def release(self, user: int) -> Lease | None:
        """End ``user``'s lease; the lease ended, or None if it held none."""
        lease = self.leases.pop(user, None)
        if lease is not None:
            self.holder[lease.nodes] = -1
        return lease

    def touch(self, user: int, now_s: float) -> None:
        lease = self.leases.get(user)
        if lease is not None:
            lease.touched_s = now_s

    def expired(self, now_s: float) -> list[int]:
        """Users whose lease saw no activity for ``timeout_s``."""
        return [u for u, lease in self.leases.items() if now_s - lease.touched_s > self.timeout_s]

    def clear(self) -> list[Lease]:
        ended = list(self.leases.values())
        self.leases.clear()
        self.holder[:] = -1
        return ended
