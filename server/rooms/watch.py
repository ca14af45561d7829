"""What the watchers of a room hold: one view per role, advanced once per send (SPEC §1.6).

Observers never act on the organ and instructors seldom do (a demonstration grab: at their
threshold the view is the share itself, below); they look at it, and a class has a hundred.
Each role's watchers follow a :class:`WatchView`: the state every watcher in step with it holds,
advanced once per send, and the frames that bring a watcher from any of its recent states to the
current one. Watchers whose last frame came from the same view state (its ``serial``) are
sent the same nodes, so each such group's frame is encoded once and renumbered per client
(:func:`wire.renumber_frame`): its own frame number, based on its own previous frame (SPEC
§1.6). A delta encoded per watcher cost a class's room its physics rate
(docs/decisions/shared-encoding.md).

A view sends a node when its quantised position differs from what the view holds by more than
the view's threshold on some axis, and, once a node has stopped (its quantised value equal in two
shares running), whatever small difference is left: so a watcher's error is below the threshold
(plus the quantum's half-step) while a node moves, and none once it rests. With the instructors'
threshold (the room's delta threshold: half a quantum, any change) the view is the share itself.
The observers' default, ``observer_threshold_m`` = 50 µm, is a third of a pixel on the paper box
across 800 pixels, and cuts their frames severalfold (docs/decisions/observer-threshold.md).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable

import numba
import numpy as np

import wire

from .clients import Client
from .delta import Quantiser, Shared


class WatchView:
    """The state a role's watchers hold (module docstring), and their frames.

    Attributes:
        threshold_m: a node is sent when it moved more than this (m, per axis) from the view.
        serial: the number of the view's current state, 1, 2, ... (one per share it took).
        held: (N, 3) float32 m, what a watcher holds once it applied the view's frames: the
            decoder's own arithmetic, so exactly.
    """

    #: How many states back a watcher may be and still get a delta (else a snapshot).
    HISTORY = 64

    def __init__(self, quantiser: Quantiser, threshold_m: float, start: Shared) -> None:
        if not threshold_m >= 0:  # NaN too
            raise ValueError(f"threshold_m: expected a distance >= 0 m, got {threshold_m!r}")
        self.threshold_m = float(threshold_m)
        self._box = quantiser.box
        self._minimum = np.asarray(quantiser.box.minimum, dtype=np.float64)
        self._step = np.asarray(quantiser.box.step, dtype=np.float64)
        n = len(quantiser.rest32)
        self.node_count = n
        self.held = np.empty_like(start.held)
        # The held state in both wire forms: its grid indices (where ``on_grid``) and the
        # displacement the full form must carry for a decoder to hold ``held``.
        self._grid = np.zeros((n, 3), np.uint16)
        self._displacement = np.empty((n, 3), np.float32)
        self._on_grid = np.zeros(n, dtype=bool)
        _take_all(start.held, start.value, start.quantised is not None,
                  start.quantised if start.quantised is not None else self._grid,
                  self._minimum, self._step, self.held, self._grid, self._displacement,
                  self._on_grid)  # fmt: skip
        self._share = start  # the last share taken: the view's tick and time are its
        self.serial = 1
        #: The last snapshot encoded, and of which state (a class joining at once shares it).
        self._snapshot_made: tuple[int, bytes] = (0, b"")
        self._changes: deque[tuple[int, np.ndarray]] = deque(maxlen=self.HISTORY)

    def advance(self, shared: Shared) -> None:
        """Take the share of a send: the nodes to send join the view (nothing if it has it)."""
        if shared is self._share:
            return
        index_out = np.empty(self.node_count, np.int64)
        grid = shared.quantised if shared.quantised is not None else self._grid
        count = _advance_view(
            shared.held, shared.value, shared.quantised is not None, grid, self._share.held,
            self.threshold_m, self._minimum, self._step, self.held, self._grid,
            self._displacement, self._on_grid, index_out,
        )  # fmt: skip
        self._share = shared
        self.serial += 1
        self._changes.append((self.serial, index_out[:count].copy()))

    @property
    def tick(self) -> int:
        return self._share.tick

    @property
    def time_s(self) -> float:
        return self._share.time_s

    def changed_since(self, serial: int) -> np.ndarray | None:
        """Nodes the view's states after ``serial`` changed (sorted), or None when ``serial`` is
        older than the history."""
        if serial == self.serial:
            return np.zeros(0, np.int64)
        if not self._changes or self._changes[0][0] > serial + 1:
            return None
        parts = [changed for number, changed in self._changes if number > serial]
        return parts[0] if len(parts) == 1 else np.unique(np.concatenate(parts))

    def snapshot(self, client: Client) -> bytes:
        """A snapshot of the view for ``client``, which then holds ``held`` (SPEC §8.3)."""
        frame_seq = client.send_state.restart(self.serial)
        serial, made = self._snapshot_made
        if serial != self.serial:  # one encoding per view state, numbered for each watcher
            box = self._box if self._on_grid.all() else None
            made = wire.encode_snapshot(1, self.tick, self.time_s, self._displacement,
                                        box=box, displacement=True)  # fmt: skip
            self._snapshot_made = (self.serial, made)
        return wire.renumber_frame(made, frame_seq, 0)

    def send(self, clients: Iterable[Client], skip_in_step: bool = True) -> None:
        """Queue each client's frame to the view's current state: one encoding per group of
        clients whose last frame came from the same state (the module docstring); with
        ``skip_in_step``, none to a client that holds it (:func:`_holds_and_settled`)."""
        groups: dict[int, list[Client]] = {}
        for client in clients:
            groups.setdefault(client.send_state.last_serial, []).append(client)
        for serial, members in groups.items():
            changed = self.changed_since(serial)
            if changed is None:  # further back than the history
                for client in members:
                    client.send_frame(self.snapshot(client))
                continue
            if skip_in_step and not changed.size:  # SPEC §1.6: none to one that holds it
                members = [c for c in members if not _holds_and_settled(c, self.serial)]
                if not members:
                    continue
            frame = self.delta(changed)
            for client in members:
                numbers = client.send_state.follow(self.serial)
                client.send_frame(wire.renumber_frame(frame, *numbers))

    def delta(self, changed: np.ndarray) -> bytes:
        """The nodes ``changed`` (sorted, unique) at the view's values, numbered 2 on base 1 for
        :func:`wire.renumber_frame` to fill in: quantised when each of them is on the grid."""
        index = changed.astype(np.uint32, copy=False)
        if self._on_grid[index].all():
            return wire.encode_quantised_delta(
                2, 1, self.tick, self.time_s, index, self._grid[index],
                node_total=self.node_count, box=self._box, displacement=True,
            )  # fmt: skip
        return wire.encode_delta(2, 1, self.tick, self.time_s, index, self._displacement[index],
                                 node_total=self.node_count, displacement=True)  # fmt: skip


#: Frames a watcher gets after its snapshot even when they carry no node (a client may wait for
#: a first delta to show that the stream works: docs/decisions/idle-rooms.md).
FRAMES_AFTER_SNAPSHOT = 2


def _holds_and_settled(client: Client, serial: int) -> bool:
    """Whether ``client``, holding the view's state (no node changed since its last frame), has
    had its frames after its snapshot; if so it now follows the view's ``serial`` without a
    frame, so it is never further back than the history for having been skipped (a room filling
    with a class sent each in-step watcher an empty delta every send period:
    docs/decisions/watchers-in-step.md)."""
    state = client.send_state
    if state.frame_seq - state.snapshot_seq < FRAMES_AFTER_SNAPSHOT:
        return False
    state.last_serial = serial
    return True


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _take(i, share_held, share_value, quantised, share_grid, minimum, step, held, grid,
          displacement, on_grid):  # fmt: skip
    """Node ``i`` of the view becomes the share's: held, grid index, and the full form's
    displacement that a decoder adds to rest to hold it (SPEC §8.4)."""
    for a in range(3):
        held[i, a] = share_held[i, a]
        if quantised:
            grid[i, a] = share_grid[i, a]
            displacement[i, a] = np.float32(minimum[a] + np.float64(share_grid[i, a]) * step[a])
        else:
            displacement[i, a] = share_value[i, a]
    on_grid[i] = quantised


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _take_all(share_held, share_value, quantised, share_grid, minimum, step, held, grid,
              displacement, on_grid):  # fmt: skip
    for i in range(share_held.shape[0]):
        _take(i, share_held, share_value, quantised, share_grid, minimum, step, held, grid,
              displacement, on_grid)  # fmt: skip


# nogil, though it runs on the event loop's thread: holding the interpreter lock here made the
# physics thread wait (docs/performance/server.md, the send kernels).
@numba.njit(cache=True, nogil=True, boundscheck=False)
def _advance_view(share_held, share_value, quantised, share_grid, last_share_held, threshold,
                  minimum, step, held, grid, displacement, on_grid, index_out):  # fmt: skip
    """One send's nodes of a view (module docstring); returns their count k, in
    ``index_out[:k]`` (increasing), and takes their share values into the view."""
    count = 0
    for i in range(held.shape[0]):
        moved = False
        differs = False
        still = True
        for a in range(3):
            d = abs(share_held[i, a] - held[i, a])
            if d > threshold:
                moved = True
            if d != 0.0:
                differs = True
            if share_held[i, a] != last_share_held[i, a]:
                still = False
        if moved or (differs and still):
            _take(i, share_held, share_value, quantised, share_grid, minimum, step, held, grid,
                  displacement, on_grid)  # fmt: skip
            index_out[count] = i
            count += 1
    return count


def warm_up() -> None:
    """Compile this module's kernels (see tissue.warmup) for both wire forms, on two nodes."""
    quantiser = Quantiser(np.zeros((2, 3)), 0.05)
    view = WatchView(quantiser, 1e-4, quantiser.shared(0, 0.0, np.zeros((2, 3))))
    view.advance(quantiser.shared(1, 0.001, np.full((2, 3), 1e-3)))
    view.advance(quantiser.shared(2, 0.002, np.full((2, 3), 1.0)))  # outside the box
