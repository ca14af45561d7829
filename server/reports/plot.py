"""A trainee's force–time plot as inline SVG, with the warning and damage lines and the breaches
marked: no script, no external file, so the report prints and archives as one page
(docs/decisions/reports.md)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from html import escape


@dataclass(frozen=True)
class PlotSize:
    """The plot's box in SVG user units (CSS pixels on screen) and its margins for the axes."""

    width: float = 720.0
    height: float = 220.0
    left: float = 52.0
    right: float = 12.0
    top: float = 12.0
    bottom: float = 34.0


def nice_ticks(high: float, count: int = 5) -> list[float]:
    """Round tick values from 0 to at least ``high`` (1, 2 or 5 times a power of ten apart)."""
    if not high > 0:
        return [0.0, 1.0]
    raw = high / count
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 5, 10) if m * power >= raw)
    last = math.ceil(high / step - 1e-9)
    return [round(i * step, 10) for i in range(last + 1)]


def _number(value: object) -> str:
    """A coordinate to a tenth of a unit (what a printed page shows); anything else as it is."""
    if isinstance(value, float):
        return f"{value:.1f}".removesuffix(".0")
    return str(value)


def tag(name: str, text: str | None = None, **attributes: object) -> str:
    """An SVG element; attribute names with ``_`` for ``-``, values and text escaped."""
    shown = " ".join(
        f'{key.rstrip("_").replace("_", "-")}="{escape(_number(value))}"'
        for key, value in attributes.items()
    )
    opening = f"<{name} {shown}" if shown else f"<{name}"
    return f"{opening}/>" if text is None else f"{opening}>{text}</{name}>"


def force_plot(
    t_s: Sequence[float], force_n: Sequence[float], warning_n: float, damage_n: float,
    duration_s: float, title: str, breaches: Sequence[tuple[float, float, str]] = (),
    size: PlotSize = PlotSize(),
) -> str:  # fmt: skip
    """The SVG of force ``force_n`` (N) over ``t_s`` (s) from 0 to ``duration_s``, the limit
    lines drawn across and each breach (time s, force N, level) marked; ``title`` is its
    accessible name."""
    width = size.width - size.left - size.right
    height = size.height - size.top - size.bottom
    right, bottom, middle = size.left + width, size.top + height, size.top + height / 2
    x_ticks = nice_ticks(max(duration_s, max(t_s, default=0.0)), 8)
    y_ticks = nice_ticks(max(damage_n * 1.15, max(force_n, default=0.0)), 5)

    def x(t: float) -> float:
        return size.left + width * t / x_ticks[-1]

    def y(f: float) -> float:
        return size.top + height * (1.0 - f / y_ticks[-1])

    parts = [tag("title", escape(title))]
    for tick in y_ticks:
        parts.append(tag("line", class_="grid", x1=size.left, x2=right, y1=y(tick), y2=y(tick)))
        parts.append(tag("text", f"{tick:g}", class_="tick", x=size.left - 6,
                         y=y(tick) + 4, text_anchor="end"))  # fmt: skip
    for tick in x_ticks:
        parts.append(tag("text", f"{tick:g}", class_="tick", x=x(tick), y=bottom + 16,
                         text_anchor="middle"))  # fmt: skip
    parts.append(tag("text", "time (s)", class_="axis", x=size.left + width / 2,
                     y=size.height - 2, text_anchor="middle"))  # fmt: skip
    parts.append(tag("text", "force (N)", class_="axis", x=12, y=middle, text_anchor="middle",
                     transform=f"rotate(-90 12 {middle:g})"))  # fmt: skip
    for name, level in (("warning", warning_n), ("damage", damage_n)):
        parts.append(tag("line", class_=f"limit {name}", x1=size.left, x2=right, y1=y(level),
                         y2=y(level)))  # fmt: skip
        parts.append(tag("text", f"{name} {level:g} N", class_=f"limit-label {name}",
                         x=right - 4, y=y(level) - 4, text_anchor="end"))  # fmt: skip
    if t_s:
        points = " ".join(
            f"{_number(x(t))},{_number(y(f))}" for t, f in zip(t_s, force_n, strict=True)
        )
        parts.append(tag("polyline", class_="force", points=points))
    else:
        parts.append(tag("text", "no force applied", class_="empty", x=size.left + width / 2,
                         y=middle, text_anchor="middle"))  # fmt: skip
    for at_s, peak_n, crossed in breaches:
        note = tag("title", escape(f"{crossed} at {at_s:.2f} s, {peak_n:.2f} N"))
        parts.append(tag("circle", note, class_=f"breach {crossed}", cx=x(at_s), cy=y(peak_n),
                         r=3.5))  # fmt: skip
    parts.append(tag("rect", class_="frame", x=size.left, y=size.top, width=width, height=height))
    box = f"0 0 {size.width:g} {size.height:g}"
    return tag("svg", "\n".join(parts), class_="plot", viewBox=box, role="img",
               aria_label=title, xmlns="http://www.w3.org/2000/svg")  # fmt: skip
