"""rooms.grasps: the springs near a grasp are those with an end within STRAIN_RADIUS_M of the
grabbed node's rest, found in one pass (docs/performance/abuse.md, the grabs)."""

import numpy as np
import pytest

from rooms import lattice_source
from rooms.grasps import STRAIN_RADIUS_M, springs_near


def _by_numpy(rest, node, radius, ends):
    # The selection springs_near replaced: numpy over every node and spring.
    near = np.linalg.norm(rest - rest[node], axis=1) <= radius
    return np.flatnonzero(near[ends[:, 0]] | near[ends[:, 1]])


@pytest.mark.parametrize("jitter_m", [0.0, 1e-4])  # a lattice's nodes at the radius exactly, or not
def test_the_springs_near_a_node_are_numpys_selection(jitter_m):
    model = lattice_source((12, 6, 12)).model
    rest = model.node_rest_position + np.random.default_rng(31).normal(
        0.0, jitter_m, model.node_rest_position.shape
    )
    ends = model.spring_node
    for node in range(0, len(rest), 7):
        for radius in (STRAIN_RADIUS_M, 0.005, 0.0):
            expected = _by_numpy(rest, node, radius, ends)
            found = springs_near(rest, node, radius, ends)
            assert found.dtype == np.intp and np.array_equal(found, expected)


def test_a_radius_that_takes_in_the_whole_body_takes_every_spring():
    model = lattice_source((4, 4, 4)).model
    found = springs_near(model.node_rest_position, 0, 10.0, model.spring_node)
    assert np.array_equal(found, np.arange(len(model.spring_node)))
