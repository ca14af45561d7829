"""The directory's tests: the database backend on both databases the store supports (SQLite
and a real PostgreSQL, the root conftest's ``postgres``), on a clock the test moves."""

from __future__ import annotations

import pytest

from directory import DatabaseDirectory
from store import Database


class Clock:
    """The directory's injected clock: time moves only when the test says."""

    def __init__(self, now: float = 1_000.0) -> None:
        self.now = now

    def __call__(self) -> float:
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += seconds


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request, tmp_path) -> str:
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'softroom.db'}"
    return request.getfixturevalue("postgres").new_database()


@pytest.fixture
def database(database_url):
    database = Database(database_url)
    yield database
    database.close()


@pytest.fixture
def clock() -> Clock:
    return Clock()


@pytest.fixture
def directory(database, clock) -> DatabaseDirectory:
    return DatabaseDirectory(database, clock)
