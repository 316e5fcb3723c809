"""Figures (matplotlib): the paper's Fig. 2 and Fig. 3, step responses, static errors, design landscapes.

Plain functions that take gyroblock results and return a :class:`matplotlib.figure.Figure`;
:func:`save_figure` writes PNG and PDF. No computation happens here beyond unit conversion.
Every title states what is shown: the block (theta^2_1, theta^3, convention) and the run's
parameters; curves over theta^2_1 break where no design exists (:func:`with_gaps`); J is in
tau = (H/A) t units; OS_j is an overshoot, sigma_min a smallest singular value.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FixedLocator

from ..errors import InvalidParameterError
from ..mounting import ILL_CONDITIONED_SIGMA
from ..simulation import describe_orientation
from .figure_check import FigureCheckWarning, figure_problems
from .figure_style import annotate_points, fit_title, legend_below, math_text, plain_log_ticks

__all__ = [
    "AXIS_COLORS",
    "DEFAULT_DPI",
    "annotate_points",
    "legend_below",
    "fit_title",
    "math_text",
    "plain_log_ticks",
    "plot_J_landscape",
    "plot_conditioning_tradeoff",
    "plot_design_angles",
    "plot_fig2",
    "plot_fig3",
    "plot_static_errors",
    "plot_step_response",
    "save_figure",
    "show_figure",
    "unwrap_deg",
    "with_gaps",
]

#: colours of axes 1, 2, 3 (body axes, gyros) in every figure
AXIS_COLORS = ("tab:blue", "tab:orange", "tab:green")
_AXIS_COLORS = AXIS_COLORS


def _sorted(table: Any, need: set[str], name: str = "sweep") -> Any:
    """``table`` sorted by theta^2_1, after checking it has the ``need`` columns."""
    if not need.issubset(getattr(table, "columns", ())):
        raise InvalidParameterError(f"{name} must be a DataFrame with columns {sorted(need)}")
    return table.sort_values("theta21_deg")


def _axes(ax: Any, figsize: tuple[float, float]) -> tuple[Any, Any]:
    """(figure, axes): a new figure (constrained layout) unless ``ax`` is given."""
    if ax is None:
        return plt.subplots(figsize=figsize, layout="constrained")
    return ax.figure, ax


#: Resolution of saved figures unless told otherwise, dots per inch.
DEFAULT_DPI = 150


def save_figure(fig: Any, path: str | Path, formats: Sequence[str] = ("png", "pdf"), dpi: int = DEFAULT_DPI
                ) -> list[Path]:
    """Save ``fig`` as ``path.<fmt>`` for each format (the suffix of ``path``, if any, is replaced).

    Creates the parent directory. Returns the written paths. The figure is checked first, at
    ``dpi`` (:func:`gyroblock.reports.figure_check.figure_problems`); its problems, if any, are
    one :class:`~gyroblock.reports.figure_check.FigureCheckWarning` naming the file.
    """
    checkable = callable(getattr(fig.canvas, "get_renderer", None))  # Agg-based canvases; others are not checked
    problems = figure_problems(fig, dpi) if checkable else []
    if problems:
        warnings.warn(FigureCheckWarning(f"{Path(path).name}: " + "; ".join(problems)), stacklevel=2)
    p = Path(path)
    p = p.with_suffix("") if p.suffix.lower() in {".png", ".pdf", ".svg"} else p
    p.parent.mkdir(parents=True, exist_ok=True)
    out = []
    # the tight bounding box once (one draw), not once per format: savefig's bbox_inches="tight"
    # draws the figure twice per file (measured: 0.84 s -> 0.55 s for a step-response figure in
    # png + pdf); the same box in inches for every format, padded as "tight" pads (0.1 in)
    renderer = getattr(fig.canvas, "get_renderer", None)  # Agg-based canvases (inline, agg); else "tight"
    box = fig.get_tightbbox(renderer()).padded(0.1) if formats and renderer is not None else "tight"
    for fmt in formats:
        f = p.with_name(p.name + "." + fmt)
        fig.savefig(f, dpi=dpi, bbox_inches=box)
        out.append(f)
    return out


def show_figure(fig: Any, saved: Sequence[str | Path] = (), *, dpi: float = DEFAULT_DPI) -> None:
    """Show a figure in a notebook, then close it: its saved PNG when there is one, else the figure.

    A figure saved by :func:`save_figure` is shown as its PNG file (the exact image written,
    scaled to the size the inline backend would draw), so it is not rendered a second time (the
    inline backend draws a figure twice more, for its tight box and its PNG: about 0.4 s for a
    three-panel figure). Outside IPython, or without a saved PNG, it falls back to
    :func:`matplotlib.pyplot.show`.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    saved : sequence of path
        What :func:`save_figure` returned.
    dpi : float
        The resolution the PNG was saved at (:func:`save_figure`'s ``dpi``); it is displayed
        ``rcParams["figure.dpi"] / dpi`` times its pixel width.
    """
    png = next((Path(p) for p in saved if Path(p).suffix.lower() == ".png" and Path(p).is_file()), None)
    try:
        from IPython import get_ipython  # lazy: IPython only when there is a notebook to show the figure in
        from IPython.display import Image, display  # lazy: as above
    except ImportError:  # pragma: no cover - IPython is a dependency of the notebooks
        get_ipython = None  # type: ignore[assignment]
    if png is None or get_ipython is None or get_ipython() is None:
        plt.show()
        return
    saved_dpi = float(dpi)
    with png.open("rb") as fh:
        head = fh.read(24)
    width_px = int.from_bytes(head[16:20], "big")  # the PNG header's IHDR width
    display(Image(filename=str(png), width=max(1, round(width_px * float(plt.rcParams["figure.dpi"]) / saved_dpi))))
    plt.close(fig)


def with_gaps(theta: np.ndarray, *columns: np.ndarray) -> tuple[np.ndarray, ...]:
    """Sorted ``theta`` and columns with a NaN row inserted wherever the grid skips a point.

    The grid step is the most frequent spacing; a spacing more than 1.5 times it (rows without
    a design were left out, or 0 deg skipped) gets a NaN point, so that plotted lines break there
    instead of drawing straight across.
    """
    th = np.asarray(theta, float)
    order = np.argsort(th)
    th = th[order]
    cols = [np.asarray(c, float)[order] for c in columns]
    if th.size < 3:
        return (th, *cols)
    d = np.diff(th)
    vals, counts = np.unique(np.round(d, 9), return_counts=True)
    step = float(vals[np.argmax(counts)])
    gaps = np.flatnonzero(d > 1.5 * step)
    if gaps.size:
        th = np.insert(th, gaps + 1, th[gaps] + 0.5 * d[gaps])
        cols = [np.insert(c, gaps + 1, np.nan) for c in cols]
    return (th, *cols)


def _overshoot_columns(df: Any) -> Any:
    """Accept the sweep's older ``sigma_j_pct`` names for the overshoots OS_j."""
    ren = {f"sigma_{j}_pct": f"overshoot_{j}_pct" for j in (1, 2, 3)} | {"sigma_mean_pct": "overshoot_mean_pct"}
    return df.rename(columns={k: v for k, v in ren.items() if k in df.columns and v not in df.columns})


def _run_text(p: dict[str, Any]) -> str:
    """Run parameters from a table's ``attrs["parameters"]``, as one line."""
    sim = p.get("simulation") or p
    bits = []
    if "design" in p:
        bits.append(f"design: {str(p['design']).split(' ')[0]}")
    amp = sim.get("amplitude_rad_s")
    if amp is not None:
        a = np.atleast_1d(np.asarray(amp, float))
        bits.append(f"step {a[0]:.5g} rad/s on each axis" if np.allclose(a, a[0]) else f"step {a.tolist()} rad/s")
    if "t_end" in sim:
        bits.append(rf"$t_{{\mathrm{{end}}}}$ {sim['t_end']}" + (" s" if sim["t_end"] != "auto" else ""))
    if "rtol" in sim:
        bits.append(f"rtol {float(sim['rtol']):g}")
    return ", ".join(bits)


def _clip_level(values: list[np.ndarray]) -> float | None:
    """A y limit that keeps a spike from flattening the rest: 1.5 times the 90th percentile of the
    drawn values, rounded up to 50 %, when the largest value exceeds 2.5 times that percentile."""
    v = np.concatenate([np.ravel(x) for x in values])
    v = v[np.isfinite(v)]
    if not v.size:
        return None
    q = float(np.percentile(v, 90))
    if q <= 0 or float(v.max()) <= 2.5 * q:
        return None
    return float(50.0 * np.ceil(1.5 * q / 50.0))


def plot_fig2(sweep: Any, ax: Any = None, title: str | None = None, ylim: tuple[float, float] | None = None,
              paper_axis: bool = True) -> Any:
    """Fig. 2: overshoots OS_j (%) and their mean against theta^2_1 (deg), with the spread over step directions.

    Parameters
    ----------
    sweep : pandas.DataFrame
        From :func:`gyroblock.simulation.overshoot_sweep` or
        :func:`gyroblock.reports.tables.overshoot_frame` (gyro 3 J-optimal at each theta^2_1):
        columns ``theta21_deg``, ``overshoot_1_pct`` .. ``overshoot_3_pct``, ``overshoot_mean_pct``
        and, when present, ``overshoot_best_pct``/``overshoot_worst_pct`` (drawn as a band: the
        linearized mean overshoot for the best and the worst of the 26 step directions) and
        ``overshoot_rms_pct``. Rows without a design are NaN or left out: the lines break there.
        With an ``ill_conditioned`` column (the orientation table), the nearly singular designs are
        shaded: there the overshoots jump from one angle to the next.
    ax : matplotlib Axes, optional
    title : str, optional
        Default: what is shown, the convention and the run's parameters (``sweep.attrs``).
    ylim : (float, float), optional
        The paper's axis is 0..120 %. Default: from 0 to the largest value, or, where a spike
        would flatten the rest (near 180 deg the overshoot of a nearly singular block reaches
        thousands of %), clipped at 1.5 times the 90th percentile: the clipped curves are
        named in the legend with their largest value and where it is.
    paper_axis : bool
        A second theta^2_1 axis on top in the paper-printed convention (theta^2_1 + 180 deg: the
        physical block at theta equals the paper-printed one at theta + 180 deg), where the
        paper's Fig. 2 spans about 150..210 deg; ticks every 10..90 deg (at most 8 of them), printed
        modulo 360.
    """
    df = _sorted(_overshoot_columns(sweep), {"theta21_deg", "overshoot_1_pct", "overshoot_2_pct", "overshoot_3_pct",
                                             "overshoot_mean_pct"})
    own = ax is None
    fig, ax = _axes(ax, (7.5, 5.6))
    names = ["overshoot_1_pct", "overshoot_2_pct", "overshoot_3_pct", "overshoot_mean_pct"]
    extra = [c for c in ("overshoot_best_pct", "overshoot_worst_pct", "overshoot_rms_pct") if c in df.columns]
    th, *cols = with_gaps(df["theta21_deg"].to_numpy(float), *(df[c].to_numpy(float) for c in names + extra))
    v = dict(zip(names + extra, cols))
    if {"overshoot_best_pct", "overshoot_worst_pct"} <= set(v):
        ax.fill_between(th, v["overshoot_best_pct"], v["overshoot_worst_pct"], color="0.8", alpha=0.6, lw=0,
                        label="best..worst of 26 step directions (linearized)")
    if "overshoot_rms_pct" in v:
        ax.plot(th, v["overshoot_rms_pct"], ":", color="0.35", lw=1.4, label="RMS over the 26 directions")
    for j in range(3):
        ax.plot(th, v[f"overshoot_{j + 1}_pct"], "-", color=_AXIS_COLORS[j], lw=1.3, label=rf"$\mathrm{{OS}}_{j + 1}$")
    ax.plot(th, v["overshoot_mean_pct"], "k--", lw=2.0, label=r"mean OS, step along (1, 1, 1)")
    if "ill_conditioned" in df.columns:  # the orientation table: where the curves jump, the block is nearly singular
        _shade_runs(ax, df["theta21_deg"].to_numpy(float), df["ill_conditioned"].fillna(False).to_numpy(bool),
                    rf"ill-conditioned design ($\sigma_{{\min}}$ < {ILL_CONDITIONED_SIGMA:g}): overshoot of a nearly "
                    "singular block", "tab:orange")
    cap = _clip_level(list(v.values())) if ylim is None else None
    if cap is not None:
        for key, sym in zip(names + extra, [r"$\mathrm{OS}_1$", r"$\mathrm{OS}_2$", r"$\mathrm{OS}_3$", "mean OS",
                                            "best", "worst", "RMS"]):
            y = v[key]
            if np.nanmax(y, initial=-np.inf) > cap:
                k = int(np.nanargmax(y))
                ax.plot([], [], " ", label=f"{sym} clipped at {cap:g} %: up to {y[k]:.0f} % at {th[k]:g} deg")
        ax.set_ylim(min(0.0, float(np.nanmin(np.concatenate(cols)))), cap)
    elif ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_xlabel(r"$\theta^2_1$ (deg), physical convention")
    ax.set_ylabel(r"overshoot $\mathrm{OS}_j$ of $x_j$ (%)")
    if paper_axis:
        top = ax.secondary_xaxis("top", functions=(lambda t: t + 180.0, lambda t: t - 180.0))
        lo, hi = ax.get_xlim()
        step = next(d for d in (10.0, 20.0, 30.0, 60.0, 90.0) if (hi - lo) / d <= 8)
        top.xaxis.set_major_locator(FixedLocator(np.arange(step * np.ceil((lo + 180) / step), hi + 180 + 1e-9, step)))
        top.xaxis.set_major_formatter(lambda val, _pos: f"{val % 360.0:g}")
        top.set_xlabel(r"$\theta^2_1$ (deg), paper-printed convention ($\theta^2_1$ + 180 deg)")
    ax.grid(True, alpha=0.3)
    legend_below(fig, ax, ncol=2, own=own)
    run = _run_text(getattr(sweep, "attrs", {}).get("parameters", {}))
    ax.set_title(fit_title(title or (
        "Fig. 2: overshoot of $x_j$ for the paper's step, gyro 3 J-optimal at each "
        r"$\theta^2_1$, physical convention" + (f"\n({run})" if run else "")), fig, 10, 0.85), fontsize=10)
    return fig


def _design_title(sim: Any) -> str:
    return math_text(f"{describe_orientation(sim.orientation)}\nt_end = {sim.t_end:g} s, rtol {sim.rtol:g}, "
                     f"atol {sim.atol:g}; {sim.outcome}")


def _true_rates(ax: Any, t_ms: np.ndarray, w: np.ndarray, label: str) -> None:
    """The true rates, dotted: one black line when the three coincide (the paper's step), else one per column."""
    if np.allclose(w, w[:, :1], rtol=0, atol=1e-15 * max(1.0, float(np.max(np.abs(w))))):
        ax.plot(t_ms, w[:, 0], ":", color="k", lw=1.2, label=label.replace("{j}", "{1,2,3}") + " (all equal)")
        return
    for j in range(w.shape[1]):
        ax.plot(t_ms, w[:, j], ":", color=_AXIS_COLORS[j], lw=1.0, label=label.replace("{j}", str(j + 1)))


def plot_fig3(sim: Any, gyro: int = 0, x_window_s: float = 2.4e-2, gyro_window_s: float = 6.0e-2) -> Any:
    """Fig. 3: x_j(t) of the onboard algorithm beside the classic reading x*_i(t) of one gyro.

    Two panels with their own time axes, as the paper drew them: x_j over 0..2.4e-2 s with the
    true rates w_j dotted (one line when they are equal), and the gyro's classic reading
    -Q_i/H_i over 0..6e-2 s with the rate about its input axis n^i_2 . w dashed. The title
    states the block (theta^2_1, theta^3, convention) and the run.

    Parameters
    ----------
    sim : Simulation
        A step response (:func:`gyroblock.simulation.simulate_step`).
    gyro : int
        0-based index of the gyro shown (the paper shows one gyro, x*_1).
    """
    if isinstance(gyro, bool) or gyro not in (0, 1, 2):
        raise InvalidParameterError(f"gyro must be 0, 1 or 2, got {gyro!r}")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 5.0), layout="constrained")
    t = np.asarray(sim.t)
    k1 = t <= x_window_s * (1 + 1e-12)
    k2 = t <= gyro_window_s * (1 + 1e-12)
    for j in range(3):
        a1.plot(t[k1] * 1e3, sim.x[k1, j], color=_AXIS_COLORS[j], lw=1.4, label=rf"$x_{j + 1}$")
    _true_rates(a1, t[k1] * 1e3, np.asarray(sim.omega)[k1], r"$\omega_{j}$")
    a1.set_xlabel("t (ms)")
    a1.set_ylabel(r"$x_j$ (rad/s)")
    a1.set_title("onboard algorithm (2): $x_j(t)$", fontsize=10)
    a1.grid(True, alpha=0.3)
    a1.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    a2.plot(t[k2] * 1e3, sim.x_classic[k2, gyro], "k", lw=1.4, label=rf"$x^*_{gyro + 1} = -Q_{gyro + 1}/H$")
    a2.plot(t[k2] * 1e3, sim.omega_input[k2, gyro], "r--", lw=1.0,
            label=rf"$n^{gyro + 1}_2 \cdot \omega$ (rate about its input axis)")
    a2.set_xlabel("t (ms)")
    a2.set_ylabel(rf"$x^*_{gyro + 1}$ (rad/s)")
    a2.set_title(f"classic reading of gyro {gyro + 1}", fontsize=10)
    a2.grid(True, alpha=0.3)
    a2.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=1, frameon=False)
    amp = float(np.max(np.abs(sim.omega[-1])))
    fig.suptitle(fit_title(f"Fig. 3: step of $\\omega$ = {amp:.5g} rad/s on each axis; {_design_title(sim)}", fig),
                 fontsize=9)
    return fig


