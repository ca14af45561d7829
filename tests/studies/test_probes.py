"""studies.probes: point values against scikit-fem's own probes, on a graded mesh."""

from __future__ import annotations

import numpy as np
import pytest

from studies.continuum import Elastic, MixedElasticity
from studies.indentation import Block, quarter_mesh
from studies.probes import locate, probe_matrix

BLOCK = Block((7, 3, 7))


def test_the_values_are_scikit_fems_at_another_meshs_nodes():
    coarse = MixedElasticity(quarter_mesh(BLOCK, 1, 1.5), Elastic(5000.0, 0.3))
    fine = MixedElasticity(quarter_mesh(BLOCK, 2, 1.3), coarse.material)
    points = fine.basis_u.doflocs[:, 0::3]  # on faces, edges and corners of coarse elements
    field = np.random.default_rng(1).standard_normal(coarse.size_u)
    ours = (probe_matrix(coarse.basis_u, points) @ field).reshape(3, -1)
    theirs = (coarse.basis_u.probes(points) @ field).reshape(3, -1)
    assert np.abs(ours - theirs).max() < 1e-12 * np.abs(theirs).max()


def test_a_point_outside_the_mesh_is_refused():
    mesh = quarter_mesh(BLOCK, 1, 1.5)
    with pytest.raises(ValueError, match="outside"):
        locate(mesh, mesh._mapping(), np.array([[0.001], [-0.01], [0.001]]))
