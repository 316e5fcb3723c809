"""Figures of the robustness study (:mod:`gyroblock.robustness`): distributions, Pareto front, slope.

Plain functions taking the tables of :mod:`gyroblock.robustness` and returning a matplotlib Figure
(save with :func:`gyroblock.reports.figures.save_figure`). No computation beyond unit conversion.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["plot_distributions", "plot_pareto", "plot_misalignment_slope"]


def plot_distributions(mc: Any, columns: tuple[str, ...] = ("static", "sigma_mean_pct", "noise_amplification")) -> Any:
    """Box plots per candidate of the worst-axis |static error| (%) of x and of the classic
    body-rate estimate, the mean overshoot (%) and the noise amplification (log scale).

    Parameters
    ----------
    mc : pandas.DataFrame
        From :func:`gyroblock.robust.compare_candidates` (a ``candidate`` column).
    """
    names = list(dict.fromkeys(mc["candidate"]))
    fig, axes = plt.subplots(1, len(columns), figsize=(4.2 * len(columns), 3.8))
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
            ax.set_ylabel("worst-axis |static error|, %")
        else:
            data = [mc.loc[mc["candidate"] == n, col].to_numpy(float) for n in names]
            labels = names
            ax.set_ylabel({"sigma_mean_pct": "mean overshoot, %", "noise_amplification": "noise amplification"}.get(col, col))
            if col == "noise_amplification":
                ax.set_yscale("log")
        data = [d[np.isfinite(d)] for d in data]
        ax.boxplot(data)
        ax.set_xticks(range(1, len(labels) + 1), labels)
        ax.tick_params(axis="x", labelsize=7, rotation=45)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_pareto(front: Any) -> Any:
    """J (trace P) against noise amplification, Pareto points joined, labelled by their setting."""
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    for kind, marker in (("min_singular_value", "o"), ("penalty", "s")):
        g = front[(front["kind"] == kind) & front["success"].astype(bool)]
        if len(g):
            ax.scatter(g["noise_amplification"], g["J"], marker=marker, label=kind.replace("_", " "))
            for _, r in g.iterrows():
                ax.annotate(f"{r['value']:g}", (r["noise_amplification"], r["J"]), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
    p = front[front["pareto"]].sort_values("noise_amplification")
    ax.plot(p["noise_amplification"], p["J"], "k--", lw=0.8, label="Pareto front")
    ax.set_xlabel("noise amplification (steady state)")
    ax.set_ylabel("J = trace(P)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_misalignment_slope(arcmin: Any, std_mc: Any, std_theory: Any) -> Any:
    """Standard deviation of the static error (%) against the misalignment spread (arcmin):
    Monte Carlo (points, per axis) and first-order theory (lines)."""
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    a = np.asarray(arcmin, float)
    mc = np.asarray(std_mc, float)
    th = np.asarray(std_theory, float)
    for j in range(mc.shape[1]):
        ax.plot(a, mc[:, j], "o", color=f"C{j}", label=f"Monte Carlo, axis {j + 1}")
        ax.plot(a, th[:, j], "-", color=f"C{j}", label=f"first-order theory, axis {j + 1}")
    ax.set_xlabel("misalignment spread, arcmin")
    ax.set_ylabel("std of static error, %")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
