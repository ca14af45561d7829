"""The (E, ν) lattice measured: a uniaxial static pull gives back the E and ν asked for."""

import numpy as np
import pytest

from tissue import Material, box_lattice
from tissue.contacts import Contacts
from tissue.static import solve_static

#: A column 4 × 12 × 4 cells (16 × 48 × 16 mm), clamped below, pulled by a uniform traction.
COLUMN = (5, 13, 5)
SPACING = 0.004
E = 5e3
STRAIN = 1e-3
#: Measured E and ν within this fraction of the asked (0.1 % seen: the clamp's reach).
TOLERANCE = 0.005


def uniaxial(nu):
    """(E, ν) measured in the column's middle, away from the clamp and the loaded face."""
    material = Material(young_modulus=E, poisson_ratio=nu)
    model = box_lattice(COLUMN, spacing=SPACING, material=material)
    nx, ny, nz = COLUMN
    grid = np.stack(
        np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1
    ).reshape(-1, 3)
    area = (nx - 1) * (nz - 1) * SPACING**2
    top = np.flatnonzero(grid[:, 1] == ny - 1)
    edge = lambda axis, n: np.where(np.isin(grid[top, axis], (0, n - 1)), 0.5, 1.0)  # noqa: E731
    share = edge(0, nx) * edge(2, nz)
    contacts = Contacts(model, max_force=1.0)
    for node, weight in zip(top, share / share.sum(), strict=True):
        contacts.add_push(int(node), [0.0, E * STRAIN * area * weight, 0.0])
    result = solve_static(model, contacts.kernel())
    assert result.converged
    u = result.state.displacement(model)
    low, high, middle = ny // 2 - 2, ny // 2 + 2, ny // 2
    layer = lambda j: u[grid[:, 1] == j, 1].mean()  # noqa: E731
    axial = (layer(high) - layer(low)) / ((high - low) * SPACING)
    at = grid[:, 1] == middle
    across = (u[at & (grid[:, 0] == nx - 1), 0].mean() - u[at & (grid[:, 0] == 0), 0].mean()) / (
        (nx - 1) * SPACING
    )
    return E * STRAIN / axial, -across / axial


@pytest.mark.parametrize("nu", [0.3, 0.45, 0.49])
def test_a_uniaxial_pull_measures_the_asked_young_modulus_and_poisson_ratio(nu):
    young, poisson = uniaxial(nu)
    assert young == pytest.approx(E, rel=TOLERANCE)
    assert poisson == pytest.approx(nu, rel=TOLERANCE)