def plot_step_response(sim: Any, t_max_s: float | None = None) -> Any:
    """x_j against w_j (top), the classic readings against n^i_2 . w (middle), gimbal angles (bottom).

    Dotted: the true rates w_j in the top panel (one line when they are equal), the rate about
    each gyro's input axis n^i_2 . w in the middle one (what a classic reading estimates).
    """
    t = np.asarray(sim.t)
    k = slice(None) if t_max_s is None else t <= t_max_s
    fig, axs = plt.subplots(3, 1, figsize=(9, 8.6), sharex=True, layout="constrained")
    for j in range(3):
        c = _AXIS_COLORS[j]
        axs[0].plot(t[k] * 1e3, sim.x[k, j], color=c, label=rf"$x_{j + 1}$")
        axs[1].plot(t[k] * 1e3, sim.x_classic[k, j], color=c, label=rf"$x^*_{j + 1}$")
        axs[1].plot(t[k] * 1e3, sim.omega_input[k, j], ":", color=c, label=rf"$n^{j + 1}_2 \cdot \omega$")
        axs[2].plot(t[k] * 1e3, np.degrees(sim.beta[k, j]), color=c, label=rf"$\beta_{j + 1}$")
    _true_rates(axs[0], t[k] * 1e3, np.asarray(sim.omega)[k], r"$\omega_{j}$")
    axs[0].set_ylabel(r"$x_j$ (rad/s)")
    axs[1].set_ylabel(r"$x^*_i = -Q_i/H_i$ (rad/s)")
    axs[2].set_ylabel(r"$\beta_i$ (deg)")
    axs[2].set_xlabel("t (ms)")
    axs[0].set_title("onboard estimate $x_j$ (solid) and the true rates $\\omega_j$ (dotted)", fontsize=9)
    axs[1].set_title("classic readings $x^*_i$ (solid) and the rate about each gyro's input axis, "
                     "$n^i_2 \\cdot \\omega$ (dotted)", fontsize=9)
    axs[2].set_title("gimbal angles", fontsize=9)
    for a in axs:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    profile = getattr(sim, "profile", None)
    what = "step response" if profile is None or profile.is_step else "response to a w(t) profile"
    fig.suptitle(fit_title(f"{what}: " + _design_title(sim), fig), fontsize=9)
    return fig


