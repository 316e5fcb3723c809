"""Figures of the model and its convention (notebook 01): the realizable band of the LQR bound, a
mounted gyro's axes in the block frame.

Plain functions returning a matplotlib Figure (save with :func:`gyroblock.reports.figures.save_figure`),
passing :func:`gyroblock.reports.figure_check.figure_problems`.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from ..orientation import dcm
from .figures import AXIS_COLORS, fit_title, legend_below, plain_log_ticks, with_gaps

__all__ = ["plot_band_scan", "plot_mounted_gyro"]



def plot_band_scan(scans: Any, printed_band_deg: tuple[float, float] | None = None, weights: Any = (1.0, 1.0, 1.0),
                   step_deg: float | None = None) -> Any:
    """The LQR bound J_lqr over theta^2_1 in each convention (top) and where it is realizable (bottom).

    Parameters
    ----------
    scans : mapping of str to pandas.DataFrame
        convention -> :func:`gyroblock.paper_method.band_scan` (columns ``theta21_deg``, ``J_lqr``,
        ``realizable``).
    printed_band_deg : (float, float), optional
        The band the paper prints (140..220 deg), shaded.
    weights : sequence of 3 float
        a_1, a_2, a_3 of the scans (for the title).
    step_deg : float, optional
        Grid step of the scans (for the title).
    """
    colors = {"physical": "tab:blue", "paper-printed": "tab:orange"}
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6.4), sharex=True, gridspec_kw={"height_ratios": [3, 1]},
                                   layout="constrained")
    for i, (conv, s) in enumerate(scans.items()):
        c = colors.get(conv, f"C{i}")
        th, J = with_gaps(s["theta21_deg"].to_numpy(float), s["J_lqr"].to_numpy(float))
        ax1.plot(th, J, color=c, label=rf"{conv}: $J_{{\mathrm{{lqr}}}}$ = tr $A$")
        ok = s[s["realizable"].astype(bool)]
        ax1.plot(ok["theta21_deg"], ok["J_lqr"], ".", color=c, ms=4, label=f"{conv}: realizable")
        ax2.fill_between(s["theta21_deg"], i, i + s["realizable"].astype(float) * 0.8, step="mid", color=c, alpha=0.7)
    if printed_band_deg is not None:
        ax1.axvspan(*printed_band_deg, color="0.85", zorder=0,
                    label=f"printed band {printed_band_deg[0]:g}..{printed_band_deg[1]:g} deg")
    ax1.set_yscale("log")
    plain_log_ticks(ax1.yaxis)
    ax1.set_ylabel(r"$J_{\mathrm{lqr}}$ ($\tau$ units)")
    a = ", ".join(f"{float(v):g}" for v in weights)
    grid = f", grid {step_deg:g} deg" if step_deg else ""
    ax1.set_title(rf"LQR bound over $\theta^2_1$ in both conventions ($a$ = ({a}){grid})", fontsize=9)
    ax1.grid(True, which="both", alpha=0.3)
    ax2.set_yticks([0.4 + k for k in range(len(scans))], list(scans))
    ax2.set_ylim(-0.1, len(scans))
    ax2.set_xlabel(r"$\theta^2_1$ (deg)")
    ax2.set_xlim(0, 360)
    ax2.set_title(r"realizable by an orthonormal $N^3$ (closed form (10)-(12) exists)", fontsize=9)
    legend_below(fig, ax1, ncol=3)
    return fig


def plot_mounted_gyro(theta_deg: Any, name: str = "gyro") -> Any:
    """A gyro's case axes in the block frame U: the rows of N = dcm(theta) drawn as arrows.

    Two views of the unit sphere, U1-U2 seen from +U3 (left) and U1-U3 seen from -U2 (right):
    U's axes grey, the case's output, input and spin axes (rows 1, 2, 3 of N) coloured, with a
    dot where an axis points towards the viewer and a cross where it points away.

    Parameters
    ----------
    theta_deg : array_like, shape (3,)
        Euler angles (theta_1, theta_2, theta_3) in degrees (:func:`gyroblock.orientation.dcm`).
    name : str
        What the gyro is, for the title.
    """
    N = np.round(dcm(theta_deg), 3) + 0.0  # no -0.000 in the labels
    th = np.asarray(theta_deg, float)
    fig, axes = plt.subplots(1, 2, figsize=(9, 5.2), layout="constrained")
    views = ((0, 1, 2, 1.0, "U1", "U2", "seen from +U3"), (0, 2, 1, -1.0, "U1", "U3", "seen from -U2"))
    names = ("output $n_1$ (row 1)", "input $n_2$ (row 2)", "spin $n_3$ (row 3)")
    for ax, (i, j, k, toward, li, lj, seen) in zip(axes, views):
        ax.add_patch(plt.Circle((0, 0), 1.0, fill=False, color="0.8", lw=0.8))
        for u, lab in ((np.eye(3)[i], li), (np.eye(3)[j], lj)):
            ax.annotate("", (u[i], u[j]), (0, 0), arrowprops={"arrowstyle": "->", "color": "0.6"})
            ax.text(1.08 * u[i], 1.08 * u[j], lab, color="0.4", ha="center", va="center", fontsize=9)
        for r, (row, lab) in enumerate(zip(N, names)):
            c = AXIS_COLORS[r]
            ax.annotate("", (row[i], row[j]), (0, 0), arrowprops={"arrowstyle": "-|>", "color": c, "lw": 1.6})
            ax.plot([row[i]], [row[j]], "o" if toward * row[k] >= 0 else "x", color=c, ms=6,
                    label=f"{lab}: ({row[0]:.3f}, {row[1]:.3f}, {row[2]:.3f})")
        ax.set_xlim(-1.3, 1.3)
        ax.set_ylim(-1.3, 1.3)
        ax.set_box_aspect(1.0)
        ax.set_xlabel(f"{li} component (dimensionless)")
        ax.set_ylabel(f"{lj} component (dimensionless)")
        ax.set_title(f"{li}-{lj} plane, {seen}", fontsize=9)
        ax.grid(True, alpha=0.3)
    legend_below(fig, axes[0], ncol=1)
    fig.suptitle(fit_title(rf"{name} at $\theta$ = ({th[0]:g}, {th[1]:g}, {th[2]:g}) deg: $N = R_1(\theta_1) "
                           r"R_2(\theta_2) R_3(\theta_3)$, rows = the case's axes in $U$ (dot: towards the viewer, "
                           "cross: away)", fig), fontsize=9)
    return fig
