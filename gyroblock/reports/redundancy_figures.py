"""Figures of redundant blocks (notebook 08): the floor against the number of gyros, a step of an
n-gyro block, the fault detection and isolation rates.

Plain functions returning a matplotlib Figure (save with :func:`gyroblock.reports.figures.save_figure`),
passing :func:`gyroblock.reports.figure_check.figure_problems`.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from .figures import AXIS_COLORS, fit_title, legend_below

__all__ = ["plot_fdi", "plot_floors", "plot_redundant_step"]

#: the designs of :func:`gyroblock.redundancy.floor_comparison`, with their markers
_DESIGN_MARKERS = (("static optimum (tight frame)", "o"), ("floor", "s"), ("one-failure", "^"), ("transient", "v"))


def plot_floors(table: Any, title: str) -> Any:
    """The static error floor of each design over the number of gyros n, as a ratio to the three-gyro
    "floor" design's, against the law sqrt(3/n) of a noise-optimal (tight-frame) block.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`gyroblock.redundancy.floor_comparison` (columns ``n``, ``design``, ``floor_ratio_to_3``).
    title : str
        What was compared (budget, cap on J): the figure's title.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    for name, marker in _DESIGN_MARKERS:
        rows = table[table["design"] == name]
        if len(rows):
            ax.plot(rows["n"], rows["floor_ratio_to_3"], marker + "-", label=name)
    ns = np.asarray(table["n"], float)
    nn = np.arange(int(ns.min()), int(ns.max()) + 1)
    ax.plot(nn, np.sqrt(3.0 / nn), "k--", label=r"$\sqrt{3/n}$")
    ax.set_xticks(nn)
    ax.set_xlabel(r"number of gyros $n$ (dimensionless)")
    ax.set_ylabel("floor / three-gyro floor (ratio, dimensionless)")
    ax.grid(alpha=0.3)
    ax.set_title(fit_title(title, fig), fontsize=9)
    legend_below(fig, ax, ncol=3)
    return fig


def plot_redundant_step(step: Any, classic: Any, title: str) -> Any:
    """The onboard estimate x_j (2) of an n-gyro block after a rate step, and the gyros' least-squares
    classic reading, each over the step w_j.

    Parameters
    ----------
    step : gyroblock.redundancy.StepN
        :func:`gyroblock.redundancy.step_n` (``t`` s, ``x`` (k, 3) rad/s, ``w`` (3,) rad/s).
    classic : (k, 3) array, rad/s
        The classic reading (``step.classic(block)``).
    title : str
        The block and the step: the figure's title.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
    t_ms = np.asarray(step.t, float) * 1e3
    w = np.asarray(step.w, float)
    x, c = np.asarray(step.x, float) / w, np.asarray(classic, float) / w
    for j in range(3):
        ax.plot(t_ms, x[:, j], color=AXIS_COLORS[j], lw=1.2, label=rf"$x_{j + 1}/w_{j + 1}$ of (2)")
        ax.plot(t_ms, c[:, j], color=AXIS_COLORS[j], lw=1.0, ls=":", label=rf"classic $x_{j + 1}/w_{j + 1}$")
    ax.set_xlabel("t (ms)")
    ax.set_ylabel("estimate / step (ratio, dimensionless)")
    ax.grid(alpha=0.3)
    ax.set_title(fit_title(title, fig), fontsize=9)
    legend_below(fig, ax, ncol=3)
    return fig


def plot_fdi(fdi_table: Any, title: str, clip_sigma: float = 30.0) -> Any:
    """Probability of detecting (and, where the block can, isolating) each fault against its size.

    Parameters
    ----------
    fdi_table : pandas.DataFrame
        :func:`gyroblock.fdi` (columns ``fault``, ``size_sigma``, ``detection_prob``, ``isolation_prob``).
    title : str
        The block, budget and runs: the figure's title.
    clip_sigma : float
        Sizes above it (a stuck gimbal is tens of sigma) are drawn at it; the legend says so.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    for i, (fault, rows) in enumerate(fdi_table.groupby("fault", sort=False)):
        size = np.asarray(rows["size_sigma"], float)
        clipped = f" (sizes > {clip_sigma:g} drawn at {clip_sigma:g})" if (size > clip_sigma).any() else ""
        size = np.minimum(size, clip_sigma)
        ax.plot(size, rows["detection_prob"], "o-", color=f"C{i}", label=f"{fault}: detected{clipped}")
        iso = np.asarray(rows["isolation_prob"], float)
        if np.isfinite(iso).any():
            ax.plot(size, iso, "x--", color=f"C{i}", label=f"{fault}: isolated")
    ax.set_xlabel(r"fault size (residual standard deviations $\sigma$)")
    ax.set_ylabel("probability (dimensionless)")
    ax.set_ylim(-0.03, 1.05)
    ax.grid(alpha=0.3)
    ax.set_title(fit_title(title, fig), fontsize=9)
    legend_below(fig, ax, ncol=2)
    return fig
