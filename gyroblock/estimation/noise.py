"""The exact noise of the onboard estimate at the sampling rate: discrete Lyapunov and Riccati equations.

For an onboard estimator written as the linear system of :mod:`gyroblock.estimation.models`,
``z_{k+1} = Phi z_k + Gamma e_{k+1}`` with white sensor noises ``e = (n, m)`` of covariance
``W = diag(s_beta^2 I, s_Q^2 I)`` (:class:`~gyroblock.error_budget.SensorNoise`, quantization as
white noise of variance step^2/12), the stationary covariance of z solves the discrete Lyapunov
equation::

    S = Phi S Phi^T + Gamma W Gamma^T,        noise covariance of the estimate = C S C^T

(:func:`noise_covariance`; numerically by scipy, symbolically for the design NLP by
:func:`noise_variance_function`, a CasADi MX function of the orientation). It is exact for the
linearized estimator at its sampling rate: the differences that feed beta' and beta'', the
discrete scheme and the filters are all inside Phi.

The Kalman filter's gain is the steady state of the discrete Riccati equation of its model
(:func:`kalman_steady_state`, scipy's ``solve_discrete_are``): the predicted covariance
``P = Phi P Phi^T + Qd - Phi P H^T (H P H^T + R)^{-1} H P Phi^T``; its residual as a CasADi
expression (:func:`kalman_dare_residual`) lets the design NLP keep P as variables.

Every function here linearizes at rest (beta = 0, w = 0) unless an operating point (beta0, w0)
is given: the design uses rest, which leaves the estimate's noise within O(beta) ~ 2 % of its value
at the paper's step (beta ~ 1 deg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg as sla

from ..error_budget import ErrorBudget, SensorNoise, as_budget, rate_equivalent_noise
from ..errors import InvalidParameterError
from .models import (
    LINEAR_ESTIMATORS,
    METHOD_THETA,
    filter_coefficient,
    kalman_model,
    kalman_noise_model,
    kalman_process_noise,
    kalman_substeps,
    linear_model,
    linear_model_function,
    operating_point,
)
from ..model import check_output_axes, theta_rad, zero_order_vector
from ..orientation import BlockOrientation
from ..params import as_gyro_triple
from ..validation import choice, integer, positive_scalar

__all__ = [
    "BETA_NOISE_FLOOR_RAD",
    "KalmanSteadyState",
    "dlyap",
    "estimator_noise_model",
    "isotropic_static_variance",
    "kalman_dare_residual",
    "kalman_design_noise",
    "kalman_steady_state",
    "noise_covariance",
    "noise_rms_rad_s",
    "noise_variance_function",
    "noise_weights",
    "sensor_scale",
    "static_error_covariance",
    "static_error_floor_pct",
]

#: the measurement-noise floor of the Kalman filter's model, rad: a filter needs R > 0, so a budget
#: without beta noise designs it for a 1e-9 rad reading (30 bits over +-1 rad)
BETA_NOISE_FLOOR_RAD = 1e-9


def noise_weights(noise: SensorNoise) -> np.ndarray:
    """W = diag(s_beta^2 (3), s_Q^2 (3)), the covariance of e = (n, m) per sample."""
    return np.diag([noise.beta_total**2] * 3 + [noise.Q_total**2] * 3)


def dlyap(Phi: np.ndarray, V: np.ndarray) -> np.ndarray:
    """S with ``S = Phi S Phi^T + V`` (symmetrized); raises when Phi is not Schur stable.

    Raises
    ------
    InvalidParameterError
        A spectral radius >= 1: the estimator is unstable and has no stationary noise.
    """
    rho = float(np.max(np.abs(np.linalg.eigvals(Phi)))) if Phi.size else 0.0
    if rho >= 1.0:
        raise InvalidParameterError(
            f"the estimator is unstable at this rate (spectral radius {rho:.6g} >= 1): it has no stationary noise; "
            "expected a stable orientation and scheme (e.g. backward_euler)"
        )
    S = sla.solve_discrete_lyapunov(Phi, V)
    return 0.5 * (S + S.T)


def _check_name(estimator: str) -> str:
    return choice(estimator, "estimator", LINEAR_ESTIMATORS)


def _sampled(budget: ErrorBudget) -> float:
    if budget.rate_hz is None:
        raise InvalidParameterError(
            "budget.rate_hz is None: the noise of a sampled estimator needs a sampling rate; expected a budget "
            "with rate_hz > 0 (e.g. ErrorBudget.reference())"
        )
    return 1.0 / budget.rate_hz


@dataclass(frozen=True)
class KalmanSteadyState:
    """The steady state of the Kalman filter of :mod:`gyroblock.estimation.models` at one point.

    Attributes
    ----------
    Phi, Gamma_Q, Qd : ndarray
        The filter's discrete model of one sample (9x9, 9x3, 9x9).
    R : (3, 3) ndarray
        Measurement-noise covariance of beta, rad^2.
    P_pred, P_filt : (9, 9) ndarray
        Steady predicted and filtered (after the measurement) error covariances.
    K : (9, 3) ndarray
        Steady gain.
    n_sub : int
        RK4 substeps per sample.
    q : float
        Spectral density of w' of the model, rad^2/s^3.
    """

    Phi: np.ndarray
    Gamma_Q: np.ndarray
    Qd: np.ndarray
    R: np.ndarray
    P_pred: np.ndarray
    P_filt: np.ndarray
    K: np.ndarray
    n_sub: int
    q: float

    @property
    def rate_covariance(self) -> np.ndarray:
        """The w block of the filtered covariance, (rad/s)^2 (3, 3)."""
        return self.P_filt[6:9, 6:9]

    @property
    def rate_rms_rad_s(self) -> float:
        """sqrt(trace / 3) of :attr:`rate_covariance`: the filter's own RMS rate error per axis."""
        return float(math.sqrt(max(np.trace(self.rate_covariance), 0.0) / 3.0))

    @property
    def closed_loop(self) -> np.ndarray:
        """(I - K H) Phi, the error dynamics of the steady filter."""
        Hm = np.hstack([np.eye(3), np.zeros((3, 6))])
        return (np.eye(9) - self.K @ Hm) @ self.Phi


