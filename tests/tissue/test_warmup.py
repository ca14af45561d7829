"""tissue.warmup: the warm-up scene takes every path a room's simulation takes."""

from tissue import bands, region
from tissue.bands import DIRECT_MIN_OFFSET, spring_bands
from tissue.lattice import box_lattice
from tissue.warmup import WARM_UP_SHAPE, warm_up


def test_warm_up_compiles_the_region_and_the_whole_body_kernels():
    warm_up()
    assert bands.banded_steps.signatures  # the whole body, stepped in place
    assert region._packed_steps.signatures  # the propagation region


def test_the_warm_up_scene_has_both_kinds_of_band():
    offsets = spring_bands(box_lattice(WARM_UP_SHAPE)).offset
    assert offsets.min() < DIRECT_MIN_OFFSET <= offsets.max()
