"""How long a room is not served after its worker is killed (issue 21 item 5): with
``softroom bench capacity --workers N`` (N ≥ 2), each trial makes a room on the last worker,
joins it from worker 0 (following ``moved``, SPEC §1.7), kills that worker
with SIGKILL and times until a client starting at worker 0 is welcomed into the room again
(its lease expires, another worker takes it over from its last checkpoint:
docs/decisions/workers.md). The supervisor starts the killed worker again; the next trial
waits for it.
"""

from __future__ import annotations

import asyncio
import os
import signal
import statistics
import time

import httpx

from .client import ScriptedClient

FORWARDED = "X-Softroom-Forwarded"  # web.forwarding's mark
#: How long a trial waits for the room to be served again, or a worker to come back, s.
TRIAL_TIMEOUT_S = 120.0


async def measure_failover(
    bases: list[str], ws_url: str, admin_token: str, room_body: dict, trials: int = 3
) -> dict:
    """``trials`` kills (see the module's doc): each one's seconds unserved, and their median
    and range. ``bases``: each worker's http base; ``ws_url``: worker 0's socket."""
    headers = {"Authorization": f"Bearer {admin_token}"}
    seconds = []
    async with httpx.AsyncClient(timeout=60, headers=headers) as http:
        for _ in range(trials):
            seconds.append(await _trial(http, bases, ws_url, room_body))
    return {
        "trials": trials,
        "served_again_s": seconds,
        "served_again_median_s": statistics.median(seconds),
        "served_again_range_s": [min(seconds), max(seconds)],
    }


async def _trial(http: httpx.AsyncClient, bases: list[str], ws_url: str, body: dict) -> float:
    # Made on the last worker itself (a request marked forwarded is answered where it arrives,
    # web.forwarding), so the trial does not depend on where the load would place it.
    where = bases[-1]
    answer = await http.post(where + "/api/rooms", json=body, headers={FORWARDED: "1"})
    answer.raise_for_status()
    room = answer.json()["room"]
    try:
        token = await _invite(http, bases[0], room)
        probe = await _joined(ws_url, room, token)
        if probe.joined_url != _socket(where):
            raise RuntimeError(f"room {room} was not served by {where}")
        worker = (await http.get(where + "/api/health")).json()["worker"]
        os.kill(int(worker.rpartition("/")[2]), signal.SIGKILL)
        killed = time.perf_counter()
        await probe.ws.close()
        again = await _joined(ws_url, room, token, until=killed + TRIAL_TIMEOUT_S)
        served_s = time.perf_counter() - killed
        await again.ws.close()
        await _back(http, where, worker)
        return served_s
    finally:
        await http.delete(bases[0] + f"/api/rooms/{room}")


async def _invite(http: httpx.AsyncClient, base: str, room: str) -> str:
    invited = await http.post(base + f"/api/rooms/{room}/invitations",
                              json={"role": "observer", "name": "failover-probe"})  # fmt: skip
    invited.raise_for_status()
    return invited.json()["token"]


async def _joined(ws_url: str, room: str, token: str, until: float | None = None) -> ScriptedClient:
    """An observer of ``room`` welcomed (from ``ws_url``, following moves), trying again until
    ``until`` (perf_counter s) when given."""
    while True:
        client = ScriptedClient(ws_url, room, token, "failover-probe", time.perf_counter(),
                                compression=None)  # fmt: skip
        if await client.connect(timeout_s=10.0):
            return client
        if until is None or time.perf_counter() > until:
            raise RuntimeError(f"room {room} not served: {dict(client.counters.errors)}")
        await asyncio.sleep(0.05)  # a retry's pause


async def _back(http: httpx.AsyncClient, base: str, killed: str) -> None:
    """Wait until the supervisor started the killed worker again (a new id on its port)."""
    deadline = time.perf_counter() + TRIAL_TIMEOUT_S
    while time.perf_counter() < deadline:
        try:
            health = (await http.get(base + "/api/health", timeout=2)).json()
            if health.get("worker") not in (None, killed):
                return
        except (httpx.HTTPError, ValueError):
            pass
        await asyncio.sleep(0.2)
    raise RuntimeError(f"the worker at {base} did not come back")


def _socket(base: str) -> str:
    return base.replace("http://", "ws://") + "/ws"
