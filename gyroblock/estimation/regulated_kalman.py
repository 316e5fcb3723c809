"""The Kalman filter of the block as it is: the gyros (1), their regulators, beta and Q both measured.

Under the regulator of (1) the feedback moment is a function of the gimbal's state,
``Q_i = kappa_i (q0_i beta_i + q1_i beta_i' + r_i . xi_i)`` (:func:`gyroblock.model.regulator_realization`;
the paper's gyro: ``Q = kappa beta``), so the measured Q is a *measurement* of the state, not an
input: with the reference budget's 1e-6 on Q and kappa = 10 it reads beta to 1e-7 rad, ten times
better than the 1 microradian pick-off. This filter models exactly that.

State ``X = (z, w)``: z the gyros' states of :func:`gyroblock.model.gyro_dynamics_function` (per
gyro beta, beta' and the regulator's own states xi; nz = 2n + sum l_i for n gyros), w (3) the angular velocity,
a random walk of spectral density q (the tuning, rad^2/s^3, isotropic)::

    z' = f(z, w, w')  (the rows of (1) with the nominal regulator),    w' = white noise of density q
    y_k = (beta_m,k, Q_m,k) = H X_k + (n_k, m_k),   H = d(beta, Q)/dX (constant: Q is linear in z)
    R = diag(s_beta^2 I, s_Q^2 I)  (the budget's noises, quantization included; floored at
        :data:`gyroblock.estimation.noise.BETA_NOISE_FLOOR_RAD` and :data:`Q_NOISE_FLOOR`)

Discretization: ``n_sub`` RK4 substeps a sample (:func:`gyroblock.estimation.models.kalman_substeps`),
Phi_k its Jacobian at the estimate (CasADi); the process noise ``Qd = q int_0^h e^{F s} G G^T
e^{F^T s} ds`` of the model linearized at rest, exactly by Van Loan's matrix exponential
(:func:`van_loan_process_noise`; G = dX'/dw' = (-d_1 rows in beta'', I for w)).

Every function is written for n = len(orders) gyros: the three of :class:`~gyroblock.estimation.computer.Onboard`
by default, or a block of n whose equations (1) are passed as ``dynamics`` (the n-gyro computer of
:mod:`gyroblock.redundancy.onboard_n`), so the filter of a redundant block is this one.

One EKF step, sample k to k+1 (:func:`regulated_step_function`)::

    X-   = RK4(X_k)                    P-   = Phi_k P_k Phi_k^T + Qd
    K    = P- H^T (H P- H^T + R)^{-1}
    X_k+1 = X- + K (y_k+1 - H X-)      P_k+1 = (I - K H) P- (I - K H)^T + K R K^T   (Joseph form)

The steady-state filter of the linearized block (:func:`regulated_steady_state`) has the gain
from scipy's discrete ARE at the operating point; ``gain="steady"`` runs the nonlinear
propagation with that fixed gain, ``gain="extended"`` the EKF above started on the steady
covariance (the filter was running, in its steady state, before its first sample).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg as sla

from ..casadi_io import evaluate_in_chunks
from ..codegen import compile_function
from ..model import gyro_dynamics_function, param_vector, theta_rad
from ..validation import positive_scalar
from .computer import Onboard
from .models import kalman_substeps
from .noise import BETA_NOISE_FLOOR_RAD

__all__ = [
    "Q_NOISE_FLOOR",
    "Dynamics",
    "RegulatedSteadyState",
    "classic_gain",
    "corrected_noise_model",
    "filter_run",
    "least_squares_correction",
    "operating_state",
    "regulated_layout",
    "regulated_model",
    "regulated_noise",
    "regulated_run",
    "regulated_steady_state",
    "regulated_step_function",
    "steady_filter_of",
    "van_loan_process_noise",
]

#: the floor of the Q measurement noise in the filter's R, units of Q (a filter needs R > 0)
Q_NOISE_FLOOR = 1e-9


#: the gyros' equations (1) the filter's model is built from: regulator orders -> CasADi Function
Dynamics = Callable[[tuple[int, ...]], ca.Function]


def _tag(dynamics: Dynamics | None) -> str:
    """A suffix of the CasADi names of a model built from other equations than the three-gyro ones."""
    return "" if dynamics is None else f"_{dynamics.__name__}"


def regulated_layout(orders: tuple[int, ...]) -> tuple[int, list[int], list[int]]:
    """(nx, the indices of beta_i in X, the indices of beta_i' in X) for regulator orders ``orders``."""
    ib, idb, k = [], [], 0
    for ell in orders:
        ib.append(k)
        idb.append(k + 1)
        k += 2 + ell
    return k + 3, ib, idb


@lru_cache(maxsize=16)
def regulated_model(orders: tuple[int, ...], n_sub: int, dynamics: Dynamics | None = None) -> ca.Function:
    """One sample of the filter's model, CasADi: ``(X, theta, p, h) -> (X_next, Phi, F, G, H)``.

    ``X_next`` is ``n_sub`` RK4 steps of ``X' = (f(z, w, 0), 0)`` (:func:`gyroblock.model.gyro_dynamics_function`
    with the full parameter vector of :func:`gyroblock.model.param_vector`: the regulator included),
    ``Phi = dX_next/dX``, ``F = dX'/dX`` (continuous, at X), ``G = dX'/dw'`` (nx, 3) and ``H`` (2n, nx),
    the rows of (beta, Q) in X, for the n = len(orders) gyros.

    ``dynamics``: ``orders -> f`` the gyros' equations (1) with that signature, ``(theta (3n), p, z, w,
    dw) -> (dz, Q, ddbeta)``; None: the three-gyro :func:`gyroblock.model.gyro_dynamics_function` (a
    block of n gyros passes its own, :func:`gyroblock.redundancy.gyros.gyro_dynamics_n_function`).
    """
    f = (dynamics or gyro_dynamics_function)(orders)
    n = len(orders)
    nx, ib, _ = regulated_layout(orders)
    nz = nx - 3
    X, theta, h = ca.SX.sym("X", nx), ca.SX.sym("theta", 3 * n), ca.SX.sym("h")
    p = ca.SX.sym("p", f.size1_in(1))
    dw = ca.SX.sym("dw", 3)
    dz, Q, _ = f(theta, p, X[:nz], X[nz:], dw)
    rhs_n = ca.vertcat(dz, dw)
    G = ca.substitute(ca.jacobian(rhs_n, dw), dw, ca.DM.zeros(3))
    rhs = ca.substitute(rhs_n, dw, ca.DM.zeros(3))
    fc = ca.Function("fc", [X, theta, p], [rhs])
    dt = h / n_sub
    y = X
    for _ in range(n_sub):
        k1 = fc(y, theta, p)
        k2 = fc(y + dt / 2 * k1, theta, p)
        k3 = fc(y + dt / 2 * k2, theta, p)
        k4 = fc(y + dt * k3, theta, p)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    Hb = ca.SX.zeros(n, nx)
    for i, j in enumerate(ib):
        Hb[i, j] = 1.0
    Hm = ca.vertcat(Hb, ca.jacobian(Q, X))
    return ca.Function(f"regulated_model_{'_'.join(map(str, orders))}_{n_sub}{_tag(dynamics)}", [X, theta, p, h],
                       [y, ca.jacobian(y, X), ca.jacobian(rhs, X), G, Hm],
                       ["X", "theta", "p", "h"], ["X_next", "Phi", "F", "G", "H"])


def van_loan_process_noise(F: np.ndarray, G: np.ndarray, q: float, h: float) -> np.ndarray:
    """``Qd = q int_0^h e^{F s} G G^T e^{F^T s} ds``, exactly (Van Loan, 1978).

    ``expm([[-F, q G G^T], [0, F^T]] h) = [[., M12], [0, M22]]``, ``Qd = M22^T M12``.
    """
    n = F.shape[0]
    blk = np.zeros((2 * n, 2 * n))
    blk[:n, :n] = -F
    blk[:n, n:] = q * G @ G.T
    blk[n:, n:] = F.T
    E = sla.expm(blk * h)
    Qd = E[n:, n:].T @ E[:n, n:]
    return 0.5 * (Qd + Qd.T)


def regulated_noise(onboard: Onboard) -> tuple[float, float]:
    """(s_beta^2, s_Q^2) of the filter's R: the budget's, floored (module docstring)."""
    nz = onboard.noise
    return max(nz.beta_total, BETA_NOISE_FLOOR_RAD) ** 2, max(nz.Q_total, Q_NOISE_FLOOR) ** 2


@dataclass(frozen=True)
class RegulatedSteadyState:
    """The steady filter of the linearized block at one operating point.

    Attributes
    ----------
    Phi, Qd : (nx, nx) ndarray
        The discrete model of one sample and its process noise.
    H : (2n, nx) ndarray
        The measurement rows of (beta, Q) of the n gyros.
    R : (2n, 2n) ndarray
        Measurement-noise covariance (rad^2; units of Q squared).
    P_pred, P_filt : (nx, nx) ndarray
        Steady predicted and filtered error covariances.
    K : (nx, 2n) ndarray
        Steady gain.
    n_sub : int
        RK4 substeps a sample.
    q : float
        Spectral density of w', rad^2/s^3.
    """

    Phi: np.ndarray
    Qd: np.ndarray
    H: np.ndarray
    R: np.ndarray
    P_pred: np.ndarray
    P_filt: np.ndarray
    K: np.ndarray
    n_sub: int
    q: float

    @property
    def nx(self) -> int:
        """The state's dimension."""
        return int(self.Phi.shape[0])

    @property
    def closed_loop(self) -> np.ndarray:
        """``(I - K H) Phi``: the error dynamics of the steady filter."""
        return (np.eye(self.nx) - self.K @ self.H) @ self.Phi

    @property
    def rate_covariance(self) -> np.ndarray:
        """The w block of the filtered covariance, (rad/s)^2 (3, 3)."""
        return self.P_filt[-3:, -3:]

    @property
    def rate_rms_rad_s(self) -> float:
        """``sqrt(trace / 3)`` of :attr:`rate_covariance`."""
        return float(math.sqrt(max(np.trace(self.rate_covariance), 0.0) / 3.0))


def operating_state(p: np.ndarray, orders: tuple[int, ...], beta0: Any, w0: Any) -> np.ndarray:
    """X at the steady state (beta0, beta' = 0, regulator states at their steady value, w0) of the gyros
    of parameter vector ``p`` (:func:`gyroblock.model.param_vector` layout) and regulator ``orders``."""
    nx, ib, _ = regulated_layout(orders)
    X = np.zeros(nx)
    b0 = np.zeros(len(orders)) if beta0 is None else np.asarray(beta0, float)
    k = 0
    for i, ell in enumerate(orders):
        X[ib[i]] = b0[i]
        if ell:  # xi' = A_c xi + e_l beta = 0: xi = (beta / d_0, 0, ...)
            d0 = p[k + 7]
            X[ib[i] + 2] = b0[i] / d0
        k += 7 + 2 * ell
    X[nx - 3:] = np.zeros(3) if w0 is None else np.asarray(w0, float)
    return X


def regulated_steady_state(onboard: Onboard, q: float, beta0: Any = None, w0: Any = None) -> RegulatedSteadyState:
    """The steady filter at (beta0, w0) (default rest): Phi by CasADi, Qd by Van Loan, K by scipy's DARE.

    ``P = Phi P Phi^T + Qd - Phi P H^T (H P H^T + R)^{-1} H P Phi^T`` (predicted),
    ``K = P H^T (H P H^T + R)^{-1}``, ``P_filt = (I - K H) P`` (:func:`steady_filter_of`).
    """
    h = onboard.sample_period("the regulated Kalman filter (a sampled-data filter)")
    p, orders = param_vector(onboard.params)
    n_sub = kalman_substeps(h, max(g.c / g.A for g in onboard.params))
    X0 = operating_state(p, orders, beta0, w0)
    return steady_filter_of(theta_rad(onboard.orientation), p, orders, h, n_sub, regulated_noise(onboard), q, X0)


def steady_filter_of(theta: np.ndarray, p: np.ndarray, orders: tuple[int, ...], h: float, n_sub: int,
                     noise: tuple[float, float], q: float, X0: np.ndarray, dynamics: Dynamics | None = None
                     ) -> RegulatedSteadyState:
    """The steady filter of the model of :func:`regulated_model` (n = len(orders) gyros) linearized at ``X0``.

    Parameters
    ----------
    theta : (3n,) rad
    p : the gyros' parameter vector
    h : float
        The sample period, s.
    noise : (s_beta^2, s_Q^2)
        R's diagonal per gyro (:func:`regulated_noise`).
    q : float
        Spectral density of w', rad^2/s^3 (> 0).
    """
    qq = positive_scalar(q, "q")
    n = len(orders)
    _, Phi, F, G, Hm = (np.asarray(v.full()) for v in regulated_model(orders, n_sub, dynamics)(X0, theta, p, h))
    Qd = van_loan_process_noise(F, G, qq, h)
    r2, sq2 = noise
    R = np.diag([r2] * n + [sq2] * n)
    P = sla.solve_discrete_are(Phi.T, Hm.T, Qd, R)
    P = 0.5 * (P + P.T)
    K = np.linalg.solve(Hm @ P @ Hm.T + R, Hm @ P).T
    Pf = (np.eye(P.shape[0]) - K @ Hm) @ P
    return RegulatedSteadyState(Phi, Qd, Hm, R, P, 0.5 * (Pf + Pf.T), K, n_sub, qq)


@lru_cache(maxsize=16)
def regulated_step_function(orders: tuple[int, ...], n_sub: int, extended: bool,
                            compiled: bool = True, dynamics: Dynamics | None = None) -> ca.Function:
    """One step of the filter (module docstring): ``(X, P, y_next (2n), theta, p, h, Qd, R, K) -> (X, P, nu)``
    (P, Qd, R, K column-major vectors; ``nu = y_next - H X-`` the innovation; n = len(orders) gyros,
    ``dynamics`` as :func:`regulated_model`).

    ``extended``: the EKF (P propagated, K from it; the input ``K`` unused); else the fixed gain ``K``
    (P passed through). Compiled C when possible (:mod:`gyroblock.codegen`); ``compiled`` False: the
    symbolic Function (to be called inside another CasADi graph, as the onboard code does).
    """
    nx, ny = regulated_layout(orders)[0], 2 * len(orders)
    model = regulated_model(orders, n_sub, dynamics)
    X, Pv, yn = ca.SX.sym("X", nx), ca.SX.sym("P", nx * nx), ca.SX.sym("y_next", ny)
    theta, p, h = ca.SX.sym("theta", model.size1_in(1)), ca.SX.sym("p", model.size1_in(2)), ca.SX.sym("h")
    Qv, Rv, Kv = ca.SX.sym("Qd", nx * nx), ca.SX.sym("R", ny * ny), ca.SX.sym("K", nx * ny)
    Qd, R, Kf = ca.reshape(Qv, nx, nx), ca.reshape(Rv, ny, ny), ca.reshape(Kv, nx, ny)
    xm, Phi, _, _, Hm = model(X, theta, p, h)
    if extended:
        P = ca.reshape(Pv, nx, nx)
        Pm = ca.mtimes([Phi, P, Phi.T]) + Qd
        S = ca.mtimes([Hm, Pm, Hm.T]) + R
        K = ca.solve(S, ca.mtimes(Hm, Pm)).T
        IKH = ca.SX.eye(nx) - ca.mtimes(K, Hm)
        Pn = ca.mtimes([IKH, Pm, IKH.T]) + ca.mtimes([K, R, K.T])
        Pn = ca.vec(0.5 * (Pn + Pn.T))
    else:
        K, Pn = Kf, Pv
    nu = yn - ca.mtimes(Hm, xm)
    xn = xm + ca.mtimes(K, nu)
    f = ca.Function(f"regulated_step_{'_'.join(map(str, orders))}_{n_sub}_{int(extended)}{_tag(dynamics)}",
                    [X, Pv, yn, theta, p, h, Qv, Rv, Kv], [xn, Pn, nu],
                    ["X", "P", "y_next", "theta", "p", "h", "Qd", "R", "K"], ["X_next", "P_next", "innovation"])
    return (compile_function(f) or f) if compiled else f


@lru_cache(maxsize=32)
def _trajectory(orders: tuple[int, ...], n_sub: int, extended: bool, n_steps: int,
                dynamics: Dynamics | None = None) -> ca.Function:
    return regulated_step_function(orders, n_sub, extended, dynamics=dynamics).mapaccum(
        f"regulated_{'_'.join(map(str, orders))}_{n_sub}_{int(extended)}_{n_steps}{_tag(dynamics)}", n_steps, 2)


@lru_cache(maxsize=256)
def _steady_at_rest(onboard: Onboard, q: float) -> RegulatedSteadyState:
    return regulated_steady_state(onboard, q)


def regulated_run(onboard: Onboard, q: float, beta: np.ndarray, Q: np.ndarray, *, extended: bool = True,
                  dbeta0: Any = None, least_squares: bool = False) -> np.ndarray:
    """Run the filter over sampled measurements: the rate estimates (n, 3), rad/s.

    Parameters
    ----------
    onboard : Onboard
        The filter's model (nominal mounting and gyros, their regulators) and R (its noise).
    q : float
        Spectral density of w', rad^2/s^3.
    beta, Q : (n, 3) ndarray
        The measured samples from the computer's first one.
    extended : bool
        The EKF (True) or the steady gain at rest (False).
    dbeta0 : (3,), optional
        beta' at the first sample (the oracle start); default 0 (the computer's own start, at rest).
    least_squares : bool
        The estimate corrected by :func:`least_squares_correction` to the static combination of the
        classic reading ``N_in^{-1} (-Q / H)`` (three gyros: it removes the filter's use of the beta
        readings at steady state, whose scale kappa the budget spreads).

    The start (:func:`filter_run`): ``X_0`` with beta the first measured beta, beta' ``dbeta0`` (or 0),
    the regulators' states and w at rest (0), ``P_0`` the steady filtered covariance at rest.
    """
    h = onboard.sample_period("the regulated Kalman filter (a sampled-data filter)")
    ks = _steady_at_rest(onboard, float(q))
    p, orders = param_vector(onboard.params)
    C = least_squares_correction(ks, classic_gain(onboard)) if least_squares else None
    return filter_run(ks, theta_rad(onboard.orientation), p, orders, h, beta, Q, extended=extended, dbeta0=dbeta0,
                      correction=C)


def classic_gain(onboard: Onboard) -> np.ndarray:
    """(3, 3) ``-N_in^{-1} diag(1 / H)``: the classic reading x = this times Q (nominal axes and gyros)."""
    H = np.array([g.H for g in onboard.params])
    return -np.linalg.solve(onboard.orientation.input_axes, np.diag(1.0 / H))


def filter_run(ks: RegulatedSteadyState, theta: np.ndarray, p: np.ndarray, orders: tuple[int, ...], h: float,
               beta: np.ndarray, Q: np.ndarray, *, extended: bool = True, dbeta0: Any = None,
               dynamics: Dynamics | None = None, correction: np.ndarray | None = None) -> np.ndarray:
    """The filter of :func:`regulated_step_function` over the samples ``beta``, ``Q`` (k, n gyros): (k, 3) rad/s.

    Started on ``X_0`` (beta the first measured beta, beta' ``dbeta0`` or 0, the rest 0) and ``P_0 =
    ks.P_filt`` (``ks``: the steady filter at rest, :func:`steady_filter_of`, whose gain a fixed-gain
    run uses). ``correction`` (3, 2n): the estimate is ``w_k + correction nu_k`` (nu_k the innovation of
    sample k; :func:`least_squares_correction`), else the filter's w_k.
    """
    nx, ib, idb = regulated_layout(orders)
    b, qm = np.asarray(beta, float), np.asarray(Q, float)
    k = b.shape[0]
    X0 = np.zeros(nx)
    X0[ib] = b[0]
    if dbeta0 is not None:
        X0[idb] = np.asarray(dbeta0, float)
    w = np.empty((k, 3))
    w[0] = X0[nx - 3:]
    if k > 1:
        Y = np.vstack([b[1:].T, qm[1:].T])
        rows = {0: list(range(nx - 3, nx)), 1: [0], **({} if correction is not None else {2: [0]})}
        X, _, nu = evaluate_in_chunks(lambda size: _trajectory(orders, ks.n_sub, extended, size, dynamics), k - 1,
                                      [X0, ks.P_filt.reshape(-1, order="F"), Y, theta, p, h,
                                       *(m.reshape(-1, order="F") for m in (ks.Qd, ks.R, ks.K))], per_step=[2],
                                      n_accum=2, rows=rows)
        w[1:] = X.T if correction is None else X.T + nu.T @ np.asarray(correction, float).T
    return w


def least_squares_correction(ks: RegulatedSteadyState, G_Q: np.ndarray) -> np.ndarray:
    """C (3, 2n) that makes the steady filter's static combination of the measurements the least-squares one.

    For constant measurements y = (beta, Q) the steady filter (linearized at rest) comes to the fixed
    point ``X* = D y``, ``D = (I - (I - K H) Phi)^{-1} K``, with the innovation ``nu* = E y``,
    ``E = I - H Phi D``. For measurements a block of the nominal model can give (every gyro reading the
    same w: the static readings consistent) ``nu* = 0`` and ``X*`` is that block's steady state; with
    more than three gyros a real block's readings are not consistent (misalignment, scale errors), and
    the filter's w* = D_w y is *some* combination of them, set by its gain (it changes with q), not the
    least-squares rate ``G_Q Q`` of the static readings (:func:`gyroblock.redundancy.floor.estimate_gain`,
    whose error is the block's floor). ``x = w + C nu`` with ``C = ([0, G_Q] - D_w) E^+`` has the
    static combination ``D_w + C E = [0, G_Q]``: exactly, since both vanish on the consistent
    measurements (the null space of E). The transient is the filter's (nu is small while it tracks).
    """
    nx = ks.nx
    D = np.linalg.solve(np.eye(nx) - (np.eye(nx) - ks.K @ ks.H) @ ks.Phi, ks.K)
    E = np.eye(ks.H.shape[0]) - ks.H @ ks.Phi @ D
    G = np.hstack([np.zeros_like(G_Q), np.asarray(G_Q, float)])
    return (G - D[-3:]) @ np.linalg.pinv(E, rcond=1e-10)


def corrected_noise_model(ks: RegulatedSteadyState, correction: np.ndarray | None) -> tuple[Any, Any, Any]:
    """(Phi, Gamma, C) of the steady filter's estimate noise, e = (n, m) of every gyro.

    Without a correction: z = dX_k, ``z_{k+1} = (I - K H) Phi z_k + K e_{k+1}``, output the w rows.
    With ``correction`` C_nu: the output ``w_k + C_nu nu_k`` reads e_k directly, so z = (dX_{k-1}, e_k):
    ``z_{k+1} = [[(I - K H) Phi, K], [0, 0]] z_k + [0; I] e_{k+1}``, output ``[C_w (I - K H) Phi - C_nu H Phi,
    C_w K + C_nu] z_k`` (C_w the w rows).
    """
    nx, ny = ks.nx, ks.H.shape[0]
    Cw = np.zeros((3, nx))
    Cw[:, -3:] = np.eye(3)
    if correction is None:
        return ks.closed_loop, ks.K, Cw
    Cn = np.asarray(correction, float)
    Phi = np.block([[ks.closed_loop, ks.K], [np.zeros((ny, nx + ny))]])
    Gam = np.vstack([np.zeros((nx, ny)), np.eye(ny)])
    C = np.hstack([Cw @ ks.closed_loop - Cn @ ks.H @ ks.Phi, Cw @ ks.K + Cn])
    return Phi, Gam, C
