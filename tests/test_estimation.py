"""Tests of gyroblock.estimation: the estimators behind one interface against their linear models,
the Monte Carlo noise against the Lyapunov prediction, identities between the estimators."""

import math

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.errors import InvalidParameterError
from gyroblock.estimation import Measurements, Onboard, make_estimator
from gyroblock.estimation.estimators import Kalman, as_estimators, gyro_bandwidth_hz
from gyroblock.estimation.filters import lowpass
from gyroblock.estimation.noise import dlyap, noise_weights
from gyroblock.robustness.estimator_comparison import steady_beta

RATE = 2000.0
W_STEP = np.full(3, 0.10472)

LINEAR = [("classic", None), ("classic-static", None), ("compensated", None), ("compensated+filter", 50.0),
          ("kalman", 1e-6), ("kalman-regulated", 1e-6)]


@pytest.fixture(scope="module")
def onboard(j_optimal_40, reference_budget):
    """The reference budget's computer on the J-optimal block at 40 deg (2 kHz: the samples' period)."""
    return Onboard.of(j_optimal_40.orientation, None, reference_budget)


def _data(beta, Q, dbeta0=None):
    t = np.arange(beta.shape[0]) / RATE
    return Measurements(t, beta, Q, dbeta0, None)


@pytest.mark.parametrize("name, tuning", LINEAR)
def test_the_linear_model_is_the_implemented_estimator(onboard, reference_budget, name, tuning):
    """Impulse response: one beta sample of gyro 1 (or one Q sample of gyro 2) off by eps at rest, fed to
    the estimator, against C Phi^(k-k0) Gamma e of its linear model (the model of the Lyapunov equation)."""
    e = make_estimator(name, tuning)
    n, k0, eps = 60, 5, 1e-9  # eps: the estimators' nonlinearity (d_2(beta), B x^2) is O(eps^2)
    responded = 0.0
    for channel in (0, 4):  # n of gyro 1, m of gyro 2
        beta, Q = np.zeros((n, 3)), np.zeros((n, 3))
        (beta if channel < 3 else Q)[k0, channel % 3] = eps
        x = e.estimate(_data(beta, Q), onboard)
        lm = e.linear_model(onboard)
        ev = np.zeros(6)
        ev[channel] = eps
        z = lm.Gamma @ ev
        ref = np.zeros((n, 3))
        for k in range(k0, n):
            ref[k] = lm.C @ z
            z = lm.Phi @ z
        scale = np.abs(ref).max()
        responded = max(responded, scale)
        # at rest the classic readings do not see beta (both sides exactly 0 then)
        np.testing.assert_allclose(x, ref, rtol=0, atol=1e-6 * max(scale, eps))
    assert responded > 0


def _stat_tolerance(lm, S, n):
    """Standard deviation of the sample mean-per-axis variance of n correlated samples (Bartlett)."""
    R = lm.C @ S @ lm.C.T
    acc = np.sum(R**2)
    PhiS = S.copy()
    for _ in range(1, 4000):
        PhiS = lm.Phi @ PhiS
        Rj = lm.C @ PhiS @ lm.C.T
        term = np.sum(Rj**2)
        acc += 2 * term
        if term < 1e-12 * np.sum(R**2):
            break
    return math.sqrt(2.0 * acc / n) / 3.0


