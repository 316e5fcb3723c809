"""The onboard computer of n gyros and the estimators it runs (gyroblock.redundancy.onboard_n, compensated_n)."""

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.estimation import (
    Classic,
    ClassicStatic,
    Compensated,
    CompensatedFilter,
    Kalman,
    Measurements,
    RegulatedKalman,
)
from gyroblock.model import theta_rad, zero_order_vector
from gyroblock.redundancy.compensated_n import compensated_n_model_function, steady_Q_n
from gyroblock.redundancy.floor import estimate_gain
from gyroblock.redundancy.model import n_gyro_J, n_gyro_param_vector
from gyroblock.redundancy.onboard_n import FAMILIES_N, OnboardN
from gyroblock.robustness.estimator_comparison import _experiment, run_measurements
from gyroblock.robustness.experiment_n import DrawnBlockN

BUDGET = gb.ErrorBudget.reference()
#: the J-optimal block at 40 deg (README: theta^3 = (283.51, 23.91, 190.13) deg)
J40 = gb.Block.paper(40.0, (283.51, 23.91, 190.13))
#: a four-gyro block of the floor design (gb.design(gb.Block.free(4), criterion="floor"), angles rounded): J = 13
B4 = gb.Block.from_euler([[0, 0, 0], [90.874, 10.361, 10.520], [157.962, 207.354, 69.115], [-73.978, -131.205, 144.741]])
ESTIMATORS = (Classic(), Compensated(), Compensated("trapezoidal"), CompensatedFilter(100.0), RegulatedKalman(3.45e-7),
              RegulatedKalman(1.75e-8, gain="steady"), RegulatedKalman(1e-8, static="least-squares"))


@pytest.fixture(scope="module")
def three():
    """Run 0 of the reference budget on the J-optimal block at 40 deg: what its computer reads (realistic start)."""
    d = J40
    trial = _experiment(d, None, BUDGET, [Classic()], None, 0)
    _, _, noisy, _ = run_measurements(trial, 0)
    return d, trial.experiment.onboard, noisy


@pytest.fixture(scope="module")
def four():
    """Run 1 of the reference budget on B4 (its misalignment and spread drawn per gyro)."""
    trial = _experiment(B4, None, BUDGET, [Compensated()], None, 0)
    _, clean, noisy, truth = run_measurements(trial, 1)
    return trial.experiment, clean, noisy, truth


@pytest.mark.parametrize("e", ESTIMATORS, ids=lambda e: e.label)
def test_three_gyros_through_the_n_gyro_computer_give_today_s_estimates(three, e):
    """n = 3: the n-gyro path's estimate, noise and bandwidth are the three-gyro estimator's (1e-10)."""
    block, ob3, data = three
    obn = OnboardN.of(block, BUDGET)
    x3, xn = ob3.estimate(e, data), obn.estimate(e, data)
    np.testing.assert_allclose(xn, x3, rtol=0, atol=1e-10 * np.max(np.abs(x3)))
    b0, w0 = np.array([0.01, -0.02, 0.015]), np.full(3, 0.10472)
    assert obn.noise_rms_rad_s(e, b0, w0) == pytest.approx(e.noise_rms_rad_s(ob3, b0, w0), rel=1e-10)
    assert obn.bandwidth_hz(e) == pytest.approx(e.bandwidth_hz(ob3), rel=1e-10)


def test_the_n_gyro_linear_model_and_steady_moments_are_the_three_gyro_ones():
    """compensated_n_model and steady_Q_n at n = 3 equal models.compensated_model / operating_point (1e-12)."""
    d = J40
    th, p3 = theta_rad(d.orientation), zero_order_vector(d.params)
    b0, w0 = np.array([0.012, -0.004, 0.02]), np.array([0.1, -0.05, 0.2])
    ref = Compensated().model_function()(th, p3, 5e-4, b0, w0, 0.0)
    got = compensated_n_model_function(3)(th, n_gyro_param_vector(d), np.ones(3), 5e-4, b0, w0)
    for a, r in zip(got, ref):
        np.testing.assert_allclose(a.full(), r.full(), rtol=1e-12, atol=1e-12 * np.max(np.abs(r.full())))
    q0 = steady_Q_n(th, n_gyro_param_vector(d), b0, w0).full().ravel()
    H = np.array([g.H for g in d.params])
    # (1) at rest with a gimbal held at beta0: Q balances the gyroscopic moment, -H d2.w - B (d2.w)(d3.w)
    D = [gb.orientation.gimbal_matrix(b0[i]) @ d.dcms[i] for i in range(3)]
    Bc = np.array([g.B for g in d.params])
    expect = np.array([-H[i] * (D[i][1] @ w0) - Bc[i] * (D[i][1] @ w0) * (D[i][2] @ w0) for i in range(3)])
    np.testing.assert_allclose(q0, expect, rtol=1e-12)


