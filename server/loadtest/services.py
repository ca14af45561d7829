"""The services a deployment of several machines shares (issue 21): a PostgreSQL server and a
redis-server from Debian's binaries, in a temporary directory, listening on a free loopback
port, removed at the end. The tests' fixtures (the root conftest) and ``softroom bench capacity
--machines`` (loadtest.deployment) start them the same way, from this one copy."""

from __future__ import annotations

import glob
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
import time
from pathlib import Path

USER = "softroom"


def postgres_binaries() -> Path | None:
    """The directory of initdb and pg_ctl: on the PATH, or Debian's newest version."""
    found = shutil.which("initdb")
    if found:
        return Path(found).parent
    versions = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"),
                      key=lambda p: int(Path(p).parent.parent.name))  # fmt: skip
    return Path(versions[-1]).parent if versions else None


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class PostgresServer:
    """``start()`` a cluster, ``new_database()`` for each test, ``stop()`` removes it all."""

    def __init__(self, bin_dir: Path) -> None:
        self.bin = bin_dir
        self.root = Path(tempfile.mkdtemp(prefix="softroom-pg-"))
        self.port = free_port()
        self.count = 0
        self._as = self._owner()

    def _owner(self) -> list[str]:
        if os.geteuid() != 0:
            return []
        postgres = pwd.getpwnam("postgres")
        os.chown(self.root, postgres.pw_uid, postgres.pw_gid)
        return ["runuser", "-u", "postgres", "--"]

    def _run(self, *command: str) -> None:
        done = subprocess.run([*self._as, *command], capture_output=True, text=True, timeout=120)
        if done.returncode != 0:
            raise RuntimeError(f"{command[0]} failed: {done.stdout}{done.stderr}")

    def start(self) -> None:
        data = self.root / "data"
        self._run(str(self.bin / "initdb"), "-D", str(data), "-U", USER, "--auth=trust",
                  "-E", "UTF8", "--no-sync")  # fmt: skip
        self.resume()

    def pause(self) -> None:
        """Stop the server (its data kept): what a database that went down looks like."""
        self._run(str(self.bin / "pg_ctl"), "-D", str(self.root / "data"), "-m", "fast", "-w",
                  "stop")  # fmt: skip

    def resume(self) -> None:
        """Start the server on its data and port (again, after :meth:`pause`)."""
        options = (f"-p {self.port} -k {self.root} -c listen_addresses=127.0.0.1 "
                   "-c fsync=off -c full_page_writes=off")  # fmt: skip
        self._run(str(self.bin / "pg_ctl"), "-D", str(self.root / "data"), "-o", options, "-l",
                  str(self.root / "server.log"), "-w", "-t", "60", "start")  # fmt: skip

    def url(self, database: str = "postgres") -> str:
        return f"postgresql+psycopg://{USER}@127.0.0.1:{self.port}/{database}"

    def new_database(self) -> str:
        """The URL of a new, empty database."""
        import psycopg

        self.count += 1
        name = f"test_{self.count}"
        with psycopg.connect(f"postgresql://{USER}@127.0.0.1:{self.port}/postgres",
                             autocommit=True) as connection:  # fmt: skip
            connection.execute(f'CREATE DATABASE "{name}"')
        return self.url(name)

    def stop(self) -> None:
        try:
            if (self.root / "data" / "postmaster.pid").exists():  # not paused
                self._run(str(self.bin / "pg_ctl"), "-D", str(self.root / "data"), "-m",
                          "immediate", "stop")  # fmt: skip
        finally:
            shutil.rmtree(self.root, ignore_errors=True)


# --- Redis ---------------------------------------------------------------------------------------

#: Databases a Redis server has (its default ``databases 16``): tests take them in turn.
REDIS_DATABASES = 16
#: How long a starting redis-server may take to answer.
REDIS_START_S = 30.0
#: Ports a first start tries: a free port picked may be bound by another process first.
REDIS_PORT_TRIES = 5


def redis_binary() -> Path | None:
    found = shutil.which("redis-server")
    return Path(found) if found else None


class RedisServer:
    """``start()`` a redis-server with nothing on disk; ``new_url()`` for each test (the next
    database, emptied); ``stop()`` and ``start()`` again keep the port (a restart)."""

    def __init__(self, binary: Path) -> None:
        self.binary = binary
        self.root = Path(tempfile.mkdtemp(prefix="softroom-redis-"))
        self.port = free_port()
        self.count = 0
        self.started = False
        self.process: subprocess.Popen | None = None

    def start(self) -> None:
        """Start, on a new port if the one picked was taken before redis bound it (the first
        start only: a restart keeps its port, which its clients hold)."""
        tries = 1 if self.started else REDIS_PORT_TRIES
        for attempt in range(tries):
            try:
                self._start_on_port()
            except RuntimeError as error:
                if attempt + 1 == tries or "Address already in use" not in str(error):
                    raise
                self.port = free_port()
            else:
                self.started = True
                return

    def _start_on_port(self) -> None:
        command = [str(self.binary), "--port", str(self.port), "--bind", "127.0.0.1",
                   "--save", "", "--appendonly", "no", "--dir", str(self.root)]  # fmt: skip
        log = open(self.root / "server.log", "ab")  # noqa: SIM115 (the server writes it)
        self.process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
        log.close()
        deadline = time.monotonic() + REDIS_START_S
        while not self._answers():
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise RuntimeError(f"redis-server did not start: {self._log()}")
            time.sleep(0.05)

    def _answers(self) -> bool:
        try:
            with socket.create_connection(("127.0.0.1", self.port), timeout=1.0) as probe:
                probe.sendall(b"PING\r\n")
                return probe.recv(16).startswith(b"+PONG")
        except OSError:
            return False

    def _log(self) -> str:
        path = self.root / "server.log"
        return path.read_text(errors="replace")[-2000:] if path.exists() else ""

    def url(self, database: int = 0) -> str:
        return f"redis://127.0.0.1:{self.port}/{database}"

    def new_url(self) -> str:
        """The URL of an empty database of this server."""
        import redis

        database = self.count % REDIS_DATABASES
        self.count += 1
        with redis.Redis.from_url(self.url(database)) as client:
            client.flushdb()
        return self.url(database)

    def stop(self) -> None:
        """Stop the server (its data is lost: nothing is saved)."""
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            self.process.wait(timeout=30)
        self.process = None

    def remove(self) -> None:
        self.stop()
        shutil.rmtree(self.root, ignore_errors=True)
