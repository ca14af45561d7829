"""requirements/*.lock: every pin of the pyprojects is locked, and the server's lock is the
server only (docs/decisions/packaging.md). A pin changed without `make lock` fails here."""

import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TOOLS_ONLY = ("matplotlib", "scikit-fem")


def _toml(path: str) -> dict:
    return tomllib.loads((ROOT / path).read_text())


def _locked(path: str) -> dict[str, str]:
    text = (ROOT / path).read_text()
    return {m[1].lower(): m[2] for m in re.finditer(r"^([A-Za-z0-9_.-]+)==(\S+)", text, re.M)}


def _pins(requirements: list[str]) -> dict[str, str]:
    pins = {}
    for line in requirements:
        name, _, version = line.partition("==")
        name = name.split("[")[0]  # psycopg[binary]: the lock pins the distribution, psycopg
        pins[name.strip().lower()] = version.strip()
    return pins


SERVER = _toml("pyproject.toml")
TOOLS = _toml("tools/pyproject.toml")
BUILD = _pins(SERVER["build-system"]["requires"])
SERVER_PINS = {**_pins(SERVER["project"]["dependencies"]), **BUILD}
DEV_PINS = {
    **SERVER_PINS,
    **_pins(SERVER["project"]["optional-dependencies"]["test"]),
    **_pins(TOOLS["project"]["dependencies"]),
}


@pytest.mark.parametrize(
    ("lock", "pins"),
    [("requirements/server.lock", SERVER_PINS), ("requirements/dev.lock", DEV_PINS)],
)
def test_every_pin_is_locked_at_its_version(lock, pins):
    locked = _locked(lock)
    stale = {name: version for name, version in pins.items() if locked.get(name) != version}
    assert stale == {}, f"{lock} lacks these pins: run make lock"


def test_every_locked_package_has_hashes():
    for lock in ("requirements/server.lock", "requirements/dev.lock"):
        blocks = re.split(r"\n(?=[A-Za-z0-9])", (ROOT / lock).read_text().split("\n", 2)[2])
        assert all("--hash=sha256:" in block for block in blocks if "==" in block)


def test_the_server_carries_no_tool():
    assert not set(TOOLS_ONLY) & set(_locked("requirements/server.lock"))
    packages = set(SERVER["tool"]["setuptools"]["packages"])
    assert not packages & {"bench", "loadtest", "studies"}
    assert set(TOOLS["tool"]["setuptools"]["packages"]) == {"bench", "loadtest", "studies"}
