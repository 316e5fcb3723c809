"""The onboard estimators as discrete linear systems driven by the sensor noises (CasADi).

Every onboard estimator of :mod:`gyroblock.estimation` is, linearized at a steady operating point
(the gyros at rest, or at the steady state of a constant rate w0), a discrete-time linear system
fed at each sample k by the noises of the measured samples, ``beta_m,k = beta_k + n_k`` and
``Q_m,k = Q_k + m_k`` (white, covariances ``s_beta^2 I`` and ``s_Q^2 I``)::

    z_{k+1} = Phi z_k + Gamma e_{k+1},   e_{k+1} = (n_{k+1}, m_{k+1}),   noise of the estimate = C z_k

where z holds the estimator's own state and the few past noise samples it still uses (the
backward differences beta' and beta'' reach back two samples). This module builds (Phi, Gamma, C)
from the block's equations, as CasADi expressions of the orientation (so that the design NLP can
differentiate them); each estimator of :mod:`gyroblock.estimation.estimators` assembles its own
model from these blocks (``casadi_model``) and evaluates it numerically (``linear_model``). The
noise variance itself is in :mod:`gyroblock.estimation.noise`.

The models (all with the onboard computer's nominal orientation and gyros, zero-order model)
------------------------------------------------------------------------------------------------
``classic``
    ``x = N_in^{-1} (-Q_i / H_i)``: the feedback moments resolved with the nominal input axes.
``classic-static``
    x solves the steady form of (1), ``H_i d^i_2(beta_i) . x + B_i (d^i_2 . x)(d^i_3 . x) = -Q_i``,
    with the measured beta (no derivatives): linearized, ``dx = -g_x^{-1} (g_beta n + m)``.
``compensated``
    The inverse problem (2) integrated by the theta-scheme ``x_{k+1} = x_k + h [(1 - th) f_k +
    th f_{k+1}]`` (th = 1 backward Euler, 1/2 trapezoidal, 0 forward Euler), fed with beta'
    and beta'' by backward differences of the sampled beta (:mod:`gyroblock.estimation.discrete`).
``compensated+filter``
    The compensated estimate through ``order`` first-order sections ``y_{k+1} = a y_k + (1 - a)
    u_{k+1}``, ``a = tau / (tau + h)``, ``tau = 1 / (2 pi cutoff_hz)`` (backward Euler of
    ``tau y' = u - y``; cutoff at infinity: tau = 0, the identity).
``kalman``
    A Kalman filter on the gyros (1) with the angular velocity as a random-walk state:
    state ``xi = (beta, beta', w)`` (9), continuous model ``beta'' = (-c beta' - Q - H d_2 . w -
    B (d_2 . w)(d_3 . w)) / A - n_1 . w'`` (the row of (1) solved for beta'', the measured Q an
    input held over each sample), ``w' = white noise of spectral density q`` (the tuning, rad^2/s^3,
    isotropic); discretized by :data:`RK4_SUBSTEPS`-controlled RK4 steps (:func:`kalman_model`);
    measurement ``beta_m = beta + n``. Its linear model uses the steady-state gain K:
    ``dxi_{k+1} = (I - K H)(Phi dxi_k + Gamma_Q m_k) + K n_{k+1}`` (w constant: the process
    noise is the filter's model, not the truth).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

import casadi as ca
import numpy as np

from ..model import gyro_dynamics_function, gyro_param_len, inverse_problem_function
from ..orientation import dcm_rad
from ..validation import choice

__all__ = [
    "METHOD_THETA",
    "RK4_MAX_STEP",
    "LinearModel",
    "append_filter",
    "classic_model",
    "classic_static_model",
    "compensated_model",
    "filter_coefficient",
    "kalman_model",
    "kalman_noise_model",
    "kalman_process_noise",
    "kalman_rhs",
    "kalman_substeps",
    "operating_point",
    "static_residual",
    "theta_scheme_model",
]

#: weight of the new end of a step in the theta-scheme of each discrete method
METHOD_THETA = {"backward_euler": 1.0, "trapezoidal": 0.5, "forward_euler": 0.0}
#: largest |c/A| h of one RK4 substep of the Kalman filter's model (the gimbal's damping pole
#: c/A = 144 1/s is the fastest of the model: 0.1 keeps RK4's local error below 1e-7 of a step)
RK4_MAX_STEP = 0.1

_NZP = 3 * gyro_param_len(0)
#: Gauss-Legendre nodes and weights on [0, 1] (3 points: exact for polynomials of degree 5)
_GL_NODES = (0.5 - math.sqrt(15.0) / 10.0, 0.5, 0.5 + math.sqrt(15.0) / 10.0)
_GL_WEIGHTS = (5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0)


@dataclass(frozen=True)
class LinearModel:
    """``z_{k+1} = Phi z_k + Gamma e_{k+1}``, estimate noise ``C z_k``; e = (n (3), m (3)).

    Attributes
    ----------
    Phi : (nz, nz) ndarray or casadi SX
    Gamma : (nz, 6)
    C : (3, nz)
        Rows: the three body axes of the estimate, rad/s per unit of z.
    """

    Phi: Any
    Gamma: Any
    C: Any

    @property
    def size(self) -> int:
        """Dimension of z."""
        return int(self.Phi.shape[0])


def _sx_blocks(rows: list[list[Any]]) -> ca.SX:
    return ca.vertcat(*[ca.horzcat(*r) for r in rows])


def _z(r: int, c: int) -> ca.SX:
    return ca.SX.zeros(r, c)


def _I(n: int) -> ca.SX:
    return ca.SX.eye(n)


def operating_point(theta: Any, p: Any, beta0: Any, w0: Any) -> Any:
    """Q at the steady state of (1) with beta = beta0, beta' = beta'' = 0 and rate w0.

    ``Q_i = -H_i d^i_2 . w0 - B_i (d^i_2 . w0)(d^i_3 . w0)`` (CasADi or numeric inputs).
    """
    f = gyro_dynamics_function((0, 0, 0))
    z = ca.vertcat(*[v for i in range(3) for v in (beta0[i], 0)])
    # the zero-order onboard vector has q0 = q1 = 0: the model's regulator Q vanishes and
    # ddbeta = (-H d2.w - B (d2.w)(d3.w)) / A at rest; Q that makes it 0 is A * ddbeta
    A = ca.vertcat(*[p[gyro_param_len(0) * i + 1] for i in range(3)])
    dd = f(theta, p, z, w0, ca.DM.zeros(3))[2]
    return A * dd


def compensated_model(theta: Any, p: Any, h: Any, beta0: Any, w0: Any, method: str = "backward_euler") -> LinearModel:
    """The discrete compensated estimator (2) linearized at (beta0, w0) (module docstring).

    z = (x_k, n_k/h, n_{k-1}/h[, n_{k-2}/h, m_k]): the past samples the differences and the scheme
    read (backward Euler: two beta samples; the trapezoidal and forward schemes three, and Q_k),
    the beta samples divided by h so that every entry of z is of the size of x's noise.
    """
    th = METHOD_THETA[choice(method, "method", tuple(METHOD_THETA))]
    f = inverse_problem_function((0, 0, 0))
    x, b, db, ddb, q = (ca.SX.sym(n, 3) for n in ("x", "b", "db", "ddb", "q"))
    rhs = f(theta, p, x, b, db, ddb, q)
    Q0 = operating_point(theta, p, beta0, w0)
    sub = lambda e: ca.substitute([e], [x, b, db, ddb, q], [w0, beta0, ca.DM.zeros(3), ca.DM.zeros(3), Q0])[0]
    Jx, Jb, Jdb, Jddb, JQ = (sub(ca.jacobian(rhs, v)) for v in (x, b, db, ddb, q))
    return theta_scheme_model(Jx, Jb, Jdb, Jddb, JQ, h, th)


def theta_scheme_model(Jx: Any, Jb: Any, Jdb: Any, Jddb: Any, JQ: Any, h: Any, th: float) -> LinearModel:
    """The theta-scheme of (2) linearized, from the Jacobians of its right-hand side at the operating point.

    ``Jx`` (3, 3) in x; ``Jb``, ``Jdb``, ``Jddb``, ``JQ`` (3, m) in the m gyros' beta, beta', beta''
    and Q (m = 3 here, any m for a block of m gyros: :mod:`gyroblock.redundancy.compensated_n`).
    z = (x_k, n_k/h, n_{k-1}/h[, n_{k-2}/h, m_k]) of :func:`compensated_model`; e = (n (m), m (m)).
    """
    m = Jb.shape[1]
    # J_s ds_k = E0 n_k + E1 n_{k-1} + E2 n_{k-2} + JQ m_k for the backward differences of the noise
    E0 = Jb + Jdb / h + Jddb / h**2
    E1 = -Jdb / h - 2 * Jddb / h**2
    E2 = Jddb / h**2
    L = ca.inv(_I(3) - h * th * Jx)
    A = ca.mtimes(L, _I(3) + h * (1 - th) * Jx)
    B0 = h * th * ca.mtimes(L, E0)
    B1 = h * ca.mtimes(L, th * E1 + (1 - th) * E0)
    B2 = h * ca.mtimes(L, th * E2 + (1 - th) * E1)
    C0 = h * th * ca.mtimes(L, JQ)
    Im, Zm, Z3m, Zm3 = _I(m), _z(m, m), _z(3, m), _z(m, 3)
    # the registers hold n / h (rad/s, the size of x's noise): Phi and Gamma stay well scaled
    if th == 1.0:
        Phi = _sx_blocks([[A, h * B1, h * B2], [Zm3, Zm, Zm], [Zm3, Im, Zm]])
        Gam = _sx_blocks([[B0, C0], [Im / h, Zm], [Zm, Zm]])
        C = ca.horzcat(_I(3), Z3m, Z3m)
    else:
        B3 = h * (1 - th) * ca.mtimes(L, E2)
        C1 = h * (1 - th) * ca.mtimes(L, JQ)
        Phi = _sx_blocks([[A, h * B1, h * B2, h * B3, C1], [Zm3, Zm, Zm, Zm, Zm], [Zm3, Im, Zm, Zm, Zm],
                          [Zm3, Zm, Im, Zm, Zm], [Zm3, Zm, Zm, Zm, Zm]])
        Gam = _sx_blocks([[B0, C0], [Im / h, Zm], [Zm, Zm], [Zm, Zm], [Zm, Im]])
        C = ca.horzcat(_I(3), Z3m, Z3m, Z3m, Z3m)
    return LinearModel(Phi, Gam, C)


def filter_coefficient(cutoff_hz: Any, h: Any) -> Any:
    """``a = tau / (tau + h)``, ``tau = 1 / (2 pi cutoff_hz)``: 0 (no filter) for an infinite cutoff."""
    if isinstance(cutoff_hz, (int, float)) and math.isinf(cutoff_hz):
        return 0.0
    tau = 1.0 / (2.0 * math.pi * cutoff_hz)
    return tau / (tau + h)


def append_filter(model: LinearModel, a: Any, order: int) -> LinearModel:
    """``order`` first-order sections ``y_{k+1} = a y_k + (1 - a) u_{k+1}`` after ``model``'s output."""
    Phi, Gam, C = model.Phi, model.Gamma, model.C
    for _ in range(order):
        n = Phi.shape[0]
        Phi = _sx_blocks([[Phi, _z(n, 3)], [(1 - a) * ca.mtimes(C, Phi), a * _I(3)]])
        Gam = ca.vertcat(Gam, (1 - a) * ca.mtimes(C, Gam))
        C = ca.horzcat(_z(3, n), _I(3))
    return LinearModel(Phi, Gam, C)


