"""Golden state hashes: each stepping path, after a fixed script, reaches a recorded state.

Any change to a kernel that alters its results, by one bit, fails here on purpose. If the change
is intended (a new kernel, a fixed bug), check that test_determinism still passes, then record
the new hash printed in the failure message in GOLDEN. The hashes hold for the pinned numba and
llvmlite versions on this project's CI machine kind (fastmath code may differ on another CPU:
docs/performance/engine.md).
"""

import pytest
from scripted import scripted_run

#: Tick at which the hash is taken: drags moved and one released, every region still moving;
#: the guard's scene later, after its first rejected, substepped and implicit ticks.
GOLDEN_TICK = {"guard": 43}
DEFAULT_TICK = 21
GOLDEN = {
    "adaptive_depth": "d33ca12fc8e9033b3b0d63d60861eff6",
    "banded": "5f7b4b85b3f385c72936a788867b4e04",
    "explicit_euler": "adb891c8b2d5139dccea895db0eb490d",
    "guard": "269d228f77944b486f682bf0ab203285",
    "pressure": "fbbd8195cfd2e19de08f7e807f430aad",
    "region": "4958762dd12cda76e16a8f40255342cb",
    "sweep": "6fbce77dac6f1d54827bd0169fdf4543",
    "velocity_verlet": "1d4927e13d4c01168d9a0315532741b9",
    "viscoelastic": "4da6de47a97539380db79a2c0f2301a7",
}


@pytest.mark.parametrize("path", sorted(GOLDEN))
def test_each_stepping_path_reaches_its_recorded_state(path):
    tick = GOLDEN_TICK.get(path, DEFAULT_TICK)
    run = scripted_run(path, ticks=tick)
    if path == "guard":
        assert run.rejected and run.fell_back
    digest = run.hashes[tick]
    assert digest == GOLDEN[path], (
        f"{path}: the state after the script changed (hash {digest}). If the change to the "
        f'kernels is intended, set GOLDEN["{path}"] = "{digest}" in tests/tissue/test_golden.py '
        "and say why in the commit message."
    )
