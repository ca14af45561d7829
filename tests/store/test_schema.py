"""The migrations create exactly store.schema's tables (a migration that drifts from the code
fails here)."""

from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext

from store import Database
from store.database import head_revision
from store.schema import metadata


def test_a_migrated_database_matches_the_schema(database):
    with database.engine.connect() as connection:
        differences = compare_metadata(MigrationContext.configure(connection), metadata)
    assert differences == []
    assert database.revision() == head_revision()


def test_migrating_twice_changes_nothing(database_url):
    Database(database_url).close()
    again = Database(database_url)
    assert again.revision() == head_revision()
    again.close()
