"""The exact largest eigenvalue of a model's M⁻¹K at rest, for tests of the stable step."""

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from tissue.forces import no_contacts
from tissue.static import tangent_stiffness


def exact_omega2(model) -> float:
    """ω²_max, 1/s², of M⁻¹K at rest over the free nodes (Lanczos)."""
    nodes = model.free_nodes
    local = np.full(model.node_count, -1, np.int64)
    local[nodes] = np.arange(nodes.size)
    springs = np.arange(model.spring_count, dtype=np.int32)
    stiffness = tangent_stiffness(
        model, no_contacts(model.node_count), model.node_rest_position, springs, nodes, local
    )
    mass = scipy.sparse.diags(np.repeat(model.node_mass[nodes], 3))
    return float(
        scipy.sparse.linalg.eigsh(stiffness, k=1, M=mass, which="LA", return_eigenvectors=False)[0]
    )


def exact_critical_step(model) -> float:
    """2/ω_max, s: undamped symplectic Euler's critical step at rest."""
    return 2.0 / np.sqrt(exact_omega2(model))
