"""web.workers' load meter: cores this process kept busy between readings (issue 21 item 1)."""

from web.workers import LoadMeter


def test_the_load_is_cpu_time_over_wall_time_since_the_last_reading():
    cpu, wall = [10.0], [100.0]
    meter = LoadMeter(cpu=lambda: cpu[0], wall=lambda: wall[0])
    cpu[0], wall[0] = 13.0, 102.0  # 3 CPU-seconds in 2 s: a core and a half
    assert meter.read() == 1.5
    assert meter.read() == 1.5  # no time passed: the last reading stands
    cpu[0], wall[0] = 13.5, 103.0
    assert meter.read() == 0.5