def _axes(theta: Any) -> tuple[ca.SX, ca.SX, ca.SX]:
    Ns = [dcm_rad(theta[3 * i], theta[3 * i + 1], theta[3 * i + 2]) for i in range(3)]
    return tuple(ca.vertcat(*[N[k, :] for N in Ns]) for k in range(3))  # type: ignore[return-value]


def classic_model(theta: Any, p: Any) -> LinearModel:
    """``x = -N_in^{-1} diag(1/H) Q``: z = (m_k), exact (the reading is linear in Q)."""
    _, Nin, _ = _axes(theta)
    H = ca.vertcat(*[p[gyro_param_len(0) * i] for i in range(3)])
    C = -ca.mtimes(ca.inv(Nin), ca.diag(1 / H))
    return LinearModel(_z(3, 3), ca.horzcat(_z(3, 3), _I(3)), C)


def static_residual(theta: Any, p: Any, x: Any, beta: Any, Q: Any) -> Any:
    """g of the classic-static reading: ``H_i d^i_2 . x + B_i (d^i_2 . x)(d^i_3 . x) + Q_i`` (steady (1)).

    Derived from (1) with beta' = beta'' = w' = 0 (:func:`gyroblock.model.gyro_dynamics_function`,
    zero-order model: its regulator moment vanishes, Q is the measured one).
    """
    f = gyro_dynamics_function((0, 0, 0))
    z = ca.vertcat(*[v for i in range(3) for v in (beta[i], 0)])
    A = ca.vertcat(*[p[gyro_param_len(0) * i + 1] for i in range(3)])
    return -A * f(theta, p, z, x, ca.DM.zeros(3))[2] + Q