def test_the_classic_reading_of_n_gyros_is_their_least_squares_rate():
    """Steady readings -Q_i/H_i = n_2^i . w + e_i: x = the least-squares solution of N_in x = -Q/H (1e-12),
    exactly w for consistent readings."""
    ob = OnboardN.of(B4, BUDGET)
    rng = np.random.default_rng(3)
    w = rng.normal(0, 0.1, (5, 3))
    H = np.array([g.H for g in B4.params])
    Q = -(w @ B4.input_axes.T) * H
    data = Measurements(np.arange(5) * ob.h, np.zeros((5, 4)), Q)
    np.testing.assert_allclose(ob.estimate(Classic(), data), w, rtol=0, atol=1e-12)
    Qe = Q + rng.normal(0, 1e-3, Q.shape)
    ls = np.linalg.lstsq(B4.input_axes, (-Qe / H).T, rcond=None)[0].T
    np.testing.assert_allclose(ob.estimate(Classic(), Measurements(data.t, data.beta, Qe)), ls, atol=1e-12)


def test_the_compensated_estimate_of_four_gyros_has_the_first_order_static_error(four):
    """On a drawn block (misalignment, spread), the clean compensated estimate's mean over the steady window is
    x - w = G diag(1/A) (g_true - g_nom)(w), g_i = H_i n_2^i . w (gyroblock.redundancy.floor): to 5 % of it,
    the O(beta) ~ 2 % the first order leaves."""
    exp, clean, _, truth = four
    drawn = exp.draw(1)
    w = np.asarray(exp.amplitude)
    A = np.array([g.A for g in B4.params])
    g_true = np.array([g.H * (drawn.block.dcms[i][1] @ w) for i, g in enumerate(drawn.block.params)])
    g_nom = np.array([g.H * (B4.dcms[i][1] @ w) for i, g in enumerate(B4.params)])
    pred = estimate_gain(B4) @ ((g_true - g_nom) / A)
    x = exp.onboard.estimate(Compensated(), clean)[truth.n_pre:]
    steady = truth.t >= 0.75 * truth.t[-1]
    meas = np.mean(x[steady] - truth.w[steady], axis=0)
    assert np.max(np.abs(meas - pred)) < 0.05 * np.max(np.abs(pred))


def test_the_regulated_filter_of_four_gyros_settles_on_the_exact_rate(four):
    """Exact samples of a block without errors: the steady-gain filter's estimate converges to w (1e-6 of it
    at the end of the span: the nominal model is the truth)."""
    exp, _, _, _ = four
    nominal = exp.simulate(DrawnBlockN(np.zeros((4, 3)), np.ones((4, 5)), None, None, B4))
    rec = exp.record(None, nominal)
    data = Measurements(rec.computer_t, rec.beta, rec.Q)
    x = exp.onboard.estimate(RegulatedKalman(1e-7, gain="steady"), data)[rec.n_pre:]
    assert np.max(np.abs(x[-1] - rec.omega[-1])) < 1e-6 * np.max(np.abs(rec.omega[-1]))
    assert n_gyro_J(B4) < 14.0  # the fixture's block: the design's J = 13 (its (2) stable)


