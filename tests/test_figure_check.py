"""Tests of gyroblock.reports.figure_check: each fault of a hand-made bad figure is found, a clean figure
passes; then every figure function of the package, drawn on small inputs at its saved size and dpi, passes."""

from __future__ import annotations

import warnings

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from gyroblock.reports.figure_check import figure_problems, plain_math
from gyroblock.reports.figures import DEFAULT_DPI


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def _clean(**kw):
    """A figure that passes: a descriptive title, labels with units, the legend outside the data."""
    fig, ax = plt.subplots(figsize=(6, 4))
    t = np.linspace(0, 10, 200)
    ax.plot(t, np.sin(t), label=r"$\sin t$")
    ax.set_ylim(-1.2, 3.0)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"$y$ (rad)")
    ax.set_title(r"a clean figure: $\sin t$ over ten seconds")
    ax.legend(loc="upper right")
    fig.tight_layout()
    return fig, ax


def _kinds(fig):
    return {p.split(":")[0] for p in figure_problems(fig, DEFAULT_DPI)}


def test_a_clean_figure_passes():
    fig, _ = _clean()
    assert figure_problems(fig, DEFAULT_DPI) == []


def test_a_text_outside_the_canvas_is_found():
    fig, ax = _clean()
    ax.set_title(r"a title far too long for the canvas: $\sin t$ " + "and more words " * 12)
    assert "outside" in _kinds(fig)
    fig, ax = _clean()
    ax.annotate("cut off", (10, 0), xytext=(400, 0), textcoords="offset points")
    assert "outside" in _kinds(fig)


def test_overlapping_texts_are_found():
    fig, ax = _clean()
    ax.annotate("w = 0", (5, 2.0))
    ax.annotate("w = 1e-05", (5.1, 2.02))
    probs = figure_problems(fig, DEFAULT_DPI)
    assert any(p.startswith("overlap") and "w = 0" in p and "w = 1e-05" in p for p in probs)
    fig, ax = _clean()  # colliding tick labels
    ax.set_xticks(np.linspace(0, 10, 60))
    assert "overlap" in _kinds(fig)


def test_a_legend_over_the_data_is_found():
    fig, ax = _clean()
    ax.set_ylim(-1.2, 1.2)  # the legend's corner now holds the sine's crest
    ax.legend(loc="upper left")
    assert "legend over data" in _kinds(fig)
    fig, ax = plt.subplots(figsize=(5, 3.5))  # a bar under the legend
    ax.bar([0, 1, 2], [1.0, 2.0, 3.0], label="bars")
    ax.set_title("three bars of growing height (hand-made)")
    ax.set_ylabel("height (m)")
    ax.legend(loc="upper right")
    fig.tight_layout()
    assert "legend over data" in _kinds(fig)
    fig, ax = plt.subplots(figsize=(5, 3.5))  # scatter points under the legend
    ax.scatter(np.linspace(0, 1, 30), np.linspace(1, 0, 30), label="points")
    ax.set(title="scatter points on a falling diagonal", xlabel="x (m)", ylabel="y (m)")
    ax.legend(loc="upper left")
    fig.tight_layout()
    assert "legend over data" in _kinds(fig)


def test_repr_text_is_found():
    fig, ax = _clean()
    ax.set_title(f"slope {np.float64(283.51)!r} of the static error against misalignment")
    assert "repr" in _kinds(fig)


def test_a_missing_or_bare_title_is_found():
    fig, ax = _clean()
    ax.set_title("")
    assert "title" in _kinds(fig)
    fig, ax = _clean()
    ax.set_title("sweep")
    assert "title" in _kinds(fig)


def test_labels_without_units_are_found():
    fig, ax = _clean()
    ax.set_ylabel("angle")
    assert "units" in _kinds(fig)
    fig, ax = _clean()
    ax.set_xlabel("")
    assert "units" in _kinds(fig)
    fig, ax = _clean()  # a twin axis counts too; "dimensionless" and ", ms" are units
    ax.twinx().set_ylabel("ratio")
    assert "units" in _kinds(fig)
    fig, ax = _clean()
    ax.twinx().set_ylabel("ratio, dimensionless")
    ax.set_xlabel("time, ms")
    fig.tight_layout()
    assert figure_problems(fig, DEFAULT_DPI) == []


def test_category_axes_and_shared_axes_need_no_label():
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(5, 5))
    a1.bar([0, 1], [1.0, 2.0])
    a1.set_xticks([0, 1], ["gyro 1", "gyro 2"])
    a1.set(title="two bars for two gyros (hand-made)", ylabel="error (%)", ylim=(0, 4))
    a2.plot([0, 1], [1, 2])
    a2.set(ylabel="error (%)", xticks=[0, 1], xticklabels=["gyro 1", "gyro 2"])
    fig.tight_layout()
    assert figure_problems(fig, DEFAULT_DPI) == []


