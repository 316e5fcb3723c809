"""Tests of gyroblock.step_response: the direction set and the linearized step overshoot."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import gyroblock as gb
from gyroblock.step_response import (
    PAPER_DIRECTION_INDEX,
    STEP_DIRECTIONS,
    direction_overshoot_summary,
    linear_overshoot_pct,
)


@pytest.fixture(scope="module")
def F40():
    return gb.paper_route(40.0).F_lqr  # the J-optimal closed loop at 40 deg (realizable)


def test_the_direction_set():
    assert STEP_DIRECTIONS.shape == (26, 3)
    np.testing.assert_allclose(np.linalg.norm(STEP_DIRECTIONS, axis=1), 1.0, atol=1e-15)
    # every direction once, with its opposite
    assert len({tuple(np.round(d, 12)) for d in STEP_DIRECTIONS}) == 26
    for d in STEP_DIRECTIONS:
        assert np.any(np.all(np.isclose(STEP_DIRECTIONS, -d), axis=1))
        nz = np.abs(d[np.abs(d) > 0])
        np.testing.assert_allclose(nz, nz[0])  # the moved axes have equal weight
    np.testing.assert_allclose(STEP_DIRECTIONS[PAPER_DIRECTION_INDEX], np.full(3, 3 ** -0.5))


def test_overshoot_matches_an_independent_integration(F40):
    """Peak of -(y_j/d_j) along y' = F y, y(0) = d, by a tight DOP853 integration with dense output."""
    d = STEP_DIRECTIONS[[0, 7, PAPER_DIRECTION_INDEX]]
    got = linear_overshoot_pct(F40, d)
    for k, dk in enumerate(d):
        sol = solve_ivp(lambda t, y: F40 @ y, (0.0, 40.0), dk, method="DOP853", rtol=1e-12, atol=1e-14,
                        dense_output=True)
        tau = np.linspace(0.0, 40.0, 400001)
        Y = sol.sol(tau)
        axes = np.flatnonzero(dk)
        want = np.mean([max(0.0, np.max(-Y[j] / dk[j])) * 100 for j in axes])
        assert got[k] == pytest.approx(want, rel=1e-5, abs=1e-6)


def test_paper_direction_agrees_with_the_nonlinear_simulation(F40):
    """To first order in beta and B w: the (1, 1, 1) mean overshoot of the full simulation."""
    d = gb.design(40.0)
    s = gb.simulate_step(40.0, d.theta3_deg)
    lin = linear_overshoot_pct(d.F, STEP_DIRECTIONS[[PAPER_DIRECTION_INDEX]])[0]
    # measured: 26.591 linearized vs 26.588 simulated (beta ~ 1e-2 rad, B w / H ~ 1e-4)
    assert lin == pytest.approx(s.overshoot_mean_pct, abs=0.05)


def test_summary_and_independence_of_scale(F40):
    s = direction_overshoot_summary(F40)
    assert s["best_pct"] <= s["paper_pct"] <= s["worst_pct"] and s["best_pct"] <= s["rms_pct"] <= s["worst_pct"]
    # the overshoot is a property of the direction only: F scaled in time gives the same numbers
    np.testing.assert_allclose(linear_overshoot_pct(3.0 * F40), linear_overshoot_pct(F40), rtol=1e-4)


def test_no_overshoot_is_zero():
    F = -np.diag([1.0, 2.0, 3.0])  # decoupled first-order decays never pass their final value
    np.testing.assert_array_equal(linear_overshoot_pct(F), np.zeros(26))


def test_bad_input():
    with pytest.raises(gb.InvalidParameterError, match="Hurwitz"):
        linear_overshoot_pct(np.eye(3))
    with pytest.raises(gb.ShapeError):
        linear_overshoot_pct(np.eye(2))
    with pytest.raises(gb.InvalidParameterError, match="directions"):
        linear_overshoot_pct(-np.eye(3), np.ones(3))
