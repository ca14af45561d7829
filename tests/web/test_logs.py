"""web.logs: one line per cause per interval, with the count of those held back."""

import logging

from web.logs import RateLimitedLog, RateLimitFilter


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _failure() -> ValueError:
    try:
        raise ValueError("step is 0")
    except ValueError as error:
        return error


def test_a_cause_writes_one_line_per_interval_with_the_count_it_held(caplog):
    clock = Clock()
    log = RateLimitedLog(logging.getLogger("test.logs"), interval_s=10.0, clock=clock)
    error = _failure()
    with caplog.at_level(logging.ERROR, logger="test.logs"):
        for _ in range(250):  # 250 cycles of 4 ms: one second of a failing room
            log.log(logging.ERROR, "physics r1", "room %s: physics failed", "r1", error=error)
            clock.now += 0.004
        assert len(caplog.records) == 1 and caplog.records[0].exc_info is not None
        clock.now = 10.5
        log.log(logging.ERROR, "physics r1", "room %s: physics failed", "r1", error=error)
        log.log(logging.ERROR, "physics r2", "room %s: physics failed", "r2", error=error)
    _, again, other = caplog.records
    assert "249 more in the last 10 s" in again.getMessage()
    assert "ValueError: step is 0" in again.getMessage() and again.exc_info is None
    assert other.getMessage().startswith("room r2") and other.exc_info is not None


def test_a_filter_lets_one_record_per_template_per_interval_through(caplog):
    clock = Clock()
    logger = logging.getLogger("test.filtered")
    logger.addFilter(RateLimitFilter(interval_s=10.0, clock=clock))
    with caplog.at_level(logging.WARNING, logger="test.filtered"):
        for _ in range(1000):  # a thousand broken requests in a second
            logger.warning("Invalid HTTP request received.")
            clock.now += 0.001
        clock.now = 11.0
        logger.warning("Invalid HTTP request received.")
    _, again = caplog.records
    assert "999 more in the last 11 s" in again.getMessage()
