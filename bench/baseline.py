"""The full-body step as a user would write it in plain vectorised numpy (docs/design.md §5's
baseline).

The same semi-implicit (symplectic) Euler step as ``tissue.integrators.symplectic_euler`` on an
elastic model (Eq. 1 of the paper: Hooke springs plus node damping), over a spring list:

    r = x[j] − x[i],  t = k (|r| − l),  f_i += t r/|r|,  f_j −= t r/|r|   (scattered by bincount)
    f −= d v,   v' = v + h f/m,   x' = x + h v'        (fixed nodes: 1/m = 0, never move)

No energy estimate and no viscoelastic terms: the baseline is the plainest correct step, so the
engine is compared against the least work a numpy user could get away with.
"""

from __future__ import annotations

import numpy as np

from tissue.model import Model


class NumpyMassSpring:
    """A numpy-only symplectic Euler stepper for an elastic :class:`tissue.Model`.

    Args:
        model: the body; its springs must be purely elastic (``model.is_elastic``).
    """

    def __init__(self, model: Model) -> None:
        if not model.is_elastic:
            raise ValueError("NumpyMassSpring: expected an elastic model, got viscoelastic springs")
        self.node_count = model.node_count
        self.spring_i = model.spring_node[:, 0].astype(np.intp)
        self.spring_j = model.spring_node[:, 1].astype(np.intp)
        self.spring_stiffness = model.spring_stiffness
        self.spring_rest_length = model.spring_rest_length
        self.node_damping = model.node_damping[:, None]
        self.node_inverse_mass = np.where(model.node_fixed, 0.0, 1.0 / model.node_mass)[:, None]

    def forces(self, position: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """(N, 3) float64, N: spring and damping force on every node."""
        r = position[self.spring_j] - position[self.spring_i]
        length = np.sqrt(np.einsum("ij,ij->i", r, r))
        scale = self.spring_stiffness * (length - self.spring_rest_length) / length
        pull = r * scale[:, None]
        n = self.node_count
        force = np.empty((n, 3))
        for axis in range(3):
            force[:, axis] = np.bincount(self.spring_i, pull[:, axis], n) - np.bincount(
                self.spring_j, pull[:, axis], n
            )
        force -= self.node_damping * velocity
        return force

    def step(
        self,
        position: np.ndarray,
        velocity: np.ndarray,
        dt: float,
        external_force: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """One symplectic Euler step of dt (s); returns new (position m, velocity m/s) arrays.

        ``external_force``: (N, 3) N, added to every node's force (a push), or None.
        """
        force = self.forces(position, velocity)
        if external_force is not None:
            force += external_force
        velocity_out = velocity + dt * self.node_inverse_mass * force
        position_out = position + dt * velocity_out
        return position_out, velocity_out
