"""Alembic's environment: run on the connection store.database hands over (no alembic.ini)."""

from alembic import context

from store.schema import metadata

connection = context.config.attributes["connection"]
# Batch mode: SQLite alters a table by copying it (https://alembic.sqlalchemy.org/en/latest/batch.html).
context.configure(connection=connection, target_metadata=metadata, render_as_batch=True)
with context.begin_transaction():
    context.run_migrations()
