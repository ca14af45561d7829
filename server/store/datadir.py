"""A server's data directory: its database, its uploaded bodies, and the lock that keeps a
second server out (issue 18 item 6).

Layout: ``softroom.db`` (+ its WAL files), ``bodies/<sha256>`` (uploaded mesh files, by content),
``softroom.lock`` (held with ``flock`` while a server runs; it holds that server's pid).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
from pathlib import Path

from .database import StoreError

DATABASE_FILE = "softroom.db"
LOCK_FILE = "softroom.lock"
BODIES = "bodies"


class DataDirectoryBusyError(StoreError):
    """Another server holds the directory's lock."""


class DataDirectory:
    """The directory at ``path``, created if absent. :meth:`lock` before using it."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path).resolve()
        try:
            (self.path / BODIES).mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise StoreError(f"cannot use {self.path} as the data directory: {error}") from None
        self._lock_file: int | None = None
        self._adopted = False

    @property
    def database_path(self) -> Path:
        return self.path / DATABASE_FILE

    def lock(self, *, shared: bool = False) -> int:
        """Hold the directory for this process; DataDirectoryBusyError if another server has it.
        ``shared``: servers that keep their rooms in one shared database (``--database``) may
        share the directory (its bodies), and still keep out a server on its SQLite file.
        Returns the lock's descriptor: the workers one ``softroom serve`` starts inherit it and
        :meth:`adopt` it, so they hold the directory as one server (docs/decisions/workers.md).

        ``flock`` is released by the kernel when the holder dies, so a server killed with
        SIGKILL leaves no stale lock behind (the lock lasts while any of its workers lives)."""
        descriptor = os.open(self.path / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o600)
        try:
            fcntl.flock(descriptor, (fcntl.LOCK_SH if shared else fcntl.LOCK_EX) | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(descriptor, 32, 0).decode(errors="replace").strip() or "unknown"
            os.close(descriptor)
            raise DataDirectoryBusyError(
                f"another softroom server (pid {holder}) is using {self.path}; stop it, or give "
                "this one another --data directory"
            ) from None
        if not shared:
            os.ftruncate(descriptor, 0)
            os.pwrite(descriptor, str(os.getpid()).encode(), 0)
        self._lock_file = descriptor
        return descriptor

    def adopt(self, descriptor: int) -> None:
        """Hold the directory through ``descriptor``, the lock :meth:`lock` took in the process
        that started this one (its open file, inherited); StoreError if it is not that lock."""
        try:
            held = os.fstat(descriptor)
        except OSError:
            raise StoreError(f"no inherited lock on descriptor {descriptor}") from None
        try:
            lock = os.stat(self.path / LOCK_FILE)
        except FileNotFoundError:
            lock = None
        if lock is None or (held.st_dev, held.st_ino) != (lock.st_dev, lock.st_ino):
            raise StoreError(f"descriptor {descriptor} is not {self.path / LOCK_FILE}")
        self._lock_file, self._adopted = descriptor, True

    def unlock(self) -> None:
        if self._lock_file is not None:
            if not self._adopted:  # an adopted lock's holder number is its supervisor's
                with contextlib.suppress(OSError):
                    os.ftruncate(self._lock_file, 0)
            os.close(self._lock_file)
            self._lock_file = None

    # --- bodies ---------------------------------------------------------------------------------

    def body_path(self, digest: str) -> Path:
        if len(digest) != 64 or any(c not in "0123456789abcdef" for c in digest):
            raise StoreError(f"not a body hash: {digest!r}")
        return self.path / BODIES / digest

    def store_body(self, data: bytes) -> str:
        """Keep ``data`` (an uploaded mesh file) by its SHA-256; the same file is kept once.

        Written to a temporary file, synced and renamed, so a crash never leaves half a file
        under a body's name."""
        digest = hashlib.sha256(data).hexdigest()
        path = self.body_path(digest)
        if path.exists():
            return digest
        partial = path.with_name(f".{digest}.{os.getpid()}.partial")
        try:
            with open(partial, "wb") as file:
                file.write(data)
                file.flush()
                os.fsync(file.fileno())
            os.replace(partial, path)
        except OSError as error:
            with contextlib.suppress(OSError):
                partial.unlink()
            raise StoreError(f"the uploaded file could not be kept: {error.strerror}") from None
        return digest

    def read_body(self, digest: str) -> bytes:
        """A kept body's bytes; StoreError if it went missing or no longer matches its hash."""
        path = self.body_path(digest)
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            missing = f"the mesh file {digest[:12]}… is missing from {path.parent}"
            raise StoreError(missing) from None
        if hashlib.sha256(data).hexdigest() != digest:
            raise StoreError(f"the mesh file {digest[:12]}… in {path.parent} was changed")
        return data
