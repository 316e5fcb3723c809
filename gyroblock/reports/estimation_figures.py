"""Figures of the onboard-estimation study (:mod:`gyroblock.robustness.estimator_comparison`,
:mod:`gyroblock.robustness.noise_design`): the trade-off, the J-noise front, the Kalman filter's
dependence on the orientation, the estimator front, and the recommended configuration's response
(:func:`plot_recommended_response`, of :func:`gyroblock.recommend`).

Plain functions taking those tables and returning a matplotlib Figure (save with
:func:`gyroblock.reports.figures.save_figure`); the caller gives the title (design, convention,
budget, runs). No computation beyond unit conversion.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from ..errors import InvalidParameterError
from ..estimation import ESTIMATORS, Classic, ClassicStatic, Compensated, CompensatedFilter, Kalman, RegulatedKalman
from ..robustness.estimator_comparison import tuning_unit
from ..robustness.trials import STEADY_FRACTION
from .figures import annotate_points, fit_title, legend_below, math_text, plain_log_ticks
from .writers import UNIT_CELLS

__all__ = ["angles_text", "budget_caption", "plot_frontier", "plot_kalman_orientation", "plot_noise_pareto",
           "plot_recommended_response", "plot_responses", "plot_tradeoff"]

_MARKERS = {Classic.name: "*", ClassicStatic.name: "D", Compensated.name: "s", CompensatedFilter.name: "o",
            Kalman.name: "^", RegulatedKalman.name: "v"}
_COLORS = {Classic.name: "0.35", ClassicStatic.name: "tab:purple", Compensated.name: "tab:red",
           CompensatedFilter.name: "tab:blue", Kalman.name: "tab:green", RegulatedKalman.name: "tab:olive"}


def _tuning_text(family: str, tuning: float) -> str:
    """A point's label: the family's own words for its tuning (``20 Hz``, ``q=1e-06``)."""
    return ESTIMATORS[family].tuned(tuning).tuning_label if family in ESTIMATORS else f"{tuning:g}"


def _family_label(family: str) -> str:
    """A tuned family's legend entry with what its point labels are and their unit
    (``compensated+filter (labels: cutoff in Hz)``, ``kalman (labels: q in rad^2/s^3)``)."""
    name = getattr(ESTIMATORS.get(family), "tuning_name", None)
    if not name:
        return family
    return math_text(f"{family} (labels: {name.split('_')[0]} in {tuning_unit(name)})")


def angles_text(theta_deg: Any, digits: int = 2) -> str:
    """Euler angles as ``(a, b, c) deg`` with ``digits`` decimals (for titles)."""
    return "(" + ", ".join(f"{float(v):.{digits}f}" for v in np.asarray(theta_deg, float).ravel()) + ") deg"


def budget_caption(budget: Any) -> str:
    """One line naming an error budget's values (for titles)."""
    d = budget.as_dict() if hasattr(budget, "as_dict") else dict(budget)
    n = d["noise"]
    rate = "continuous" if d["rate_hz"] is None else f"{d['rate_hz']:g} Hz"
    return (f"misalignment {d['misalignment_arcmin']:g} arcmin, parameter spread {d['param_spread']:g}, "
            f"noise beta {n['beta_rad']:g} rad / Q {n['Q']:g}, {rate}")