@pytest.mark.parametrize("name, tuning", LINEAR)
def test_monte_carlo_noise_matches_the_lyapunov_prediction(onboard, reference_budget, name, tuning):
    """Stationary noisy samples at the paper's step's steady state: the sample variance of the estimate
    against trace(C S C^T)/3 of the linearized estimator there, within 5 standard errors of the sample."""
    b = reference_budget
    beta0 = steady_beta(onboard.orientation, onboard.params, W_STEP)
    Q0 = 10.0 * beta0  # the paper's regulator Q = kappa beta at steady state
    n, skip = 4000, 400  # skip 0.2 s: the slowest estimator here (Kalman, 19 Hz) has forgotten its start
    rng = np.random.default_rng(np.random.SeedSequence(7))
    beta = beta0 + b.noise.beta_rad * rng.standard_normal((n, 3))
    Q = Q0 + b.noise.Q * rng.standard_normal((n, 3))
    e = make_estimator(name, tuning)
    x = e.estimate(_data(beta, Q, np.zeros(3)), onboard)[skip:]
    v_mc = float(np.mean(np.var(x, axis=0)))
    lm = e.linear_model(onboard, beta0, W_STEP)
    S = dlyap(lm.Phi, lm.Gamma @ noise_weights(b.noise) @ lm.Gamma.T)
    v = float(np.trace(lm.C @ S @ lm.C.T) / 3)
    assert v == pytest.approx(float(np.trace(e.noise_covariance(onboard, beta0, W_STEP))) / 3, rel=1e-12)
    tol = _stat_tolerance(lm, S, n - skip)
    assert abs(v_mc - v) < 5 * tol, (v_mc, v, tol)
    assert tol < 0.2 * v  # the test can fail: the sample pins the variance to better than 20 %


def test_filter_with_infinite_cutoff_is_the_compensated_estimator(onboard, reference_budget):
    rng = np.random.default_rng(3)
    beta = 1e-2 + 1e-6 * rng.standard_normal((100, 3))
    Q = 0.1 + 1e-6 * rng.standard_normal((100, 3))
    d = _data(beta, Q, np.zeros(3))
    a = make_estimator("compensated").estimate(d, onboard)
    f = make_estimator("compensated+filter", math.inf).estimate(d, onboard)
    assert np.array_equal(a, f)
    assert not np.array_equal(a, make_estimator("compensated+filter", 100.0).estimate(d, onboard))


def test_filter_sections_have_unit_gain_and_the_critically_damped_settling():
    h, cut = 2e-5, 10.0
    tau = 1 / (2 * math.pi * cut)
    y = lowpass(np.ones((10001, 1)), h, cut, 2, y0=np.zeros(1))
    t = h * np.arange(1, 10002)
    # two equal first-order lags: 1 - (1 + t/tau) exp(-t/tau) (backward Euler: O(h/tau) = 1.3e-3 relative)
    np.testing.assert_allclose(y[:, 0], 1 - (1 + t / tau) * np.exp(-t / tau), atol=2e-3)
    assert lowpass(np.ones((5, 2)), h, cut, 2)[-1] == pytest.approx([1.0, 1.0], abs=1e-15)  # DC gain 1
    k = np.nonzero(np.abs(y[:, 0] - 1) > 0.05)[0][-1]
    # 1 - (1 + s) exp(-s) = 0.95 at s = 4.744
    assert (k + 1) * h == pytest.approx(4.7439 * tau, rel=3e-3)


def test_static_estimators_agree_at_steady_state(onboard, reference_budget):
    """At the gyros' exact steady state, classic-static returns w (it is the steady form of (1)) and the
    Kalman filter converges to the same reading; the classic reading is off by about 1 %."""
    beta0 = steady_beta(onboard.orientation, onboard.params, W_STEP)
    n = 1000
    beta, Q = np.tile(beta0, (n, 1)), np.tile(10.0 * beta0, (n, 1))
    d = _data(beta, Q, np.zeros(3))
    xs = make_estimator("classic-static").estimate(d, onboard)
    np.testing.assert_allclose(xs, np.tile(W_STEP, (n, 1)), rtol=1e-12)
    xk = make_estimator("kalman", 1e-4).estimate(d, onboard)
    np.testing.assert_allclose(xk[-1], W_STEP, rtol=1e-9)  # 0.5 s at a 37 Hz slowest pole: converged
    xc = make_estimator("classic").estimate(d, onboard)
    assert 0.5 < np.max(np.abs(xc[-1] / W_STEP - 1)) * 100 < 3


def test_gyro_bandwidth_is_the_gimbal_decay_rate():
    g = gb.PAPER_GYRO  # underdamped: poles -c/(2A) +- j..., so the decay rate is c/(2A) = 72 1/s
    assert gyro_bandwidth_hz((g,) * 3) == pytest.approx(g.c / (2 * g.A) / (2 * math.pi), rel=1e-9)


