"""The figure check: what makes a drawn figure unfit to go into a report unchanged.

:func:`figure_problems` draws a matplotlib Figure at the resolution it is saved at and returns
every problem it finds, one sentence each (an empty list: the figure passes). The checks, each
on what the renderer draws (bounding boxes from ``fig.canvas.get_renderer()`` and
``artist.get_window_extent``; data points through the artists' own transforms):

* **outside** — a text (suptitle, titles, axis labels, tick labels, legend texts, annotations)
  reaching beyond the figure's canvas (``fig.bbox``: the size the figure was made for);
* **overlap** — two texts whose boxes intersect by more than :data:`OVERLAP_PX` pixels either
  way, or a legend's frame over a text that is not its own;
* **legend over data** — a legend's frame over a data point: a vertex of a line (its segments
  sampled every :data:`SAMPLE_PX` pixels), a scatter point, a vertex of a band
  (``fill_between``) or a bar, wherever it is visible inside its axes;
* **repr** — Python's repr in a text (``np.float64(``, ``array(``, ``dtype=``, ``<function``);
* **title** — no title (suptitle or axes title) or one of fewer than :data:`MIN_TITLE_WORDS`
  words;
* **units** — an axis with numeric tick labels whose label names no unit: a unit in
  parentheses or brackets, or after a comma (``, ms``), or "dimensionless";
* **math** — plain-text mathematics (``sigma_min``, ``||M^-1||``, ``theta21``, ``J_lqr``,
  ``tau units``) outside ``$...$`` in a figure that uses mathtext elsewhere (every figure of
  gyroblock does).

The figures of :mod:`gyroblock.reports.figures`, :mod:`~gyroblock.reports.robustness_figures`
and :mod:`~gyroblock.reports.estimation_figures` pass it (``tests/test_figure_check.py``), and
:func:`gyroblock.reports.figures.save_figure` runs it on every figure it writes and warns
(:class:`FigureCheckWarning`) with the problems it finds.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.layout_engine import PlaceHolderLayoutEngine

from ..errors import GyroblockWarning, InvalidParameterError

__all__ = ["MIN_TITLE_WORDS", "OVERLAP_PX", "SAMPLE_PX", "FigureCheckWarning", "figure_problems", "plain_math"]

#: two boxes that intersect by at most this many pixels (in either direction) do not overlap
OVERLAP_PX = 1.0

#: line segments are sampled every this many pixels for the legend check
SAMPLE_PX = 2.0

#: the fewest words of a descriptive title
MIN_TITLE_WORDS = 4

_REPR = re.compile(r"np\.\w+\(|numpy\.\w+\(|array\(|dtype=|<function|<bound method|object at 0x")
_MATHTEXT = re.compile(r"(?<!\\)\$(.+?)(?<!\\)\$")
#: plain-text mathematics: a one-letter or Greek symbol with _ or ^ (sigma_min, x_j, M^-1, J_lqr),
#: a Greek name or theta with its gyro digits as a word (theta21, tau units), a norm bar ||
_GREEK = r"(?:alpha|beta|gamma|delta|epsilon|theta|lambda|mu|nu|sigma|tau|omega|phi|psi)"
_PLAIN_MATH = re.compile(rf"(?<![\w\\])(?:(?:[A-Za-z]|{_GREEK})[_^]\S|{_GREEK}\d*\b)|\|\||\^-?\d")
_UNIT = re.compile(r"\([^()]*\S[^()]*\)|\[[^\[\]]+\]|,\s*[^,]+$|dimensionless", re.IGNORECASE)
_NUMERIC_TICK = re.compile(r"^[\s+\-\u2212.,0-9eE\u00d7^%]*\d[\s+\-\u2212.,0-9eE\u00d7^%]*$")


def _numeric_tick(text: str) -> bool:
    """A tick label that is a number (``40``, ``-0.5``, ``$\\mathdefault{10^{2}}$``, ``2x10^1``)."""
    bare = re.sub(r"\\mathdefault|\\times|[${}]", " ", text)
    return bool(_NUMERIC_TICK.match(bare))


class FigureCheckWarning(GyroblockWarning):
    """A figure saved with problems :func:`figure_problems` found (listed in the message)."""


@dataclass(frozen=True)
class _Text:
    """One drawn text: its string, what it is (for the message), its box in pixels, its legend if any."""

    text: str
    role: str
    box: Any
    legend: Any = None


def plain_math(text: str) -> list[str]:
    """The plain-text mathematics of ``text`` outside its ``$...$`` segments (``sigma_min``, ``theta21``)."""
    bare = _MATHTEXT.sub(" ", text)
    return [m.group(0) for m in _PLAIN_MATH.finditer(bare)]


def _shown(t: Any) -> bool:
    return bool(t.get_visible() and t.get_text().strip() and t.get_alpha() != 0)


def _all_axes(fig: Any) -> Iterator[Any]:
    """Every axes of the figure, with their child axes (secondary axes), once each."""
    seen: set[int] = set()
    stack = list(fig.axes)
    while stack:
        ax = stack.pop(0)
        if id(ax) in seen or not ax.get_visible():
            continue
        seen.add(id(ax))
        yield ax
        stack.extend(getattr(ax, "child_axes", []))


def _tick_texts(axis: Any, which: str) -> Iterator[Any]:
    """The visible tick labels of an axis, only those of ticks inside its view interval."""
    lo, hi = sorted(axis.get_view_interval())
    span = max(hi - lo, 1e-300)
    ticks = axis.get_major_ticks() if which == "major" else axis.get_minor_ticks()
    locs = axis.get_majorticklocs() if which == "major" else axis.get_minorticklocs()
    for tick, loc in zip(ticks, locs):
        if not (lo - 1e-9 * span <= loc <= hi + 1e-9 * span):
            continue
        for lab in (tick.label1, tick.label2):
            if _shown(lab):
                yield lab


def _texts(fig: Any, renderer: Any) -> list[_Text]:
    """Every drawn text of the figure with its role and box."""
    out: list[_Text] = []

    def add(t: Any, role: str, legend: Any = None) -> None:
        if _shown(t):
            out.append(_Text(t.get_text(), role, t.get_window_extent(renderer), legend))

    sup = fig.get_suptitle()
    for t in fig.texts:  # the suptitle is one of the figure's texts
        add(t, "suptitle" if sup and t.get_text() == sup else "figure text")
    for leg in fig.legends:
        for t in [leg.get_title(), *leg.get_texts()]:
            add(t, "legend text", leg)
    for ax in _all_axes(fig):
        add(ax.title, "title")
        for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            if not axis.get_visible():
                continue
            add(axis.label, f"{name} label")
            add(axis.get_offset_text(), f"{name} offset text")
            for which in ("major", "minor"):
                for lab in _tick_texts(axis, which):
                    add(lab, f"{name} tick label")
        for t in ax.texts:
            add(t, "annotation")
        leg = ax.get_legend()
        if leg is not None and leg.get_visible():
            for t in [leg.get_title(), *leg.get_texts()]:
                add(t, "legend text", leg)
    return out


def _legends(fig: Any) -> list[tuple[Any, Any]]:
    """(legend, the axes it belongs to or None) for every visible legend."""
    out = [(leg, None) for leg in fig.legends if leg.get_visible()]
    for ax in _all_axes(fig):
        leg = ax.get_legend()
        if leg is not None and leg.get_visible():
            out.append((leg, ax))
    return out


def _densify(xy: np.ndarray) -> np.ndarray:
    """Points along a polyline in pixels, at most :data:`SAMPLE_PX` apart (NaN vertices break it)."""
    if len(xy) < 2:
        return xy
    a, b = xy[:-1], xy[1:]
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    a, b = a[ok], b[ok]
    n = np.clip(np.ceil(np.hypot(*(b - a).T) / SAMPLE_PX), 1, 2000).astype(int)
    if not n.size:
        return xy
    k = np.repeat(np.arange(n.size), n)
    s = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    return np.vstack([a[k] + (b - a)[k] * s[:, None], xy])


def _data_points(ax: Any) -> Iterator[tuple[str, np.ndarray]]:
    """(what, points in pixels) of the data drawn in ``ax``: lines (sampled), scatter points, bands, bars."""
    for ln in ax.get_lines():
        if not ln.get_visible():
            continue
        xy = ln.get_transform().transform(np.column_stack([ln.get_xdata(orig=False), ln.get_ydata(orig=False)])
                                          .astype(float)) if len(ln.get_xdata()) else np.empty((0, 2))
        pts = _densify(xy) if ln.get_linestyle() not in ("None", "", " ", "none") else xy
        yield f"line {ln.get_label()!r}", pts
    for col in ax.collections:
        if not col.get_visible():
            continue
        offs = col.get_offsets()
        if len(offs) and not (len(offs) == 1 and np.allclose(offs, 0)):
            yield f"points {col.get_label()!r}", col.get_offset_transform().transform(np.asarray(offs, float))
        for path in col.get_paths():
            if len(path.vertices) > 1 and not len(offs) > 1:
                yield f"band {col.get_label()!r}", _densify(col.get_transform().transform(path.vertices))
    for cont in ax.containers:
        for patch in getattr(cont, "patches", []):
            if patch.get_visible():
                ext = patch.get_window_extent()  # the bar's area, on a grid
                gx = np.linspace(ext.x0, ext.x1, int(np.clip(ext.width / SAMPLE_PX, 2, 60)))
                gy = np.linspace(ext.y0, ext.y1, int(np.clip(ext.height / SAMPLE_PX, 2, 60)))
                yield f"bar {cont.get_label()!r}", np.array(np.meshgrid(gx, gy)).reshape(2, -1).T


def _overlap(a: Any, b: Any, tol: float = OVERLAP_PX) -> bool:
    return (min(a.x1, b.x1) - max(a.x0, b.x0) > tol) and (min(a.y1, b.y1) - max(a.y0, b.y0) > tol)


def _legend_problems(fig: Any, renderer: Any, texts: list[_Text]) -> list[str]:
    out = []
    for leg, owner in _legends(fig):
        box = leg.get_window_extent(renderer)
        for ax in _all_axes(fig):
            if owner is not None and not np.allclose(ax.bbox.bounds, owner.bbox.bounds):
                continue  # a legend inside one panel is checked against that panel (and its twins)
            clip = ax.bbox
            for what, pts in _data_points(ax):
                if not len(pts):
                    continue
                pts = pts[np.isfinite(pts).all(axis=1)]
                inside = ((pts[:, 0] > box.x0 + OVERLAP_PX) & (pts[:, 0] < box.x1 - OVERLAP_PX)
                          & (pts[:, 1] > box.y0 + OVERLAP_PX) & (pts[:, 1] < box.y1 - OVERLAP_PX)
                          & (pts[:, 0] >= clip.x0) & (pts[:, 0] <= clip.x1)
                          & (pts[:, 1] >= clip.y0) & (pts[:, 1] <= clip.y1))
                if inside.any():
                    out.append(f"legend over data: the legend covers the {what} ({int(inside.sum())} points)")
        for t in texts:
            if t.legend is not leg and _overlap(box, t.box):
                out.append(f"overlap: the legend covers the {t.role} {t.text!r}")
    return out


def _unit_problems(fig: Any, renderer: Any) -> list[str]:
    out = []
    for ax in _all_axes(fig):
        for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            if not axis.get_visible():
                continue
            ticks = [t.get_text() for t in _tick_texts(axis, "major")]
            if not ticks or not all(_numeric_tick(s) for s in ticks):
                continue  # no tick labels (a shared axis) or categories: no unit to name
            label = axis.label.get_text().strip() if axis.label.get_visible() else ""
            if not label:
                out.append(f"units: the {name} axis of {ax.get_title() or 'an axes'!r} has numbers but no label")
            elif not _UNIT.search(_MATHTEXT.sub("m", label)):
                out.append(f"units: the {name} label {label!r} names no unit (in parentheses, brackets, after a "
                           "comma, or 'dimensionless')")
    return out


def _title_problems(texts: list[_Text]) -> list[str]:
    titles = [t.text for t in texts if t.role in ("suptitle", "title")]
    if not titles:
        return ["title: the figure has no title (suptitle or axes title)"]
    best = max(len(_MATHTEXT.sub("x", t).split()) for t in titles)
    if best < MIN_TITLE_WORDS:
        return [f"title: no title says what is shown in {MIN_TITLE_WORDS} words or more: {titles!r}"]
    return []


def figure_problems(fig: Any, dpi: float | None = None) -> list[str]:
    """Every problem of a drawn figure, at the resolution it is saved at (module docstring).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        On an Agg-based canvas (the default, inline and Agg backends).
    dpi : float, optional
        The resolution of the saved file (default: the figure's own); the figure's dpi is
        restored afterwards.

    Returns
    -------
    list of str
        One sentence per problem, naming the text, legend or axis; empty when the figure passes.

    Raises
    ------
    InvalidParameterError
        ``fig`` is not a Figure on a canvas with a renderer.
    """
    if not callable(getattr(getattr(fig, "canvas", None), "get_renderer", None)):
        raise InvalidParameterError("fig must be a matplotlib Figure on an Agg-based canvas (Agg, inline), got "
                                    f"{type(fig).__name__}")
    old = fig.get_dpi()
    moved = dpi is not None and float(dpi) != old
    if moved:
        fig.set_dpi(float(dpi))
    try:
        # laid out twice where a layout engine lays it out (its first pass may still move the axes), once
        # where none does (the positions are fixed: a second draw would find the same), without
        # rasterizing: the positions and extents of a draw at a third of its cost
        fig.draw_without_rendering()
        if not isinstance(fig.get_layout_engine(), (type(None), PlaceHolderLayoutEngine)):
            fig.draw_without_rendering()
        renderer = fig.canvas.get_renderer()
        texts = _texts(fig, renderer)
        canvas = fig.bbox
        out = []
        for t in texts:
            b = t.box
            if b.x0 < canvas.x0 - OVERLAP_PX or b.y0 < canvas.y0 - OVERLAP_PX or b.x1 > canvas.x1 + OVERLAP_PX \
                    or b.y1 > canvas.y1 + OVERLAP_PX:
                out.append(f"outside: the {t.role} {t.text!r} reaches beyond the canvas")
            if _REPR.search(t.text):
                out.append(f"repr: the {t.role} {t.text!r} holds Python's repr text")
        for i, a in enumerate(texts):
            for b in texts[i + 1:]:
                if _overlap(a.box, b.box) and not (a.legend is not None and a.legend is b.legend):
                    out.append(f"overlap: the {a.role} {a.text!r} overlaps the {b.role} {b.text!r}")
        out += _legend_problems(fig, renderer, texts)
        out += _title_problems(texts)
        out += _unit_problems(fig, renderer)
        if any(_MATHTEXT.search(t.text) for t in texts):
            for t in texts:
                bad = plain_math(t.text)
                if bad:
                    out.append(f"math: the {t.role} {t.text!r} writes {bad} in plain text beside mathtext")
        return list(dict.fromkeys(out))
    finally:
        if moved:
            fig.set_dpi(old)
