"""A room's physics thread (web.physics_worker): results, errors, order, and a close that waits
for the call it was given."""

import asyncio
import threading

import pytest

from web.physics_worker import PhysicsWorker


async def test_a_call_runs_in_the_thread_and_its_future_has_the_result():
    worker = PhysicsWorker(asyncio.get_running_loop(), "room-test")
    try:
        name = await worker.call(lambda _: threading.current_thread().name, None)
        assert name == "room-test"
        assert await worker.call(lambda x: x * 2, 21) == 42
    finally:
        await worker.close()


async def test_an_exception_in_the_call_is_the_futures():
    worker = PhysicsWorker(asyncio.get_running_loop(), "room-test")

    def broken(_):
        raise ValueError("an engine bug")

    try:
        with pytest.raises(ValueError, match="an engine bug"):
            await worker.call(broken, None)
        assert await worker.call(lambda x: x, 1) == 1  # the thread goes on
    finally:
        await worker.close()


async def test_then_runs_on_the_loop_with_the_result_before_the_awaiting_task_resumes():
    worker = PhysicsWorker(asyncio.get_running_loop(), "room-test")
    seen = []  # (thread, what the loop's other task had counted) when then ran

    def then(result):
        seen.append((threading.current_thread(), passes))
        return result + 1

    passes = 0

    async def count_passes():
        nonlocal passes
        while True:
            passes += 1
            await asyncio.sleep(0)

    counting = asyncio.create_task(count_passes())
    try:
        assert await worker.call(lambda x: x * 2, 20, then=then) == 41
        at_then = seen[0][1]
        assert seen[0][0] is threading.main_thread()
        assert passes - at_then >= 1  # the task resumed at least one pass after then ran
    finally:
        counting.cancel()
        await worker.close()


async def test_an_exception_in_then_is_the_futures_and_a_failed_call_skips_then():
    worker = PhysicsWorker(asyncio.get_running_loop(), "room-test")
    called = []

    def broken_then(_):
        raise RuntimeError("a commit bug")

    def broken(_):
        raise ValueError("an engine bug")

    try:
        with pytest.raises(RuntimeError, match="a commit bug"):
            await worker.call(lambda x: x, 1, then=broken_then)
        with pytest.raises(ValueError, match="an engine bug"):
            await worker.call(broken, None, then=called.append)
        assert not called
    finally:
        await worker.close()


async def test_calls_run_in_the_order_given():
    worker = PhysicsWorker(asyncio.get_running_loop(), "room-test")
    done = []
    futures = [worker.call(done.append, n) for n in range(5)]
    await asyncio.gather(*futures)
    await worker.close()
    assert done == [0, 1, 2, 3, 4]


async def test_a_close_waits_for_a_call_whose_future_was_cancelled():
    worker = PhysicsWorker(asyncio.get_running_loop(), "room-test")
    entered, release, finished = threading.Event(), threading.Event(), []

    def held(_):
        entered.set()
        release.wait()
        finished.append(True)

    future = worker.call(held, None)
    try:
        assert await asyncio.to_thread(entered.wait, 10.0)
        future.cancel()
        closing = asyncio.create_task(worker.close())
        for _ in range(20):
            await asyncio.sleep(0)
        assert not closing.done() and not finished
    finally:
        release.set()
    await closing
    assert finished and future.cancelled()
