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
        t_s=[0.0, 1.0, 2.0, 3.0], force_n=[0.0, 2.5, 6.0, 0.0], warning_n=2.0, damage_n=5.0,
        duration_s=3.0, title="force of <Ana> & co", breaches=[(1.0, 2.5, "warning")],
    )  # fmt: skip
    arguments.update(changes)
    return ET.fromstring(force_plot(**arguments))


def test_the_plot_is_svg_with_the_force_the_limits_and_the_breaches():
    svg = _plot()
    size = PlotSize()
    assert svg.get("aria-label") == "force of <Ana> & co"
    points = [
        tuple(map(float, p.split(","))) for p in svg.find(f"{SVG}polyline").get("points").split()
    ]
    assert len(points) == 4
    assert points[0] == (size.left, size.height - size.bottom)  # 0 s, 0 N: the bottom left
    limits = {line.get("class"): float(line.get("y1")) for line in svg.iter(f"{SVG}line")
              if "limit" in line.get("class")}  # fmt: skip
    assert limits["limit warning"] > limits["limit damage"]  # higher force, higher on the page
    peak_y = min(y for _, y in points)
    assert peak_y < limits["limit damage"]  # 6 N is drawn above the 5 N line
    (breach,) = svg.iter(f"{SVG}circle")
    assert breach.get("class") == "breach warning"
    assert (float(breach.get("cx")), float(breach.get("cy"))) == points[1]


def test_a_trainee_who_never_pulled_gets_an_empty_plot_saying_so():
    svg = _plot(t_s=[], force_n=[], breaches=[])
    assert svg.find(f"{SVG}polyline") is None
    assert any(t.text == "no force applied" for t in svg.iter(f"{SVG}text"))
