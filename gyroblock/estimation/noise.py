"""The exact noise of the onboard estimate at the sampling rate: discrete Lyapunov and Riccati equations.

For an onboard estimator written as the linear system of :mod:`gyroblock.estimation.models`,
``z_{k+1} = Phi z_k + Gamma e_{k+1}`` with white sensor noises ``e = (n, m)`` of covariance
``W = diag(s_beta^2 I, s_Q^2 I)`` (:class:`~gyroblock.error_budget.SensorNoise`, quantization as
white noise of variance step^2/12), the stationary covariance of z solves the discrete Lyapunov
equation::

    S = Phi S Phi^T + Gamma W Gamma^T,        noise covariance of the estimate = C S C^T

(:func:`stationary_covariance`; numerically by scipy, symbolically for the design NLP by
:func:`lyapunov_variance_function`, a CasADi MX function of the orientation). It is exact for the
linearized estimator at its sampling rate: the differences that feed beta' and beta'', the
discrete scheme and the filters are all inside Phi. Which (Phi, Gamma, C) is each estimator's
own (:meth:`gyroblock.estimation.estimators.Estimator.linear_model`).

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

from ..error_budget import SensorNoise
from ..errors import InvalidParameterError
from ..model import theta_rad, zero_order_vector
from ..validation import positive_scalar
from .computer import Onboard
from .models import LinearModel, kalman_model, kalman_process_noise, kalman_substeps, operating_point

__all__ = [
    "BETA_NOISE_FLOOR_RAD",
    "KalmanSteadyState",
    "dlyap",
    "kalman_dare_residual",
    "kalman_design_noise",
    "kalman_steady_state",
    "lyapunov_variance_function",
    "noise_weights",
    "rms_of",
    "stationary_covariance",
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


def kalman_steady_state(onboard: Onboard, q: float, beta0: Any = None, w0: Any = None) -> KalmanSteadyState:
    """Steady-state Kalman filter of the block at (beta0, w0) (default rest): scipy's discrete ARE.

    Parameters
    ----------
    onboard : Onboard
        The filter's model (nominal mounting and gyros); its rate sets the sample period, its
        noise R = s_beta^2 I and the measured Q's noise in Qd
        (:func:`gyroblock.estimation.models.kalman_process_noise`).
    q : float
        Spectral density of w' in the model, rad^2/s^3 (> 0): the tuning.
    """
    h = onboard.sample_period("the Kalman filter (a sampled-data filter)")
    qq = positive_scalar(q, "q")
    gy = onboard.params
    p = zero_order_vector(gy)
    n_sub = kalman_substeps(h, max(g.c / g.A for g in gy))
    b0 = np.zeros(3) if beta0 is None else np.asarray(beta0, float)
    ww = np.zeros(3) if w0 is None else np.asarray(w0, float)
    xi0 = np.concatenate([b0, np.zeros(3), ww])
    th = theta_rad(onboard.orientation)
    Q0 = _steady_Q(th, p, b0, ww)
    out = kalman_model(n_sub)(xi0, Q0, th, p, h)
    _, Phi, GQ, F, G = (np.asarray(v.full()) for v in out)
    r2, sq2 = kalman_design_noise(onboard.noise)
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


def stationary_covariance(model: LinearModel, noise: SensorNoise) -> np.ndarray:
    """Stationary covariance (3, 3) of the estimate's noise, (rad/s)^2: ``C S C^T`` (module docstring).

    ``model`` the estimator's numeric linear model, ``noise`` the sensor noise that drives it.
    """
    S = dlyap(model.Phi, model.Gamma @ noise_weights(noise) @ model.Gamma.T)
    V = model.C @ S @ model.C.T
    return 0.5 * (V + V.T)


def rms_of(V: np.ndarray) -> float:
    """RMS over the three axes of a noise covariance: ``sqrt(trace(V) / 3)``."""
    return float(math.sqrt(max(np.trace(V), 0.0) / 3.0))


# --------------------------------------------------------------------------------------------
# symbolic forms for the design NLP


def lyapunov_variance_function(model: ca.Function, name: str) -> ca.Function:
    """CasADi (MX) Function ``(theta (9), e) -> v``: the mean noise variance per axis of a linear estimator.

    ``model`` is the estimator's ``(theta, p, h, beta0, w0, c) -> (Phi, Gamma, C)``
    (:meth:`gyroblock.estimation.estimators.Estimator.model_function`), ``e = (p, h, c, s_b2,
    s_q2)`` its design parameters (:meth:`~gyroblock.estimation.estimators.Estimator.design_parameters`).
    ``v = trace(C S C^T) / 3`` with S from the discrete Lyapunov equation solved as the linear
    system ``(I - Phi kron Phi) vec S = vec(Gamma W Gamma^T)`` (exact, differentiable; LAPACK's LU, 4.5x
    faster in the noise-aware design than CasADi's default sparse QR of this dense system); the
    model at rest.
    """
    nob = model.size1_in(1)
    theta, e = ca.MX.sym("theta", 9), ca.MX.sym("e", nob + 4)
    p, h, c, sb2, sq2 = e[:nob], e[nob], e[nob + 1], e[nob + 2], e[nob + 3]
    Phi, Gam, C = model(theta, p, h, ca.DM.zeros(3), ca.DM.zeros(3), c)
    n = model.size1_out(0)
    W = ca.diag(ca.vertcat(sb2, sb2, sb2, sq2, sq2, sq2))
    V = ca.mtimes([Gam, W, Gam.T])
    L = ca.DM.eye(n * n) - ca.kron(Phi, Phi)
    s = ca.solve(L, ca.vec(V), "lapacklu")
    S = ca.reshape(s, n, n)
    v = ca.trace(ca.mtimes([C, S, C.T])) / 3.0
    return ca.Function(f"noise_variance_{name}", [theta, e], [v], ["theta", "e"], ["v"])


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
