"""Tests of gyroblock.estimation.noise, models and static_error: Lyapunov and Riccati solutions, the
symbolic forms of the design NLP (each estimator's own), the Kalman filter's discretization, the static
error floor."""

import math

import casadi as ca
import numpy as np
import pytest
import scipy.linalg as sla

import gyroblock as gb
from gyroblock.estimation import noise as nm
from gyroblock.errors import InvalidParameterError
from gyroblock.estimation.kalman import ekf_trajectory_function
from gyroblock.estimation import Classic, ClassicStatic, Compensated, CompensatedFilter, Kalman, Onboard, make_estimator
from gyroblock.estimation import static_error as se
from gyroblock.estimation.models import kalman_model, kalman_process_noise
from gyroblock.model import theta_rad, zero_order_vector
from gyroblock.robustness import ARCMIN, static_error_sensitivity

W_STEP = np.full(3, 0.10472)


def test_dlyap_residual_and_unstable_refusal():
    rng = np.random.default_rng(0)
    Phi = 0.5 * rng.standard_normal((6, 6)) / 3
    V = rng.standard_normal((6, 6))
    V = V @ V.T
    S = nm.dlyap(Phi, V)
    assert np.abs(S - Phi @ S @ Phi.T - V).max() < 1e-12 * np.abs(S).max()
    with pytest.raises(InvalidParameterError, match="spectral radius"):
        nm.dlyap(np.diag([1.0, 0.5]), np.eye(2))


@pytest.mark.parametrize("estimator, tuning", [("compensated", None), ("compensated+filter", 50.0),
                                               ("classic", None), ("classic-static", None)])
def test_symbolic_noise_variance_equals_numeric(j_optimal_40, reference_budget, estimator, tuning):
    """The design NLP's MX Lyapunov solve and scipy's agree (the estimator's one model, two solvers)."""
    e = make_estimator(estimator, tuning)
    onboard = Onboard.of(j_optimal_40.orientation, None, reference_budget)
    v = e.noise_variance_function()(theta_rad(onboard.orientation), e.design_parameters(onboard))
    ref = e.noise_rms_rad_s(onboard) ** 2
    assert float(v) == pytest.approx(ref, rel=1e-8)  # two direct linear solves of a 9..15-state system


def test_filter_at_infinite_cutoff_is_the_compensated_noise(j_optimal_40, reference_budget):
    onboard = Onboard.of(j_optimal_40.orientation, None, reference_budget)
    comp = Compensated().noise_rms_rad_s(onboard)
    assert CompensatedFilter(math.inf).noise_rms_rad_s(onboard) == pytest.approx(comp, rel=1e-12)
    # and a finite cutoff filters: the noise falls roughly as cutoff^(3/2) for two sections
    n50, n5 = (CompensatedFilter(c).noise_rms_rad_s(onboard) for c in (50.0, 5.0))
    assert n5 < n50 / 10 < comp / 10
    # one CasADi model serves every cutoff (the coefficient is a number it takes)
    assert CompensatedFilter(5.0).model_function() is CompensatedFilter(50.0).model_function()


def test_static_error_covariance_against_casadi_sensitivity(j_optimal_40, reference_budget):
    """The closed form against the Jacobian of the two steady states (CasADi root-finders, all terms)."""
    o, b = j_optimal_40.orientation, reference_budget
    V = se.static_error_covariance(o, b, W_STEP) / np.outer(W_STEP, W_STEP) * 1e4  # %^2
    S = static_error_sensitivity(o)
    ref = (S.misalignment @ S.misalignment.T) * (b.misalignment_arcmin * ARCMIN) ** 2 + \
        (S.params @ S.params.T) * b.param_spread**2
    # the closed form drops the O(beta) terms (beta ~ 1 deg at the step): measured 0.3-1 %
    np.testing.assert_allclose(np.diag(V), np.diag(ref), rtol=0.03)
    # isotropic variance = the average over the three axis directions of the same norm (E (n.w)^2 = |w|^2/3)
    wn = np.linalg.norm(W_STEP)
    avg = np.mean([np.trace(se.static_error_covariance(o, b, wn * e)) / 3 for e in np.eye(3)])
    iso = se.isotropic_static_variance(o.input_axes, b.misalignment_arcmin * ARCMIN, b.param_spread, wn)
    assert iso == pytest.approx(avg, rel=1e-12)
    assert se.static_error_floor_pct(o, b, W_STEP) > 0.2  # the J-optimal block: about 0.27 % (p95 worst axis)