def classic_static_model(theta: Any, p: Any, beta0: Any, w0: Any) -> LinearModel:
    """The classic-static reading linearized at (beta0, w0): z = (n_k, m_k), ``dx = -g_x^{-1}(g_b n + m)``."""
    x, b, q = ca.SX.sym("x", 3), ca.SX.sym("b", 3), ca.SX.sym("q", 3)
    g = static_residual(theta, p, x, b, q)
    Q0 = operating_point(theta, p, beta0, w0)
    sub = lambda e: ca.substitute([e], [x, b, q], [w0, beta0, Q0])[0]
    gx, gb = sub(ca.jacobian(g, x)), sub(ca.jacobian(g, b))
    gxi = ca.inv(gx)
    C = -ca.horzcat(ca.mtimes(gxi, gb), gxi)
    return LinearModel(_z(6, 6), _I(6), C)


# --------------------------------------------------------------------------------------------
# the Kalman filter's model


def kalman_substeps(h: float, params_c_over_A: float) -> int:
    """RK4 substeps per sample: the smallest n with ``|c/A| h / n <= RK4_MAX_STEP``."""
    return max(1, math.ceil(abs(params_c_over_A) * h / RK4_MAX_STEP - 1e-12))


def kalman_rhs(theta: Any, p: Any, xi: Any, Q: Any) -> tuple[Any, Any]:
    """Continuous model of the Kalman filter: ``xi' = f(xi, Q)`` and the process-noise matrix G.

    ``xi = (beta (3), beta' (3), w (3))``; ``beta''`` from (1) with the measured Q as input
    (:func:`gyroblock.model.gyro_dynamics_function` with the zero-order onboard vector, whose own
    regulator moment vanishes), ``w' = 0``; G = d(xi')/d(w') = (0, -M, I) (the n_1 . w' term of (1)).
    """
    f = gyro_dynamics_function((0, 0, 0))
    z = ca.vertcat(*[v for i in range(3) for v in (xi[i], xi[3 + i])])
    A = ca.vertcat(*[p[gyro_param_len(0) * i + 1] for i in range(3)])
    dw = ca.SX.sym("dw", 3)
    dd = f(theta, p, z, xi[6:9], dw)[2] - Q / A
    G = ca.substitute(ca.jacobian(dd, dw), dw, ca.DM.zeros(3))
    dd = ca.substitute(dd, dw, ca.DM.zeros(3))
    rhs = ca.vertcat(xi[3:6], dd, ca.SX.zeros(3))
    Gfull = ca.vertcat(ca.SX.zeros(3, 3), G, ca.SX.eye(3))
    return rhs, Gfull