def kalman_design_noise(noise: SensorNoise) -> tuple[float, float]:
    """(R scale s_beta^2 with the floor :data:`BETA_NOISE_FLOOR_RAD`, s_Q^2) of the filter's model."""
    return max(noise.beta_total, BETA_NOISE_FLOOR_RAD) ** 2, noise.Q_total**2


def kalman_steady_state(orientation: BlockOrientation, budget: ErrorBudget, q: float, params: Any = None,
                        beta0: Any = None, w0: Any = None) -> KalmanSteadyState:
    """Steady-state Kalman filter of the block at (beta0, w0) (default rest): scipy's discrete ARE.

    Parameters
    ----------
    orientation : BlockOrientation
        Nominal mounting (the filter's model).
    budget : ErrorBudget
        Its rate and sensor noise set the sample period and R = s_beta^2 I, the measured Q's
        noise enters Qd (:func:`gyroblock.estimation.models.kalman_process_noise`).
    q : float
        Spectral density of w' in the model, rad^2/s^3 (> 0): the tuning.
    """
    b = as_budget(budget)
    h = _sampled(b)
    qq = positive_scalar(q, "q")
    gy = as_gyro_triple(params)
    p = zero_order_vector(gy)
    n_sub = kalman_substeps(h, max(g.c / g.A for g in gy))
    b0 = np.zeros(3) if beta0 is None else np.asarray(beta0, float)
    ww = np.zeros(3) if w0 is None else np.asarray(w0, float)
    xi0 = np.concatenate([b0, np.zeros(3), ww])
    th = theta_rad(orientation)
    Q0 = _steady_Q(th, p, b0, ww)
    out = kalman_model(n_sub)(xi0, Q0, th, p, h)
    _, Phi, GQ, F, G = (np.asarray(v.full()) for v in out)
    r2, sq2 = kalman_design_noise(b.noise)
    Qd = kalman_process_noise(F, G, GQ, h, qq, sq2, n_sub)
    Qd = 0.5 * (Qd + Qd.T)
    R = r2 * np.eye(3)
    Hm = np.hstack([np.eye(3), np.zeros((3, 6))])
    P = sla.solve_discrete_are(Phi.T, Hm.T, Qd, R)
    P = 0.5 * (P + P.T)
    S = Hm @ P @ Hm.T + R
    K = np.linalg.solve(S, Hm @ P).T
    Pf = (np.eye(9) - K @ Hm) @ P
    return KalmanSteadyState(Phi, GQ, Qd, R, P, 0.5 * (Pf + Pf.T), K, n_sub, qq)


