"""The rooms package is free of I/O and clocks: no module of it imports asyncio, threading or
time (issue 17; the clock is injected, the loop lives in web.room_loop)."""

import ast
from pathlib import Path

import rooms

FORBIDDEN = {"asyncio", "threading", "time", "concurrent"}


def test_no_rooms_module_imports_a_clock_a_thread_or_an_event_loop():
    offenders = []
    for path in sorted(Path(rooms.__file__).parent.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            else:
                continue
            offenders += [f"{path.name}: {n}" for n in names if n.split(".")[0] in FORBIDDEN]
    assert offenders == []
