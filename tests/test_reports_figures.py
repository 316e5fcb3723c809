"""Tests of gyroblock.plots: the figures draw the data they are given, with units, and save as PNG/PDF."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

import gyroblock as gb
from gyroblock import simulation as sim
from gyroblock.paper_method import closed_form_design
from gyroblock.reports import figures as plots


@pytest.fixture(scope="module")
def step():
    return sim.simulate_step(40.0, design=closed_form_design)


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def test_fig2_draws_the_sweep(tmp_path):
    df = sim.overshoot_sweep([10.0, 20.0, 30.0, 40.0, 120.0], design=closed_form_design, n_points=1001)
    fig = plots.plot_fig2(df)
    ax = fig.axes[0]
    assert "deg" in ax.get_xlabel() and "%" in ax.get_ylabel()
    lines = ax.get_lines()
    assert len(lines) == 4
    order = np.argsort(df["theta21_deg"].to_numpy())
    np.testing.assert_array_equal(lines[3].get_ydata(), df["sigma_mean_pct"].to_numpy()[order])
    assert np.isnan(lines[3].get_ydata()[-1])  # no design at 120 deg: a gap, not a number
    paths = plots.save_figure(fig, tmp_path / "fig2.png")
    assert [p.suffix for p in paths] == [".png", ".pdf"]
    assert all(p.stat().st_size > 1000 for p in paths)
    assert paths[0].read_bytes()[:4] == b"\x89PNG" and paths[1].read_bytes()[:4] == b"%PDF"


def test_fig2_rejects_other_tables():
    with pytest.raises(gb.InvalidParameterError, match="sigma_1_pct"):
        plots.plot_fig2(pd.DataFrame({"a": [1]}))


def test_fig3_two_time_axes(step, tmp_path):
    fig = plots.plot_fig3(step)
    a1, a2 = fig.axes[:2]
    assert a1.get_xlabel() == "t (ms)" and a2.get_xlabel() == "t (ms)"
    assert "rad/s" in a1.get_ylabel() and "rad/s" in a2.get_ylabel()
    # left: x_j over 0..24 ms; right: the gyro over 0..60 ms (the paper's two time axes)
    t1 = a1.get_lines()[0].get_xdata()
    t2 = a2.get_lines()[0].get_xdata()
    assert t1[-1] == pytest.approx(24.0, abs=0.03) and t2[-1] == pytest.approx(60.0, abs=0.03)
    np.testing.assert_array_equal(a1.get_lines()[0].get_ydata(), step.x[: t1.size, 0])
    np.testing.assert_array_equal(a2.get_lines()[0].get_ydata(), step.x_classic[: t2.size, 0])
    plots.save_figure(fig, tmp_path / "sub" / "fig3")
    assert (tmp_path / "sub" / "fig3.png").exists() and (tmp_path / "sub" / "fig3.pdf").exists()
    with pytest.raises(gb.InvalidParameterError, match="gyro"):
        plots.plot_fig3(step, gyro=3)


def test_step_response_and_static_errors(step):
    fig = plots.plot_step_response(step, t_max_s=0.06)
    assert [a.get_ylabel() for a in fig.axes][2] == r"$\beta_i$ (deg)"
    np.testing.assert_allclose(fig.axes[2].get_lines()[0].get_ydata(), np.degrees(step.beta[step.t <= 0.06, 0]))
    fig = plots.plot_static_errors(step)
    ax = fig.axes[0]
    assert ax.get_yscale() == "log" and "%" in ax.get_ylabel()
    heights = [p.get_height() for p in ax.patches]
    np.testing.assert_allclose(heights[3:], np.abs(step.classic_error_pct))