def plot_tradeoff(df: Any, title: str = "", static_floor_pct: float | None = None, ax: Any = None) -> Any:
    """Total error (p95, %) against settling time (s), log-log, one line per estimator family.

    Tuned families are drawn slow to fast with each point labelled by its tuning (the filter's
    cutoff in Hz, the Kalman filter's q in rad^2/s^3); the untuned ones are single points. Dashed
    lines: the gyros' settling time and a third of it (vertical), the classic reading's total
    error and a tenth of it (horizontal); the shaded band is below the first-order static error
    floor of the budget (no estimator with the nominal model reaches it) when given.

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`gyroblock.compare_estimators` (or :func:`~gyroblock.robustness.tradeoff`).
    title : str
    static_floor_pct : float, optional
        :func:`gyroblock.estimation.static_error.static_error_floor_pct` of the block and budget.
    """
    need = {"estimator", "tuning", "settling_time_s", "total_error_p95_pct", "gyro_settling_time_s"}
    if not need <= set(getattr(df, "columns", ())):
        raise InvalidParameterError(f"df must be a compare_estimators table with columns {sorted(need)}")
    own = ax is None
    fig, ax = (plt.subplots(figsize=(9.0, 7.0), layout="constrained") if ax is None else (ax.figure, ax))
    ax.set_xscale("log")
    ax.set_yscale("log")
    pending = []
    for fam in dict.fromkeys(df["estimator"]):
        g = df[df["estimator"] == fam].sort_values("settling_time_s")
        x = g["settling_time_s"].to_numpy(float)
        y = g["total_error_p95_pct"].to_numpy(float)
        ok = np.isfinite(x) & np.isfinite(y)
        style = "-" if len(g) > 1 else ""
        ax.plot(1e3 * x[ok], y[ok], style, marker=_MARKERS.get(fam, "o"), color=_COLORS.get(fam),
                label=_family_label(fam) if len(g) > 1 else fam, ms=11 if fam == Classic.name else 6)
        if len(g) > 1:  # labelled once the limits are set, below
            pending.append((1e3 * x[ok], y[ok], [math_text(_tuning_text(fam, t)) for t in g["tuning"].to_numpy(float)[ok]],
                            _COLORS.get(fam)))
        n_bad = int((~ok).sum())
        if n_bad:
            ax.plot([], [], " ", label=f"{fam}: {n_bad} tuning(s) not settled in the span, not drawn")
    g_ts = float(np.nanmedian(df["gyro_settling_time_s"].to_numpy(float)))
    ax.axvline(1e3 * g_ts, color="grey", ls="--", lw=0.9, label=f"gyros' settling time {1e3 * g_ts:.1f} ms")
    ax.axvline(1e3 * g_ts / 3, color="grey", ls=":", lw=0.9, label="a third of it")
    cl = df[df["estimator"] == Classic.name]
    e = float("nan")
    if len(cl):
        e = float(cl["total_error_p95_pct"].iloc[0])
        ax.axhline(e, color="black", ls="--", lw=0.8, label=f"classic reading's total error {e:.3g} %")
        ax.axhline(e / 10, color="black", ls=":", lw=0.8, label="a tenth of it")
    if static_floor_pct is not None and np.isfinite(static_floor_pct):
        ax.axhspan(1e-12, static_floor_pct, color="tab:orange", alpha=0.12,
                   label=f"below the budget's static-error floor {static_floor_pct:.3g} % (first order)")
    plain_log_ticks(ax.xaxis)
    plain_log_ticks(ax.yaxis)
    ys = df["total_error_p95_pct"].to_numpy(float)
    ys = ys[np.isfinite(ys) & (ys > 0)]
    if ys.size:
        marks = [v for v in (ys.min(), static_floor_pct, e / 10) if v is not None and np.isfinite(v) and v > 0]
        ax.set_ylim(min(marks) / 1.5, ys.max() * 2)
    ax.set_xlabel("settling time (5 % band, run without noise, median over runs), ms")
    ax.set_ylabel("total error: p95 of worst-axis $|x - w| / |w|$, %")
    ax.set_title(fit_title(title, fig, 9, 0.8), fontsize=9)
    ax.grid(alpha=0.3, which="both")
    legend_below(fig, ax, ncol=2, own=own)
    # the point labels last, once the layout (title, labels, legend) has fixed where the points are drawn;
    # the labels of every family avoid each other
    placed: list[Any] = []
    every = np.column_stack([1e3 * df["settling_time_s"].to_numpy(float), df["total_error_p95_pct"].to_numpy(float)])
    for k, args in enumerate(pending):  # one layout for every family's labels
        annotate_points(ax, *args[:3], color=args[3], placed=placed, others=every, draw=k == 0)
    return fig


