"""Opening the database: WAL, foreign keys, and a clear StoreError for every file it cannot use."""

import pytest
from sqlalchemy import insert, text

from store import Database, StoreError
from store.schema import principals


def test_the_embedded_database_is_in_wal_mode_with_foreign_keys(tmp_path):
    database = Database.sqlite(tmp_path / "softroom.db")
    with database.engine.connect() as connection:
        assert connection.execute(text("PRAGMA journal_mode")).scalar() == "wal"
        assert connection.execute(text("PRAGMA foreign_keys")).scalar() == 1


def test_a_file_that_is_not_a_database_is_refused_clearly(tmp_path):
    path = tmp_path / "softroom.db"
    path.write_bytes(b"this is a text file, not SQLite\n" * 200)
    with pytest.raises(StoreError, match=r"cannot be read .*backup"):
        Database.sqlite(path)


def test_a_truncated_database_is_refused_clearly(tmp_path):
    path = tmp_path / "softroom.db"
    database = Database.sqlite(path)
    with database.engine.begin() as connection:
        for n in range(2000):
            connection.execute(insert(principals).values(
                id=f"p{n}", kind="instructor", name="x" * 100, token_hash=f"{n:064d}",
                created_at=0.0,
            ))  # fmt: skip
    with database.engine.connect() as connection:
        connection.execute(text("PRAGMA wal_checkpoint(TRUNCATE)"))
    database.close()
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(StoreError, match=r"damaged|cannot be read"):
        Database.sqlite(path)


def test_a_database_from_a_newer_softroom_is_refused(tmp_path):
    path = tmp_path / "softroom.db"
    Database.sqlite(path).close()
    database = Database.sqlite(path)
    with database.engine.begin() as connection:
        connection.execute(text("UPDATE alembic_version SET version_num = '9999'"))
    database.close()
    with pytest.raises(StoreError, match="newer than this softroom"):
        Database.sqlite(path)
