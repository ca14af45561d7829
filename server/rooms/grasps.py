"""One grasp's measures, sampled (rooms.assessment): force, breaches, tool path, tissue
displacement and the strain of the springs around the grasp.

A sample reads only the simulation and the grab, so the physics thread may take it; what it
keeps between samples is a fixed set of numbers and scratch arrays made when the grasp opens,
so a held grasp allocates nothing that stays (tests/rooms/test_assessment.py; values are read
with ``tolist``: a generator over an array's rows kept ~60 bytes a sample alive here).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from tissue.model import State
from tissue.simulation import Simulation

from .users import Grab

#: Springs with an end within this rest distance of the grabbed node are "near the grasp":
#: their largest elongation is the damage proxy (issue 19), m.
STRAIN_RADIUS_M = 0.01
#: A level that was crossed counts again only once the force has fallen below this fraction
#: of it: a force hovering at a limit is one breach, not one per sample.
REARM_FRACTION = 0.9


# One call instead of eight numpy ones: the sample's largest cost (docs/decisions/assessment.md).
@numba.njit(cache=True, nogil=True, boundscheck=False)
def largest_elongation(positions, a, b, rest_length) -> float:
    """max(0, the largest (|x_a - x_b| - L0) / L0 over the springs (a, b))."""
    best = 0.0
    for i in range(a.size):
        dx = positions[a[i], 0] - positions[b[i], 0]
        dy = positions[a[i], 1] - positions[b[i], 1]
        dz = positions[a[i], 2] - positions[b[i], 2]
        strain = (math.sqrt(dx * dx + dy * dy + dz * dz) - rest_length[i]) / rest_length[i]
        if strain > best:
            best = strain
    return best


# A drag's sample in one call: its reaction force as Simulation.reaction_force computes it
# (the same operations, in the same order: the same doubles), the node's position and the
# largest elongation, instead of numpy's small temporaries and three calls (docs/performance/
# server.md, session 32).
@numba.njit(cache=True, nogil=True, boundscheck=False)
def drag_sample(positions, velocities, contact, target, stiffness, damping, node, a, b, rest):
    """(force_x, force_y, force_z, x, y, z, largest elongation): the force of the drag on node
    ``contact``, the position of node ``node``, the elongation of the springs (a, b, rest)."""
    p, v = positions[contact], velocities[contact]
    fx = stiffness * (p[0] - target[0]) + damping * v[0]
    fy = stiffness * (p[1] - target[1]) + damping * v[1]
    fz = stiffness * (p[2] - target[2]) + damping * v[2]
    x, y, z = positions[node, 0], positions[node, 1], positions[node, 2]
    return fx, fy, fz, x, y, z, largest_elongation(positions, a, b, rest)


# One pass, without the interpreter lock, instead of numpy's temporaries over every node and
# spring, which held the loop for a large body's grab (docs/performance/abuse.md, the grabs).
@numba.njit(cache=True, nogil=True, boundscheck=False)
def springs_near(rest, node, radius, spring_node) -> np.ndarray:
    """The springs (increasing) with an end within ``radius`` (m) of node ``node``'s rest."""
    near = np.empty(rest.shape[0], dtype=np.bool_)
    for i in range(rest.shape[0]):
        dx = rest[i, 0] - rest[node, 0]
        dy = rest[i, 1] - rest[node, 1]
        dz = rest[i, 2] - rest[node, 2]
        near[i] = math.sqrt(dx * dx + dy * dy + dz * dz) <= radius  # as np.linalg.norm
    chosen = np.empty(spring_node.shape[0], dtype=np.intp)
    count = 0
    for s in range(spring_node.shape[0]):
        if near[spring_node[s, 0]] or near[spring_node[s, 1]]:
            chosen[count] = s
            count += 1
    return chosen[:count].copy()


#: What a sample that crossed no level returns (shared, never changed: no list per sample).
_NONE_CROSSED: list[tuple[str, float]] = []


def warm_up() -> None:
    """Compile :func:`largest_elongation`, :func:`drag_sample` and :func:`springs_near`
    (web.app, before the server serves)."""
    positions = np.zeros((2, 3))
    positions[1, 0] = 1.0
    ends = np.array([0], dtype=np.intp)
    largest_elongation(positions, ends, ends + 1, np.ones(1))
    drag_sample(positions, positions, 0, np.zeros(3), 1.0, 0.0, 0, ends, ends + 1, np.ones(1))
    springs_near(positions, 0, STRAIN_RADIUS_M, np.array([[0, 1]], dtype=np.int32))


