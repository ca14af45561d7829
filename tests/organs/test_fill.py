import numpy as np
import pytest
from organ_meshes import sphere_surface

from organs.elastic import tetra_volumes
from organs.errors import NonManifoldError
from organs.fill import fill_surface
from organs.volume import enclosed_volume


def test_fill_keeps_the_surface_and_its_volume():
    position, triangles = sphere_surface(2)
    filled, tetra = fill_surface(position, triangles)
    np.testing.assert_array_equal(filled[: len(position)], position)
    volume = tetra_volumes(filled, tetra)
    assert np.all(volume > 0)
    assert volume.sum() == pytest.approx(enclosed_volume(triangles, position), rel=1e-9)


def test_fill_is_deterministic_and_max_volume_refines():
    position, triangles = sphere_surface(1)
    a = fill_surface(position, triangles)
    b = fill_surface(position, triangles)
    np.testing.assert_array_equal(a[1], b[1])
    fine = fill_surface(position, triangles, max_volume=1e-6)
    assert len(fine[1]) > len(a[1])


def test_open_surface_cannot_be_filled():
    position, triangles = sphere_surface(1)
    with pytest.raises(NonManifoldError, match="not closed"):
        fill_surface(position, triangles[1:])


def test_tetgen_s_debug_files_are_removed_and_a_user_s_own_kept(tmp_path, monkeypatch):
    # A synthetic self-intersecting surface can crash TetGen itself (heap corruption), so the
    # files it writes on refusing one (SOFA's liver-smooth.obj) are made here by hand.
    from organs.fill import _no_skipped_files

    monkeypatch.chdir(tmp_path)
    (tmp_path / "_skipped.face").write_text("the user's own")
    with _no_skipped_files():
        (tmp_path / "_skipped.face").write_text("the user's own")
        (tmp_path / "_skipped.node").write_text("TetGen's")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["_skipped.face"]
