"""The engine loads without the web stack (docs/design.md §3)."""

import subprocess
import sys

FORBIDDEN = ("fastapi", "uvicorn", "websockets", "starlette", "wire", "rooms", "web", "organs")


def test_engine_imports_only_numpy_numba_scipy():
    code = (
        "import sys, tissue, tissue.simulation, tissue.depth, tissue.static, tissue.implicit\n"
        f"bad = [m for m in {FORBIDDEN!r} if m in sys.modules]\n"
        "print(','.join(bad))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == ""
