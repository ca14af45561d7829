"""The writer thread: batched commits, one failing write fails alone."""

import threading

import pytest
from sqlalchemy import func, insert, select
from sqlalchemy.exc import IntegrityError

from store.schema import principals
from store.writer import Writer, WriterClosedError


def _principal(n: int):
    row = {"id": f"p{n}", "kind": "instructor", "name": f"n{n}", "token_hash": f"{n:064d}",
           "created_at": 0.0}  # fmt: skip
    return lambda connection: connection.execute(insert(principals).values(**row))


def _count(database) -> int:
    with database.engine.connect() as connection:
        return connection.execute(select(func.count()).select_from(principals)).scalar()


def test_writes_queued_together_commit_in_one_batch(database):
    writer = Writer(database.engine)
    started, gate = threading.Event(), threading.Event()
    blocker = writer.submit(lambda _connection: started.set() or gate.wait(10))
    started.wait(10)
    futures = [writer.submit(_principal(n)) for n in range(50)]
    gate.set()
    blocker.result(10)
    for future in futures:
        future.result(10)
    writer.close()
    assert _count(database) == 50
    assert writer.batches == 2  # the blocker's, then all fifty together


def test_a_failing_write_fails_alone(database):
    writer = Writer(database.engine)
    started, gate = threading.Event(), threading.Event()
    writer.submit(lambda _connection: started.set() or gate.wait(10))
    started.wait(10)
    good = [writer.submit(_principal(n)) for n in (1, 1, 2)]
    gate.set()
    assert good[0].result(10) is not None
    with pytest.raises(IntegrityError):
        good[1].result(10)
    good[2].result(10)
    writer.close()
    assert _count(database) == 2
    assert writer.failures == 1


def test_close_commits_what_is_queued_then_refuses(database):
    writer = Writer(database.engine)
    futures = [writer.submit(_principal(n)) for n in range(10)]
    writer.close()
    assert all(future.done() and future.exception() is None for future in futures)
    with pytest.raises(WriterClosedError):
        writer.submit(_principal(99)).result(1)
    assert _count(database) == 10
