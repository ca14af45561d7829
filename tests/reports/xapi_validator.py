"""Runs server/reports/validate_xapi.mjs (Learning Locker's validator, from client/node_modules).

Where node or the validator is missing the tests that need it skip, except in CI (``CI`` set, as
CI services and .ci/run's `npm ci` environment have it), where they fail: a validation that
silently never ran would prove nothing."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "server" / "reports" / "validate_xapi.mjs"
PACKAGE = ROOT / "client" / "node_modules" / "@learninglocker" / "xapi-validation"


def require_validator() -> None:
    missing = []
    if shutil.which("node") is None:
        missing.append("node")
    if not PACKAGE.is_dir():
        missing.append("client/node_modules (cd client && npm ci)")
    if not missing:
        return
    message = "the xAPI validator needs " + " and ".join(missing)
    if os.environ.get("CI"):
        pytest.fail(message)
    pytest.skip(message)


def validate(statements: object) -> tuple[int, list[dict]]:
    """The validator's exit status and what it found, for ``statements`` given on stdin."""
    require_validator()
    run = subprocess.run(
        ["node", str(SCRIPT)], input=json.dumps(statements), capture_output=True, text=True,
        timeout=60, check=False,
    )  # fmt: skip
    if run.returncode not in (0, 1):
        raise AssertionError(f"validate_xapi.mjs failed ({run.returncode}): {run.stderr}")
    return run.returncode, json.loads(run.stdout)
