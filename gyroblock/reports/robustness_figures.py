"""Figures of the robustness study (:mod:`gyroblock.robustness`): distributions, Pareto front, slope.

Plain functions taking the tables of :mod:`gyroblock.robustness` and returning a matplotlib Figure
(save with :func:`gyroblock.reports.figures.save_figure`). No computation beyond unit conversion.
The caller gives the title (the designs, the convention and the run's parameters).

"Noise amplification" everywhere here is the RMS noise of the onboard estimate x at steady state
divided by the sensors' rate-equivalent noise sigma_in
(:func:`gyroblock.error_budget.rate_equivalent_noise`): 1 for a reading as noisy as the sensors,
about 0.1 for the classic reading (its Q noise alone), several hundred for the paper's algorithm
(2) fed with differenced beta.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from .figures import annotate_points, fit_title, legend_below, plain_log_ticks

__all__ = ["NOISE_AMPLIFICATION_LABEL", "plot_distributions", "plot_misalignment_slope", "plot_pareto"]

#: axis label of the noise amplification (module docstring)
NOISE_AMPLIFICATION_LABEL = "noise amplification: RMS noise of $x$ / sensors' rate-equivalent noise (dimensionless)"


def _finish(fig: Any, ax: Any, title: str) -> Any:
    """Grid, the legend below the axes, the title (typeset, when given): the common end of the figures here."""
    ax.grid(alpha=0.3)
    legend_below(fig, ax, ncol=2)
    if title:
        fig.suptitle(fit_title(title, fig), fontsize=9)
    return fig


def plot_distributions(mc: Any, columns: tuple[str, ...] = ("static", "sigma_mean_pct", "noise_amplification"),
                       title: str = "") -> Any:
    """Box plots per candidate of the worst-axis |static error| (%) of x and of the classic
    body-rate estimate, the mean overshoot (%) and the noise amplification (log scale).

    Parameters
    ----------
    mc : pandas.DataFrame
        From :func:`gyroblock.robust.compare_candidates` (a ``candidate`` column).
    """
    names = list(dict.fromkeys(mc["candidate"]))
    fig, axes = plt.subplots(1, len(columns), figsize=(4.6 * len(columns), 4.6), layout="constrained")
    axes = np.atleast_1d(axes)
    for ax, col in zip(axes, columns):
        if col == "static":
            data, labels = [], []
            for n in names:
                g = mc[mc["candidate"] == n]
                data.append(np.abs(g[[f"static_error_pct_{j}" for j in (1, 2, 3)]].to_numpy(float)).max(axis=1))
                labels.append(f"{n}\nonboard")
            g = mc[mc["candidate"] == names[0]]
            for n in names:
                g = mc[mc["candidate"] == n]
                data.append(np.abs(g[[f"classic_body_error_pct_{j}" for j in (1, 2, 3)]].to_numpy(float)).max(axis=1))
                labels.append(f"{n}\nclassic")
            ax.set_ylabel("worst-axis |static error| (%)")
        else:
            data = [mc.loc[mc["candidate"] == n, col].to_numpy(float) for n in names]
            labels = names
            ax.set_ylabel({"sigma_mean_pct": "mean overshoot of $x$ (%)",
                           "noise_amplification": "noise amplification of $x$ (dimensionless)\n(RMS noise / "
                                                  "sensors' rate-equivalent)"}.get(col, col))
            if col == "noise_amplification":
                ax.set_yscale("log")
                plain_log_ticks(ax.yaxis)
        data = [d[np.isfinite(d)] for d in data]
        ax.boxplot(data)
        ax.set_xticks(range(1, len(labels) + 1), labels)
        ax.tick_params(axis="x", labelsize=7, rotation=45)
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(fit_title(title, fig), fontsize=9)
    return fig


def plot_pareto(front: Any, title: str = "") -> Any:
    """J (trace P) against noise amplification, Pareto points joined, each point labelled by its setting.

    Circles: free six-angle designs, labelled by the lower bound imposed on sigma_min(M) and
    sigma_min(N_in); squares: the J-optimal block at 40 deg with a penalty on ||M^{-1}||_F^2,
    labelled by the penalty weight (:func:`gyroblock.pareto_front`).
    """
    fig, ax = plt.subplots(figsize=(7.0, 5.6), layout="constrained")
    labels = {"min_singular_value": r"free six-angle design; label = bound on $\sigma_{\min}(M)$, "
                                    r"$\sigma_{\min}(N_{\mathrm{in}})$",
              "penalty": r"J-optimal at 40 deg + penalty; label = weight on $\|M^{-1}\|_F^2$"}
    for kind, marker in (("min_singular_value", "o"), ("penalty", "s")):
        g = front[(front["kind"] == kind) & front["success"].astype(bool)]
        if len(g):
            ax.scatter(g["noise_amplification"], g["J"], marker=marker, label=labels[kind])
            annotate_points(ax, g["noise_amplification"], g["J"], [f"{v:g}" for v in g["value"]])
    p = front[front["pareto"]].sort_values("noise_amplification")
    ax.plot(p["noise_amplification"], p["J"], "k--", lw=0.8, label="Pareto front")
    ax.set_xlabel(NOISE_AMPLIFICATION_LABEL, fontsize=8)
    ax.set_ylabel(r"$J$ = tr $P$ ($\tau$ units)")
    return _finish(fig, ax, title)


def plot_misalignment_slope(arcmin: Any, std_mc: Any, std_theory: Any, title: str = "") -> Any:
    """Standard deviation of the static error (%) against the misalignment spread (arcmin):
    Monte Carlo (points, per axis) and first-order theory (lines)."""
    fig, ax = plt.subplots(figsize=(7.0, 5.0), layout="constrained")
    a = np.asarray(arcmin, float)
    mc = np.asarray(std_mc, float)
    th = np.asarray(std_theory, float)
    for j in range(mc.shape[1]):
        ax.plot(a, mc[:, j], "o", color=f"C{j}", label=f"Monte Carlo, axis {j + 1}")
        ax.plot(a, th[:, j], "-", color=f"C{j}", label=f"first-order theory, axis {j + 1}")
    ax.set_xlabel("misalignment spread: std of each mounting angle (arcmin)")
    ax.set_ylabel("std of the static error of $x$ (% of the step)")
    return _finish(fig, ax, title)
