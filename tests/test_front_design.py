"""Tests of gyroblock.robustness.front_design: the orientation designed for the regulated Kalman filter's front.

The design is checked against independent computations: the surrogate against the normal quantile and the
Monte Carlo floor, the NLP's noise against the estimator's own noise model, the optimum against its
constraints, the mounting margin and the J-optimal start it improves on."""

import math

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.errors import InvalidParameterError
from gyroblock.estimation import Onboard, RegulatedKalman
from gyroblock.estimation.static_error import static_error_covariance, static_error_floor_pct
from gyroblock.paper_data import STEP_RAD_S
from gyroblock.robustness.front_design import (
    RELAXED_FRACTION,
    FrontDesignOptions,
    front_design,
    front_objective,
    p95_surrogate_pct,
    rate_noise_covariance,
)

W = np.full(3, STEP_RAD_S)
#: one run, one NLP round: the design's checks hold at any run count (the q it is solved at is an input)
OPTIONS = FrontDesignOptions(runs=1, iterations=1, n_starts=2)


@pytest.fixture(scope="module")
def fd():
    return front_design(40.0, options=OPTIONS)


def test_the_surrogate_is_the_normal_quantile_on_one_axis_and_a_sidak_bound_on_three(j_optimal_40, reference_budget):
    # one axis: z = Phi^-1(0.975) s (the two-sided 95 % quantile), 1.959963984540054
    s = 1e-4
    assert p95_surrogate_pct(np.diag([s**2, 0.0, 0.0]), W) == pytest.approx(1.959963984540054 * s / STEP_RAD_S * 100,
                                                                            rel=1e-10)
    # three correlated axes: an upper bound of the worst-axis quantile (20000 seeded draws: the Monte Carlo
    # quantile's sampling error is about 1 %); the correlation of the J-optimal block's axes makes it 3.3 % higher
    o = j_optimal_40.orientation
    z = p95_surrogate_pct(static_error_covariance(o, reference_budget, W), W)
    mc = static_error_floor_pct(o, reference_budget, W)
    assert mc * 0.98 <= z <= mc * 1.05


def test_the_noise_is_the_estimators_own_noise_model(j_optimal_40, reference_budget):
    """Sigma_w of the steady filter under measurement noise = the estimator's Lyapunov noise (its linear model)."""
    onboard = Onboard.of(j_optimal_40.orientation, None, reference_budget)
    Sw, _ = rate_noise_covariance(onboard, 1e-7)
    assert math.sqrt(np.trace(Sw) / 3) == pytest.approx(RegulatedKalman(q=1e-7).noise_rms_rad_s(onboard), rel=1e-9)
    np.testing.assert_allclose(Sw, Sw.T, rtol=0, atol=1e-20)
    assert np.all(np.linalg.eigvalsh(Sw) > 0)


def test_the_design_meets_its_bounds_and_is_mountable(fd):
    assert fd.success, fd.status
    o = fd.block.orientation
    F = -np.linalg.solve(o.output_axes, o.input_axes)
    assert (fd.stability_margin, fd.min_sv_output) == (OPTIONS.stability_margin, OPTIONS.min_sv_output)  # not relaxed
    assert np.max(np.linalg.eigvals(F).real) <= -OPTIONS.stability_margin + 1e-6
    assert np.linalg.svd(o.output_axes, compute_uv=False)[-1] >= OPTIONS.min_sv_output - 1e-6
    m = gb.mounting_margin(o)
    assert fd.mountable == m.mountable and fd.mounting_margin_deg == pytest.approx(m.margin_deg, rel=1e-12)
    assert m.mountable
    np.testing.assert_allclose(fd.block.angles_deg[2], fd.theta3_deg, atol=1e-12)


def test_the_optimum_is_the_independent_evaluation_and_beats_its_j_optimal_start(fd, j_optimal_40, reference_budget):
    """The result's numbers are numpy's (scipy's stabilizing DARE) at the designed block; the J-optimal
    block (a start) is worse at the same q; the floor is the seeded Monte Carlo one of the block."""
    ex = front_objective(fd.block.orientation, reference_budget, fd.q)
    assert fd.p95_surrogate_pct == ex["p95_surrogate_pct"] and fd.spectral_abscissa == ex["spectral_abscissa"]
    jo = front_objective(j_optimal_40.orientation, reference_budget, fd.q)
    assert fd.p95_surrogate_pct < jo["p95_surrogate_pct"]
    assert fd.floor_pct == static_error_floor_pct(fd.block.orientation, reference_budget, W)
    assert fd.floor_pct < static_error_floor_pct(j_optimal_40.orientation, reference_budget, W)
    # noise and static parts add in the surrogate: it lies above the static one, which on this block (axes
    # nearly uncorrelated) is the Monte Carlo floor within its 1 % sampling error
    assert ex["static_surrogate_pct"] < ex["p95_surrogate_pct"]
    assert ex["static_surrogate_pct"] == pytest.approx(fd.floor_pct, rel=0.02)


def test_the_record_says_what_was_solved(fd):
    assert len(fd.record) == 1 and fd.record[0]["status"]
    r = fd.record[0]
    assert r["q_next"] == fd.q and fd.settling_time_s == r["settling_time_s"] and fd.met == r["met"]
    assert "stopped after 1 solves" in fd.status or "converged after 1 solves" in fd.status
    assert fd.met == (fd.settling_time_s <= fd.target_s)


def test_no_design_says_why():
    r = front_design(180.0, options=OPTIONS)  # the paper's placement is uncontrollable there
    assert not r.success and r.block is None and "no J-optimal design" in r.status
    assert all(math.isnan(v) for v in r.theta3_deg)



def test_a_bound_the_j_optimal_block_misses_is_relaxed_to_its_own(j_optimal_40):
    # F's eigenvalues of a unit-row block are bounded (|lambda| <= ||M^-1|| ||N_in||, 10 sqrt(3) at sigma_min(M)
    # >= 0.1): no block has them all at Re <= -20; the J-optimal block's own margin is imposed instead
    r = front_design(40.0, options=FrontDesignOptions(runs=1, iterations=1, n_starts=1, stability_margin=20.0))
    ab = np.max(np.linalg.eigvals(-np.linalg.solve(j_optimal_40.orientation.output_axes,
                                                   j_optimal_40.orientation.input_axes)).real)
    assert r.success and r.stability_margin == pytest.approx(-RELAXED_FRACTION * ab, rel=1e-12)
    assert "relaxed" in r.status and r.min_sv_output == OPTIONS.min_sv_output
    assert r.spectral_abscissa <= -r.stability_margin + 1e-6


def test_bad_input_is_named():
    for kw, word in [({"stability_margin": 0.0}, "stability_margin"), ({"min_sv_output": 1.0}, "min_sv_output"),
                     ({"iterations": 0}, "iterations"), ({"grid_step_deg": 120.0}, "grid_step_deg"),
                     ({"settling_s": -1.0}, "settling_s"), ({"runs": 0}, "runs")]:
        with pytest.raises(InvalidParameterError, match=word):
            FrontDesignOptions(**kw)
    with pytest.raises(InvalidParameterError, match="theta21_deg"):
        front_design("forty")
    with pytest.raises(InvalidParameterError, match="rate_hz"):
        front_design(40.0, gb.ErrorBudget.exact())
    with pytest.raises(InvalidParameterError, match="options"):
        front_design(40.0, options={"runs": 1})
    with pytest.raises(InvalidParameterError, match="cov"):
        p95_surrogate_pct(np.zeros((3, 3)), W)
