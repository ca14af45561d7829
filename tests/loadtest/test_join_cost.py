"""loadtest.join_cost: a served process's join stages measured by its probe, per connection."""

from loadtest.join_cost import measure


def test_each_join_stage_is_measured_in_the_served_process():
    figures = measure(None, joins=4, rounds=1)
    assert figures["joins"] == 4 and "baseline" not in figures and "ratio" not in figures
    joins = figures["this"]["joins"]
    for stage in ("decode", "admit", "welcome", "write", "leave"):
        cell = joins[f"stage {stage}"]
        assert 0 < cell["min"] <= cell["median"] <= cell["max"]
    assert "thread loop" in joins and joins["wall ms"]["median"] > 0
    assert "stage welcome" not in figures["this"]["handshakes"]  # no join, no welcome