def test_mixed_math_typesetting_is_found():
    assert plain_math(r"$\sigma_{min}(M)$ and sigma_min(N_in)") == ["sigma_m", "N_i"]
    assert plain_math("weight on ||M^-1||_F^2") and plain_math("theta21 = 40 deg") and plain_math("J, tau units")
    assert plain_math(r"$\theta^2_1$ (deg), closed_form_design, noise weight w") == []
    fig, ax = _clean()
    ax.set_xlabel("sigma_min(M) (-)")
    assert "math" in _kinds(fig)
    fig, ax = _clean()
    ax.set_title(r"gyro 3 at theta21 = 40 deg: $\sin t$")
    assert "math" in _kinds(fig)


def test_the_check_runs_at_the_dpi_asked_and_restores_the_figure():
    fig, ax = _clean()
    ax.set_xticks(np.linspace(0, 10, 11))  # fits at 72 dpi and 150 dpi alike: sizes scale with dpi
    dpi = fig.get_dpi()
    assert figure_problems(fig, 72) == figure_problems(fig, 150) == []
    assert fig.get_dpi() == dpi


# --------------------------------------------------------------------------------------------
# every figure the package draws, on small inputs, at the size and dpi save_figure writes


@pytest.fixture(scope="module")
def step():
    from gyroblock import experiments as exp
    from gyroblock.paper_method import closed_form_design

    return exp.simulate_step(40.0, design=closed_form_design, n_points=1001)


def _sweep_frame():
    """A sweep over theta^2_1 with a gap near 180 deg, a spike, a 360 -> 0 wrap, a branch change and
    ill-conditioned designs beside the gap."""
    import pandas as pd

    th = np.array([t for t in np.arange(2.0, 360.0, 4.0) if abs(t - 180.0) > 20])
    n = th.size
    rng = np.random.default_rng(0)
    os_ = 40 + 30 * np.cos(np.radians(th)) ** 2
    spike = np.where(np.abs(th - 158) < 3, 1750.0, os_)
    return pd.DataFrame({
        "theta21_deg": th, "overshoot_1_pct": os_, "overshoot_2_pct": os_ * 0.8, "overshoot_3_pct": spike,
        "overshoot_mean_pct": (2 * os_ + spike) / 3, "overshoot_best_pct": os_ * 0.2, "overshoot_worst_pct": os_ * 1.6,
        "overshoot_rms_pct": os_ * 0.9, "J": 3 + th / 100, "J_lqr": 2.9 + th / 100, "success": np.ones(n, bool),
        "realizable": (th < 47) | (th > 313), "theta3_1_deg": np.mod(300 + th, 360.0),
        "theta3_2_deg": 20 + 10 * np.sin(np.radians(th)),
        "theta3_3_deg": np.mod(190 + 2 * th, 360.0) + rng.normal(0, 0.1, n),
        "branch": (th > 200).astype(int), "ill_conditioned": np.abs(th - 180.0) < 40})


def gb_budget():
    from gyroblock import ErrorBudget

    return ErrorBudget.reference()


def _recommendation(estimator):
    """gb.recommend's row at 180 deg (no design) filled in with hand-made numbers of a recommended block."""
    import dataclasses

    from gyroblock import recommend

    return dataclasses.replace(recommend(180.0, runs=1), theta21_deg=40.0, theta3_deg=(283.51, 23.91, 190.13),
                               mountable=True, mounting_margin_deg=16.9, mounting_verdict="mountable", estimator=estimator,
                               settling_time_s=0.0202, overshoot_pct=9.3, total_error_p95_pct=0.266, floor_pct=0.2731,
                               classic_total_error_p95_pct=1.249, gyro_settling_time_s=0.0349, settling_target_s=0.0349,
                               meets_target=True, runs=1000)


