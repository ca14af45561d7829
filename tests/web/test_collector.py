"""web.collector: what the start made is frozen out of the collector's passes, garbage first
collected; a server made to freeze its heap does so once started."""

import gc
import weakref

import pytest

from web.app import create_app
from web.collector import freeze_startup_heap


class _Node:
    def __init__(self) -> None:
        self.other: _Node | None = None


@pytest.fixture
def unfrozen():
    yield
    gc.unfreeze()  # what this test froze goes back to the collector


def test_the_living_are_frozen_and_the_garbage_collected_first(unfrozen):
    living, lost = _Node(), _Node()
    lost.other, lost.other.other = _Node(), lost  # a cycle only the collector frees
    gone = weakref.ref(lost)
    del lost
    frozen = freeze_startup_heap()
    assert gone() is None  # collected, not frozen
    assert frozen == gc.get_freeze_count() > 0
    assert not any(o is living for o in gc.get_objects())  # no collection walks it now


@pytest.mark.parametrize("freeze", [False, True])
async def test_a_server_freezes_its_heap_once_started_only_when_asked(settings, unfrozen, freeze):
    gc.unfreeze()
    app = create_app(settings, freeze_heap=freeze)
    async with app.router.lifespan_context(app):
        assert (gc.get_freeze_count() > 0) is freeze
