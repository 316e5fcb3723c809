"""The extended Kalman filter of the block: the gyros (1) with the angular velocity as a random walk.

State ``xi = (beta (3), beta' (3), w (3))``; model, discretization and process noise of
:mod:`gyroblock.estimation.models` (``kalman_model``: RK4 steps of the continuous model with the
measured Q held over the sample; ``kalman_process_noise``: the random walk of w of spectral density
q and the noise of the measured Q); measurement ``beta_m,k = beta_k + n_k``, R = s_beta^2 I
(:func:`gyroblock.estimation.noise.kalman_design_noise`). One step, from sample k to k+1::

    xi-   = RK4(xi_k, Q_m,k)                     P-   = Phi_k P_k Phi_k^T + Qd_k
    K     = P- H^T (H P- H^T + R)^{-1}           H    = (I, 0, 0)
    xi_k+1 = xi- + K (beta_m,k+1 - H xi-)        P_k+1 = (I - K H) P- (I - K H)^T + K R K^T  (Joseph form)

with Phi_k, Gamma_Q and the continuous Jacobian F_k of Qd_k taken by CasADi at the current
estimate (extended: the gimbal angle turns the input axis, ``d_2(beta) = cos(beta) n_2 +
sin(beta) n_3``, and the B term couples the axes). The whole run is one CasADi ``mapaccum``.

Start: ``xi_0 = (beta_m,0, beta'_0, x0)`` with beta'_0 the differentiator history of the sampled
computer (:data:`gyroblock.robustness.engine.STARTS`) and ``P_0`` the filter's steady covariance at
rest (:func:`gyroblock.estimation.noise.kalman_steady_state`): the filter was running, in its steady
state, before the computer's first sample, so the step response shows the steady filter's
dynamics, not the decay of an arbitrary prior.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from ..casadi_io import evaluate_in_chunks
from ..codegen import compile_function
from ..model import theta_rad, zero_order_vector
from .computer import Onboard
from .models import kalman_model, kalman_process_noise, kalman_substeps
from .noise import KalmanSteadyState, kalman_design_noise, kalman_steady_state

__all__ = ["ekf_run", "ekf_step_function", "ekf_trajectory_function", "steady_filter"]


@lru_cache(maxsize=8)
def ekf_step_function(n_sub: int, compiled: bool = True) -> ca.Function:
    """One EKF step (module docstring): ``(xi, P (81), beta_next, Q, theta, p, h, q, r2, sq2) -> (xi, P)``.

    Compiled C when possible (:mod:`gyroblock.codegen`: about 6 times faster than the virtual
    machine); the chained runs call it. ``compiled=False``: the symbolic (SX) function itself, the
    same expressions (for a caller that builds on them: the onboard code, :mod:`gyroblock.onboard`).
    """
    xi, Pv = ca.SX.sym("xi", 9), ca.SX.sym("P", 81)
    bn, Q = ca.SX.sym("beta_next", 3), ca.SX.sym("Q", 3)
    theta, p = ca.SX.sym("theta", 9), ca.SX.sym("p", len(zero_order_vector(None)))
    h, q, r2, sq2 = ca.SX.sym("h"), ca.SX.sym("q"), ca.SX.sym("r2"), ca.SX.sym("sq2")
    P = ca.reshape(Pv, 9, 9)
    xm, Phi, GQ, F, G = kalman_model(n_sub)(xi, Q, theta, p, h)
    Qd = kalman_process_noise(F, G, GQ, h, q, sq2, n_sub)
    Pm = ca.mtimes([Phi, P, Phi.T]) + Qd
    S = Pm[0:3, 0:3] + r2 * ca.SX.eye(3)
    K = ca.solve(S, Pm[0:3, :]).T
    xn = xm + ca.mtimes(K, bn - xm[0:3])
    IKH = ca.SX.eye(9) - ca.horzcat(K, ca.SX.zeros(9, 6))
    Pn = ca.mtimes([IKH, Pm, IKH.T]) + r2 * ca.mtimes(K, K.T)
    Pn = 0.5 * (Pn + Pn.T)
    f = ca.Function(f"ekf_step_{n_sub}", [xi, Pv, bn, Q, theta, p, h, q, r2, sq2], [xn, ca.vec(Pn)],
                    ["xi", "P", "beta_next", "Q", "theta", "p", "h", "q", "r2", "sq2"], ["xi_next", "P_next"])
    return (compile_function(f) or f) if compiled else f


@lru_cache(maxsize=32)
def ekf_trajectory_function(n_sub: int, n_steps: int) -> ca.Function:
    """``n_steps`` EKF steps chained (CasADi ``mapaccum``: xi and P accumulated).

    CasADi's graph costs about 10 kB a step: :func:`ekf_run` chains at most
    :data:`gyroblock.casadi_io.CHUNK_STEPS` steps (:func:`gyroblock.casadi_io.evaluate_in_chunks`).
    """
    return ekf_step_function(n_sub).mapaccum(f"ekf_{n_sub}_{n_steps}", n_steps, 2)


@lru_cache(maxsize=256)
def steady_filter(onboard: Onboard, q: float) -> KalmanSteadyState:
    """:func:`gyroblock.estimation.noise.kalman_steady_state` at rest, cached (the start covariance of every run)."""
    return kalman_steady_state(onboard, q)


def ekf_run(onboard: Onboard, q: float, beta: np.ndarray, Q: np.ndarray, dbeta0: Any = None, x0: Any = None
            ) -> tuple[np.ndarray, np.ndarray]:
    """Run the EKF over sampled measurements.

    Parameters
    ----------
    onboard : Onboard
        The filter's model (nominal mounting and gyros); its rate is the sample rate, its noise R
        and the Q noise of the model.
    q : float
        Spectral density of w' of the model, rad^2/s^3 (the tuning).
    beta, Q : (n, 3) ndarray
        Measured samples.
    dbeta0 : (3,), optional
        beta' at the first sample (default 0: at rest).
    x0 : (3,), optional
        The rate estimate at the first sample (default 0).

    Returns
    -------
    w : (n, 3) ndarray
        The rate estimates at the samples, rad/s.
    sd : (n, 3) ndarray
        The filter's own standard deviation of each rate estimate (sqrt of P's diagonal), rad/s.
    """
    h = onboard.sample_period("the Kalman filter (a sampled-data filter)")
    params = onboard.params
    n_sub = kalman_substeps(h, max(g.c / g.A for g in params))
    ks = steady_filter(onboard, float(q))
    b = np.asarray(beta, float)
    qm = np.asarray(Q, float)
    n = b.shape[0]
    xi0 = np.concatenate([b[0], np.zeros(3) if dbeta0 is None else np.asarray(dbeta0, float),
                          np.zeros(3) if x0 is None else np.asarray(x0, float)])
    P0 = ks.P_filt.reshape(-1, order="F")
    r2, sq2 = kalman_design_noise(onboard.noise)
    w = np.empty((n, 3))
    sd = np.empty((n, 3))
    w[0] = xi0[6:9]
    sd[0] = np.sqrt(np.diag(ks.P_filt)[6:9])
    if n > 1:
        X, PP = evaluate_in_chunks(lambda size: ekf_trajectory_function(n_sub, size), n - 1,
                                   [xi0, P0, b[1:].T, qm[:-1].T, theta_rad(onboard.orientation), zero_order_vector(params), h,
                                    float(q), r2, sq2], per_step=[2, 3], n_accum=2,
                                   rows={1: [10 * k for k in range(6, 9)]})  # column-major vec: P[k, k] at 10 k
        w[1:] = X[6:9].T
        sd[1:] = np.sqrt(np.maximum(PP.T, 0.0))
    return w, sd
