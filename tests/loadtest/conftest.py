import asyncio
import contextlib

import pytest
import uvicorn

from rooms import RoomConfig
from web.app import create_app, uvicorn_config
from web.settings import Settings

#: How long the server may take to start (its kernels compile first): a busy machine is slow.
STARTUP_TIMEOUT_S = 60.0
#: The operator's token of the test server (the load tool reads it from SOFTROOM_ADMIN_TOKEN).
ADMIN = "loadtest-operator-token"


class LoopbackServer:
    """uvicorn on 127.0.0.1, a free port, in the test's event loop."""

    def __init__(self, settings: Settings) -> None:
        self.app = create_app(settings, admin_token=ADMIN)
        self.server = uvicorn.Server(
            uvicorn_config(self.app, settings, host="127.0.0.1", port=0, log_level="warning")
        )

    async def __aenter__(self):
        self.task = asyncio.create_task(self.server.serve())
        for _ in range(int(STARTUP_TIMEOUT_S / 0.01)):
            if self.server.started:
                break
            await asyncio.sleep(0.01)
        port = self.server.servers[0].sockets[0].getsockname()[1]
        self.ws_url = f"ws://127.0.0.1:{port}/ws"
        return self

    async def __aexit__(self, *exc) -> None:
        self.server.should_exit = True
        with contextlib.suppress(Exception):
            await asyncio.wait_for(self.task, 10)


@pytest.fixture
async def server(monkeypatch, tmp_path):
    monkeypatch.setenv("SOFTROOM_ADMIN_TOKEN", ADMIN)
    # A busy machine must not close a client for being slow to join or to read here: these
    # tests count, and those closes are tested without a socket (tests/rooms/test_room.py).
    settings = Settings(
        demo_room_id="", join_timeout_s=30.0, idle_timeout_s=30.0,
        room=RoomConfig(too_slow_s=60.0), data_dir=str(tmp_path / "data"),
    )  # fmt: skip
    async with LoopbackServer(settings) as running:
        yield running
