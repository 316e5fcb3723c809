"""Tests of gyroblock.estimation.regulated_kalman: the filter of the block as it is (the regulator in the
state model, beta and Q both measured) against an independent discretization and Riccati solution,
its steady covariance against the Lyapunov equation, and its run against the block's true rate."""

import numpy as np
import pytest
import scipy.linalg as sla

import gyroblock as gb
from gyroblock.errors import InvalidParameterError
from gyroblock.estimation import Measurements, Onboard, RegulatedKalman
from gyroblock.estimation.estimators import Kalman
from gyroblock.estimation.noise import noise_weights
from gyroblock.estimation.regulated_kalman import regulated_layout, regulated_model, regulated_steady_state
from gyroblock.model import param_vector, theta_rad
from gyroblock.simulation import simulate_gyros, step_profile

W_STEP = np.full(3, 0.10472)


@pytest.fixture(scope="module")
def onboard(j_optimal_40, reference_budget):
    return Onboard.of(j_optimal_40.orientation, None, reference_budget)


def _independent_model(onboard):
    """The paper's gyros (Q = kappa beta) linearized at rest, written from (1) by hand: X = (beta_1, beta_1',
    beta_2, beta_2', beta_3, beta_3', w); ``A beta'' + c beta' + kappa beta = -H n_2 . w - A n_1 . w'``."""
    g = onboard.params[0]
    N = onboard.orientation.dcms
    F, G, H = np.zeros((9, 9)), np.zeros((9, 3)), np.zeros((6, 9))
    for i in range(3):
        F[2 * i, 2 * i + 1] = 1.0
        F[2 * i + 1, 2 * i] = -g.kappa / g.A
        F[2 * i + 1, 2 * i + 1] = -g.c / g.A
        F[2 * i + 1, 6:9] = -g.H / g.A * N[i][1]
        G[2 * i + 1] = -N[i][0]
        H[i, 2 * i] = 1.0
        H[3 + i, 2 * i] = g.kappa
    G[6:9] = np.eye(3)
    return F, G, H


@pytest.mark.parametrize("q", [1e-7, 1e-4])
def test_the_steady_filter_is_the_riccati_solution_of_the_block_written_by_hand(onboard, q):
    """Phi against expm(F h) of the hand-written model (RK4's error per substep |c/A h_sub|^5/120 < 1e-7),
    H against the regulator, and the gain against scipy's DARE on the independent discrete model."""
    h = onboard.h
    F, G, H = _independent_model(onboard)
    Phi = sla.expm(F * h)
    n = 30  # Qd by a midpoint sum of q e^{F s} G G^T e^{F^T s} (independent of Van Loan's exponential)
    Qd = sum(q * (h / n) * (E @ G @ G.T @ E.T) for E in (sla.expm(F * (k + 0.5) * h / n) for k in range(n)))
    R = noise_weights(onboard.noise)
    P = sla.solve_discrete_are(Phi.T, H.T, Qd, R)
    K = np.linalg.solve(H @ P @ H.T + R, H @ P).T
    ks = regulated_steady_state(onboard, q)
    np.testing.assert_allclose(ks.Phi, Phi, rtol=0, atol=1e-6 * np.abs(Phi).max())
    np.testing.assert_allclose(ks.H, H, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ks.Qd, Qd, rtol=0, atol=2e-3 * np.abs(Qd).max())  # midpoint error O((h/n)^2)
    np.testing.assert_allclose(ks.K, K, rtol=0, atol=2e-3 * np.abs(K).max())
    # the filtered covariance is the fixed point of one predict/update cycle (Joseph form); its entries
    # span six decades (beta ~ 1e-15 rad^2, w ~ 1e-9 (rad/s)^2): the DARE's solution holds to 1e-6 of the largest
    Pm = ks.Phi @ ks.P_filt @ ks.Phi.T + ks.Qd
    IKH = np.eye(ks.nx) - ks.K @ ks.H
    np.testing.assert_allclose(IKH @ Pm @ IKH.T + ks.K @ ks.R @ ks.K.T, ks.P_filt, rtol=0,
                               atol=1e-6 * np.abs(ks.P_filt).max())


