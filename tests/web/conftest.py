import pytest
from wsclient import Server

from rooms import RoomConfig
from web.settings import Settings


@pytest.fixture
def settings(tmp_path) -> Settings:
    room = RoomConfig(resume_grace_s=5.0)
    return Settings(demo_room_id="", join_timeout_s=2.0, idle_timeout_s=5.0, room=room,
                    data_dir=str(tmp_path / "data"))  # fmt: skip


@pytest.fixture
async def server(settings):
    async with Server(settings) as running:
        yield running
