"""A server's store, opened: its data directory locked, its database migrated, its writer
running (issue 18). ``softroom serve`` opens one before it serves, so a store it cannot use
stops it with the store's message rather than a traceback."""

from __future__ import annotations

from pathlib import Path

from .database import Database
from .datadir import DataDirectory
from .writer import Writer


class Store:
    """The data directory at ``path`` and its database (``url``: another database than the
    directory's SQLite file, issue 21)."""

    def __init__(self, path: Path | str, url: str | None = None) -> None:
        self.data = DataDirectory(path)
        self.data.lock()
        try:
            self.database = Database(url) if url else Database.sqlite(self.data.database_path)
        except BaseException:
            self.data.unlock()
            raise
        self.writer = Writer(self.database.engine)

    def close(self) -> None:
        """Commit what is queued, then release the database and the directory."""
        self.writer.close()
        self.database.close()
        self.data.unlock()
