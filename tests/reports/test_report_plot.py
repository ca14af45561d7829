import xml.etree.ElementTree as ET

import pytest

from reports.plot import PlotSize, force_plot, nice_ticks

SVG = "{http://www.w3.org/2000/svg}"


@pytest.mark.parametrize(
    ("high", "ticks"),
    [
        (20.0, [0, 5, 10, 15, 20]),
        (5.75, [0, 2, 4, 6]),
        (0.3, [0, 0.1, 0.2, 0.3]),
        (0.0, [0, 1]),
    ],
)
def test_ticks_are_round_and_reach_the_top(high, ticks):
    assert nice_ticks(high, 4) == pytest.approx(ticks)


def _plot(**changes):
    arguments = dict(
        t_s=[0.0, 1.0, 2.0, 3.0], force_n=[0.0, 2.5, 6.0, 0.0], limits=[(0.0, 2.0, 5.0)],
        duration_s=3.0, title="force of <Ana> & co", breaches=[(1.0, 2.5, "warning")],
    )  # fmt: skip
    arguments.update(changes)
    return ET.fromstring(force_plot(**arguments))


def _points(element) -> list[tuple[float, float]]:
    return [tuple(map(float, p.split(","))) for p in element.get("points").split()]


def _limits(svg) -> dict[str, list[tuple[float, float]]]:
    return {line.get("class"): _points(line) for line in svg.iter(f"{SVG}polyline")
            if "limit" in line.get("class")}  # fmt: skip


def test_the_plot_is_svg_with_the_force_the_limits_and_the_breaches():
    svg = _plot()
    size = PlotSize()
    assert svg.get("aria-label") == "force of <Ana> & co"
    points = _points(next(p for p in svg.iter(f"{SVG}polyline") if p.get("class") == "force"))
    assert len(points) == 4
    assert points[0] == (size.left, size.height - size.bottom)  # 0 s, 0 N: the bottom left
    limits = _limits(svg)
    assert {y for _, y in limits["limit warning"]} == {limits["limit warning"][0][1]}  # level
    warning_y, damage_y = limits["limit warning"][0][1], limits["limit damage"][0][1]
    assert warning_y > damage_y  # higher force, higher on the page
    assert min(y for _, y in points) < damage_y  # 6 N is drawn above the 5 N line
    assert limits["limit damage"][-1][0] == size.width - size.right  # across to the end
    (breach,) = svg.iter(f"{SVG}circle")
    assert breach.get("class") == "breach warning"
    assert (float(breach.get("cx")), float(breach.get("cy"))) == points[1]


def test_a_limit_changed_during_the_session_steps_where_it_changed():
    svg = _plot(limits=[(0.0, 2.0, 5.0), (1.5, 3.0, 5.0)], duration_s=3.0)
    warning = _limits(svg)["limit warning"]
    levels = sorted({y for _, y in warning}, reverse=True)
    assert len(levels) == 2  # 2 N (lower on the page) then 3 N
    change_x = sorted({x for x, _ in warning})[1]
    at_change = [y for x, y in warning if x == change_x]
    assert sorted(at_change, reverse=True) == levels
    assert warning[-1][1] == levels[1]  # held at 3 N to the end
    labels = [t.text for t in svg.iter(f"{SVG}text") if "limit-label" in t.get("class")]
    assert labels == ["warning 3 N", "damage 5 N"]


def test_a_trainee_who_never_pulled_gets_an_empty_plot_saying_so():
    svg = _plot(t_s=[], force_n=[], breaches=[])
    assert all(p.get("class") != "force" for p in svg.iter(f"{SVG}polyline"))
    assert any(t.text == "no force applied" for t in svg.iter(f"{SVG}text"))


def test_a_plot_needs_its_limits():
    with pytest.raises(ValueError, match="at least one"):
        _plot(limits=[])