def test_kalman_discretization_against_matrix_exponential(j_optimal_40, reference_budget):
    """RK4's Phi and the quadrature Qd against expm and Van Loan's exact integral (scipy)."""
    o, b = j_optimal_40.orientation, reference_budget
    h, q = b.h, 1e-6
    _, Phi, _, F, G = (np.asarray(v.full()) for v in kalman_model(1)(np.zeros(9), np.zeros(3), theta_rad(o),
                                                                        zero_order_vector(None), h))
    np.testing.assert_allclose(Phi, sla.expm(F * h), atol=1e-7)  # RK4: local error (|F| h)^5 / 120 ~ 1e-8
    n = 9
    Cv = np.zeros((2 * n, 2 * n))  # Van Loan: exp([[-F, G q G^T], [0, F^T]] h)
    Cv[:n, :n], Cv[:n, n:], Cv[n:, n:] = -F, q * G @ G.T, F.T
    E = sla.expm(Cv * h)
    Qd_exact = E[n:, n:].T @ E[:n, n:]
    Qd = kalman_process_noise(F, G, np.zeros((9, 3)), h, q, 0.0, 1)
    np.testing.assert_allclose(Qd, Qd_exact, rtol=1e-4, atol=1e-6 * np.abs(Qd_exact).max())


def test_kalman_covariance_recursion_converges_to_scipy_dare(j_optimal_40, reference_budget):
    """The EKF's own covariance steps (compiled CasADi) reach scipy's discrete ARE solution."""
    o, b = j_optimal_40.orientation, reference_budget
    q = 1e-6
    ks = Kalman(q).steady_state(Onboard.of(o, None, b))
    P0 = np.diag([1e-10] * 3 + [1e-4] * 3 + [1e-2] * 3)
    n = 3000  # slowest mode |z| = 0.990 a step: its covariance decays as 0.98^n ~ 1e-26
    r2, sq2 = nm.kalman_design_noise(b.noise)
    _, PP = ekf_trajectory_function(ks.n_sub, n)(np.zeros(9), P0.reshape(-1, order="F"), np.zeros((3, n)),
                                                 np.zeros((3, n)), theta_rad(o), zero_order_vector(None), b.h, q, r2, sq2)
    P = np.asarray(PP.full())[:, -1].reshape(9, 9, order="F")
    np.testing.assert_allclose(P, ks.P_filt, rtol=1e-6, atol=1e-9 * np.abs(ks.P_filt).max())
    # and the DARE residual of the NLP's CasADi expression vanishes at scipy's solution
    res = nm.kalman_dare_residual(ca.DM(theta_rad(o)), ca.DM(zero_order_vector(None)), b.h, q, r2, sq2,
                                  ca.DM(ks.P_pred), ks.n_sub)
    assert np.abs(np.asarray(res)).max() < 1e-9 * np.abs(ks.P_pred).max()


def test_kalman_needs_a_rate_and_a_positive_q(j_optimal_40):
    o = j_optimal_40.orientation
    with pytest.raises(InvalidParameterError, match="budget.rate_hz is None"):
        nm.kalman_steady_state(Onboard.of(o), 1e-6)
    with pytest.raises(InvalidParameterError, match="budget.rate_hz is None"):
        Compensated().noise_rms_rad_s(Onboard.of(o))  # a discrete scheme's noise needs its rate
    assert Classic().noise_rms_rad_s(Onboard.of(o)) == 0.0  # a memoryless reading's holds at any rate
    with pytest.raises(InvalidParameterError, match="q must be > 0"):
        nm.kalman_steady_state(Onboard.of(o, None, gb.ErrorBudget.reference()), 0.0)
    with pytest.raises(InvalidParameterError, match="estimator must be one of"):
        make_estimator("wiener")
    with pytest.raises(InvalidParameterError, match="cutoff"):
        CompensatedFilter(-5.0)
    with pytest.raises(InvalidParameterError, match="Riccati"):
        Kalman().noise_variance_function()
    assert ClassicStatic().noise_rms_rad_s(Onboard.of(o, None, gb.ErrorBudget.reference())) > 0
