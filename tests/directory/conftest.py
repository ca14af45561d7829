"""The directory's tests: the database backend on both databases the store supports (SQLite
and a real PostgreSQL, the root conftest's ``postgres``), on a clock the test moves."""

from __future__ import annotations

import subprocess
import sys

import pytest

from directory import DatabaseDirectory


class Clock:
    """The directory's injected clock: time moves only when the test says."""

    def __init__(self, now: float = 1_000.0) -> None:
        self.now = now

    def __call__(self) -> float:
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += seconds


@pytest.fixture
def clock() -> Clock:
    return Clock()


@pytest.fixture
def directory(database, clock) -> DatabaseDirectory:
    return DatabaseDirectory(database, clock)


#: A claimant in its own process: claims, renews and releases ``room`` until it held it
#: ``times`` times (argv: backend, url, worker, room, times); prints how many it held.
CLAIMANT = """
import sys
from directory import DatabaseDirectory
from directory.in_redis import RedisDirectory
from store import Database

backend, url, worker, room, times = sys.argv[1:]
database = Database(url) if backend == "database" else None
directory = DatabaseDirectory(database) if database else RedisDirectory(url)
held = 0
for _ in range(20_000):
    if held == int(times):
        break
    lease = directory.claim(room, worker, 60.0)
    if lease is not None:
        held += 1
        directory.release(directory.renew(lease, 60.0))
directory.close()
print(held)
"""


def _race(backend: str, url: str, room: str, processes: int, times: int) -> int:
    """Run ``processes`` claimants of ``room`` at once; how many leases they were granted."""
    command = [sys.executable, "-c", CLAIMANT, backend, url]
    pipes = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, "text": True}
    started = [
        subprocess.Popen([*command, f"w{n}", room, str(times)], **pipes) for n in range(processes)
    ]
    granted = 0
    for process in started:
        out, err = process.communicate(timeout=300)
        assert process.returncode == 0, err
        granted += int(out)
    return granted


@pytest.fixture
def race_in_processes():
    return _race