@cache
def kalman_model(n_sub: int = 1) -> ca.Function:
    """One sample of the Kalman filter's model, CasADi (cached per number of RK4 substeps).

    Inputs ``xi`` (9), ``Q`` (3, held over the sample), ``theta`` (9) rad, ``p`` (zero-order
    onboard vector), ``h`` s. Outputs ``xi_next`` (``n_sub`` RK4 steps of
    :func:`kalman_rhs`), ``Phi = d xi_next / d xi``, ``Gamma_Q = d xi_next / d Q``, ``F = d f / d xi``
    (continuous Jacobian at xi) and ``G`` (process-noise matrix).
    """
    xi, Q = ca.SX.sym("xi", 9), ca.SX.sym("Q", 3)
    theta, p, h = ca.SX.sym("theta", 9), ca.SX.sym("p", _NZP), ca.SX.sym("h")
    rhs, G = kalman_rhs(theta, p, xi, Q)
    fc = ca.Function("f", [xi, Q, theta, p], [rhs])
    dt = h / n_sub
    y = xi
    for _ in range(n_sub):
        k1 = fc(y, Q, theta, p)
        k2 = fc(y + dt / 2 * k1, Q, theta, p)
        k3 = fc(y + dt / 2 * k2, Q, theta, p)
        k4 = fc(y + dt * k3, Q, theta, p)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function(f"kalman_model_{n_sub}", [xi, Q, theta, p, h],
                       [y, ca.jacobian(y, xi), ca.jacobian(y, Q), ca.jacobian(rhs, xi), G],
                       ["xi", "Q", "theta", "p", "h"], ["xi_next", "Phi", "Gamma_Q", "F", "G"])


