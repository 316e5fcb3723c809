"""Tests of gyroblock.reports.estimation_figures and the titles of the robustness figures."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from gyroblock.errors import InvalidParameterError
from gyroblock.reports import estimation_figures as ef
from gyroblock.reports import figures
from gyroblock.reports import robustness_figures as rf


def test_tradeoff_figure_draws_every_family_and_the_reference_lines(estimator_table, reference_budget):
    title = "Total error vs settling time, " + ef.budget_caption(reference_budget)
    fig = ef.plot_tradeoff(estimator_table, title=title, static_floor_pct=0.27)
    ax = fig.axes[0]
    labels = [t.get_text() for t in fig.legends[0].get_texts()]  # the legend below the axes
    assert {"classic", "classic-static", "compensated", "compensated+filter", "kalman"} <= set(labels)
    assert any(lab.startswith("gyros' settling time") for lab in labels)
    assert any("static-error floor 0.27 %" in lab for lab in labels)
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log" and ax.get_title().replace("\n", " ") == figures.math_text(title)
    assert "1 arcmin" in title and "2000 Hz" in title
    plt.close(fig)
    with pytest.raises(InvalidParameterError, match="compare_estimators table"):
        ef.plot_tradeoff(pd.DataFrame({"x": [1]}))


def test_noise_pareto_and_kalman_figures_label_their_points():
    front = pd.DataFrame({"noise_weight": [0.0, 1e-3], "J": [12.35, 21.8], "noise_rms_rad_s": [4.2e-3, 3.1e-3],
                          "static_rms_rad_s": [1e-4, 2e-4], "success": [True, True]})
    fig = ef.plot_noise_pareto(front, title="t")
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert texts == ["w=0", "w=0.001"]
    plt.close(fig)
    tab = pd.DataFrame({"name": ["", "", "J-optimal"], "kalman_rate_rms_rad_s": [7e-5, 7.2e-5, 7.5e-5],
                        "compensated_noise_rms_rad_s": [4e-3, np.nan, 4.2e-3], "static_rms_rad_s": [1e-4, 5e-5, 1.1e-4],
                        "sigma_min_input": [0.3, 0.9, 0.29]})
    fig = ef.plot_kalman_orientation(tab, title="t")
    assert [t.get_text() for t in fig.axes[0].texts] == ["J-optimal", "J-optimal"]
    plt.close(fig)


def test_robustness_figures_say_what_noise_amplification_is():
    front = pd.DataFrame({"kind": ["min_singular_value", "penalty"], "value": [0.3, 2.0], "success": [True, True],
                          "J": [20.0, 14.0], "noise_amplification": [200.0, 300.0], "pareto": [True, True]})
    fig = rf.plot_pareto(front, title="J vs noise")
    ax = fig.axes[0]
    assert ax.get_xlabel() == rf.NOISE_AMPLIFICATION_LABEL and "sensors' rate-equivalent noise" in ax.get_xlabel()
    labels = [t.get_text() for t in fig.legends[0].get_texts()]  # the legend below the axes, typeset
    assert any(r"label = bound on $\sigma_{\min}(M)$, $\sigma_{\min}(N_{\mathrm{in}})$" in lab for lab in labels)
    assert any(r"label = weight on $\|M^{-1}\|_F^2$" in lab for lab in labels)
    assert fig.get_suptitle() == "J vs noise"
    plt.close(fig)


def test_frontier_figure_draws_the_front_and_the_limit(j_optimal_40, reference_budget):
    from gyroblock.robustness.estimator_front import estimator_frontier

    f = estimator_frontier(j_optimal_40.block, reference_budget, runs=1, families=["classic", "kalman-regulated"])
    fig = ef.plot_frontier(f, title="front")
    labels = [t.get_text() for t in fig.legends[0].get_texts()]  # the legend below the axes, outside the data
    assert len(fig.legends) == 1 and fig.axes[0].get_legend() is None
    assert f"the front ({len(f.front)} points)" in labels
    assert any(lab.startswith("the limit: static floor") for lab in labels)
    plt.close(fig)
    with pytest.raises(InvalidParameterError, match="EstimatorFrontier"):
        ef.plot_frontier(pd.DataFrame())


def test_the_labels_of_every_family_avoid_each_other():
    # the full run of notebook 07 (1000 runs, J-optimal block at 40 deg): its kalman-regulated labels
    # overlapped the filter's ("100 Hz" over "q=1e-04") when each family was labelled on its own
    from gyroblock.reports.figure_check import figure_problems

    nan = float("nan")
    rows = [("classic", nan, 0.02971, 1.24403), ("classic-static", nan, 0.0301, 0.33777),
            ("compensated", nan, 0.00527, 10.79754)]
    rows += [("compensated+filter", hz, ts, e) for hz, ts, e in (
        (500.0, 0.00347, 3.00358), (200.0, 0.00496, 1.1988), (100.0, 0.00788, 0.54272), (50.0, 0.01474, 0.31605),
        (20.0, 0.03755, 0.28465), (10.0, 0.07625, 5.06646), (5.0, nan, 31.16471))]
    rows += [("kalman", q, ts, e) for q, ts, e in (
        (1.0, 0.00113, 14.35408), (1e-2, 0.00294, 3.21221), (1e-4, 0.00928, 0.57141), (1e-6, 0.02191, 0.28241),
        (1e-8, 0.05509, 0.7988), (1e-10, nan, 88.2714), (1e-12, nan, 24.9023))]
    rows += [("kalman-regulated", q, ts, e) for q, ts, e in (
        (1e-2, 0.00111, 1.41011), (1e-4, 0.00293, 0.40984), (1e-5, 0.00619, 0.29906), (1e-6, 0.00953, 0.26815),
        (1e-7, 0.01459, 0.26144), (1e-8, 0.0223, 0.26083), (1e-9, 0.03329, 0.29351))]
    df = pd.DataFrame(rows, columns=["estimator", "tuning", "settling_time_s", "total_error_p95_pct"])
    df["gyro_settling_time_s"] = 0.03486
    fig = ef.plot_tradeoff(df, title="Total error vs settling time, J-optimal block at 40 deg, reference budget",
                           static_floor_pct=0.2731)
    assert figure_problems(fig, 150) == []
    plt.close(fig)


def test_a_tuned_family_says_what_its_point_labels_are_and_their_unit():
    rows = [("compensated+filter", 100.0, 0.008, 0.54), ("compensated+filter", 20.0, 0.04, 0.28),
            ("kalman", 1e-4, 0.009, 0.57), ("kalman", 1e-6, 0.022, 0.28), ("classic", float("nan"), 0.03, 1.24)]
    df = pd.DataFrame(rows, columns=["estimator", "tuning", "settling_time_s", "total_error_p95_pct"])
    df["gyro_settling_time_s"] = 0.035
    fig = ef.plot_tradeoff(df, title="Total error vs settling time of two tuned families")
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "compensated+filter (labels: cutoff in Hz)" in labels and "classic" in labels
    assert "kalman (labels: q in rad$^2$/s$^3$)" in labels
    assert {t.get_text() for t in fig.axes[0].texts} == {"100 Hz", "20 Hz", "q=1e-04", "q=1e-06"}
    plt.close(fig)


def test_estimates_drawn_over_each_other_say_so():
    """Two estimates within COINCIDENT_PCT of the step on every axis are one curve to the eye: the legend says
    which and by how much; one that differs by more is a curve of its own."""
    t = np.linspace(0.0, 0.05, 101)
    w = np.full((t.size, 3), 0.1)
    rise = (1 - np.exp(-t / 0.008))[:, None]
    resp = {"t": t, "w": w, "estimates": {"classic": {"noisy": w * rise}, "classic-static": {"noisy": w * rise * 1.01},
                                          "kalman q=1e-06": {"noisy": w * (1 - np.exp(-t / 0.004))[:, None]}}}
    fig = ef.plot_responses(resp, title="Step estimates of three estimators, hand-made")
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "classic-static (within 1 % of the step of classic: drawn over it)" in labels
    assert "kalman q=1e-06" in labels and "classic" in labels
    plt.close(fig)


@pytest.fixture(scope="module")
def recommended():
    """A Recommendation with hand-made numbers (gb.recommend's own no-design row, filled in) and a synthetic
    response of its estimator: x = w (1 - exp(-t / 5 ms)) plus a steady offset of 0.1 %."""
    import dataclasses

    import gyroblock as gb
    from gyroblock.estimation import RegulatedKalman

    est = RegulatedKalman(q=2.02e-9)
    rec = dataclasses.replace(gb.recommend(180.0, runs=1), theta21_deg=40.0, theta3_deg=(283.51, 23.91, 190.13),
                              mountable=True, mounting_margin_deg=16.9, mounting_verdict="mountable", estimator=est,
                              settling_time_s=0.0202, overshoot_pct=9.3, total_error_p95_pct=0.266, floor_pct=0.2731,
                              classic_total_error_p95_pct=1.249, gyro_settling_time_s=0.0349, settling_target_s=0.0349,
                              meets_target=True, runs=50)
    t = np.linspace(0.0, 0.1, 201)
    w = np.full((t.size, 3), 0.10472)
    x = w * (1 - np.exp(-t / 0.005))[:, None] * 1.001
    return rec, {"t": t, "w": w, "estimates": {est.label: {"noisy": x, "clean": x}}}


def test_the_recommended_response_marks_settling_band_and_floor(recommended):
    import gyroblock as gb

    rec, resp = recommended
    fig = ef.plot_recommended_response(rec, resp, gb.ErrorBudget.reference())
    title = fig.get_suptitle().replace("\n", " ")
    for part in ("θ²₁ = 40 deg", "θ³ = (283.51, 23.91, 190.13) deg", "kalman-regulated (tuning q = 2.02e-09 rad²/s³)",
                 "run 0 of the 50", "1 arcmin", "2000 Hz"):
        assert part in title, part
    left, right = fig.axes[0], fig.axes[1]
    vlines = [ln.get_xdata()[0] for ln in left.get_lines() if ln.get_linestyle() == "--"]
    assert vlines == pytest.approx([20.2])  # the settling time, ms
    floor = sorted(ln.get_ydata()[0] for ln in right.get_lines() if ln.get_color() == "tab:orange")
    assert floor == pytest.approx([-0.2731, 0.2731])
    band = [p.get_extents() for p in right.patches]  # the p95 band, +-0.266 % in data units
    lo, hi = right.transData.inverted().transform([[0, band[0].y0], [0, band[0].y1]])[:, 1]
    assert (lo, hi) == pytest.approx((-0.266, 0.266), abs=1e-9)
    err = right.get_lines()[0].get_ydata()  # (x - w) / |w| in the steady window: 0.1 % once settled
    np.testing.assert_allclose(err, 0.1, atol=1e-3)
    plt.close(fig)
    with pytest.raises(InvalidParameterError, match="with an estimator"):
        ef.plot_recommended_response(gb.recommend(180.0, runs=1), resp, gb.ErrorBudget.reference())
    with pytest.raises(InvalidParameterError, match="estimator_responses of the recommended block"):
        ef.plot_recommended_response(rec, {"t": resp["t"], "w": resp["w"], "estimates": {}}, gb.ErrorBudget.reference())