class Grasp:
    """One user's hold from its first sample to its last (``number``: the user's n-th)."""

    def __init__(self, number: int, grab: Grab, sim: Simulation, rest: np.ndarray, tick: int):
        self.number = number
        self.grab = grab
        self.node = grab.node
        self.start_tick = self.end_tick = tick
        self.samples = 0
        self.force = 0.0  # at the last sample, N
        self.force_sum = self.peak = self.impulse = 0.0
        self.over_warning = self.over_damage = self.breaches = 0
        self.path_m = self.max_displacement_m = self.peak_strain = 0.0
        self._armed = [True, True]  # warning, damage
        self._tool: tuple[float, float, float] | None = None
        self._rest = tuple(rest[self.node].tolist())
        self._near_springs(sim, rest)

    def _near_springs(self, sim: Simulation, rest: np.ndarray) -> None:
        model = sim.model
        ends = model.spring_node
        chosen = springs_near(rest, self.node, STRAIN_RADIUS_M, ends)
        self._a = np.ascontiguousarray(ends[chosen, 0], dtype=np.intp)
        self._b = np.ascontiguousarray(ends[chosen, 1], dtype=np.intp)
        self._rest_length = np.ascontiguousarray(model.spring_rest_length[chosen])

    def sample(
        self, sim: Simulation, state: State, tick: int, dt: float, limits
    ) -> list[tuple[str, float]]:
        """Take the sample at ``tick`` of ``state`` (``sim``'s then: tissue.tick_states;
        ``dt``: s since the last one); the levels of ``limits`` (warning_n, damage_n) crossed
        upward, with the force."""
        grab = self.grab
        contact = sim.contacts.get(grab.contact)
        positions = state.node_position
        if contact.target is None:  # a push: the tissue's internal force on the node
            force = math.hypot(*sim.reaction_force(grab.contact, state).tolist())
            x, y, z = positions[self.node].tolist()
            strain = largest_elongation(positions, self._a, self._b, self._rest_length)
        else:
            fx, fy, fz, x, y, z, strain = drag_sample(
                positions, state.node_velocity, contact.node, contact.target,
                contact.stiffness, contact.damping, self.node, self._a, self._b,
                self._rest_length,
            )  # fmt: skip
            force = math.hypot(fx, fy, fz)
        self.force = force
        self.end_tick = tick
        self.samples += 1
        self.force_sum += force
        self.impulse += force * dt
        if force > self.peak:
            self.peak = force
        crossed: list[tuple[str, float]] = _NONE_CROSSED
        armed = self._armed
        warning_n, damage_n = limits.warning_n, limits.damage_n
        if force >= warning_n:  # SPEC §6.15: at or above
            self.over_warning += 1
            if armed[0]:
                armed[0] = False
                self.breaches += 1
                crossed = [("warning", force)]
        elif force < REARM_FRACTION * warning_n:
            armed[0] = True
        if force >= damage_n:
            self.over_damage += 1
            if armed[1]:
                armed[1] = False
                self.breaches += 1
                crossed = [*crossed, ("damage", force)]
        elif force < REARM_FRACTION * damage_n:
            armed[1] = True
        rx, ry, rz = self._rest
        self.max_displacement_m = max(self.max_displacement_m, math.hypot(x - rx, y - ry, z - rz))
        target = contact.target if grab.mode == "drag" else None
        tool = (x, y, z) if target is None else tuple(target.tolist())
        if self._tool is not None:
            self.path_m += math.dist(self._tool, tool)
        self._tool = tool
        self.peak_strain = max(self.peak_strain, strain)
        return crossed

    def metrics(self, sample_s: float) -> dict:
        """The grasp's measures (the assessment dict's metric names, docs/assessment.md)."""
        return {
            "peak_force_n": self.peak,
            "mean_force_n": self.force_sum / self.samples if self.samples else 0.0,
            "impulse_n_s": self.impulse,
            "time_over_warning_s": self.over_warning * sample_s,
            "time_over_damage_s": self.over_damage * sample_s,
            "breaches": self.breaches,
            "grasp_time_s": self.samples * sample_s,
            "path_length_m": self.path_m,
            "max_displacement_m": self.max_displacement_m,
            "peak_strain": self.peak_strain,
        }


def total_metrics(grasps: list[Grasp], sample_s: float) -> dict:
    """A user's measures over its grasps: sums, and the peaks' maxima."""
    samples = sum(g.samples for g in grasps)
    return {
        "peak_force_n": max((g.peak for g in grasps), default=0.0),
        "mean_force_n": sum(g.force_sum for g in grasps) / samples if samples else 0.0,
        "impulse_n_s": sum(g.impulse for g in grasps),
        "time_over_warning_s": sum(g.over_warning for g in grasps) * sample_s,
        "time_over_damage_s": sum(g.over_damage for g in grasps) * sample_s,
        "breaches": sum(g.breaches for g in grasps),
        "grasps": len(grasps),
        "grasp_time_s": samples * sample_s,
        "path_length_m": sum(g.path_m for g in grasps),
        "max_displacement_m": max((g.max_displacement_m for g in grasps), default=0.0),
        "peak_strain": max((g.peak_strain for g in grasps), default=0.0),
    }