def _taylor4(Fh: Any, n: int) -> Any:
    """RK4's transition matrix of a linear ODE over one sample of n substeps: (T4(Fh/n))^n."""
    E = Fh / n
    sym = isinstance(Fh, (ca.SX, ca.MX))
    I9 = ca.DM.eye(9) if sym else np.eye(9)
    mm = ca.mtimes if sym else np.matmul
    E2 = mm(E, E)
    E3 = mm(E2, E)
    T = I9 + E + E2 / 2 + E3 / 6 + mm(E3, E) / 24
    out = T
    for _ in range(n - 1):
        out = mm(out, T)
    return out


def kalman_process_noise(F: Any, G: Any, Gamma_Q: Any, h: Any, q: Any, s_Q2: Any, n_sub: int) -> Any:
    """Discrete process-noise covariance of one sample.

    ``Qd = q int_0^h Phi(h - s) G G^T Phi(h - s)^T ds + s_Q^2 Gamma_Q Gamma_Q^T``: the random walk
    of w over the sample (3-point Gauss-Legendre quadrature, Phi(t) RK4's transition matrix of
    the continuous Jacobian F, as the filter propagates) and the noise of the measured Q, held
    over the sample. CasADi SX or numpy inputs.
    """
    sym = isinstance(F, (ca.SX, ca.MX))
    mm = ca.mtimes if sym else np.matmul
    tr = (lambda a: a.T)
    acc = 0
    for s, w in zip(_GL_NODES, _GL_WEIGHTS):
        tau = (1.0 - s) * h
        E = _taylor4(F * tau, n_sub)
        EG = mm(E, G)
        acc = acc + w * h * mm(EG, tr(EG))
    return q * acc + s_Q2 * mm(Gamma_Q, tr(Gamma_Q))


def kalman_noise_model(Phi: Any, Gamma_Q: Any, K: Any) -> LinearModel:
    """The steady-state Kalman filter as a noise model: z = (dxi_k (9), m_k (3)).

    ``dxi_{k+1} = (I - K H)(Phi dxi_k + Gamma_Q m_k) + K n_{k+1}``, H = (I, 0, 0) (beta measured),
    estimate noise = the w block of dxi. numpy inputs.
    """
    Phi, Gamma_Q, K = (np.asarray(v, float) for v in (Phi, Gamma_Q, K))
    Hm = np.hstack([np.eye(3), np.zeros((3, 6))])
    IKH = np.eye(9) - K @ Hm
    top = np.hstack([IKH @ Phi, IKH @ Gamma_Q])
    P = np.vstack([top, np.zeros((3, 12))])
    Gam = np.zeros((12, 6))
    Gam[:9, :3] = K
    Gam[9:, 3:] = np.eye(3)
    C = np.zeros((3, 12))
    C[:, 6:9] = np.eye(3)
    return LinearModel(P, Gam, C)
