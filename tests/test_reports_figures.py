"""Tests of gyroblock.reports.figures: the figures draw the data they are given, with units, titles that
state the design and the run, lines that break where no design exists; PNG/PDF files."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

import gyroblock as gb
from gyroblock import experiments as exp
from gyroblock import simulation as sim
from gyroblock.paper_method import closed_form_design
from gyroblock.reports import figures as plots


@pytest.fixture(scope="module")
def step():
    return exp.simulate_step(40.0, design=closed_form_design, n_points=2001)


@pytest.fixture(scope="module")
def sweep():
    return exp.overshoot_sweep([-20.0, -10.0, 10.0, 20.0, 120.0], design=closed_form_design, n_points=501)


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def test_with_gaps_breaks_lines_where_points_are_missing():
    th, y = plots.with_gaps(np.array([30.0, 10.0, 20.0, 60.0, 70.0]), np.array([3.0, 1.0, 2.0, 6.0, 7.0]))
    np.testing.assert_array_equal(th, [10, 20, 30, 45, 60, 70])
    assert np.isnan(y[3]) and np.array_equal(y[[0, 1, 2, 4, 5]], [1, 2, 3, 6, 7])
    th, y = plots.with_gaps(np.arange(5.0), np.arange(5.0))  # a full grid: nothing inserted
    assert th.size == 5 and not np.isnan(y).any()


def test_fig2_draws_the_sweep_with_its_band_and_both_axes(sweep, tmp_path):
    fig = plots.plot_fig2(sweep)
    ax = fig.axes[0]
    assert "deg" in ax.get_xlabel() and "physical" in ax.get_xlabel() and "%" in ax.get_ylabel()
    mean = next(ln for ln in ax.get_lines() if "mean" in ln.get_label())
    x, y = mean.get_xdata(), mean.get_ydata()
    # the row without a design (120 deg) and the skipped 0 deg are gaps (NaN), not straight lines
    assert np.isnan(y[np.argmin(np.abs(x - 0.0))]) and np.isnan(y[x > 100]).all()
    ok = sweep[sweep.outcome == "converged"]
    np.testing.assert_array_equal(y[np.isin(x, ok.theta21_deg)], ok.overshoot_mean_pct.to_numpy())
    assert len(ax.collections) == 1  # the best..worst band over the 26 directions
    band = ax.collections[0].get_paths()[0].vertices[:, 1]
    assert np.nanmax(band) == pytest.approx(np.nanmax(ok.overshoot_worst_pct))
    # the paper-printed axis on top: theta + 180 deg, printed modulo 360
    top = ax.child_axes[0]
    assert "paper-printed" in top.get_xlabel()
    assert top.xaxis.get_major_formatter()(400.0, 0) == "40"  # physical 220 deg is paper-printed 40 deg
    assert "closed_form_design" in ax.get_title() and "0.10472 rad/s" in ax.get_title()
    paths = plots.save_figure(fig, tmp_path / "fig2.png", ("png",), dpi=50)
    assert [p.suffix for p in paths] == [".png"] and paths[0].read_bytes()[:4] == b"\x89PNG"


def test_fig2_accepts_the_older_sigma_names_and_rejects_other_tables(sweep):
    old = sweep.rename(columns={f"overshoot_{j}_pct": f"sigma_{j}_pct" for j in (1, 2, 3)})
    old = old.rename(columns={"overshoot_mean_pct": "sigma_mean_pct"})
    plots.plot_fig2(old, paper_axis=False)
    with pytest.raises(gb.InvalidParameterError, match="overshoot_1_pct"):
        plots.plot_fig2(pd.DataFrame({"a": [1]}))


def test_fig3_two_time_axes_and_one_line_for_equal_true_rates(step, tmp_path):
    fig = plots.plot_fig3(step)
    a1, a2 = fig.axes[:2]
    assert a1.get_xlabel() == "t (ms)" and "rad/s" in a1.get_ylabel() and "rad/s" in a2.get_ylabel()
    t1 = a1.get_lines()[0].get_xdata()
    t2 = a2.get_lines()[0].get_xdata()
    assert t1[-1] == pytest.approx(24.0, abs=0.06) and t2[-1] == pytest.approx(60.0, abs=0.06)
    np.testing.assert_array_equal(a1.get_lines()[0].get_ydata(), step.x[: t1.size, 0])
    np.testing.assert_array_equal(a2.get_lines()[0].get_ydata(), step.x_classic[: t2.size, 0])
    dotted = [ln for ln in a1.get_lines() if ln.get_linestyle() == ":"]
    assert len(dotted) == 1 and "all equal" in dotted[0].get_label()  # w_1 = w_2 = w_3: one line, not three
    title = fig.texts[0].get_text()
    assert plots.math_text(sim.describe_orientation(step.orientation)) in title and "rtol" in title
    with pytest.raises(gb.InvalidParameterError, match="gyro"):
        plots.plot_fig3(step, gyro=3)


def test_step_response_labels_projections_as_projections(step):
    fig = plots.plot_step_response(step, t_max_s=0.06)
    assert [a.get_ylabel() for a in fig.axes][2] == r"$\beta_i$ (deg)"
    assert "input axis" in fig.axes[1].get_title() and "true rates" not in fig.axes[1].get_title()
    labels = [ln.get_label() for ln in fig.axes[1].get_lines()]
    assert any(r"\cdot \omega" in lab for lab in labels)
    np.testing.assert_allclose(fig.axes[2].get_lines()[0].get_ydata(), np.degrees(step.beta[step.t <= 0.06, 0]))
    fig = plots.plot_static_errors(step)
    ax = fig.axes[0]
    assert ax.get_yscale() == "log" and "%" in ax.get_ylabel() and '$\\theta^{2}_{1}$ = 40' in ax.get_title()
    np.testing.assert_allclose([p.get_height() for p in ax.patches][3:], np.abs(step.classic_error_pct))


def test_save_figure_writes_png_and_pdf(step, tmp_path):
    paths = plots.save_figure(plots.plot_static_errors(step), tmp_path / "sub" / "static.png")
    assert [p.suffix for p in paths] == [".png", ".pdf"]
    assert paths[0].read_bytes()[:4] == b"\x89PNG" and paths[1].read_bytes()[:4] == b"%PDF"


def test_show_figure_shows_the_saved_png_without_drawing_again(step, tmp_path, monkeypatch):
    import IPython
    import IPython.display

    fig = plots.plot_static_errors(step)
    saved = plots.save_figure(fig, tmp_path / "f", ("png",), dpi=150)
    shown = []
    monkeypatch.setattr(IPython, "get_ipython", lambda: object())  # as in a notebook
    monkeypatch.setattr(IPython.display, "display", lambda obj: shown.append(obj))
    draws = []
    monkeypatch.setattr(fig.canvas, "draw", lambda *a, **k: draws.append(1))
    plots.show_figure(fig, saved, dpi=150)
    assert len(shown) == 1 and not draws and not plt.fignum_exists(fig.number)  # shown, not redrawn, closed
    img = shown[0]
    assert img.data == saved[0].read_bytes()  # the very file written
    from PIL import Image

    with Image.open(saved[0]) as im:
        w_px = im.size[0]
    # displayed at the inline resolution: the pixel width scaled by figure.dpi / savefig dpi
    assert img.width == round(w_px * plt.rcParams["figure.dpi"] / 150)
    # no PNG (or no IPython): the figure itself is shown
    fig2 = plots.plot_static_errors(step)
    calls = []
    monkeypatch.setattr(plt, "show", lambda: calls.append(1))
    plots.show_figure(fig2, [tmp_path / "f.pdf"])  # a path that is no PNG
    assert calls == [1] and shown == [img]
    plt.close(fig2)


def test_J_landscape_has_tau_units_and_breaks_at_missing_designs():
    df = pd.DataFrame({"theta21_deg": [10.0, 20.0, 30.0, 40.0], "J": [5.0, np.nan, 4.0, 3.0],
                       "J_lqr": [4.0, 4.0, 3.5, 3.0], "success": [True, False, True, True],
                       "realizable": [False, False, True, True]})
    fig = plots.plot_J_landscape(df)
    ax = fig.axes[0]
    assert "tau" in ax.get_ylabel() and "convention" in ax.get_title()
    y = next(ln for ln in ax.get_lines() if "NLP" in ln.get_label()).get_ydata()
    assert np.isnan(y[1]) and not np.isnan(y[[0, 2, 3]]).any()


def test_fig2_clips_a_spike_and_names_it(sweep):
    df = sweep.copy()
    ok = df.index[df.outcome == "converged"]
    df.loc[ok[0], "overshoot_3_pct"] = 1750.0  # a spike like the nearly singular blocks near 180 deg
    fig = plots.plot_fig2(df)
    ax = fig.axes[0]
    top = ax.get_ylim()[1]
    assert top < 1750.0 and top >= np.nanpercentile(df[[f"overshoot_{j}_pct" for j in (1, 2)]], 90)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("clipped" in lab and "1750 %" in lab and f"{df.theta21_deg[ok[0]]:g} deg" in lab for lab in labels)
    # the paper-printed axis: 3 to 8 evenly spaced ticks at multiples of their step, printed modulo 360
    locs = np.asarray(ax.child_axes[0].xaxis.get_major_locator()())
    step = np.diff(locs)
    assert 3 <= locs.size <= 9 and np.allclose(step, step[0]) and np.allclose(np.mod(locs, step[0]), 0)


def test_angles_are_unwrapped_and_branch_changes_marked():
    th = np.arange(0.0, 100.0, 10.0)
    y = np.mod(300.0 + 10 * th, 360.0)  # wraps 360 -> 0 twice
    u = plots.unwrap_deg(th, y)
    assert np.allclose(np.diff(u), 100.0) and 0 <= np.mean(u) < 360
    br = np.zeros(th.size, bool)
    br[5] = True  # a new branch: unwrapped on its own
    u2 = plots.unwrap_deg(th, y, br)
    assert np.allclose(np.diff(u2[:5]), 100.0) and np.allclose(np.diff(u2[5:]), 100.0)
    df = pd.DataFrame({"theta21_deg": th, "theta3_1_deg": y, "theta3_2_deg": 10.0, "theta3_3_deg": 20.0,
                       "branch": (th >= 50).astype(int)})
    fig = plots.plot_design_angles(df)
    ax = fig.axes[0]
    marks = [ln for ln in ax.get_lines() if ln.get_label() == "change of branch"]
    assert len(marks) == 1 and marks[0].get_xdata()[0] == 50.0
    x1 = ax.get_lines()[0].get_ydata()
    assert np.nanmax(np.abs(np.diff(x1))) <= 100.0 + 1e-9  # no 360 deg jump drawn


def test_log_ticks_are_plain_numbers_and_titles_have_no_repr():
    fig, ax = plt.subplots()
    ax.set_yscale("log")
    ax.set_ylim(10, 50)
    plots.plain_log_ticks(ax.yaxis)
    fmt, minor = ax.yaxis.get_major_formatter(), ax.yaxis.get_minor_formatter()
    assert fmt(10.0, 0) == "10" and minor(20.0, 0) == "20" and minor(30.0, 0) == "" and fmt(1e6, 0) == "$10^{6}$"
    ax.set_ylim(1, 1e6)  # six decades: no labels between the decades
    assert minor(20.0, 0) == ""
    ax.set_ylim(320, 700)  # no decade in view: every minor tick labelled, or the axis could not be read
    assert [minor(v, 0) for v in (400.0, 500.0, 600.0)] == ["400", "500", "600"]
    ax.set_ylim(1e-4, 1.2e-3)  # one style on the axis: 10^-3 beside 2 x 10^-4, not 0.001
    assert fmt(1e-3, 0) == "$10^{-3}$" and minor(2e-4, 0) == r"$2 \times 10^{-4}$" and fmt(1e-4, 0) == "$10^{-4}$"
    assert plots.math_text("(np.float64(283.51), 23.9) deg at theta21 = 40 deg") == \
        r"(283.51, 23.9) deg at $\theta^{2}_{1}$ = 40 deg"


def test_angles_without_a_design_are_shaded_and_ill_conditioned_designs_marked():
    th = np.arange(150.0, 211.0, 2.0)
    nodesign = np.abs(th - 180.0) < 5
    df = pd.DataFrame({"theta21_deg": th, "theta3_1_deg": np.where(nodesign, np.nan, 200.0), "theta3_2_deg": 5.0,
                       "theta3_3_deg": 40.0, "branch": 0})
    fig = plots.plot_design_angles(df)
    spans = [p for p in fig.axes[0].patches if p.get_label().startswith("no verified optimum")]
    assert len(spans) == 1 and np.allclose(spans[0].get_x(), 175.0)  # 176..184 deg, half a 2 deg step either side
    assert np.isclose(spans[0].get_width(), 10.0)
    plt.close(fig)
    os_ = np.where(nodesign, np.nan, 50.0)
    sw = pd.DataFrame({"theta21_deg": th, **{f"overshoot_{j}_pct": os_ for j in (1, 2, 3)}, "overshoot_mean_pct": os_,
                       "ill_conditioned": np.abs(th - 180.0) < 15})
    fig = plots.plot_fig2(sw)
    marked = [p for p in fig.axes[0].patches if p.get_label().startswith("ill-conditioned design")]
    assert len(marked) == 1 and np.isclose(marked[0].get_x(), 165.0) and np.isclose(marked[0].get_width(), 30.0)
    plt.close(fig)


def test_titles_are_broken_into_even_lines_without_splitting_brackets():
    fig = plt.figure(figsize=(7.0, 5.0))
    text = ("Static error of x vs misalignment: J-optimal gyro 3 = (283.51, 23.91, 190.13) deg at theta21 = 40 deg "
            "(physical convention), exact steady states of 400 drawn blocks per point, seed 0")
    lines = plots.fit_title(text, fig).split("\n")
    width = int(7.0 * 72.0 / (0.52 * 9.0))
    assert len(lines) == 2 and all(len(line) <= width + 20 for line in lines)  # mathtext: a few more characters
    assert any("(283.51, 23.91, 190.13)" in line for line in lines)
    assert any("(physical convention)" in line for line in lines)
    assert min(map(len, lines)) > 0.5 * max(map(len, lines))  # no line of one or two leftover words
    plt.close(fig)
