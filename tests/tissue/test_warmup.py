"""tissue.warmup: the warm-up scene takes every path a room's simulation takes."""

import subprocess
import sys

from tissue.band_kernels import DIRECT_MIN_OFFSET
from tissue.bands import spring_bands
from tissue.lattice import box_lattice
from tissue.warmup import WARM_UP_SHAPE

# In a fresh interpreter: in this one, other tests may have compiled the kernels already.
PROBE = """
from tissue import band_plan, moving_batch, region
from tissue.warmup import warm_up
# Their callees compile with them.
kernels = (band_plan.planned_batch, region._packed_batch, moving_batch.moving_batch)
assert not any(k.signatures for k in kernels), "compiled before the warm-up"
warm_up()
assert all(k.signatures for k in kernels), [k.__name__ for k in kernels if not k.signatures]
"""


def test_warm_up_compiles_the_region_the_whole_body_and_the_moving_kernels():
    done = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_the_warm_up_scene_has_both_kinds_of_band():
    offsets = spring_bands(box_lattice(WARM_UP_SHAPE)).offset
    assert offsets.min() < DIRECT_MIN_OFFSET <= offsets.max()
