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
    "adaptive_depth": "d79e24cc0903f00b360c0d664e4a8554",
    "banded": "7237a3250f27ffeff7f4fae90322dfa4",
    "explicit_euler": "e83d8b69fb8042516733780aa3d44d53",
    "guard": "27890f779706dab98b8b83cde49d9fe2",
    "pressure": "ef7969c475fe2fca8d2e6df461d5b445",
    "region": "99d49fb46d7a2cdebe00778920cd5f85",
    "sweep": "be69d1b5c557f40483419330fcc30770",
    "velocity_verlet": "8c2967619101d1b78d14d46c365ca288",
    "viscoelastic": "d99a621d444f548e71aff420b8f82915",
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
