"""A room's figures (rooms.figures): the ``stats`` message made only for its watchers, and the
bytes/s interval each stats due starts, watched or not; a fake clock, outboxes read in line."""

from driver import FakeClock, drain, join, make_room, messages, run

import wire
from rooms.figures import ClientFigures


def _count_stats_made(monkeypatch) -> list[float]:
    """The times ``ClientFigures.stats_message`` ran (the real one runs)."""
    made: list[float] = []
    real = ClientFigures.stats_message

    def counted(self, clients, grab_node, stats, tick, time_s, now):
        made.append(now)
        return real(self, clients, grab_node, stats, tick, time_s, now)

    monkeypatch.setattr(ClientFigures, "stats_message", counted)
    return made


def test_no_stats_are_made_while_no_one_watches(monkeypatch):
    made = _count_stats_made(monkeypatch)
    clock = FakeClock()
    room = make_room(clock, stats_hz=4.0)
    ana = join(room, "ana")
    run(room, clock, 1.0, each_cycle=lambda room: drain(ana))
    assert made == []  # SPEC §7.10: stats go to observers and instructors only
    gone = join(room, "gone", role="observer")
    gone.close("protocol_error", "test")  # a closed connection watches nothing
    run(room, clock, 1.0, each_cycle=lambda room: drain(ana))
    assert made == []
    teacher = join(room, "teacher", role="instructor")
    got: dict[str, list] = {"ana": [], "teacher": []}

    def read(room):
        got["ana"].extend(messages(drain(ana), "stats"))
        got["teacher"].extend(messages(drain(teacher), "stats"))

    run(room, clock, 1.0, each_cycle=read)
    assert len(made) >= 3 and len(got["teacher"]) == len(made) and got["ana"] == []


def test_the_first_stats_a_watcher_gets_counts_bytes_over_one_period():
    # The interval restarts at every stats due, watched or not: without that, a trainee's bytes
    # since the room started would be spread over the time since it did.
    clock = FakeClock(100.0)
    room = make_room(clock, stats_hz=1.0)
    ana = join(room, "ana")
    drain(ana)  # the welcome and snapshot: before the interval
    clock.now = 101.0
    room.tend(clock.now)  # the stats due, no one watching
    before = ana.bytes_sent
    room.pong(ana, wire.Ping(seq=3, time_s=0.0))
    drain(ana)
    clock.now = 101.5
    observer = join(room, "bo", role="observer")
    drain(observer)
    ana_bytes, observer_bytes = ana.bytes_sent, observer.bytes_sent
    clock.now = 102.0
    room.tend(clock.now)
    [stats] = messages(drain(observer), "stats")
    by_user = {c.user: c.bytes_per_s for c in stats.clients}
    assert ana_bytes > before > 0
    assert by_user[ana.user] == ana_bytes - before  # over 1.0 s
    assert by_user[observer.user] == observer_bytes  # its bytes since it joined, in it
