"""Joins' welcomes and connections' ends a few a pass of the event loop (web.pass_budget), alone
and through a real socket."""

import asyncio
import dataclasses
import itertools

import pytest
from wsclient import Server, User

from web.pass_budget import PassBudget


class _Passes:
    """The number of the event loop's current pass: a callback that comes again each pass."""

    def __init__(self) -> None:
        self.count = 0
        self._loop = asyncio.get_running_loop()
        self._loop.call_soon(self._tick)

    def _tick(self) -> None:
        self.count += 1
        self._loop.call_soon(self._tick)


async def _until(predicate, passes: int = 5000) -> None:
    for _ in range(passes):
        if predicate():
            return
        await asyncio.sleep(0)  # one pass of the event loop
    raise AssertionError("not reached")


async def test_at_most_per_pass_turns_are_given_in_a_pass_oldest_first():
    budget, passes, order = PassBudget(3), _Passes(), []

    async def worker(k: int) -> None:
        await budget.turn()
        order.append((k, passes.count))

    await asyncio.gather(*(worker(k) for k in range(10)))
    assert [k for k, _ in order] == list(range(10))
    per_pass = [len(list(group)) for _, group in itertools.groupby(order, key=lambda x: x[1])]
    assert per_pass == [3, 3, 3, 1]
    assert budget.waiting == 0


async def test_a_waiter_cancelled_takes_no_turn_and_a_bad_budget_is_refused():
    budget, passes, order = PassBudget(2), _Passes(), []

    async def worker(k: int) -> None:
        await budget.turn()
        order.append((k, passes.count))

    tasks = [asyncio.create_task(worker(k)) for k in range(4)]
    await asyncio.sleep(0)  # all four wait
    tasks[0].cancel()
    await asyncio.gather(*tasks, return_exceptions=True)
    assert [k for k, _ in order] == [1, 2, 3]
    assert order[0][1] == order[1][1] < order[2][1]  # two in the first pass, then the third
    with pytest.raises(ValueError, match="expected a count >= 1"):
        PassBudget(0)


async def _observers(server: Server, room: dict, count: int) -> list[User]:
    return list(await asyncio.gather(*(User(server, room, role="observer", name=f"o{k}").connect()
                                       for k in range(count))))  # fmt: skip


async def test_a_class_dropping_at_once_is_ended_a_few_connections_a_pass(settings):
    async with Server(dataclasses.replace(settings, ends_per_pass=2)) as server:
        room = await server.create_room()
        users = await _observers(server, room, 8)
        served = server.registry.get(room["room"])
        assert len(served.users) == 8
        left, leave = [], served.leave  # what the budget paces: each connection's leave

        def counted(client, reason):
            left.append(client)
            return leave(client, reason)

        served.leave = counted
        for user in users:
            user.ws.transport.abort()  # every socket's end ready in the server's next pass
        ended = []  # how many have ended, seen once a pass

        def all_ended() -> bool:
            ended.append(len(left))
            return ended[-1] == 8

        await _until(all_ended)
        assert max(b - a for a, b in itertools.pairwise(ended)) <= 2, ended


async def test_a_class_joining_at_once_is_welcomed_a_few_a_pass(settings):
    paced = dataclasses.replace(settings, joins_per_pass=2, join_burst=64)
    async with Server(paced) as server:
        room = await server.create_room()
        users = server.registry.get(room["room"]).users
        joined = []  # how many have joined, seen once a pass
        watching = asyncio.create_task(_watch(users, joined))
        await _observers(server, room, 8)
        watching.cancel()
        assert joined[-1] == 8
        assert max(b - a for a, b in itertools.pairwise(joined)) <= 2, joined


async def _watch(users: dict, joined: list[int]) -> None:
    while True:
        joined.append(len(users))
        await asyncio.sleep(0)
