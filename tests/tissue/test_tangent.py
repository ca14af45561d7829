"""tissue.tangent: the static solve's tangent stiffness, exact and clamped."""

import numpy as np
import pytest

from tissue import Material, box_lattice
from tissue.forces import compute_forces, kernel_model, no_contacts
from tissue.integrators import incident_springs
from tissue.tangent import Tangent, tet_volume_hessian
from tissue.volume import tet_volumes

SHAPE = (5, 4, 5)


def continuum(nu):
    return box_lattice(SHAPE, material=Material(young_modulus=5e3, poisson_ratio=nu))


def squeezed(model, seed=0):
    """Positions with every free node moved down by up to 15 % of a cell and shaken: strains
    large enough that the geometric terms matter."""
    position = model.node_rest_position.copy()
    free = model.free_nodes
    height = position[free, 1] / position[:, 1].max()
    position[free, 1] -= 0.15 * 0.004 * height * np.arange(free.size) % 1.0
    position[free] += np.random.default_rng(seed).normal(0.0, 3e-4, (free.size, 3))
    return position


def force_of(model, nodes, position):
    out = np.zeros_like(position)
    compute_forces(
        nodes, position, np.zeros_like(position), np.zeros(model.spring_count),
        kernel_model(model), no_contacts(model.node_count), False, out,
    )  # fmt: skip
    return out[nodes].ravel()


def tangent_of(model, nodes):
    local = np.full(model.node_count, -1, np.int64)
    local[nodes] = np.arange(nodes.size)
    return Tangent(model, incident_springs(model, nodes), nodes, local)


@pytest.mark.parametrize("nu", [0.3, 0.49])
def test_the_exact_tangent_is_minus_the_force_jacobian_away_from_rest(nu):
    model = continuum(nu)
    nodes = model.free_nodes[::2]  # a region: some neighbours held
    position = squeezed(model)
    K = tangent_of(model, nodes).at(position, no_contacts(model.node_count), exact=True)
    direction = np.random.default_rng(1).normal(size=(nodes.size, 3))
    step = 1e-9
    ahead, behind = position.copy(), position.copy()
    ahead[nodes] += step * direction
    behind[nodes] -= step * direction
    jacobian = -(force_of(model, nodes, ahead) - force_of(model, nodes, behind)) / (2 * step)
    product = K @ direction.ravel()
    assert np.abs(product - jacobian).max() < 1e-5 * np.abs(jacobian).max()


def test_the_clamped_tangent_leaves_out_the_volume_s_geometric_part_and_is_semi_definite():
    model = continuum(0.49)
    nodes = model.free_nodes
    position = squeezed(model)
    tangent = tangent_of(model, nodes)
    contacts = no_contacts(model.node_count)
    exact = tangent.at(position, contacts, exact=True).toarray()
    clamped = tangent.at(position, contacts).toarray()
    assert np.abs(exact - clamped).max() > 1e-3 * np.abs(exact).max()
    assert np.linalg.eigvalsh(clamped).min() > -1e-9 * np.abs(clamped).max()


def tet_gradient(position):
    """(4, 3) ∂V/∂x of the tet of ``position``'s four corners."""
    a, b, c, d = position
    gb, gc, gd = np.cross(c - a, d - a), np.cross(d - a, b - a), np.cross(b - a, c - a)
    return np.stack([-(gb + gc + gd), gb, gc, gd]) / 6.0


def test_a_tet_s_volume_hessian_is_the_derivative_of_its_gradient():
    position = np.random.default_rng(2).normal(size=(4, 3))
    tets = np.array([[0, 1, 2, 3]])
    volume = tet_volumes(position, tets)[0]
    hessian = tet_volume_hessian(position, tets)[0].reshape(4, 4, 3, 3)
    step = 1e-6
    for corner in range(4):
        for axis in range(3):
            ahead, behind = position.copy(), position.copy()
            ahead[corner, axis] += step
            behind[corner, axis] -= step
            numeric = (tet_gradient(ahead) - tet_gradient(behind)) / (2 * step)
            assert np.abs(hessian[corner, :, axis, :] - numeric).max() < 1e-8
    assert tet_gradient(position)[1] @ (position[1] - position[0]) == pytest.approx(volume)