def plot_noise_pareto(front: Any, title: str = "") -> Any:
    """The transient+noise designs over noise_weight: J against the estimate's noise RMS (left) and
    against the budget's static error RMS (right); each point labelled by its noise_weight."""
    need = {"noise_weight", "J", "noise_rms_rad_s", "static_rms_rad_s", "success"}
    if not need <= set(getattr(front, "columns", ())):
        raise InvalidParameterError(f"front must be a noise_pareto table with columns {sorted(need)}")
    g = front[front["success"].astype(bool)]
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.8), layout="constrained")
    for ax, col, lab in ((axes[0], "noise_rms_rad_s", "noise RMS of the estimate (exact, Lyapunov), rad/s"),
                         (axes[1], "static_rms_rad_s", "static error RMS left by the budget (first order), rad/s")):
        ax.set_xscale("log")
        plain_log_ticks(ax.xaxis)
        ax.plot(g[col], g["J"], "o-", color="tab:blue")
        ax.margins(x=0.15, y=0.12)
        ax.set_xlabel(lab)
        ax.set_ylabel(r"$J$ = tr $P$ ($\tau$ units)")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_title("transient J against noise (labels: noise_weight)", fontsize=9)
    axes[1].set_title("the same designs: their static error", fontsize=9)
    fig.suptitle(fit_title(title, fig), fontsize=9)
    for k, (ax, col) in enumerate(zip(axes, ("noise_rms_rad_s", "static_rms_rad_s"))):  # on the final layout
        annotate_points(ax, g[col], g["J"], [f"w={v:g}" for v in g["noise_weight"]], draw=k == 0)
    return fig