def test_the_noise_covariance_solves_the_lyapunov_equation_of_the_steady_filter(onboard):
    e = RegulatedKalman(1e-6)
    lm = e.linear_model(onboard)
    ks = e.steady_state(onboard)
    np.testing.assert_array_equal(lm.Gamma, ks.K)
    V = e.noise_covariance(onboard)
    S = sla.solve_discrete_lyapunov(lm.Phi, lm.Gamma @ noise_weights(onboard.noise) @ lm.Gamma.T)
    res = lm.Phi @ S @ lm.Phi.T + lm.Gamma @ noise_weights(onboard.noise) @ lm.Gamma.T - S
    assert np.abs(res).max() <= 1e-10 * np.abs(S).max()
    np.testing.assert_allclose(V, lm.C @ S @ lm.C.T, rtol=1e-8, atol=0)


def test_modelling_the_regulator_is_worth_the_information_of_q(onboard):
    """Q as a measurement of the state (not a noisy input): the filter's own rate covariance is smaller
    at the same q (the same random walk of w), by more than the Q noise's share alone."""
    for q in (1e-7, 1e-6, 1e-4):
        reg = RegulatedKalman(q).steady_state(onboard).rate_rms_rad_s
        old = Kalman(q).steady_state(onboard).rate_rms_rad_s
        assert reg < 0.8 * old, (q, reg, old)


def _run(onboard, e, budget_o, params=None, n=241):
    """A clean step on the nominal block with the computer running from rest 40 samples before it."""
    g = simulate_gyros(budget_o, params, step_profile(W_STEP), (n - 1) / onboard.rate_hz, n_points=n)
    pre = 40
    beta = np.vstack([np.zeros((pre, 3)), g.beta])
    Q = np.vstack([np.zeros((pre, 3)), g.Q])
    t = np.arange(beta.shape[0]) / onboard.rate_hz
    return e.estimate(Measurements(t, beta, Q), onboard)[pre:], g


@pytest.mark.parametrize("gain", ["extended", "steady"])
def test_a_clean_step_is_estimated_to_the_rate(onboard, gain):
    """The nominal block, exact samples: the estimate ends on w (the model is the block; within the
    linearization of the steady gain: 0.05 % for beta ~ 1 deg)."""
    x, _ = _run(onboard, RegulatedKalman(1e-4, gain), onboard.orientation)
    err = np.abs(x[-1] - W_STEP) / W_STEP * 100
    assert err.max() < (1e-3 if gain == "extended" else 0.05), err


def test_a_general_regulator_is_modelled(j_optimal_40, reference_budget):
    """A lag regulator Q = kappa beta / (1 + 0.002 s): one state more a gyro, H's Q rows the realization's,
    and the filter follows the block that has it."""
    lag = gb.GyroParams(reg_den=(1.0, 0.002), reg_num=(1.0,))
    params = (lag, lag, lag)
    ob = Onboard.of(j_optimal_40.orientation, params, reference_budget)
    p, orders = param_vector(params)
    nx, ib, _ = regulated_layout(orders)
    assert (nx, orders) == (12, (1, 1, 1))
    X = np.random.default_rng(0).standard_normal(nx)
    Hm = np.asarray(regulated_model(orders, 1)(X, theta_rad(ob.orientation), p, ob.h)[4].full())
    Qtrue = np.asarray(gb.model.gyro_dynamics_function(orders)(theta_rad(ob.orientation), p, X[:9], X[9:],
                                                               np.zeros(3))[1].full()).ravel()
    np.testing.assert_allclose(Hm[3:] @ X, Qtrue, rtol=1e-12)
    np.testing.assert_allclose(Hm[:3] @ X, X[ib], rtol=0)
    x, _ = _run(ob, RegulatedKalman(1e-4), ob.orientation, params)
    assert (np.abs(x[-1] - W_STEP) / W_STEP * 100).max() < 1e-3


def test_bad_input_is_named(onboard):
    with pytest.raises(InvalidParameterError, match="gain"):
        RegulatedKalman(1e-6, "fixed")
    with pytest.raises(InvalidParameterError, match="q must be > 0"):
        RegulatedKalman(-1.0)
    cont = Onboard(onboard.orientation, onboard.params, None)
    with pytest.raises(InvalidParameterError, match="rate_hz"):
        RegulatedKalman(1e-6).steady_state(cont)
