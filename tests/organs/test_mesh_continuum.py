"""organs.continuum (named apart from tests/studies/test_continuum.py: test modules share one
namespace): a solid organ given tissue.Material(E, ν) measures the E and ν asked, and a
material by stiffness afterwards goes back to the volume term as built."""

import numpy as np
import pytest
from organ_meshes import cube_tetra, sphere_surface

from bench.mesh_calibration import block, uniaxial_moduli
from organs import ElasticMaterial, hollow_organ, solid_organ
from organs.continuum import RULE_KEY
from tissue.builder import apply_material
from tissue.errors import InvalidArgumentError
from tissue.materials import Material

E = 4100.0
#: Measured against asked on the TetGen block: E within this fraction, ν within NU_TOLERANCE.
#: The rule is affine and the mesh irregular: 0.93–1.00 E and ν ± 0.007 seen on this block,
#: 0.93–1.06 E and ν ± 0.015 over the blocks of docs/decisions/mesh-continuum.md.
E_TOLERANCE = 0.08
NU_TOLERANCE = 0.02


@pytest.fixture(scope="module")
def column():
    """A 16 × 48 × 16 mm column filled by TetGen (bench.mesh_calibration), clamped at y = 0."""
    position, tetra = block()
    organ = solid_organ(position, tetra, fixed=np.isclose(position[:, 1], 0.0))
    return organ


@pytest.mark.parametrize("nu", [0.3, 0.45, 0.49])
def test_a_uniaxial_pull_measures_the_asked_young_modulus_and_poisson_ratio(column, nu):
    """The material built by Van Gelder's rule measures 1.9–2.5 E here (the springs' shear)."""
    model = apply_material(column.model, Material(young_modulus=E, poisson_ratio=nu))
    young, poisson = uniaxial_moduli(model, column.element_tetra, E)
    assert young == pytest.approx(E, rel=E_TOLERANCE)
    assert poisson == pytest.approx(nu, abs=NU_TOLERANCE)


def test_inside_a_regular_mesh_the_volume_term_adds_lambda_minus_mu():
    """Where every spring's owners carry the same springs, the springs carry μ (their bulk
    5μ/3) and κ = K − 5μ/3 = λ − μ, the lattice's rule."""
    position, tetra = cube_tetra(n=5, h=0.01)
    organ = solid_organ(position, tetra)
    material = Material(young_modulus=E, poisson_ratio=0.45)
    rule = organ.model.metadata[RULE_KEY]
    _, volume = rule.springs(organ.model, material)
    centre = np.all(np.abs(position[tetra].mean(axis=1) - 0.025) < 0.005, axis=1)
    assert centre.sum() == 6  # the central cell's Kuhn tets
    kappa = volume.modulus[np.isin(volume.min_node, tetra[centre].min(axis=1))]
    mu = material.shear_modulus
    lam = material.bulk_modulus - 2.0 * mu / 3.0
    assert np.allclose(rule.shear_bulk[centre], 5.0 / 3.0, rtol=1e-12)
    assert np.allclose(kappa, lam - mu, rtol=1e-12)


def test_a_stiffness_after_young_modulus_goes_back_to_the_volume_term_as_built():
    position, tetra = cube_tetra(n=2, h=0.01)
    organ = solid_organ(position, tetra, material=ElasticMaterial(poisson_ratio=0.45))
    built = organ.model.volume
    given = apply_material(organ.model, Material(young_modulus=E, poisson_ratio=0.49))
    assert given.volume is not built and given.volume.modulus.max() > built.modulus.max()
    rule = organ.model.metadata[RULE_KEY]
    mu = E / (2.0 * 1.49)
    assert np.allclose(given.spring_stiffness, mu * rule.shear_stiffness, rtol=1e-12)
    back = apply_material(given, Material(stiffness=(5.0, 5.0, 5.0)))
    assert back.volume is built


def test_a_hollow_organ_refuses_young_modulus_and_poisson_ratio_saying_where_it_works():
    position, triangles = sphere_surface()
    organ = hollow_organ(position, triangles)
    with pytest.raises(InvalidArgumentError, match="solid \\(tetrahedral\\) organs") as refused:
        apply_material(organ.model, Material(young_modulus=E, poisson_ratio=0.45))
    assert "nu 0.45" in str(refused.value) and "Material(" not in str(refused.value)
