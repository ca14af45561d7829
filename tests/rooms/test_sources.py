import numpy as np

from organs import volume_preserving_forces
from organs.phantoms import phantom
from rooms.sources import lattice_source, organ_source
from tissue.pressure import EnclosedVolume


def test_a_closed_hollow_organ_gets_its_volume_term_as_the_engines_kernel():
    organ = phantom("stomach")
    source = organ_source(organ)
    # The numba kernel the engine evaluates every step, not a Python function around numpy.
    assert isinstance(source.body_force, EnclosedVolume)
    rng = np.random.default_rng(0)
    squeezed = organ.model.node_rest_position * 0.97 + rng.normal(
        0.0, 1e-4, (organ.model.node_count, 3)
    )
    expected = volume_preserving_forces(organ, squeezed)
    assert np.abs(expected).max() > 0
    np.testing.assert_allclose(source.body_force(squeezed), expected, rtol=1e-9, atol=1e-15)
    assert source.kind == "hollow" and source.summary["closed"] is True


def test_solids_and_lattices_have_no_body_force():
    assert organ_source(phantom("liver")).body_force is None
    box = lattice_source((4, 3, 4), neighbours=6, spacing_m=0.01)
    assert box.body_force is None and box.model.node_count == 48
    assert box.triangles.shape[1] == 3 and box.summary["fixed_nodes"] == 16
