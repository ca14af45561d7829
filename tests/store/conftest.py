"""The store's tests run on both databases it supports: SQLite (the embedded default) and a
real PostgreSQL server (``--database URL``, issue 21; the ``postgres`` fixture: tests/conftest.py).
"""

from __future__ import annotations

import pytest

from store import Database


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request, tmp_path) -> str:
    """The URL of a new, empty database of each kind."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'softroom.db'}"
    return request.getfixturevalue("postgres").new_database()


@pytest.fixture
def database(database_url):
    database = Database(database_url)
    yield database
    database.close()