def plot_static_errors(sim: Any) -> Any:
    """|static error| (%) of x_j and of the classic readings x*_i, log scale."""
    fig, ax = plt.subplots(figsize=(6.5, 4.4), layout="constrained")
    xs = np.abs(np.asarray(sim.static_error_pct, float))
    cs = np.abs(np.asarray(sim.classic_error_pct, float))
    floor = 1e-16
    idx = np.arange(3)
    ax.bar(idx - 0.2, np.maximum(xs, floor), 0.4, label=r"onboard $x_j$ (2)")
    ax.bar(idx + 0.2, np.maximum(cs, floor), 0.4, label=r"classic $x^*_i = -Q_i/H_i$")
    ax.set_yscale("log")
    for k, v in enumerate(np.concatenate([xs, cs])):
        if v <= floor:  # drawn at the floor: say so
            ax.annotate(f"0 or < {floor:g} %", (idx[k % 3] + (0.2 if k >= 3 else -0.2), floor), xytext=(0, 3),
                        textcoords="offset points", ha="center", fontsize=7)
    ax.set_xticks(idx, ["axis / gyro 1", "axis / gyro 2", "axis / gyro 3"])
    ax.set_ylabel("|static error| (%)")
    ax.set_title(fit_title(f"static errors: {describe_orientation(sim.orientation)}\n(t_end {sim.t_end:g} s, "
                           f"rtol {sim.rtol:g}, atol {sim.atol:g})", fig, 9, 0.9), fontsize=9)
    ax.grid(True, axis="y", alpha=0.3)
    legend_below(fig, ax, ncol=2)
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
        From :func:`gyroblock.sweep`. The realizable band (closed form exists, J = J_lqr)
        is shaded; points without a stable orientation are marked on the axis.
    joint : DesignResult, optional
        The joint optimum (free="theta21+theta3"), drawn as a star.
    """
    df = _sorted(sweep, {"theta21_deg", "J", "J_lqr", "success", "realizable"})
    own = ax is None
    fig, ax = _axes(ax, (8, 5.0))
    th = df["theta21_deg"].to_numpy(float)
    J = np.where(df["success"].to_numpy(bool), df["J"].to_numpy(float), np.nan)
    thg, Jlqr_g, J_g = with_gaps(th, df["J_lqr"].to_numpy(float), J)
    ax.plot(thg, Jlqr_g, "k--", lw=1.2, label=r"LQR bound $J_{\mathrm{lqr}}$ = tr $A$")
    ax.plot(thg, J_g, "-", color="tab:blue", lw=1.8, label=r"NLP optimum $J$ = tr $P$")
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
    ax.set_ylabel(r"$J$ = tr $P$ ($\tau = (H/A)\,t$ units)")
    if logy:
        plain_log_ticks(ax.yaxis)
    p = getattr(sweep, "attrs", {}).get("parameters", {})
    a = p.get("weights", (1.0, 1.0, 1.0))
    ax.set_title("Transient cost of the J-optimal gyro 3 against the LQR bound\n"
                 f"(physical convention, a = ({', '.join(f'{float(v):g}' for v in a)}))", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    legend_below(fig, ax, ncol=2, own=own)
    return fig


def unwrap_deg(theta: np.ndarray, angles: np.ndarray, breaks: np.ndarray | None = None) -> np.ndarray:
    """Angles (deg) along sorted ``theta`` without their 360 -> 0 wraps: each contiguous run
    (split at NaN and at the True entries of ``breaks``, e.g. a change of branch) unwrapped with
    period 360 deg and shifted by a multiple of 360 deg so that its mean lies in [0, 360)."""
    y = np.asarray(angles, float).copy()
    cut = ~np.isfinite(y)
    if breaks is not None:
        cut = cut | np.asarray(breaks, bool)
    starts = np.flatnonzero(np.concatenate([[True], cut[1:] | cut[:-1]]))
    bounds = list(starts) + [y.size]
    for i, j in zip(bounds[:-1], bounds[1:]):
        seg = y[i:j]
        ok = np.isfinite(seg)
        if ok.sum() > 1:
            seg[ok] = np.degrees(np.unwrap(np.radians(seg[ok])))
        if ok.any():
            seg[ok] -= 360.0 * np.floor(np.mean(seg[ok]) / 360.0)
    return y


def _shade_runs(ax: Any, theta21: np.ndarray, mask: np.ndarray, label: str, color: str = "tab:red") -> None:
    """Shade each run of grid angles where ``mask`` holds, half a grid step either side, labelled once."""
    mask = np.asarray(mask, bool)
    if not mask.any() or mask.all():
        return
    step = float(np.median(np.diff(theta21))) if theta21.size > 1 else 1.0
    starts = np.flatnonzero(mask & ~np.r_[False, mask[:-1]])
    ends = np.flatnonzero(mask & ~np.r_[mask[1:], False])
    for k, (a, b) in enumerate(zip(starts, ends)):
        ax.axvspan(theta21[a] - step / 2, theta21[b] + step / 2, color=color, alpha=0.12, lw=0,
                   label=label if k == 0 else None)


def _mark_no_design(ax: Any, theta21: np.ndarray, angle: np.ndarray) -> None:
    """Shade the grid angles without a design (``angle`` NaN): a gap in the curves that says what it is."""
    _shade_runs(ax, theta21, ~np.isfinite(angle), "no verified optimum (no stable orientation found, or rank W < 3)")


def plot_design_angles(sweep: Any, ax: Any = None) -> Any:
    """The optimal Euler angles theta^3_j (deg) against theta^2_1 (deg), unwrapped, branch changes marked.

    Each angle is unwrapped along theta^2_1 (:func:`unwrap_deg`: no 360 -> 0 jump); where the
    sweep's ``branch`` column changes (the optimum moves to another branch of equal-J or
    locally optimal orientations) the lines break and a dotted vertical line marks the change;
    the angles without a design (no stable orientation found near 180 deg, rank W < 3 at 0 and
    180 deg) are shaded.
    """
    df = _sorted(sweep, {"theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg"})
    own = ax is None
    fig, ax = _axes(ax, (8, 4.6))
    cols = [df[f"theta3_{j + 1}_deg"].to_numpy(float) for j in range(3)]
    br = df["branch"].to_numpy(float) if "branch" in df.columns else np.zeros(len(df))
    br = np.where(np.isfinite(cols[0]), br, np.nan)  # a row without a design is on no branch
    th, br, *cols = with_gaps(df["theta21_deg"].to_numpy(float), br, *cols)
    change = np.zeros(th.size, bool)
    fin = np.isfinite(br)
    idx = np.flatnonzero(fin)
    change[idx[1:]] = (br[idx[1:]] != br[idx[:-1]]) & (np.diff(idx) == 1)
    for j, y in enumerate(cols):
        u = unwrap_deg(th, y, change)
        xs, ys = np.insert(th, np.flatnonzero(change), np.nan), np.insert(u, np.flatnonzero(change), np.nan)
        ax.plot(xs, ys, ".-", ms=2.5, lw=1.0, color=_AXIS_COLORS[j], label=rf"$\theta^3_{j + 1}$")
    for k, x in enumerate(th[change]):
        ax.axvline(x, color="0.5", ls=":", lw=0.9, label="change of branch" if k == 0 else None)
    _mark_no_design(ax, df["theta21_deg"].to_numpy(float), df["theta3_1_deg"].to_numpy(float))
    ax.set_xlabel(r"$\theta^2_1$ (deg)")
    ax.set_ylabel(r"Euler angle $\theta^3_j$ (deg, unwrapped)")
    ax.set_title("J-optimal orientation of gyro 3 (Euler angles (12), physical convention)", fontsize=10)
    ax.grid(True, alpha=0.3)
    legend_below(fig, ax, ncol=3, own=own)
    return fig


def plot_conditioning_tradeoff(table: Any, ax: Any = None) -> Any:
    """J of the free six-angle design against its conditioning bound.

    ``table`` from :func:`gyroblock.direct_design.sweeps.conditioning_tradeoff`; the achieved smallest singular
    values of M and N_in on a second axis.
    """
    df = table[table["constrained"] & table["success"]].sort_values("min_singular_value")
    own = ax is None
    fig, ax = _axes(ax, (6.5, 4.8))
    s = df["min_singular_value"].to_numpy(float)
    ax.plot(s, df["J"].to_numpy(float), "o-", color="tab:blue", label="J (free gyros 2 and 3)")
    ax.set_xlabel(r"conditioning bound on $\sigma_{\min}(M)$, $\sigma_{\min}(N_{\mathrm{in}})$ (dimensionless)")
    ax.set_ylabel(r"$J$ = tr $P$ ($\tau$ units)")
    ax.set_yscale("log")
    plain_log_ticks(ax.yaxis)
    ax.grid(True, which="both", alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(s, df["sigma_min_output"].to_numpy(float), "s:", color="tab:gray", ms=4, label=r"$\sigma_{\min}(M)$")
    ax2.plot(s, df["sigma_min_input"].to_numpy(float), "^:", color="tab:red", ms=4,
             label=r"$\sigma_{\min}(N_{\mathrm{in}})$")
    ax2.set_ylabel("achieved smallest singular value (dimensionless)")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    legend_below(fig, ax, ncol=3, own=own, handles=h1 + h2, labels=l1 + l2)
    ax.set_title("Free gyros 2 and 3: a lower J needs a worse-conditioned block\n(physical convention; "
                 "without a bound the optimum tends to nearly parallel gyros)", fontsize=10)
    return fig

