"""A session cut off by a server killed with SIGKILL mid-session (issue 19, "bad input and
faults"): a real ``softroom serve`` process recording a trainee's pull; after the kill its
recording reads back up to its last whole chunk, replays there with every hash it passes
matching, and the sessions REST of the restarted server says it is truncated."""

from __future__ import annotations

import test_restart
from test_restart import SHAPE, ProcessServer, _pull
from wsclient import User, top_node

from rooms.replayer import Replayer
from store import Database, DataDirectory
from web.recordings import load_recording
from web.room_bodies import build_source
from web.settings import Settings


async def test_a_session_cut_off_by_sigkill_replays_to_its_last_whole_chunk(tmp_path, monkeypatch):
    monkeypatch.setitem(test_restart.ENV, "SOFTROOM_RECORD_KEYFRAME_INTERVAL_S", "1.0")
    data = tmp_path / "data"
    async with ProcessServer(data) as first:
        box = (await first.admin.post("/api/rooms", json={"lattice": {"shape": SHAPE},
                                                          "room": "ward"})).json()  # fmt: skip
        ana = await User(first, box, name="Ana").connect()
        await _pull(ana, top_node(tuple(SHAPE)))
        await ana.wait_frames(100)  # over three seconds of room time: three keyframes or more
        seen = ana.frames[-1].tick
        (running,) = (await first.admin.get("/api/rooms/ward/sessions")).json()
        assert running["live"] and not running["truncated"]
        first.kill()  # wherever the writer was

    database = Database.sqlite(data / "softroom.db")
    try:
        with database.engine.connect() as connection:
            record, recording = load_recording(connection, running["session"])
    finally:
        database.close()
    assert not record.complete and record.ended_at is None
    assert recording.truncated and 2000 <= recording.end_tick <= seen + 1000
    assert len(recording.keyframes) >= 3
    settings = Settings()
    source = await build_source(record.source, DataDirectory(data), settings)
    replayer = Replayer(source, recording, settings.room_config(**record.options))
    replayer.seek(recording.keyframes[1].tick)
    while not replayer.at_end:
        replayer.advance(700)
    assert replayer.tick == recording.end_tick and replayer.truncated
    assert replayer.mismatch_tick is None and replayer.checked_tick == recording.end_tick

    async with ProcessServer(data) as again:
        cut = (await again.admin.get(f"/api/sessions/{running['session']}")).json()
        assert cut["truncated"] and not cut["complete"] and not cut["live"]
        assert cut["end_tick"] == recording.end_tick
        assert [t["name"] for t in cut["trainees"]] == ["Ana"]
        newest, older = (await again.admin.get("/api/rooms/ward/sessions")).json()
        assert older["session"] == running["session"] and newest["live"]
