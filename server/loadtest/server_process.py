"""The server a benchmark measures: ``softroom serve --no-demo --workers N`` on 127.0.0.1 in a
child process (loadtest.capacity, loadtest.abuse), worker k on its port + k; one "machine" of
several sharing a PostgreSQL and a Redis (loadtest.deployment) with their URLs."""

from __future__ import annotations

import contextlib
import os
import secrets
import socket
import subprocess
import sys
import tempfile
import time

import httpx

from .run import ADMIN_TOKEN_VARIABLE


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _free_ports(count: int) -> int:
    """A port P with P .. P+count-1 free now (worker k of ``--workers`` listens on P+k)."""
    for _ in range(100):
        base = _free_port()
        with contextlib.ExitStack() as held:
            try:
                for port in range(base, base + count):
                    held.enter_context(socket.socket()).bind(("127.0.0.1", port))
            except OSError:
                continue
            return base
    raise RuntimeError(f"no {count} free ports in a row")


class ServerProcess:
    """``softroom serve --no-demo --workers N`` on 127.0.0.1 in a child process, until closed;
    worker k on ``port`` + k (docs/decisions/workers.md)."""

    def __init__(self, max_rooms: int = 64, workers: int = 1, *, database_url: str = "",
                 redis_url: str = "", admin_token: str | None = None,
                 cwd: str | None = None) -> None:  # fmt: skip
        self.workers = workers
        self.sharded = workers > 1 or bool(redis_url)  # web.supervisor.sharded
        self.port = _free_ports(workers)
        #: The operator's token the load runs use (this server's only, or its deployment's).
        self.admin_token = admin_token or secrets.token_urlsafe(24)
        # The worker count goes by the environment, not `--workers`, so that a baseline revision
        # from before issue 21 (bench loop --baseline) starts too: it ignores the variable.
        env = {**os.environ, "SOFTROOM_MAX_ROOMS": str(max_rooms), "SOFTROOM_LOG_LEVEL": "warning",
               "SOFTROOM_HOST": "127.0.0.1", "SOFTROOM_WORKERS": str(workers),
               ADMIN_TOKEN_VARIABLE: self.admin_token}  # fmt: skip
        if database_url or redis_url:  # only then: a baseline before issue 21 ignores them
            env |= {"SOFTROOM_DATABASE_URL": database_url, "SOFTROOM_REDIS_URL": redis_url}
        self.data = tempfile.TemporaryDirectory(prefix="softroom-capacity-")  # this run's rooms
        self.process = subprocess.Popen(
            [sys.executable, "-m", "cli", "serve", "--no-demo", "--host", "127.0.0.1",
             "--port", str(self.port), "--data", self.data.name],
            env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        self.bases = [f"http://127.0.0.1:{self.port + k}" for k in range(workers)]
        self.base = self.bases[0]
        self.url = f"ws://127.0.0.1:{self.port}/ws"
        self.ws_urls = [f"ws://127.0.0.1:{self.port + k}/ws" for k in range(workers)]

    def wait_ready(self, timeout_s: float = 60.0) -> None:
        deadline = time.monotonic() + timeout_s * self.workers
        waiting = list(self.bases)
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"the server exited with {self.process.returncode}")
            with contextlib.suppress(httpx.HTTPError):
                if httpx.get(waiting[0] + "/api/health", timeout=1).status_code == 200:
                    waiting.pop(0)
                    if not waiting:
                        return
                    continue
            time.sleep(0.2)
        raise RuntimeError("the server did not answer /api/health in time")

    def pids(self) -> list[int]:
        """The processes that serve: the one, or the supervisor's workers (its children)."""
        if not self.sharded:
            return [self.process.pid]
        with open(f"/proc/{self.process.pid}/task/{self.process.pid}/children") as children:
            return [int(pid) for pid in children.read().split()]

    def close(self) -> None:
        self.process.terminate()
        try:
            self.process.wait(15)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(5)
        self.data.cleanup()
