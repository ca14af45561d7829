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


@dataclass(frozen=True)
class Frame:
    """Where the plot's data go: seconds and newtons to SVG units."""

    size: PlotSize
    x_ticks: list[float]
    y_ticks: list[float]

    @property
    def right(self) -> float:
        return self.size.width - self.size.right

    @property
    def bottom(self) -> float:
        return self.size.height - self.size.bottom

    def x(self, t: float) -> float:
        return self.size.left + (self.right - self.size.left) * t / self.x_ticks[-1]

    def y(self, f: float) -> float:
        return self.bottom - (self.bottom - self.size.top) * f / self.y_ticks[-1]


def _axes(frame: Frame) -> list[str]:
    size, middle = frame.size, (frame.size.top + frame.bottom) / 2
    parts = []
    for tick in frame.y_ticks:
        y = frame.y(tick)
        parts.append(tag("line", class_="grid", x1=size.left, x2=frame.right, y1=y, y2=y))
        parts.append(tag("text", f"{tick:g}", class_="tick", x=size.left - 6, y=y + 4,
                         text_anchor="end"))  # fmt: skip
    for tick in frame.x_ticks:
        parts.append(tag("text", f"{tick:g}", class_="tick", x=frame.x(tick), y=frame.bottom + 16,
                         text_anchor="middle"))  # fmt: skip
    parts.append(tag("text", "time (s)", class_="axis", x=(size.left + frame.right) / 2,
                     y=size.height - 2, text_anchor="middle"))  # fmt: skip
    parts.append(tag("text", "force (N)", class_="axis", x=12, y=middle, text_anchor="middle",
                     transform=f"rotate(-90 12 {middle:g})"))  # fmt: skip
    return parts


def _limit_lines(frame: Frame, limits: Sequence[tuple[float, float, float]]) -> list[str]:
    """Each limit as a step line: the value set at each time, held until the next change."""
    parts = []
    for index, name in ((1, "warning"), (2, "damage")):
        points, level = [], limits[0][index]
        for change in limits:
            x = frame.x(change[0])
            points += [(x, frame.y(level)), (x, frame.y(change[index]))]
            level = change[index]
        points.append((frame.right, frame.y(level)))
        shown = " ".join(f"{_number(px)},{_number(py)}" for px, py in points)
        parts.append(tag("polyline", class_=f"limit {name}", points=shown))
        parts.append(tag("text", f"{name} {level:g} N", class_=f"limit-label {name}",
                         x=frame.right - 4, y=frame.y(level) - 4, text_anchor="end"))  # fmt: skip
    return parts


def force_plot(
    t_s: Sequence[float], force_n: Sequence[float], limits: Sequence[tuple[float, float, float]],
    duration_s: float, title: str, breaches: Sequence[tuple[float, float, str]] = (),
    size: PlotSize = PlotSize(),
) -> str:  # fmt: skip
    """The SVG of force ``force_n`` (N) over ``t_s`` (s) from 0 to ``duration_s``; the limits
    as lines, ``limits`` (time s, warning N, damage N) each from its time on (the first from
    0 s); each breach (time s, force N, level) marked. ``title``: its accessible name."""
    if not limits:
        raise ValueError("force_plot: expected at least one (time_s, warning_n, damage_n)")
    high_n = max(max(damage for _, _, damage in limits) * 1.15, max(force_n, default=0.0))
    frame = Frame(size, nice_ticks(max(duration_s, max(t_s, default=0.0)), 8),
                  nice_ticks(high_n, 5))  # fmt: skip
    parts = [tag("title", escape(title)), *_axes(frame)]
    parts += _limit_lines(frame, [(0.0, *limits[0][1:]), *limits[1:]])
    if t_s:
        points = " ".join(
            f"{_number(frame.x(t))},{_number(frame.y(f))}"
            for t, f in zip(t_s, force_n, strict=True)
        )
        parts.append(tag("polyline", class_="force", points=points))
    else:
        parts.append(tag("text", "no force applied", class_="empty",
                         x=(size.left + frame.right) / 2, y=(size.top + frame.bottom) / 2,
                         text_anchor="middle"))  # fmt: skip
    for at_s, peak_n, crossed in breaches:
        note = tag("title", escape(f"{crossed} at {at_s:.2f} s, {peak_n:.2f} N"))
        parts.append(tag("circle", note, class_=f"breach {crossed}", cx=frame.x(at_s),
                         cy=frame.y(peak_n), r=3.5))  # fmt: skip
    parts.append(tag("rect", class_="frame", x=size.left, y=size.top,
                     width=frame.right - size.left, height=frame.bottom - size.top))  # fmt: skip
    box = f"0 0 {size.width:g} {size.height:g}"
    return tag("svg", "\n".join(parts), class_="plot", viewBox=box, role="img",
               aria_label=title, xmlns="http://www.w3.org/2000/svg")  # fmt: skip
