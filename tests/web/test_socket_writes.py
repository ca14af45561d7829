"""web.socket's send side: the connections a pass filled are flushed from one callback."""

import asyncio
import gc
import weakref

from web import socket as socket_module


class _Connection:
    def __init__(self, name: str, flushed: list[str], fails: bool = False) -> None:
        self.name, self.flushed, self.fails = name, flushed, fails

    def _flush(self) -> None:
        self.flushed.append(self.name)
        if self.fails:
            raise RuntimeError("gone")


async def test_a_pass_flushes_its_connections_in_order_from_one_callback():
    loop = asyncio.get_running_loop()
    flushes, flushed, handles = socket_module._flushes(loop), [], []
    assert socket_module._flushes(loop) is flushes  # one a loop
    real = loop.call_soon

    def counted(callback, *args, **kwargs):
        handles.append(callback)
        return real(callback, *args, **kwargs)

    loop.call_soon = counted  # type: ignore[method-assign]
    try:
        for name in ("ana", "ben", "cy"):
            flushes.add(_Connection(name, flushed, fails=name == "ana"))
        assert flushed == [] and handles.count(flushes._run) == 1  # after the pass, once
        await asyncio.sleep(0)
        assert flushed == ["ana", "ben", "cy"]  # one failing does not keep the others'
        flushes.add(_Connection("dee", flushed))  # the next pass: a callback of its own
        await asyncio.sleep(0)
        assert flushed[-1] == "dee" and handles.count(flushes._run) == 2
    finally:
        del loop.call_soon


def test_a_closed_loop_is_not_kept_by_its_flushes():
    loop = asyncio.new_event_loop()
    socket_module._flushes(loop)
    gone = weakref.ref(loop)
    loop.close()
    del loop
    gc.collect()
    assert gone() is None