@pytest.mark.parametrize(
    "name, tuning, match",
    [
        ("wiener", None, "estimator must be one of"),
        ("classic", 5.0, "has no tuning"),
        ("kalman", -1.0, "q must be > 0"),
        ("compensated+filter", 0.0, "cutoff_hz must be > 0"),
        ("compensated+filter", "fast", "cutoff_hz must be a number"),
    ],
)
def test_bad_estimators_are_named(name, tuning, match):
    with pytest.raises(InvalidParameterError, match=match):
        make_estimator(name, tuning)


def test_bad_estimator_lists_and_continuous_kalman(onboard):
    with pytest.raises(InvalidParameterError, match="estimators must be None or a sequence"):
        as_estimators("kalman", None, True)
    with pytest.raises(InvalidParameterError, match="tunings key must be one of"):
        as_estimators(None, {"classic": [1.0]}, True)
    with pytest.raises(InvalidParameterError, match="estimators must hold names"):
        as_estimators([3.0], None, True)
    assert [e.name for e in as_estimators(None, None, False)] == ["classic", "classic-static", "compensated"] + \
        ["compensated+filter"] * 7  # no Kalman filter without a sampling rate
    with pytest.raises(InvalidParameterError, match="budget.rate_hz is None.*sampled-data filter"):
        Kalman(1e-6).estimate(_data(np.zeros((5, 3)), np.zeros((5, 3))), Onboard.of(onboard.orientation))


def test_the_registry_names_the_classes_once():
    """One registry: name -> class, in the tables' order; each class carries its name, tuning and defaults."""
    from gyroblock.estimation import ESTIMATORS, Classic, ClassicStatic, Compensated, CompensatedFilter, RegulatedKalman

    # the sixth family (issue 22): the filter that models the regulator and measures Q
    assert list(ESTIMATORS.values()) == [Classic, ClassicStatic, Compensated, CompensatedFilter, Kalman,
                                         RegulatedKalman]
    for name, cls in ESTIMATORS.items():
        assert cls.name == name and make_estimator(name).name == name and isinstance(make_estimator(name), cls)
    assert [make_estimator(n).label for n in ESTIMATORS] == ["classic", "classic-static", "compensated",
                                                             "compensated+filter 50 Hz", "kalman q=1e-06",
                                                             "kalman-regulated q=1e-07"]
    assert make_estimator("compensated+filter", 20.0) == CompensatedFilter(cutoff_hz=20.0)
    assert math.isnan(Classic().tuning) and Kalman(1e-4).tuning == 1e-4
    assert gb.estimation.DEFAULT_TUNINGS["kalman"] == Kalman.default_tunings
    with pytest.raises(InvalidParameterError, match="carries its tuning"):
        gb.estimation.as_estimator(Kalman(), 1e-6)
    assert gb.estimation.as_estimator(None) == Compensated()  # the paper's algorithm (2)


def test_the_computer_rate_is_the_one_sample_period(onboard, reference_budget):
    """The estimators read the samples' values, never their times: the budget's rate is the sample period."""
    rng = np.random.default_rng(5)
    beta = 1e-2 + 1e-6 * rng.standard_normal((200, 3))
    Q = 0.1 + 1e-6 * rng.standard_normal((200, 3))
    d = _data(beta, Q, np.zeros(3))
    other_times = Measurements(3.0 * d.t, beta, Q, np.zeros(3))
    for e in (make_estimator("compensated"), make_estimator("compensated+filter", 100.0), Kalman(1e-6)):
        np.testing.assert_array_equal(e.estimate(d, onboard), e.estimate(other_times, onboard))
    slower = Onboard.of(onboard.orientation, None, reference_budget.replace(rate_hz=1000.0))
    assert not np.array_equal(Kalman(1e-6).estimate(d, onboard), Kalman(1e-6).estimate(d, slower))
