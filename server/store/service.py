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
    directory's SQLite file, issue 21). ``lock_fd``: the directory's lock, taken by the
    process that started this one (store.datadir.DataDirectory.adopt)."""

    def __init__(
        self, path: Path | str, url: str | None = None, *, lock_fd: int | None = None
    ) -> None:
        self.data = DataDirectory(path)
        if lock_fd is None:
            self.data.lock()
        else:  # a worker of softroom serve --workers: its supervisor holds the directory
            self.data.adopt(lock_fd)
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