def _steady_Q(theta: np.ndarray, p: np.ndarray, beta0: np.ndarray, w0: np.ndarray) -> np.ndarray:
    return np.asarray(_steady_Q_function()(theta, p, beta0, w0).full()).ravel()


@cache
def _steady_Q_function() -> ca.Function:
    theta, p, b0, w0 = ca.SX.sym("theta", 9), ca.SX.sym("p", len(zero_order_vector(None))), ca.SX.sym("b", 3), \
        ca.SX.sym("w", 3)
    return ca.Function("steady_Q", [theta, p, b0, w0], [operating_point(theta, p, b0, w0)])


def estimator_noise_model(orientation: BlockOrientation, budget: ErrorBudget, estimator: str = "compensated",
                          tuning: float | None = None, *, params: Any = None, method: str = "backward_euler",
                          order: int = 2, beta0: Any = None, w0: Any = None):
    """The :class:`~gyroblock.estimation.models.LinearModel` of an estimator (numeric).

    ``tuning``: the cutoff in Hz of "compensated+filter" (inf: no filter), q in rad^2/s^3 of
    "kalman"; ignored by the others.
    """
    b = as_budget(budget)
    name = _check_name(estimator)
    check_output_axes(orientation) if name in ("compensated", "compensated+filter") else None
    gy = as_gyro_triple(params)
    p = zero_order_vector(gy)
    th = theta_rad(orientation)
    if name == "kalman":
        if tuning is None:
            raise InvalidParameterError("tuning must be the Kalman filter's q (rad^2/s^3, > 0), got None")
        ks = kalman_steady_state(orientation, b, tuning, gy, beta0, w0)
        return kalman_noise_model(ks.Phi, ks.Gamma_Q, ks.K)
    h = _sampled(b) if name in ("compensated", "compensated+filter") else (b.h or 1.0)
    a = 0.0
    nord = 0
    if name == "compensated+filter":
        if tuning is None:
            raise InvalidParameterError("tuning must be the filter's cutoff in Hz (> 0, inf = no filter), got None")
        cut = float(tuning)
        if not cut > 0:
            raise InvalidParameterError(f"tuning (cutoff_hz) must be > 0, got {tuning!r}")
        a = filter_coefficient(cut, h)
        nord = integer(order, "order", minimum=1, maximum=8)
    choice(method, "method", tuple(METHOD_THETA))
    return linear_model("compensated" if name == "compensated+filter" else name, th, p, h, beta0, w0,
                        method=method, order=nord, a=a)


def noise_covariance(orientation: BlockOrientation, budget: ErrorBudget, estimator: str = "compensated",
                     tuning: float | None = None, **kwargs: Any) -> np.ndarray:
    """Stationary covariance (3, 3) of the estimate's noise, (rad/s)^2: ``C S C^T`` (module docstring).

    Parameters
    ----------
    orientation : BlockOrientation
    budget : ErrorBudget
        Its sensor noise and rate (a sampled budget for the compensated and Kalman estimators).
    estimator : {"classic", "classic-static", "compensated", "compensated+filter", "kalman"}
    tuning : float, optional
        Cutoff (Hz) of the filter, q (rad^2/s^3) of the Kalman filter.
    **kwargs
        ``params``, ``method``, ``order``, ``beta0``, ``w0`` of :func:`estimator_noise_model`.
    """
    b = as_budget(budget)
    m = estimator_noise_model(orientation, b, estimator, tuning, **kwargs)
    S = dlyap(m.Phi, m.Gamma @ noise_weights(b.noise) @ m.Gamma.T)
    V = m.C @ S @ m.C.T
    return 0.5 * (V + V.T)


