"""web.collector: what the start made is frozen out of the collector's passes, garbage first
collected; a server made to freeze its heap does so once started, and then collects the oldest
generation itself: not while a burst's objects are alive, once they are freed or after a wait."""

import gc
import weakref

import pytest

from web.app import create_app
from web.collector import NEVER, FullCollectionPolicy, FullCollections, freeze_startup_heap

#: CPython's default thresholds, which the rule these tests drive is stated against.
DEFAULT_THRESHOLDS = (700, 10, 10)
#: A class's connections (the joins abuse's 256), each about as many tracked objects as a
#: server's (docs/decisions/connections-freed.md).
CONNECTIONS = 256


class _Node:
    def __init__(self) -> None:
        self.other: _Node | None = None


class _Connection:
    """A connection's objects: most freed by reference counting as it ends, and (``cycle``) a
    small cycle, as asyncio's transport keeps, that only a collection frees."""

    def __init__(self, cycle: bool = True) -> None:
        self.state = [{"value": [k]} for k in range(40)]
        self.transport = _Node()
        if cycle:
            self.transport.other = self.transport
            self.transport.buffers = [[k] for k in range(4)]


def _full_collections() -> int:
    return gc.get_stats()[2]["collections"]


def _churn(cycles: int = 200_000) -> None:
    """Allocations that die young in cycles: enough of CPython's young collections to meet its
    rule for the oldest generation twice over (its count of the middle one's)."""
    for _ in range(cycles):
        garbage: list = []
        garbage.append(garbage)


@pytest.fixture
def unfrozen():
    saved = gc.get_threshold()
    gc.set_threshold(*DEFAULT_THRESHOLDS)
    yield
    gc.set_threshold(*saved)
    gc.unfreeze()  # what this test froze goes back to the collector


@pytest.fixture
def frozen(unfrozen):
    """The heap as a server's after its start: frozen, then collected once (CPython counts its
    rule against what that collection left, which the freeze made few)."""
    freeze_startup_heap()
    gc.collect()


class _Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def clock() -> _Clock:
    return _Clock()


@pytest.fixture
def collections(frozen, clock):
    schedule = FullCollections(FullCollectionPolicy(min_objects=1000, wait_s=30.0), clock)
    schedule.take_over()
    yield schedule
    schedule.give_back()


def test_the_living_are_frozen_and_the_garbage_collected_first(unfrozen):
    living, lost = _Node(), _Node()
    lost.other, lost.other.other = _Node(), lost  # a cycle only the collector frees
    gone = weakref.ref(lost)
    del lost
    frozen = freeze_startup_heap()
    assert gone() is None  # collected, not frozen
    assert frozen == gc.get_freeze_count() > 0
    assert not any(o is living for o in gc.get_objects())  # no collection walks it now


def test_cpython_s_own_rule_collects_a_class_held_after_the_freeze(frozen):
    """Why the server takes the oldest generation over: with CPython's thresholds a burst's
    live objects set off a full collection that walks them while they are alive."""
    burst = [_Connection() for _ in range(CONNECTIONS)]
    before = _full_collections()
    _churn()
    assert _full_collections() > before
    del burst


def test_a_class_held_sets_off_no_full_collection(collections):
    burst = [_Connection() for _ in range(CONNECTIONS)]
    before = _full_collections()
    for _ in range(4):
        _churn()
        assert not collections.check()
    assert _full_collections() == before
    assert collections.due  # its objects are counted, the collection held back
    del burst


def test_the_held_back_collection_runs_once_the_class_is_freed(collections):
    burst = [_Connection() for _ in range(CONNECTIONS)]
    _churn()
    assert not collections.check()
    assert collections.due
    cycle = weakref.ref(burst[0].transport)
    before = _full_collections()
    del burst  # the class leaves: its connections freed, their transports' cycles left
    assert cycle() is not None
    assert collections.check()
    assert cycle() is None
    assert _full_collections() == before + 1
    assert not collections.due


