"""A short load run against a server in the test: the report's counts agree with the server's."""

from __future__ import annotations

import gc
import json

from loadtest import LoadConfig, Script, Target, run_load
from loadtest.report import summary_table, write_report

REQUIRED = ("users", "latency_p50_s", "latency_p99_s", "drags_sent", "deltas_received", "errors",
            "disconnects")  # fmt: skip


async def test_short_run_counts_agree_with_the_server(server, tmp_path):
    script = Script(drag_hz=30, hold_s=(0.3, 0.6), pause_s=(0.05, 0.1), conflict=0.5)
    config = LoadConfig(
        Target.parse(server.ws_url), rooms=2, users=3, observers=1, duration_s=2.5, warmup_s=0.5,
        seed=3, script=script, room_body={"lattice": {"shape": [10, 6, 10]}}, progress=False,
    )  # fmt: skip
    threshold = gc.get_threshold()
    report = await run_load(config)

    # the collector was held off while the run measured, and is as it was after
    assert report["client_collector"]["quiet"] is True
    assert gc.get_threshold() == threshold and gc.get_freeze_count() == 0
    assert 0 <= report["client_runqueue_wait_share"] < 1
    assert report["errors"] == 0, report["errors_by_code"]
    assert report["disconnects"] == 0, report["disconnect_codes"]
    assert report["clients"] == report["connected_at_end"] == 8
    assert report["users"] == 6 and report["observers"] == 2
    assert report["drags_sent"] > 0 and report["deltas_received"] > 0
    assert report["latency_samples"] > 0
    assert 0 < report["latency_p50_s"] <= report["latency_p99_s"] <= report["latency_max_s"]
    assert report["grabs_sent"] == report["grabs_granted"] + report["refused_grabs"]
    # every join, grab, drag and its ping, and the acks; every frame and the rest
    sent = report["clients"] + report["grabs_sent"] + 2 * report["drags_sent"]
    assert report["messages_sent"] > sent
    assert report["messages_received"] > report["deltas_received"] + report["snapshots_received"]
    assert report["bytes_per_s_per_client"]["mean"] > 0
    for room in report["rooms_detail"]:
        server_figures = room["server"]
        assert server_figures is not None
        assert server_figures["clients_connected"] == 4
        # every refusal we counted is one node_locked the server counted, exactly
        assert room["refused_grabs"] == (room["server_node_locked"] or 0)
        # frames in flight make a count read on both sides while they run inexact (how many
        # depends on the machine's load): the bytes, read once everyone left, are compared
        assert server_figures["frames_sent"] > 0 and room["client"]["frames_received"] > 0
        # bytes: the server's counter once everyone left, against what we received
        assert room["server_bytes_sent"] is not None
        assert abs(room["server_bytes_sent"] - room["bytes_received"]) <= (
            0.02 * room["server_bytes_sent"] + 20_000
        ), (room["server_bytes_sent"], room["bytes_received"])
    assert sum(r["refused_grabs"] for r in report["rooms_detail"]) == report["refused_grabs"]

    json_path, png_path = write_report(report, tmp_path)
    data = json.loads(json_path.read_text())
    assert all(key in data for key in REQUIRED)
    assert png_path.stat().st_size > 1000
    assert "reflecting frame" in summary_table(report)


async def test_existing_rooms_and_a_server_close_counts_as_disconnects(server):
    import asyncio
    import os

    import httpx

    base = server.ws_url.replace("ws://", "http://").removesuffix("/ws")
    headers = {"Authorization": f"Bearer {os.environ['SOFTROOM_ADMIN_TOKEN']}"}  # the fixture's
    async with httpx.AsyncClient(base_url=base, timeout=10, headers=headers) as http:
        room = (await http.post("/api/rooms", json={"lattice": {"shape": [8, 5, 8]}})).json()
        config = LoadConfig(
            Target.parse(server.ws_url), rooms=1, users=2, observers=1, duration_s=3.0,
            warmup_s=0.2, existing=[room], progress=False,
        )  # fmt: skip
        run = asyncio.create_task(run_load(config))
        for _ in range(100):  # until every client has joined
            users = (await http.get(f"/api/rooms/{room['room']}")).json()["users"]
            if len(users) == 3:
                break
            await asyncio.sleep(0.05)
        closed = await http.delete(f"/api/rooms/{room['room']}")
        assert closed.status_code == 204
        report = await asyncio.wait_for(run, 30)
    assert report["disconnects"] == 3
    assert report["disconnect_codes"] == {"4006": 3}  # room_closed (SPEC §9.2)
    assert report["connected_at_end"] == 0
