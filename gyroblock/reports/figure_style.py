"""The text and layout of gyroblock's figures: legends outside the data, plain log ticks, typeset titles.

Shared by :mod:`gyroblock.reports.figures`, :mod:`~gyroblock.reports.model_figures`,
:mod:`~gyroblock.reports.robustness_figures` and :mod:`~gyroblock.reports.estimation_figures`, so
that every figure passes :func:`gyroblock.reports.figure_check.figure_problems`:

* :func:`legend_below` — the legend under the axes (constrained layout), never over the data;
* :func:`plain_log_ticks` — log-axis ticks as ``20``, ``0.5`` or ``10^6``, not ``2x10^1``;
* :func:`math_text` / :func:`fit_title` — a title's plain-text symbols (``theta21``,
  ``sigma_min(M)``, ``||M^-1||_F^2``, ``t_end``) as mathtext, numpy's repr as numbers, broken into
  lines that fit the figure;
* :func:`annotate_points` — point labels that do not overlap (close points share one label).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.ticker import FuncFormatter
from matplotlib.transforms import Bbox

__all__ = ["annotate_points", "fit_title", "legend_below", "math_text", "plain_log_ticks"]


def legend_below(fig: Any, ax: Any, ncol: int = 2, own: bool = True, handles: Any = None, labels: Any = None) -> Any:
    """The legend under the axes, outside the data (a figure of its own, constrained layout), or
    inside ``ax`` at the best place when the axes belong to the caller's figure (``own`` False)."""
    h, lab = ax.get_legend_handles_labels() if handles is None else (handles, labels)
    if own and fig.get_layout_engine() is not None:
        return fig.legend(h, lab, loc="outside lower center", ncol=ncol, fontsize=8, frameon=False)
    return ax.legend(h, lab, loc="best", fontsize=8)


def _log_label(v: float, sci: bool | None = None) -> str:
    """A log-axis tick as a plain number (``20``, ``0.5``), or a power of ten (``sci``; default: beyond 1e5
    or below 1e-3)."""
    if v <= 0:
        return ""
    e = np.log10(v)
    if (v >= 1e5 or v < 1e-3) if sci is None else sci:
        k = int(np.floor(e + 1e-9))
        m = v / 10.0**k
        return f"$10^{{{k}}}$" if abs(m - 1) < 1e-9 else f"${m:.3g} \\times 10^{{{k}}}$"
    return f"{v:g}"


def plain_log_ticks(axis: Any) -> None:
    """Tick labels of a log axis as plain numbers (``20``, ``0.5``; ``10^6`` for the large and small
    decades), not ``2x10^1``: the decades and, where the axis spans less than 2.5 decades, 2 and 5
    times a decade between them; where no decade is in view (a range of 300 to 700, say), every
    minor tick (300, 400, ... 700), so that the axis can be read. One style on an axis: where a tick in
    view is below 1e-3 or from 1e5 up, every label is a power of ten (not ``10^-4`` beside ``0.001``)."""
    def sci() -> bool:  # one style on an axis: powers of ten throughout once one tick in view needs them
        lo, hi = sorted(axis.get_view_interval())
        return lo < 1e-3 or hi >= 1e5

    def minor(v: float, _pos: Any) -> str:
        lo, hi = sorted(axis.get_view_interval())
        if lo <= 0:
            return ""
        no_decade = np.ceil(np.log10(lo) - 1e-9) > np.log10(hi) + 1e-9  # no major tick in view
        return _log_label(v, True if sci() else None) if no_decade or (np.log10(hi / lo) < 2.5 and f"{v:.0e}"[0] in "25") else ""

    axis.set_major_formatter(FuncFormatter(lambda v, _pos: _log_label(v, True if sci() else None)))
    axis.set_minor_formatter(FuncFormatter(minor))


#: plain-text symbols of captions and titles and their mathtext (:func:`math_text`)
_MATH_WORDS = (
    (re.compile(r"np\.float64\(([^()]*)\)"), r"\1"),
    (re.compile(r"\btheta\^?(\d)_?(\d)(?=\b|_)"), r"$\\theta^{\1}_{\2}$"),
    (re.compile(r"\btheta\^?(\d)\b"), r"$\\theta^{\1}$"),
    (re.compile(r"\bsigma_min\(N_in\)"), r"$\\sigma_{\\min}(N_{\\mathrm{in}})$"),
    (re.compile(r"\bsigma_min\(M\)"), r"$\\sigma_{\\min}(M)$"),
    (re.compile(r"\bsigma_min\b"), r"$\\sigma_{\\min}$"),
    (re.compile(r"\|\|M\^(?:\{)?-1(?:\})?\|\|_F\^2"), r"$\\|M^{-1}\\|_F^2$"),
    (re.compile(r"\brad\^2/s\^3\b"), r"rad$^2$/s$^3$"),
    (re.compile(r"\bnoise beta\b"), r"noise $\\beta$"),
    (re.compile(r"\btau units\b"), r"$\\tau$ units"),
    (re.compile(r"\bt_end\b"), r"$t_{\\mathrm{end}}$"),
    (re.compile(r"\bN_in\b"), r"$N_{\\mathrm{in}}$"),
)


#: the clear margin kept around a point's label, points
_LABEL_PAD_PX = 1.5
#: where a point's label may go, offset points from the point, in the order tried
_LABEL_OFFSETS = ((4, 4), (4, -10), (-34, 4), (-34, -10), (4, 13), (4, -19), (-34, 13), (-34, -19))


#: the half-width of the box a labelled data point keeps clear of other points' labels, points
_POINT_PX = 2.0