def test_the_lyapunov_noise_of_four_gyros_is_the_measured_noise(four):
    """The stationary noise of the compensated estimate of four gyros (Lyapunov, the linear model driven by
    e = (n (4), m (4))) is the noise of x_noisy - x_clean over the steady window of one run: 51 x 3 samples,
    correlated over about two (the backward differences), so the sample RMS is within 3 sigma ~ 20 %."""
    exp, clean, noisy, truth = four
    ob = exp.onboard
    steady = truth.t >= 0.75 * truth.t[-1]
    d = (ob.estimate(Compensated(), noisy) - ob.estimate(Compensated(), clean))[truth.n_pre:][steady]
    assert float(np.sqrt(np.mean(d**2))) == pytest.approx(ob.noise_rms_rad_s(Compensated()), rel=0.2)


def test_a_family_n_gyros_do_not_run_is_refused_by_name():
    ob = OnboardN.of(B4, BUDGET)
    data = Measurements(np.arange(3) * ob.h, np.zeros((3, 4)), np.zeros((3, 4)))
    for e in (Kalman(), ClassicStatic()):
        with pytest.raises(gb.UnsupportedBlockError, match="does not run on a block of 4 gyros"):
            ob.estimate(e, data)
    with pytest.raises(gb.InvalidParameterError, match=r"shape \(k, 4\)"):
        ob.estimate(Classic(), Measurements(data.t, np.zeros((3, 3)), np.zeros((3, 3))))
    with pytest.raises(gb.InvalidParameterError, match="rate_hz"):
        OnboardN(B4, None)
    assert set(FAMILIES_N) == {Classic, Compensated, CompensatedFilter, RegulatedKalman}


@pytest.mark.parametrize("e", [Compensated(), RegulatedKalman(1e-7, gain="steady"),
                               RegulatedKalman(1e-7, gain="steady", static="least-squares")], ids=lambda e: e.label)
def test_the_n_gyro_linear_model_is_the_implemented_estimator(e):
    """Impulse response on four gyros: one beta sample of gyro 1 and one Q sample of gyro 4 off by eps at rest,
    against C Phi^(k-k0) Gamma e of the linear model (the Lyapunov equation's), 1e-6 of the response
    (the nonlinearity is O(eps^2))."""
    ob = OnboardN.of(B4, BUDGET)
    n, k0, eps = 40, 5, 1e-9
    lm = ob.linear_model(e)
    for channel in (0, 7):
        beta, Q = np.zeros((n, 4)), np.zeros((n, 4))
        (beta if channel < 4 else Q)[k0, channel % 4] = eps
        x = ob.estimate(e, Measurements(np.arange(n) * ob.h, beta, Q))
        ev = np.zeros(8)
        ev[channel] = eps
        z, ref = lm.Gamma @ ev, np.zeros((n, 3))
        for k in range(k0, n):
            ref[k] = lm.C @ z
            z = lm.Phi @ z
        assert np.abs(ref).max() > 0
        np.testing.assert_allclose(x, ref, rtol=0, atol=1e-6 * np.abs(ref).max())


def test_the_least_squares_filter_of_four_gyros_reads_inconsistent_gyros_as_least_squares():
    """Constant readings of four gyros that no single rate explains (each gyro's Q_i and beta_i = Q_i / kappa
    its own): the corrected filter comes to the least-squares rate of -Q/H (1e-5 of it: the model's O(beta)),
    the filter's own w to another rate (off by more than 1e-3 of it)."""
    ob = OnboardN.of(B4, BUDGET)
    rng = np.random.default_rng(11)
    w = np.array([1e-5, -2e-5, 1.5e-5])  # small: the filter's model (beta turns d_2) is linear to O(beta) ~ 1e-7
    H = np.array([g.H for g in B4.params])
    kappa = np.array([g.kappa for g in B4.params])
    u = B4.input_axes @ w + rng.normal(0, 2e-7, 4)  # each gyro's input rate, misaligned by ~1 %
    Q = np.tile(-H * u, (600, 1))
    data = Measurements(np.arange(600) * ob.h, Q / kappa, Q)
    ls = np.linalg.lstsq(B4.input_axes, u, rcond=None)[0]
    lsq = ob.estimate(RegulatedKalman(1e-7, gain="steady", static="least-squares"), data)[-1]
    own = ob.estimate(RegulatedKalman(1e-7, gain="steady"), data)[-1]
    assert np.max(np.abs(lsq - ls)) < 1e-5 * np.max(np.abs(ls))
    assert np.max(np.abs(own - ls)) > 1e-3 * np.max(np.abs(ls))