def plot_kalman_orientation(table: Any, title: str = "") -> Any:
    """Over gyro 3's orientations, against sigma_min(N_in): the steady Kalman filter's rate error and the
    compensated estimator's noise (left, where (2) is stable), and the budget's static error (right).
    Named orientations are starred and labelled."""
    need = {"name", "kalman_rate_rms_rad_s", "compensated_noise_rms_rad_s", "static_rms_rad_s", "sigma_min_input"}
    if not need <= set(getattr(table, "columns", ())):
        raise InvalidParameterError(f"table must be a kalman_orientation_study table with columns {sorted(need)}")
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 5.4), layout="constrained")
    d = table[table["name"] == ""]
    nm = table[table["name"] != ""]
    axes[0].scatter(d["sigma_min_input"], d["kalman_rate_rms_rad_s"], s=10, alpha=0.6, color=_COLORS[Kalman.name],
                    label="Kalman filter: steady rate error RMS")
    axes[0].scatter(d["sigma_min_input"], d["compensated_noise_rms_rad_s"], s=10, alpha=0.6,
                    color=_COLORS[Compensated.name], label="compensated (2): noise RMS (where (2) is stable)")
    axes[1].scatter(d["sigma_min_input"], d["static_rms_rad_s"], s=10, alpha=0.6, label="random gyro-3 orientations")
    named: dict[Any, list[tuple[float, float, str]]] = {axes[0]: [], axes[1]: []}
    for _, r in nm.iterrows():
        for ax, y in ((axes[0], r["kalman_rate_rms_rad_s"]), (axes[0], r["compensated_noise_rms_rad_s"]),
                      (axes[1], r["static_rms_rad_s"])):
            if np.isfinite(y):
                named[ax].append((float(r["sigma_min_input"]), float(y), str(r["name"])))
    for ax, pts in named.items():
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "k*", ms=9, ls="", label="named orientations (labelled)")
    axes[0].set_ylabel("RMS of the estimate's error per axis, rad/s")
    axes[0].set_title("the optimal filter hardly depends on the orientation", fontsize=9)
    axes[1].set_ylabel("static error RMS left by the budget (first order), rad/s")
    axes[1].set_title("what the orientation still sets: the static error", fontsize=9)
    for ax in axes:
        ax.set_yscale("log")
        ax.set_xlabel(r"$\sigma_{\min}(N_{\mathrm{in}})$ of the input axes (dimensionless)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), frameon=False)
    fig.suptitle(fit_title(title, fig), fontsize=9)
    # the names last, once the layout is fixed, each beside its star and clear of the scattered points
    cloud = {axes[0]: d[["sigma_min_input", "kalman_rate_rms_rad_s"]].to_numpy(float),
             axes[1]: d[["sigma_min_input", "static_rms_rad_s"]].to_numpy(float)}
    cloud[axes[0]] = np.vstack([cloud[axes[0]], d[["sigma_min_input", "compensated_noise_rms_rad_s"]].to_numpy(float)])
    for k, (ax, pts) in enumerate(named.items()):  # one layout for both panels' names
        if pts:
            annotate_points(ax, [p[0] for p in pts], [p[1] for p in pts], [p[2] for p in pts], min_px=0.0,
                            others=cloud[ax], draw=k == 0 or not named[axes[0]])
    return fig


def plot_responses(resp: Any, title: str = "", window_s: float | None = None) -> Any:
    """Every estimator's output (with the sensor noise) on each body axis over one run, with the true rate.

    Parameters
    ----------
    resp : dict
        :func:`gyroblock.robustness.estimator_comparison.estimator_responses`.
    title : str
    window_s : float, optional
        Show only ``t <= window_s`` (the transient).

    Returns
    -------
    Figure
        Three panels (body axes), rate in % of the step's final value; an estimate within
        :data:`COINCIDENT_PCT` % of the step of an earlier one on every axis says so in the legend
        (the two curves are drawn over each other).
    """
    if not isinstance(resp, dict) or not {"t", "w", "estimates"} <= set(resp):
        raise InvalidParameterError("resp must be the dict of estimator_responses (keys t, w, estimates)")
    t = np.asarray(resp["t"], float)
    w = np.asarray(resp["w"], float)
    keep = t <= window_s if window_s else np.ones(t.size, bool)
    fig, axes = plt.subplots(3, 1, figsize=(9.0, 8.0), sharex=True, layout="constrained")
    pct = {lab: np.asarray(d["noisy"], float)[keep] / w[-1] * 100 for lab, d in resp["estimates"].items()}
    for j, ax in enumerate(axes):
        ax.plot(1e3 * t[keep], w[keep, j] / w[-1, j] * 100, "k-", lw=1.4, label="true rate w")
        for k, (lab, y) in enumerate(pct.items()):
            ax.plot(1e3 * t[keep], y[:, j], lw=0.8, color=_COLORS.get(lab.split(" ")[0], f"C{k}"), alpha=0.85,
                    label=_coincident_label(lab, pct))
        ax.set_ylabel(f"axis {j + 1}: $x_{j + 1} / w_{{{j + 1},\\mathrm{{final}}}}$ (%)")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t (ms)")
    legend_below(fig, axes[-1], ncol=3)
    fig.suptitle(fit_title(title, fig), fontsize=9)
    return fig


#: two estimates closer than this on every axis and sample (% of the step) are drawn over each other: said so
COINCIDENT_PCT = 2.0


def _coincident_label(lab: str, pct: dict[str, np.ndarray]) -> str:
    """``lab``, or ``lab (within d % of the step of <earlier label>: drawn over it)`` when its curves
    (``pct[lab]``: (n, 3), % of the step) lie within :data:`COINCIDENT_PCT` of an earlier one's on every axis."""
    for other, y in pct.items():
        if other == lab:
            return lab
        d = float(np.max(np.abs(pct[lab] - y))) if y.size else 0.0
        if d < COINCIDENT_PCT:
            return f"{lab} (within {d:.2g} % of the step of {other}: drawn over it)"
    return lab


def plot_frontier(frontier: Any, title: str = "") -> Any:
    """The estimator front of a block (:func:`gyroblock.estimator_frontier`): every point as in
    :func:`plot_tradeoff`, the front drawn through its points, the block's static floor as the limit.

    Parameters
    ----------
    frontier : EstimatorFrontier
    title : str
    """
    if not hasattr(frontier, "table") or not hasattr(frontier, "floor_pct"):
        raise InvalidParameterError(f"frontier must be an EstimatorFrontier (gb.estimator_frontier), got {frontier!r}")
    df = frontier.table()
    df["gyro_settling_time_s"] = frontier.gyro_settling_time_s
    fig = plot_tradeoff(df, title=title, static_floor_pct=frontier.floor_pct)
    ax = fig.axes[0]
    front = df[df["front"]].sort_values("settling_time_s")
    ax.plot(1e3 * front["settling_time_s"].to_numpy(float), front["total_error_p95_pct"].to_numpy(float), "-",
            color="black", lw=2.2, alpha=0.45, zorder=0, label=f"the front ({len(front)} points)")
    ax.axhline(frontier.floor_pct, color="tab:orange", lw=1.4, label=f"the limit: static floor {frontier.floor_pct:.4g} %")
    for old in list(fig.legends):  # plot_tradeoff's legend, drawn again with the front and the limit
        old.remove()
    legend_below(fig, ax, ncol=2)
    return fig


# --------------------------------------------------------------------------------------------
# the recommended configuration's response (gyroblock.recommend)


#: the axes' subscripts, as text (mathtext costs a parse per label and per dpi: the figure is drawn three times)
_SUB = ("₁", "₂", "₃")
#: the body axes' colours in :func:`plot_recommended_response`
_AXIS_COLORS = ("tab:blue", "tab:green", "tab:red")


def _recommended_title(rec: Any, budget: Any, run: int) -> str:
    """The title of :func:`plot_recommended_response`: the design, the estimator, its tuning, the budget, the runs."""
    e = rec.estimator
    field = type(e).tuning_field
    unit = tuning_unit(e.tuning_name)
    unit = UNIT_CELLS[unit][1] if unit in UNIT_CELLS else unit  # as the Markdown tables write it (no mathtext)
    tuning = f"tuning {field.split('_')[0]} = {e.tuning:.3g} {unit}" if field else "no tuning"
    return (f"Recommended block at θ²₁ = {rec.theta21_deg:g} deg: gyro 3 at θ³ = {angles_text(rec.theta3_deg)} "
            f"(physical convention; {rec.mounting_verdict}, mounting margin {rec.mounting_margin_deg:.3g} deg), read by "
            f"{e.name} ({tuning}); run {run} of the {rec.runs} it was chosen on, with sensor noise; "
            f"{budget_caption(budget)}")


def plot_recommended_response(rec: Any, resp: Any, budget: Any, run: int = 0) -> Any:
    """The recommended configuration's step response: estimate against the true rate on each body axis.

    Left, each axis' estimate x_j (with sensor noise) and the true rate w_j in % of w_j's final
    value, the 5 % band, the estimator's settling time (median over the runs of the clean runs'
    worst axis, the recommendation's ``settling_time_s``) and the gyros' own. Right, the steady
    window (the last :data:`~gyroblock.robustness.trials.STEADY_FRACTION` of the span, where the
    total error is measured): each axis' ``(x_j - w_j) / |w_j|`` in %, the band of the p95 total
    error (pooled over the runs, the samples and the worst axis) and the block's first-order static
    floor, which no estimator with the nominal model goes below.

    Parameters
    ----------
    rec : Recommendation
        :func:`gyroblock.recommend` with an estimator (a mountable block).
    resp : dict
        :func:`~gyroblock.robustness.estimator_comparison.estimator_responses` of the recommended block
        with ``estimators=[rec.estimator]`` (``t`` (n,) s, ``w`` (n, 3) rad/s, ``estimates``).
    budget : ErrorBudget
        The budget of both (named in the title).
    run : int
        The run ``resp`` is (named in the title).

    Returns
    -------
    Figure
        Two panels; the title names the design, the estimator, its tuning, the budget and the runs.
    """
    if getattr(rec, "estimator", None) is None or not hasattr(rec, "total_error_p95_pct"):
        raise InvalidParameterError(f"rec must be a gb.recommend result with an estimator (a mountable block), "
                                    f"got {rec!r}")
    if not isinstance(resp, dict) or not {"t", "w", "estimates"} <= set(resp) or rec.estimator.label not in resp["estimates"]:
        raise InvalidParameterError(f"resp must be estimator_responses of the recommended block with estimators="
                                    f"[rec.estimator] (keys t, w, estimates holding {rec.estimator.label!r})")
    t, w = np.asarray(resp["t"], float), np.asarray(resp["w"], float)
    x = np.asarray(resp["estimates"][rec.estimator.label]["noisy"], float)
    steady = t >= t[-1] - STEADY_FRACTION * (t[-1] - t[0])
    fig, (left, right) = plt.subplots(1, 2, figsize=(11.0, 5.6), layout="constrained",
                                      gridspec_kw={"width_ratios": (1.5, 1.0)})
    left.axhspan(95.0, 105.0, color="0.85", alpha=0.6, lw=0, label="5 % band")
    for j, c in enumerate(_AXIS_COLORS):
        wf = w[-1, j]
        left.plot(1e3 * t, w[:, j] / wf * 100, "k-", lw=1.4, label="true rate w (each axis)" if j == 0 else None)
        left.plot(1e3 * t, x[:, j] / wf * 100, lw=0.9, color=c, label=f"axis {j + 1}: estimate x{_SUB[j]}")
        right.plot(1e3 * t[steady], (x[steady, j] - w[steady, j]) / np.abs(w[steady, j]) * 100, lw=0.9, color=c,
                   label=f"axis {j + 1}: x{_SUB[j]} − w{_SUB[j]} of this run")
    left.axvline(1e3 * rec.settling_time_s, color="tab:purple", ls="--", lw=1.0,
                 label=f"its settling time {1e3 * rec.settling_time_s:.3g} ms (median of {rec.runs} runs)")
    left.axvline(1e3 * rec.gyro_settling_time_s, color="0.4", ls=":", lw=1.0,
                 label=f"the gyros' settling time {1e3 * rec.gyro_settling_time_s:.3g} ms")
    slow = max(v for v in (rec.settling_time_s, rec.gyro_settling_time_s, 0.0) if np.isfinite(v))
    left.set_xlim(0.0, 1e3 * min(t[-1], 2.0 * slow) if slow > 0 else 1e3 * t[-1])  # the transient
    left.set_ylabel("estimate and true rate, % of the axis' final rate")
    left.set_title(f"the step: {rec.estimator.label}", fontsize=9)
    p95, floor = rec.total_error_p95_pct, rec.floor_pct
    right.axhspan(-p95, p95, color="tab:purple", alpha=0.12, lw=0,
                  label=f"p95 total error ±{p95:.3g} % (worst axis, {rec.runs} runs)")
    for s in (-1, 1):
        right.axhline(s * floor, color="tab:orange", lw=1.2,
                      label=f"the block's static floor ±{floor:.3g} % (first order)" if s > 0 else None)
    err = np.abs(x[steady] - w[steady]) / np.abs(w[steady]) * 100
    lim = 1.5 * max(p95, floor, float(np.nanmax(err)) if err.size else 0.0)
    right.set_ylim(-lim, lim)
    right.set_ylabel("(x − w) / |w| per axis (%)")
    right.set_title("the steady window: the last quarter of the span", fontsize=9)
    for ax in (left, right):
        ax.set_xlabel("t since the step (ms)")
        ax.grid(alpha=0.3)
    h0, l0 = left.get_legend_handles_labels()
    h1, l1 = right.get_legend_handles_labels()
    legend_below(fig, left, ncol=2, handles=h0 + h1[3:], labels=l0 + l1[3:])
    fig.suptitle(fit_title(_recommended_title(rec, budget, run), fig, 9, 0.95), fontsize=9)
    return fig