def noise_rms_rad_s(orientation: BlockOrientation, budget: ErrorBudget, estimator: str = "compensated",
                    tuning: float | None = None, params: Any = None, **kwargs: Any) -> float:
    """RMS over the three axes of the stationary noise of the estimate, rad/s: sqrt(trace(C S C^T) / 3).

    The exact noise of the linearized estimator at the budget's sampling rate
    (:func:`noise_covariance`); at rest unless ``beta0``/``w0`` are given.
    """
    V = noise_covariance(orientation, budget, estimator, tuning, params=params, **kwargs)
    return float(math.sqrt(max(np.trace(V), 0.0) / 3.0))


# --------------------------------------------------------------------------------------------
# symbolic forms for the design NLP


@cache
def noise_variance_function(estimator: str = "compensated", method: str = "backward_euler", order: int = 2
                            ) -> ca.Function:
    """CasADi (MX) Function ``(theta (9), p, h, a, s_b2, s_q2) -> v``: the mean noise variance per axis.

    ``v = trace(C S C^T) / 3`` with S from the discrete Lyapunov equation solved as the linear
    system ``(I - Phi kron Phi) vec S = vec(Gamma W Gamma^T)`` (exact, differentiable; LAPACK's LU, 4.5x
    faster in the noise-aware design than CasADi's default sparse QR of this dense system); the
    model at rest (:func:`gyroblock.estimation.models.linear_model_function`). ``a`` is the filter
    coefficient of "compensated+filter" (:func:`gyroblock.estimation.models.filter_coefficient`).
    """
    name = choice(estimator, "estimator", LINEAR_ESTIMATORS[:4])
    nord = order if name == "compensated+filter" else 0
    kind = "compensated" if name == "compensated+filter" else name
    lm = linear_model_function(kind, method, nord)
    theta, p = ca.MX.sym("theta", 9), ca.MX.sym("p", lm.size1_in(1))
    h, a, sb2, sq2 = ca.MX.sym("h"), ca.MX.sym("a"), ca.MX.sym("s_b2"), ca.MX.sym("s_q2")
    Phi, Gam, C = lm(theta, p, h, ca.DM.zeros(3), ca.DM.zeros(3), a)
    n = lm.size1_out(0)
    W = ca.diag(ca.vertcat(sb2, sb2, sb2, sq2, sq2, sq2))
    V = ca.mtimes([Gam, W, Gam.T])
    L = ca.DM.eye(n * n) - ca.kron(Phi, Phi)
    s = ca.solve(L, ca.vec(V), "lapacklu")
    S = ca.reshape(s, n, n)
    v = ca.trace(ca.mtimes([C, S, C.T])) / 3.0
    return ca.Function(f"noise_variance_{name.replace('-', '_').replace('+', '_')}_{method}_{nord}", [theta, p, h, a, sb2, sq2], [v],
                       ["theta", "p", "h", "a", "s_b2", "s_q2"], ["v"])


def kalman_dare_residual(theta: Any, p: Any, h: float, q: Any, r2: float, sq2: float, P: Any, n_sub: int) -> Any:
    """``Phi P Phi^T + Qd - Phi P H^T (H P H^T + R)^{-1} H P Phi^T - P`` at rest, CasADi.

    ``P`` the (9, 9) symbolic predicted covariance; the model of
    :func:`gyroblock.estimation.models.kalman_model` linearized at rest (theta symbolic).
    """
    f = kalman_model(n_sub)
    _, Phi, GQ, F, G = f(ca.DM.zeros(9), ca.DM.zeros(3), theta, p, h)
    Qd = kalman_process_noise(F, G, GQ, h, q, sq2, n_sub)
    Hm = ca.horzcat(ca.DM.eye(3), ca.DM.zeros(3, 6))
    S = ca.mtimes([Hm, P, Hm.T]) + r2 * ca.DM.eye(3)
    PH = ca.mtimes([Phi, P, Hm.T])
    return ca.mtimes([Phi, P, Phi.T]) + Qd - ca.mtimes([PH, ca.solve(S, PH.T)]) - P


