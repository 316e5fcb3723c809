"""Figures (matplotlib): the paper's Fig. 2 and Fig. 3, step responses and static errors.

Plain functions that take gyroblock results and return a :class:`matplotlib.figure.Figure`;
:func:`save_figure` writes PNG and PDF. No computation happens here beyond unit conversion.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from ..errors import InvalidParameterError

__all__ = [
    "plot_J_landscape",
    "plot_design_angles",
    "plot_conditioning_tradeoff",
    "plot_fig2",
    "plot_fig3",
    "plot_static_errors",
    "plot_step_response",
    "save_figure",
]

_AXIS_COLORS = ("tab:blue", "tab:orange", "tab:green")


def _sorted(table: Any, need: set[str], name: str = "sweep") -> Any:
    """``table`` sorted by theta^2_1, after checking it has the ``need`` columns."""
    if not need.issubset(getattr(table, "columns", ())):
        raise InvalidParameterError(f"{name} must be a DataFrame with columns {sorted(need)}")
    return table.sort_values("theta21_deg")


def _axes(ax: Any, figsize: tuple[float, float]) -> tuple[Any, Any]:
    """(figure, axes): a new figure unless ``ax`` is given."""
    if ax is None:
        return plt.subplots(figsize=figsize)
    return ax.figure, ax


def save_figure(fig: Any, path: str | Path, formats: Sequence[str] = ("png", "pdf"), dpi: int = 150) -> list[Path]:
    """Save ``fig`` as ``path.<fmt>`` for each format (the suffix of ``path``, if any, is replaced).

    Creates the parent directory. Returns the written paths.
    """
    p = Path(path)
    p = p.with_suffix("") if p.suffix.lower() in {".png", ".pdf", ".svg"} else p
    p.parent.mkdir(parents=True, exist_ok=True)
    out = []
    for fmt in formats:
        f = p.with_name(p.name + "." + fmt)
        fig.savefig(f, dpi=dpi, bbox_inches="tight")
        out.append(f)
    return out


def plot_fig2(sweep: Any, ax: Any = None, title: str | None = None, ylim: tuple[float, float] | None = None) -> Any:
    """Fig. 2: overshoots sigma_j (%) and their mean against theta^2_1 (deg).

    Parameters
    ----------
    sweep : pandas.DataFrame
        From :func:`gyroblock.simulate.overshoot_sweep` (gyro 3 J-optimal at each theta^2_1).
        Rows without design or with a diverged simulation are left out (gaps in the curves).
    ax : matplotlib Axes, optional
    title : str, optional
    ylim : (float, float), optional
        The paper's axis is 0..120 %.
    """
    df = _sorted(sweep, {"theta21_deg", "sigma_1_pct", "sigma_2_pct", "sigma_3_pct", "sigma_mean_pct"})
    fig, ax = _axes(ax, (7, 4.2))
    th = df["theta21_deg"].to_numpy(float)
    for j in range(3):
        ax.plot(th, df[f"sigma_{j + 1}_pct"].to_numpy(float), "-", color=_AXIS_COLORS[j], lw=1.4,
                label=rf"$\sigma_{j + 1}$")
    ax.plot(th, df["sigma_mean_pct"].to_numpy(float), "k--", lw=2.0, label=r"mean $\sigma$")
    ax.set_xlabel(r"$\theta^2_1$ (deg)")
    ax.set_ylabel(r"overshoot $\sigma_j$ (%)")
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=9)
    ax.set_title(title or r"Fig. 2: overshoot of $x_j$, $\theta^3$ J-optimal at each $\theta^2_1$")
    return fig


def plot_fig3(sim: Any, gyro: int = 0, x_window_s: float = 2.4e-2, gyro_window_s: float = 6.0e-2) -> Any:
    """Fig. 3: x_j(t) of the onboard algorithm beside the classic reading x*_i(t) of one gyro.

    Two panels with their own time axes, as the paper drew them: x_j over 0..2.4e-2 s and the
    gyro's classic reading -Q_i/H_i over 0..6e-2 s, each with the true rate dashed.

    Parameters
    ----------
    sim : Simulation
        A step response (:func:`gyroblock.simulate.simulate_step`).
    gyro : int
        0-based index of the gyro shown (the paper shows one gyro, x*_1).
    """
    if gyro not in (0, 1, 2):
        raise InvalidParameterError(f"gyro must be 0, 1 or 2, got {gyro!r}")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.0))
    t = np.asarray(sim.t)
    k1 = t <= x_window_s * (1 + 1e-12)
    k2 = t <= gyro_window_s * (1 + 1e-12)
    for j in range(3):
        a1.plot(t[k1] * 1e3, sim.x[k1, j], color=_AXIS_COLORS[j], lw=1.4, label=rf"$x_{j + 1}$")
        a1.plot(t[k1] * 1e3, sim.omega[k1, j], ":", color=_AXIS_COLORS[j], lw=1.0)
    a1.set_xlabel("t (ms)")
    a1.set_ylabel(r"$x_j$ (rad/s)")
    a1.set_title("onboard algorithm (2): $x_j(t)$ (dotted: $\\omega_j$)")
    a1.grid(True, alpha=0.3)
    a1.legend(fontsize=9)
    a2.plot(t[k2] * 1e3, sim.x_classic[k2, gyro], "k", lw=1.4, label=rf"$x^*_{gyro + 1} = -Q_{gyro + 1}/H$")
    a2.plot(t[k2] * 1e3, sim.omega_input[k2, gyro], "r--", lw=1.0, label=rf"$n^{gyro + 1}_2 \cdot \omega$")
    a2.set_xlabel("t (ms)")
    a2.set_ylabel(rf"$x^*_{gyro + 1}$ (rad/s)")
    a2.set_title(f"classic reading of gyro {gyro + 1}")
    a2.grid(True, alpha=0.3)
    a2.legend(fontsize=9)
    fig.suptitle(r"Fig. 3: step of $\omega$ = %.5g rad/s on each axis" % float(np.max(np.abs(sim.omega[-1]))))
    fig.tight_layout()
    return fig


def plot_step_response(sim: Any, t_max_s: float | None = None) -> Any:
    """x_j against w_j (top), the classic readings against n^i_2 . w (middle), gimbal angles (bottom)."""
    t = np.asarray(sim.t)
    k = slice(None) if t_max_s is None else t <= t_max_s
    fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for j in range(3):
        c = _AXIS_COLORS[j]
        axs[0].plot(t[k] * 1e3, sim.x[k, j], color=c, label=rf"$x_{j + 1}$")
        axs[0].plot(t[k] * 1e3, sim.omega[k, j], ":", color=c)
        axs[1].plot(t[k] * 1e3, sim.x_classic[k, j], color=c, label=rf"$x^*_{j + 1}$")
        axs[1].plot(t[k] * 1e3, sim.omega_input[k, j], ":", color=c)
        axs[2].plot(t[k] * 1e3, np.degrees(sim.beta[k, j]), color=c, label=rf"$\beta_{j + 1}$")
    axs[0].set_ylabel(r"$x_j$ (rad/s)")
    axs[1].set_ylabel(r"$x^*_i = -Q_i/H_i$ (rad/s)")
    axs[2].set_ylabel(r"$\beta_i$ (deg)")
    axs[2].set_xlabel("t (ms)")
    for a in axs:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8, loc="best")
    axs[0].set_title("step response (dotted: true rates)")
    fig.tight_layout()
    return fig


def plot_static_errors(sim: Any) -> Any:
    """|static error| (%) of x_j and of the classic readings x*_i, log scale."""
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    xs = np.abs(np.asarray(sim.static_error_pct, float))
    cs = np.abs(np.asarray(sim.classic_error_pct, float))
    floor = 1e-16
    idx = np.arange(3)
    ax.bar(idx - 0.2, np.maximum(xs, floor), 0.4, label=r"onboard $x_j$ (2)")
    ax.bar(idx + 0.2, np.maximum(cs, floor), 0.4, label=r"classic $x^*_i = -Q_i/H_i$")
    ax.set_yscale("log")
    ax.set_xticks(idx, ["axis / gyro 1", "axis / gyro 2", "axis / gyro 3"])
    ax.set_ylabel("|static error| (%)")
    ax.set_title(f"static errors (rtol {sim.rtol:g}, atol {sim.atol:g})")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=9)
    fig.tight_layout()
    return fig


def _bands(theta: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Contiguous runs of True in ``mask`` along sorted ``theta`` as (first, last) pairs."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]]).astype(int)
    starts = np.flatnonzero(np.diff(m) == 1)
    ends = np.flatnonzero(np.diff(m) == -1) - 1
    return [(float(theta[i]), float(theta[j])) for i, j in zip(starts, ends)]


def plot_J_landscape(sweep: Any, joint: Any = None, ax: Any = None, logy: bool = True) -> Any:
    """J of the NLP optimum and the LQR bound J_lqr against theta^2_1.

    Parameters
    ----------
    sweep : pandas.DataFrame
        From :func:`gyroblock.design.sweep`. The realizable band (closed form exists, J = J_lqr)
        is shaded; points without a stable orientation are marked on the axis.
    joint : DesignResult, optional
        The joint optimum (free="theta21+theta3"), drawn as a star.
    """
    df = _sorted(sweep, {"theta21_deg", "J", "J_lqr", "success", "realizable"})
    fig, ax = _axes(ax, (8, 4.2))
    th = df["theta21_deg"].to_numpy(float)
    J = np.where(df["success"].to_numpy(bool), df["J"].to_numpy(float), np.nan)
    ax.plot(th, df["J_lqr"].to_numpy(float), "k--", lw=1.2, label=r"LQR bound $J_{lqr}$ = tr $A$")
    ax.plot(th, J, "-", color="tab:blue", lw=1.8, label=r"NLP optimum $J$ = tr $P$")
    for k, (a, b) in enumerate(_bands(th, df["realizable"].to_numpy(bool))):
        ax.axvspan(a - 0.5, b + 0.5, color="tab:green", alpha=0.12, label="closed form realizable" if k == 0 else None)
    fail = ~df["success"].to_numpy(bool)
    if fail.any():
        ax.plot(th[fail], np.full(fail.sum(), np.nanmin(df["J_lqr"].to_numpy(float))), "|", color="tab:red",
                ms=8, label="no stable orientation / rank W < 3")
    if joint is not None and getattr(joint, "success", False):
        ax.plot([joint.theta21_deg], [joint.J], "*", color="tab:orange", ms=14,
                label=rf"joint optimum ({joint.theta21_deg:.1f} deg, J = {joint.J:.3f})")
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(r"$\theta^2_1$ (deg)")
    ax.set_ylabel(r"$J$ = tr $P$ (tau units)")
    ax.set_title("Transient cost of the J-optimal gyro 3 against the LQR bound")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper center")
    return fig


def plot_design_angles(sweep: Any, ax: Any = None) -> Any:
    """The optimal Euler angles theta^3_j (deg) against theta^2_1 (deg)."""
    df = _sorted(sweep, {"theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg"})
    fig, ax = _axes(ax, (8, 3.6))
    th = df["theta21_deg"].to_numpy(float)
    for j in range(3):
        ax.plot(th, df[f"theta3_{j + 1}_deg"].to_numpy(float), ".", ms=3, color=_AXIS_COLORS[j],
                label=rf"$\theta^3_{j + 1}$")
    ax.set_xlabel(r"$\theta^2_1$ (deg)")
    ax.set_ylabel("angle (deg)")
    ax.set_title("J-optimal orientation of gyro 3")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=9, ncol=3)
    return fig


def plot_conditioning_tradeoff(table: Any, ax: Any = None) -> Any:
    """J of the free six-angle design against its conditioning bound.

    ``table`` from :func:`gyroblock.design.conditioning_tradeoff`; the achieved smallest singular
    values of M and N_in on a second axis.
    """
    df = table[table["constrained"] & table["success"]].sort_values("min_singular_value")
    fig, ax = _axes(ax, (6.5, 4.0))
    s = df["min_singular_value"].to_numpy(float)
    ax.plot(s, df["J"].to_numpy(float), "o-", color="tab:blue", label="J (free gyros 2 and 3)")
    ax.set_xlabel(r"conditioning bound on $\sigma_{min}(M)$, $\sigma_{min}(N_{in})$")
    ax.set_ylabel(r"$J$ = tr $P$")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(s, df["sigma_min_output"].to_numpy(float), "s:", color="tab:gray", ms=4, label=r"$\sigma_{min}(M)$")
    ax2.plot(s, df["sigma_min_input"].to_numpy(float), "^:", color="tab:red", ms=4, label=r"$\sigma_{min}(N_{in})$")
    ax2.set_ylabel("achieved smallest singular value")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=8, loc="upper left")
    ax.set_title("Lower J costs conditioning (reproduction-notes item 7c)")
    return fig
