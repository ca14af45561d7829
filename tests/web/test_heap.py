"""web.heap: the C heap's settings take on this (glibc) machine."""

import platform

import pytest

from web.heap import keep_freed_heap


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="mallopt is glibc's")
def test_the_heap_settings_are_accepted():
    assert keep_freed_heap() is True