def _place(fig: Any, label: Any, placed: list[Any], points: Sequence[Any] = ()) -> None:
    """Move ``label`` (an offset-points annotation) to the first of :data:`_LABEL_OFFSETS` where it
    overlaps no label of ``placed`` and no data point of ``points`` (their boxes), then add it there
    (it stays where it overlaps fewest of the data points if no place is free)."""
    renderer = fig.canvas.get_renderer()
    first = tuple(label.xyann)
    best = (None, first)
    for off in (first, *(o for o in _LABEL_OFFSETS if o != first)):
        label.xyann = off
        box = label.get_window_extent(renderer).padded(_LABEL_PAD_PX * fig.dpi / 72.0)  # a margin: the check
        if any(box.overlaps(b) for b in placed):  # runs at the saved dpi, where hinting differs a little
            continue
        hits = sum(box.overlaps(p) for p in points)
        if best[0] is None or hits < best[0]:
            best = (hits, off)
        if not hits:
            break
    if best[0] is not None:  # else every place holds a label: it stays at the last one tried
        label.xyann = best[1]
    placed.append(label.get_window_extent(renderer).padded(_LABEL_PAD_PX * fig.dpi / 72.0))


def annotate_points(ax: Any, x: Any, y: Any, labels: Sequence[str], color: Any = None, min_px: float = 14.0,
                    placed: list[Any] | None = None, others: Any = None, draw: bool = True) -> None:
    """Label data points without overlapping labels: points closer than ``min_px`` pixels (at the
    figure's dpi) to the previous labelled one share its label (``w=0, 1e-05``); each label is put
    where it overlaps none of ``placed`` (the boxes of labels already drawn, e.g. by another call for
    another curve of the same axes; the new ones are appended) and, where it can, none of the points
    of this call or of ``others`` ((m, 2) data coordinates of the other curves' points): a label
    beside its point, not across its neighbour's. ``draw`` False: the figure was laid out by the
    caller's previous call (labels of several curves placed on one layout, without drawing again)."""
    fig = ax.figure
    if draw:
        fig.draw_without_rendering()  # the layout (where the points are), without rasterizing
    placed = [] if placed is None else placed
    pts = ax.transData.transform(np.column_stack([np.asarray(x, float), np.asarray(y, float)]))
    groups: list[tuple[int, list[str]]] = []
    for k, lab in enumerate(labels):
        if not np.isfinite(pts[k]).all():
            continue
        if groups and np.hypot(*(pts[k] - pts[groups[-1][0]])) < min_px * fig.dpi / 72.0:
            groups[-1][1].append(lab)
        else:
            groups.append((k, [lab]))
    r = _POINT_PX * fig.dpi / 72.0
    if others is not None:
        pts_all = np.vstack([pts, ax.transData.transform(np.asarray(others, float).reshape(-1, 2))])
    else:
        pts_all = pts
    points = [Bbox.from_extents(px - r, py - r, px + r, py + r) for px, py in pts_all if np.isfinite([px, py]).all()]
    for k, (i, labs) in enumerate(groups):
        text = labs[0] if len(labs) == 1 else f"{labs[0]} .. {labs[-1]}"
        label = ax.annotate(text, (np.asarray(x, float)[i], np.asarray(y, float)[i]), fontsize=7, color=color,
                            xytext=(4, 4 if k % 2 == 0 else -10), textcoords="offset points")
        _place(fig, label, placed, points)


def _drawn_len(text: str) -> int:
    """The characters of ``text`` that are drawn (mathtext commands and braces not counted)."""
    return len(re.sub(r"\\[a-zA-Z]+|[{}$^_]", "", text))


def _greedy(words: list[str], width: int) -> list[str]:
    """``words`` into lines of at most ``width`` drawn characters (a longer word alone on its line)."""
    lines: list[str] = []
    cur: list[str] = []
    for word in words:
        if cur and _drawn_len(" ".join([*cur, word])) > width:
            lines.append(" ".join(cur))
            cur = []
        cur.append(word)
    return [*lines, " ".join(cur)]


def fit_title(text: str, fig: Any, fontsize: float = 9.0, fraction: float = 1.0) -> str:
    """``math_text(text)`` broken into lines that fit ``fraction`` of the figure's width at
    ``fontsize`` points (about 0.5 em per character; a ``$...$`` segment is never broken).

    Each line of ``text`` takes the fewest lines that fit, and those lines are as even as they can be
    (the narrowest width that needs no more lines), so that no line holds one or two leftover words;
    a short bracket, a list of angles or "(physical convention)", is not broken."""
    width = max(20, int(fraction * fig.get_figwidth() * 72.0 / (0.52 * fontsize)))
    out = []
    for line in math_text(text).split("\n"):
        # a $...$ segment and a short bracket ("(283.51, 23.91, 190.13)", "(physical convention)") stay whole
        keep = re.sub(r"\$[^$]*\$", lambda m: m.group(0).replace(" ", "\x00"), line)
        words = re.sub(r"\([^()$]{1,32}\)", lambda m: m.group(0).replace(" ", "\x00"), keep).split(" ")
        lines = _greedy(words, width)
        narrow = width
        while narrow > 20 and len(_greedy(words, narrow - 1)) == len(lines):
            narrow -= 1
        out += _greedy(words, narrow)
    return "\n".join(out).replace("\x00", " ")


def math_text(text: str) -> str:
    """A caption or title with its plain-text symbols typeset as mathtext (``theta21`` -> theta^2_1,
    ``sigma_min(M)``, ``||M^-1||_F^2``, ``rad^2/s^3``, ``t_end``) and numpy scalars' repr
    (``np.float64(283.51)``) as their numbers; what is inside ``$...$`` already is kept."""
    parts = re.split(r"(\$[^$]*\$)", text)
    for k in range(0, len(parts), 2):
        for pat, rep in _MATH_WORDS:
            parts[k] = pat.sub(rep, parts[k])
    return "".join(parts)