def test_a_class_freed_by_reference_counting_sets_off_no_collection(collections):
    """Half its memory freed and the oldest generation back to little growth: nothing for a
    collection to free, so it is no longer due."""
    burst = [_Connection(cycle=False) for _ in range(CONNECTIONS)]
    _churn()
    assert not collections.check()
    assert collections.due
    before = _full_collections()
    del burst
    assert not collections.check()
    assert not collections.due
    assert _full_collections() == before


def test_memory_freed_while_the_class_stays_is_not_its_leaving(collections):
    """Blocks that fall while the class is connected (a welcome's buffers, say): counted again,
    the class is still there, and its collection waits."""
    burst = [_Connection() for _ in range(CONNECTIONS)]
    _churn()
    assert not collections.check()
    spare = [f"{k:08}" for k in range(100_000)]  # memory the collector does not track
    assert not collections.check()
    before = _full_collections()
    del spare
    assert not collections.check()
    assert collections.due
    assert _full_collections() == before
    del burst
    assert collections.check()


def test_a_due_collection_runs_after_its_wait_though_nothing_was_freed(collections, clock):
    burst = [_Connection() for _ in range(CONNECTIONS)]
    _churn()
    assert not collections.check()
    clock.now += 29.0
    assert not collections.check()
    clock.now += 1.0
    before = _full_collections()
    assert collections.check()
    assert _full_collections() == before + 1
    # What it left is the new measure: the same class held on is no growth.
    _churn()
    assert not collections.check()
    assert not collections.due
    del burst


def test_growth_under_the_minimum_is_not_due(frozen, clock):
    schedule = FullCollections(FullCollectionPolicy(min_objects=100_000), clock)
    schedule.take_over()
    try:
        burst = [_Connection() for _ in range(CONNECTIONS)]
        _churn()
        clock.now += 60.0
        before = _full_collections()
        assert not schedule.check()
        assert not schedule.due
        assert _full_collections() == before
        del burst
    finally:
        schedule.give_back()


def test_a_burst_is_counted_at_the_next_look_by_the_memory_it_took(collections):
    """A burst's growth is seen within a look (its blocks), not only after CPython's count of
    young collections: the class is still connected, so its collection waits."""
    burst = [_Connection() for _ in range(CONNECTIONS)]
    gc.collect(1)  # promoted into the oldest generation, one young collection counted
    assert not collections.check()
    assert collections.due
    del burst
    assert collections.check()


def test_memory_freed_elsewhere_is_not_a_class_leaving(collections):
    """Blocks freed that the class did not take (what the start or a room left) do not make
    its collection's moment: the fall is counted from the peak since it became due."""
    spare = [f"{k:08}" for k in range(100_000)]  # memory the collector does not track
    gc.collect()
    collections.take_over()  # measured with the spare memory in use
    del spare
    assert not collections.check()
    burst = [_Connection() for _ in range(CONNECTIONS)]
    gc.collect(1)
    for _ in range(3):
        assert not collections.check()
    assert collections.due
    del burst
    assert collections.check()


def test_taking_over_stops_cpython_s_full_collections_and_giving_back_restores_them(unfrozen):
    schedule = FullCollections(FullCollectionPolicy())
    schedule.take_over()
    assert gc.get_threshold() == (*DEFAULT_THRESHOLDS[:2], NEVER)
    schedule.give_back()
    assert gc.get_threshold() == DEFAULT_THRESHOLDS


@pytest.mark.parametrize("bad", [{"check_s": 0}, {"growth": 0}, {"min_objects": -1},
                                 {"wait_s": -1.0}])  # fmt: skip
def test_a_policy_out_of_range_is_refused(bad):
    with pytest.raises(ValueError, match="full collections"):
        FullCollectionPolicy(**bad)


@pytest.mark.parametrize("freeze", [False, True])
async def test_a_server_freezes_its_heap_once_started_only_when_asked(settings, unfrozen, freeze):
    gc.unfreeze()
    app = create_app(settings, freeze_heap=freeze)
    async with app.router.lifespan_context(app):
        assert (gc.get_freeze_count() > 0) is freeze
        # ... and then schedules the oldest generation's collections itself.
        assert (gc.get_threshold()[2] == NEVER) is freeze
    assert gc.get_threshold() == DEFAULT_THRESHOLDS
