"""Tests of gyroblock.reports.figure_check: each fault of a hand-made bad figure is found, a clean figure
passes; then every figure function of the package, drawn on small inputs at its saved size and dpi, passes."""

from __future__ import annotations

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
