"""The frozen model and the state that steps (docs/style.md: Warp's Model/State, Box2D's SI fields).

A :class:`Model` holds what never changes during a simulation: rest geometry, masses, springs and
their material, which nodes are fixed, and the adjacency the force propagation searches. A
:class:`State` holds what does: positions, velocities and the viscoelastic springs' internal
forces. Integrators read one state and write another (``step(model, state_in, state_out, ...)``).

Array naming is ``<entity>_<quantity>``; N is the node count, S the spring count.

Equation (1) of the paper, per free node i:
    m_i ü_i + d_i u̇_i + Σ_j k_ij (|r_ij| − l_ij)(−r_ij/|r_ij|) = F_i,   r_ij = x_j − x_i.
This engine adds, per spring, a Kelvin–Voigt dashpot c_ij (force along the spring proportional to
its rate of extension), a Maxwell arm (k1, τ) that makes the spring a standard linear solid, and a
cubic stiffening term β (the spring's force is k·e·(1 + β·(e/l)²), e = |r| − l).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from .errors import InvalidArgumentError

if TYPE_CHECKING:
    from .volume import VolumeElements


@dataclass(frozen=True, eq=False)
class Model:
    """What stays fixed while a tissue simulates. Build with :mod:`tissue.builder`.

    Attributes:
        node_rest_position: (N, 3) float64, m. Positions in the unloaded shape.
        node_mass: (N,) float64, kg. Lumped mass of each node, > 0.
        node_damping: (N,) float64, N·s/m. Viscous damping of each node's absolute velocity
            (d_i of Eq. 1), >= 0.
        node_fixed: (N,) bool. Fixed nodes never move (the body's attachment).
        spring_node: (S, 2) int32. The two node indices of each spring, i < j.
        spring_rest_length: (S,) float64, m, > 0.
        spring_stiffness: (S,) float64, N/m, > 0. Long-term (equilibrium) stiffness k.
        spring_damping: (S,) float64, N·s/m, >= 0. Kelvin–Voigt dashpot c in parallel with k.
        spring_relaxation_stiffness: (S,) float64, N/m, >= 0. Maxwell arm stiffness k1 of the
            standard linear solid; 0 means no Maxwell arm.
        spring_relaxation_time: (S,) float64, s, > 0. Maxwell arm time constant τ = η1/k1.
        spring_stiffening: (S,) float64, dimensionless, >= 0. Cubic stiffening β.
        adjacency_offset: (N + 1,) int64. CSR row pointer: node i's springs are entries
            adjacency_offset[i] .. adjacency_offset[i + 1] − 1.
        adjacency_node: (2S,) int32. The neighbour at the other end of each entry.
        adjacency_spring: (2S,) int32. The spring index of each entry.
        adjacency_stiffness: (2S,) float64, N/m. spring_stiffness gathered per entry, so the hot
            loops read one contiguous array instead of following adjacency_spring.
        adjacency_rest_length: (2S,) float64, m. spring_rest_length gathered per entry.
        name: a label for reports ("box 30x15x30 n6", a mesh file name, ...).
        volume: the volume term's elements (tissue.volume.VolumeElements), or None (the
            default: springs only, ν = 1/4 on a lattice).
    """

    node_rest_position: np.ndarray
    node_mass: np.ndarray
    node_damping: np.ndarray
    node_fixed: np.ndarray
    spring_node: np.ndarray
    spring_rest_length: np.ndarray
    spring_stiffness: np.ndarray
    spring_damping: np.ndarray
    spring_relaxation_stiffness: np.ndarray
    spring_relaxation_time: np.ndarray
    spring_stiffening: np.ndarray
    adjacency_offset: np.ndarray
    adjacency_node: np.ndarray
    adjacency_spring: np.ndarray
    adjacency_stiffness: np.ndarray
    adjacency_rest_length: np.ndarray
    name: str = "tissue"
    metadata: dict = field(default_factory=dict)
    volume: VolumeElements | None = None

    @property
    def node_count(self) -> int:
        """N, the number of nodes."""
        return int(self.node_rest_position.shape[0])

    @property
    def spring_count(self) -> int:
        """S, the number of springs."""
        return int(self.spring_node.shape[0])

    @cached_property
    def free_nodes(self) -> np.ndarray:
        """(F,) int32 indices of the nodes that are not fixed, ascending."""
        return np.flatnonzero(~self.node_fixed).astype(np.int32)

    @cached_property
    def is_elastic(self) -> bool:
        """True when no spring has a dashpot, a Maxwell arm or stiffening (the fast kernels)."""
        return not (self.has_spring_damping or self.has_relaxation or self.has_stiffening)

    @cached_property
    def has_spring_damping(self) -> bool:
        return bool(np.any(self.spring_damping > 0.0))

    @cached_property
    def has_relaxation(self) -> bool:
        return bool(np.any(self.spring_relaxation_stiffness > 0.0))

    @cached_property
    def has_stiffening(self) -> bool:
        return bool(np.any(self.spring_stiffening > 0.0))

    def neighbours(self, node: int) -> np.ndarray:
        """The nodes joined to ``node`` by a spring, as an int32 array."""
        self.check_node("node", node)
        return self.adjacency_node[self.adjacency_offset[node] : self.adjacency_offset[node + 1]]

    def check_node(self, argument: str, node: object) -> int:
        """Return ``node`` as int if it names a node of this model, else raise."""
        if isinstance(node, bool) or not isinstance(node, int | np.integer):
            raise InvalidArgumentError(argument, node, "an integer node index")
        index = int(node)
        if not 0 <= index < self.node_count:
            raise InvalidArgumentError(argument, node, f"a node index in [0, {self.node_count})")
        return index

    def with_springs(self, **spring_arrays: np.ndarray) -> Model:
        """A copy with some ``spring_*`` arrays replaced (a material change), re-checked.

        The adjacency's per-entry copies are regathered so they never disagree with the springs.
        """
        from .builder import validate_spring_material

        unknown = set(spring_arrays) - {
            "spring_stiffness",
            "spring_damping",
            "spring_relaxation_stiffness",
            "spring_relaxation_time",
            "spring_stiffening",
        }
        if unknown:
            raise InvalidArgumentError("spring_arrays", sorted(unknown), "spring material arrays")
        arrays = {
            name: np.array(np.broadcast_to(np.asarray(value, np.float64), (self.spring_count,)))
            for name, value in spring_arrays.items()
        }
        changed = replace(self, **arrays)
        validate_spring_material(changed)
        # Its own metadata: a material noted on the copy must not show on the original (a
        # phantom's cached model, which the next room on it starts from).
        return replace(
            changed,
            adjacency_stiffness=changed.spring_stiffness[self.adjacency_spring],
            metadata=dict(self.metadata),
        )


@dataclass(eq=False)
class State:
    """What changes as the tissue steps.

    Attributes:
        node_position: (N, 3) float64, m.
        node_velocity: (N, 3) float64, m/s.
        spring_relaxation_force: (S,) float64, N. Tension carried by each spring's Maxwell arm
            (the standard linear solid's internal variable); zero for purely elastic springs.
        time: simulated time, s.
    """

    node_position: np.ndarray
    node_velocity: np.ndarray
    spring_relaxation_force: np.ndarray
    time: float = 0.0

    @classmethod
    def at_rest(cls, model: Model) -> State:
        """The model's rest state: rest positions, zero velocity, relaxed springs, time 0."""
        return cls(
            node_position=model.node_rest_position.copy(),
            node_velocity=np.zeros_like(model.node_rest_position),
            spring_relaxation_force=np.zeros(model.spring_count),
        )

    def copy(self) -> State:
        return State(
            self.node_position.copy(),
            self.node_velocity.copy(),
            self.spring_relaxation_force.copy(),
            self.time,
        )

    def assign(self, other: State) -> None:
        """Copy ``other`` into this state's arrays in place (no reallocation)."""
        self.node_position[...] = other.node_position
        self.node_velocity[...] = other.node_velocity
        self.spring_relaxation_force[...] = other.spring_relaxation_force
        self.time = other.time

    def displacement(self, model: Model) -> np.ndarray:
        """(N, 3) float64, m: position minus rest position."""
        return self.node_position - model.node_rest_position