def _figures(step):
    import pandas as pd

    from gyroblock.reports import estimation_figures as ef
    from gyroblock.reports import figures as f
    from gyroblock.reports import model_figures as mf
    from gyroblock.reports import redundancy_figures as xf
    from gyroblock.reports import robustness_figures as rf
    from gyroblock.redundancy.gyros import StepN

    sw = _sweep_frame()
    cond = pd.DataFrame({"constrained": True, "success": True, "min_singular_value": [0.1, 0.2, 0.3, 0.4],
                         "J": [3.0, 4.0, 6.0, 11.0], "sigma_min_output": [0.1, 0.2, 0.3, 0.4],
                         "sigma_min_input": [0.12, 0.22, 0.31, 0.45]})
    rows = [("classic", 0.0, 0.030, 1.24), ("classic-static", 0.0, 0.031, 0.3), ("compensated", 0.0, 0.007, 10.9)]
    rows += [("compensated+filter", hz, ts, e) for hz, ts, e in ((500, 0.0078, 3.0), (200, 0.0081, 1.2),
                                                                  (100, 0.0085, 0.54), (20, 0.040, 0.28))]
    rows += [("kalman", q, ts, e) for q, ts, e in ((1.0, 0.008, 14.0), (1e-4, 0.011, 0.6), (1e-6, 0.020, 0.15))]
    trade = pd.DataFrame(rows, columns=["estimator", "tuning", "settling_time_s", "total_error_p95_pct"])
    trade["gyro_settling_time_s"] = 0.0349
    front = pd.DataFrame({"noise_weight": [0.0, 1e-5, 1e-3, 0.1], "J": [3.0, 3.0001, 3.5, 6.0],
                          "noise_rms_rad_s": [1e-3, 0.99e-3, 5e-4, 1e-4], "static_rms_rad_s": [1e-4, 1e-4, 9e-5, 8e-5],
                          "success": True})
    kal = pd.DataFrame({"name": ["", "", "", "J-optimal"], "kalman_rate_rms_rad_s": [1e-5, 1.1e-5, 1.2e-5, 1.05e-5],
                        "compensated_noise_rms_rad_s": [1e-3, 2e-3, np.nan, 1.5e-3],
                        "static_rms_rad_s": [1e-4, 3e-4, 2e-4, 1.2e-4], "sigma_min_input": [0.2, 0.4, 0.6, 0.5]})
    mc = pd.DataFrame({"candidate": np.repeat(["J-optimal", "paper"], 8), "sigma_mean_pct": np.linspace(10, 60, 16),
                       "noise_amplification": np.geomspace(10, 400, 16),
                       **{f"static_error_pct_{j}": np.linspace(-0.1, 0.1, 16) * j for j in (1, 2, 3)},
                       **{f"classic_body_error_pct_{j}": np.linspace(-1, 1, 16) * j for j in (1, 2, 3)}})
    pareto = pd.DataFrame({"kind": ["min_singular_value"] * 3 + ["penalty"] * 2, "value": [0.1, 0.2, 0.3, 0.01, 0.1],
                           "success": True, "noise_amplification": [300.0, 200.0, 120.0, 250.0, 150.0],
                           "J": [3.0, 4.0, 6.0, 3.2, 3.9], "pareto": [True, True, True, False, False]})
    t = np.linspace(0, 0.06, 200)
    w = np.full((t.size, 3), 0.10472)
    resp = {"t": t, "w": w, "estimates": {  # classic and classic-static coincide here: the legend says so
        lab: {"noisy": w * (1 - np.exp(-t / tau))[:, None]}
        for lab, tau in (("classic", 0.008), ("classic-static", 0.008), ("compensated", 0.002),
                         ("compensated+filter 100 Hz", 0.003), ("kalman q=1e-06", 0.005))}}
    from gyroblock.estimation import make_estimator
    from gyroblock.robustness.estimator_front import EstimatorFrontier, FrontierPoint, pareto_mask

    on_front = pareto_mask(trade.settling_time_s.to_numpy(), trade.total_error_p95_pct.to_numpy())
    frontier = EstimatorFrontier(
        points=tuple(FrontierPoint(make_estimator(r.estimator, None if r.tuning == 0 else r.tuning), r.settling_time_s,
                                   r.total_error_p95_pct, 1.0, 0.1, 1e-5, front=bool(f))
                     for r, f in zip(trade.itertuples(), on_front)),
        floor_pct=0.27, classic_total_error_p95_pct=1.24, gyro_settling_time_s=0.0349, angles_deg=(0.0,) * 9,
        budget=gb_budget(), runs=60)
    floors = pd.DataFrame([(n, d, r) for n in (3, 4, 5, 6) for d, r in (("static optimum (tight frame)", (3 / n) ** 0.5),
                                                                         ("floor", 1.05 * (3 / n) ** 0.5),
                                                                         ("transient", 1.4 * (3 / n) ** 0.4))],
                          columns=["n", "design", "floor_ratio_to_3"])
    fdi = pd.DataFrame([(f, s, min(1.0, s / 8), min(1.0, s / 10) if f != "noise-burst" else np.nan)
                        for f in ("q-bias", "stuck-gimbal", "noise-burst") for s in (2.0, 5.0, 10.0, 60.0)],
                       columns=["fault", "size_sigma", "detection_prob", "isolation_prob"])
    rec = _recommendation(make_estimator("kalman-regulated", 2.02e-9))
    rec_resp = {"t": t, "w": w, "estimates": {rec.estimator.label: {"noisy": w * (1 - np.exp(-t / 0.005))[:, None]}}}
    title = ("J-optimal gyro 3 = (np.float64(283.51), 23.91, 190.13) deg at theta21 = 40 deg (physical convention), "
             "misalignment 1 arcmin, parameter spread 0.0003, noise beta 1e-06 rad / Q 1e-06, 2000 Hz, 60 runs")
    return {  # name -> a function drawing it
        "fig2": lambda: f.plot_fig2(sw),
        "fig3": lambda: f.plot_fig3(step),
        "step_response": lambda: f.plot_step_response(step, 0.06),
        "static_errors": lambda: f.plot_static_errors(step),
        "J_landscape": lambda: f.plot_J_landscape(sw),
        "design_angles": lambda: f.plot_design_angles(sw),
        "conditioning": lambda: f.plot_conditioning_tradeoff(cond),
        "distributions": lambda: rf.plot_distributions(mc, title=title),
        "pareto": lambda: rf.plot_pareto(pareto, title=title),
        "misalignment_slope": lambda: rf.plot_misalignment_slope(
            [0.5, 1, 2, 4], np.outer([0.5, 1, 2, 4], [0.13, 0.04, 0.1]),
            np.outer([0.5, 1, 2, 4], [0.134, 0.041, 0.104]), title=title),
        "tradeoff": lambda: ef.plot_tradeoff(trade, title=title, static_floor_pct=0.27),
        "noise_pareto": lambda: ef.plot_noise_pareto(front, title=title),
        "kalman_orientation": lambda: ef.plot_kalman_orientation(kal, title=title),
        "responses": lambda: ef.plot_responses(resp, title=title, window_s=0.06),
        "band_scan": lambda: mf.plot_band_scan(
            {c: pd.DataFrame({"theta21_deg": sw.theta21_deg, "J_lqr": sw.J_lqr * (1 + k),
                              "realizable": sw.realizable ^ bool(k)})
             for k, c in enumerate(("physical", "paper-printed"))}, (140.0, 220.0), (1, 1, 1), 4.0),
        "mounted_gyro": lambda: mf.plot_mounted_gyro([40.0, 0.0, 90.0], "gyro 2 of the paper's placement"),
        "frontier": lambda: ef.plot_frontier(frontier, title=title),
        "floors": lambda: xf.plot_floors(floors, "Static error floor of redundant blocks (reference budget, J <= 100)"),
        "redundant_step": lambda: xf.plot_redundant_step(
            StepN(t=t, x=w * (1 - np.exp(-t / 0.003))[:, None], beta=np.zeros((t.size, 6)), Q=np.zeros((t.size, 6)),
                  w=w[0]), w * (1 - np.exp(-t / 0.02))[:, None], "Step of 6 gyros (floor design): (2) vs classic"),
        "fdi": lambda: xf.plot_fdi(fdi, "Fault detection and isolation, 6 gyros, reference budget, 20 runs per fault"),
        "recommended_response": lambda: ef.plot_recommended_response(rec, rec_resp, gb_budget()),
    }


