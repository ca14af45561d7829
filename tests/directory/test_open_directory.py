"""open_directory: no URL is the database's directory; a URL of no known kind is refused
without showing its password."""

import pytest

from directory import DatabaseDirectory, Directory, open_directory
from directory.contract import shown


def test_no_url_is_the_directory_in_the_database(database, clock):
    directory = open_directory(None, database, clock)
    assert isinstance(directory, DatabaseDirectory) and isinstance(directory, Directory)
    assert directory.now() == clock.now


def test_an_unknown_url_is_refused_without_its_password(database):
    with pytest.raises(ValueError, match="redis://host:port/db") as refused:
        open_directory("memcached://admin:secret@cache:11211", database)
    assert "secret" not in str(refused.value)


def test_a_url_is_shown_without_its_credentials():
    assert shown("redis://:secret@cache:6379/2") == "redis://cache:6379/2"
    assert (
        shown("postgresql+psycopg://softroom:pw@db/softroom") == "postgresql+psycopg://db/softroom"
    )
    assert shown("sqlite:////var/lib/softroom.db") == "sqlite:////var/lib/softroom.db"