def sensor_scale(budget: ErrorBudget, params: Any = None) -> float:
    """sigma_in of the budget's noise (:func:`gyroblock.error_budget.rate_equivalent_noise`), rad/s."""
    return rate_equivalent_noise(as_budget(budget).noise, as_gyro_triple(params))


# --------------------------------------------------------------------------------------------
# the static error the budget leaves (first order)


def static_error_covariance(orientation: BlockOrientation, budget: ErrorBudget, w: Any) -> np.ndarray:
    """First-order covariance (3, 3) of the static error of an estimator with the nominal model, (rad/s)^2.

    At the steady state of a constant rate w every estimator that inverts the nominal steady form
    of (1) (classic-static, compensated, filtered, Kalman) reads ``x - w = g_x^{-1} (g_true -
    g_nom)(w)``: with ``g_x = diag(H) N_in`` at beta = 0, a mounting rotation of gyro i by
    ``(t_out, t_in, t_spin)`` turns its input axis to ``n_2 - t_spin n_1 + t_out n_3`` and a
    relative error r of H_i scales its row, so::

        Cov(x - w) = N_in^{-1} D N_in^{-T},  D_ii = s_mis^2 ((n^i_1 . w)^2 + (n^i_3 . w)^2) + s_par^2 (n^i_2 . w)^2

    (s_mis in rad, the budget's misalignment; s_par its parameter spread; the other parameters do
    not enter the steady state: the computer measures Q). The neglected terms are O(beta) ~ 2 %
    of it at the paper's step (beta ~ 1 deg).
    """
    b = as_budget(budget)
    sm = b.misalignment_arcmin * math.pi / (180.0 * 60.0)
    ww = np.asarray(w, float)
    N = orientation.dcms
    D = np.array([sm**2 * ((N[i][0] @ ww) ** 2 + (N[i][2] @ ww) ** 2) + b.param_spread**2 * (N[i][1] @ ww) ** 2
                  for i in range(3)])
    Ni = np.linalg.inv(orientation.input_axes)
    V = Ni @ np.diag(D) @ Ni.T
    return 0.5 * (V + V.T)


def static_error_floor_pct(orientation: BlockOrientation, budget: ErrorBudget, w: Any, n_draws: int = 20000,
                           seed: int = 0, quantile: float = 95.0) -> float:
    """The ``quantile`` of the worst axis' ``|x_j - w_j| / |w_j| * 100`` of the first-order static error.

    Gaussian draws of :func:`static_error_covariance` (seeded): the floor of ``bias_p95_pct``
    that no estimator with the nominal model removes, whatever its noise and dynamics.
    """
    V = static_error_covariance(orientation, budget, w)
    ww = np.abs(np.asarray(w, float))
    L = np.linalg.cholesky(V + 1e-300 * np.eye(3)) if np.any(V) else np.zeros((3, 3))
    z = np.random.default_rng(np.random.SeedSequence(seed)).standard_normal((integer(n_draws, "n_draws", minimum=100), 3))
    e = z @ L.T
    return float(np.percentile(np.max(np.abs(e) / ww * 100.0, axis=1), quantile))


def isotropic_static_variance(N_in: Any, misalignment_rad: Any, param_spread: Any, w_norm: Any) -> Any:
    """Mean per-axis variance of :func:`static_error_covariance` for a rate of norm ``w_norm`` in a
    uniformly random direction: ``(|w|^2 / 3)(2 s_mis^2 + s_par^2) ||N_in^{-1}||_F^2 / 3``.

    (``E (n . w)^2 = |w|^2 / 3`` for a unit n.) CasADi or numpy ``N_in``: the design criterion's term.
    """
    if isinstance(N_in, (ca.SX, ca.MX)):
        Ni = ca.inv(N_in)
        fro2 = ca.sum1(ca.sum2(Ni * Ni))
    else:
        fro2 = float(np.sum(np.linalg.inv(np.asarray(N_in, float)) ** 2))
    return (w_norm**2 / 3.0) * (2.0 * misalignment_rad**2 + param_spread**2) * fro2 / 3.0
