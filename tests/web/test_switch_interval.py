"""web.switch_interval: the interpreter's switch interval is the server's setting while it
serves, and the interpreter's own again once it stops."""

import dataclasses
import sys

import pytest

from web.app import create_app
from web.settings import Settings
from web.switch_interval import SwitchInterval


@pytest.fixture
def interval():
    before = sys.getswitchinterval()
    sys.setswitchinterval(0.005)  # CPython's default, whatever another test left
    yield
    sys.setswitchinterval(before)


def test_the_interval_is_the_setting_until_given_back(interval):
    switch = SwitchInterval(0.0005)
    switch.take_over()
    assert sys.getswitchinterval() == pytest.approx(0.0005)
    switch.take_over()  # twice: the interpreter's own is still the one kept
    switch.give_back()
    assert sys.getswitchinterval() == pytest.approx(0.005)
    switch.give_back()  # given back already: nothing changes
    assert sys.getswitchinterval() == pytest.approx(0.005)


def test_zero_leaves_the_interpreters_own(interval):
    switch = SwitchInterval(0.0)
    switch.take_over()
    assert sys.getswitchinterval() == pytest.approx(0.005)


@pytest.mark.parametrize("bad", [-0.001, 0.2, float("nan")])
def test_an_interval_out_of_range_is_refused(bad):
    with pytest.raises(ValueError, match="switch interval"):
        SwitchInterval(bad)
    with pytest.raises(ValueError, match="SOFTROOM_SWITCH_INTERVAL_S"):
        Settings(switch_interval_s=bad)


async def test_a_server_sets_the_interval_while_it_serves(settings, interval):
    app = create_app(dataclasses.replace(settings, switch_interval_s=0.001))
    async with app.router.lifespan_context(app):
        assert sys.getswitchinterval() == pytest.approx(0.001)
    assert sys.getswitchinterval() == pytest.approx(0.005)