FIGURES = ("fig2", "fig3", "step_response", "static_errors", "J_landscape", "design_angles", "conditioning",
           "distributions", "pareto", "misalignment_slope", "tradeoff", "noise_pareto", "kalman_orientation",
           "responses", "band_scan", "mounted_gyro", "frontier", "floors", "redundant_step", "fdi",
           "recommended_response")


@pytest.mark.parametrize("name", FIGURES)
def test_every_figure_of_the_package_passes_the_check(step, name):
    draw = _figures(step)
    assert set(draw) == set(FIGURES)
    fig = draw[name]()
    assert figure_problems(fig, DEFAULT_DPI) == []


def test_every_plot_function_is_drawn_above():
    """A figure function added to the package without a case in _figures fails here."""
    import inspect

    from gyroblock.reports import estimation_figures, figures, model_figures, redundancy_figures, robustness_figures

    mods = (figures, robustness_figures, estimation_figures, model_figures, redundancy_figures)
    names = {n for mod in mods for n, f in inspect.getmembers(mod)
             if n.startswith("plot_") and inspect.isfunction(f) and f.__module__ == mod.__name__}
    src = inspect.getsource(_figures)
    assert names and all(f"{n}(" in src for n in names), sorted(n for n in names if f"{n}(" not in src)


def test_a_figure_without_a_renderer_is_refused_by_name():
    from gyroblock.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="fig must be a matplotlib Figure"):
        figure_problems("not a figure")


def test_save_figure_warns_with_the_problems_and_writes_png_and_pdf(tmp_path):
    from gyroblock.reports.figure_check import FigureCheckWarning
    from gyroblock.reports.figures import save_figure

    fig, ax = _clean()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        paths = save_figure(fig, tmp_path / "clean")  # passes: no warning
    assert sorted(p.suffix for p in paths) == [".pdf", ".png"]
    ax.set_ylabel("angle")
    with pytest.warns(FigureCheckWarning, match=r"bad: units: the y label 'angle' names no unit"):
        save_figure(fig, tmp_path / "bad", ("png",))
