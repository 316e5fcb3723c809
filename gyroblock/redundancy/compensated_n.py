"""The inverse problem (2) of n gyros on a sampled computer: the discrete scheme and its linear model.

The onboard computer of a block of n gyros reads the samples of the n gimbal angles beta_i and
feedback moments Q_i at ``h = 1 / rate_hz``; beta' and beta'' are their backward differences
(:func:`gyroblock.estimation.discrete.finite_differences`, column by column), and x follows the n
equations (2) combined into three by L (:func:`gyroblock.redundancy.model.inverse_problem_n_function`)::

    L M x' = L r(x; beta, beta', beta'', Q),   r_i = -beta_i'' - (c_i beta_i' + Q_i + H_i d^i_2 . x
                                                              + B_i (d^i_2 . x)(d^i_3 . x)) / A_i

integrated by the theta-scheme of :func:`gyroblock.estimation.discrete.scheme_step` (backward Euler
by default: ``x_{k+1} = x_k + h f(x_{k+1}, s_{k+1})``, three Newton iterations), exactly as the
three-gyro :func:`gyroblock.estimation.discrete.sampled_onboard`; for n = 3 the combined equations are
the three-gyro ones for every L, so both give the same estimate (to rounding).

Its noise model (:func:`compensated_n_model`) is the theta-scheme linearized at a steady point
(beta0, w0), :func:`gyroblock.estimation.models.theta_scheme_model` fed with CasADi's Jacobians of the
n-gyro right-hand side: z = (x_k, n_k/h, n_{k-1}/h[, ...]), e = (n (n), m (n)).
"""

from __future__ import annotations

from functools import cache, lru_cache
from typing import Any

import casadi as ca
import numpy as np

from ..casadi_io import evaluate_in_chunks
from ..codegen import compile_function
from ..estimation.discrete import finite_differences, scheme_step
from ..estimation.models import METHOD_THETA, LinearModel, theta_scheme_model
from ..validation import choice
from .gyros import gyro_dynamics_n_function
from .model import inverse_problem_n_function

__all__ = [
    "compensated_n_model",
    "compensated_n_model_function",
    "compensated_n_run",
    "linearized_F_t_n",
    "steady_Q_n",
    "step_n_function",
]


@cache
def step_n_function(n: int, method: str, combination: str = "rate") -> ca.Function:
    """One step x_k -> x_{k+1} of (2) of n gyros: inputs ``x`` (3,), ``s`` (8n,) = the signals at k and
    k+1 (beta, beta', beta'', Q, each (n,)), ``theta`` (3n,) rad, ``p`` (4n,), ``gw`` (n,), ``h`` s;
    outputs ``x_next`` and ``residual`` (of the implicit equation)."""
    choice(method, "method", tuple(METHOD_THETA))
    f = inverse_problem_n_function(n, combination)
    x, s, h = ca.SX.sym("x", 3), ca.SX.sym("s", 8 * n), ca.SX.sym("h")
    theta, p, gw = ca.SX.sym("theta", 3 * n), ca.SX.sym("p", 4 * n), ca.SX.sym("gw", n)

    def rhs(xx: ca.SX, k: int) -> ca.SX:
        o = 4 * n * k
        return f(theta, p, gw, xx, *(s[o + j * n: o + (j + 1) * n] for j in range(4)))

    xn, res = scheme_step(rhs, x, h, [s, theta, p, gw], method)
    return ca.Function(f"onboard_n{n}_{method}_{combination}", [x, s, theta, p, gw, h], [xn, res],
                       ["x", "s", "theta", "p", "gw", "h"], ["x_next", "residual"])


@lru_cache(maxsize=32)
def _chain(n: int, method: str, combination: str, n_steps: int) -> ca.Function:
    f = step_n_function(n, method, combination)
    return (compile_function(f) or f).mapaccum(f"onboard_n{n}_{method}_{combination}_{n_steps}", n_steps)


def compensated_n_run(theta: np.ndarray, p: np.ndarray, gw: np.ndarray, h: float, beta: Any, Q: Any, *,
                      method: str = "backward_euler", combination: str = "rate", dbeta0: Any = None
                      ) -> tuple[np.ndarray, float]:
    """The discrete (2) of n gyros over their samples ``beta``, ``Q`` (k, n), from x = 0.

    Returns the estimates (k, 3) rad/s at the sample times and the largest Newton residual.
    ``dbeta0`` (n,): the differentiator's history (None: at rest before the first sample).
    """
    b, q = np.asarray(beta, float), np.asarray(Q, float)
    k, n = b.shape
    db, ddb = finite_differences(b, h, dbeta0)
    S = np.hstack([b, db, ddb, q])
    x0 = np.zeros(3)
    if k < 2:
        return np.zeros((k, 3)), 0.0
    pairs = np.hstack([S[:-1], S[1:]]).T
    xs, r = evaluate_in_chunks(lambda size: _chain(n, method, combination, size), k - 1,
                               [x0, pairs, theta, p, gw, h], per_step=[1], n_accum=1)
    return np.vstack([x0[None, :], xs.T]), float(np.max(r)) if r.size else 0.0


@cache
def _steady_Q_function(n: int) -> ca.Function:
    theta, p, b0, w0 = ca.SX.sym("theta", 3 * n), ca.SX.sym("p", 4 * n), ca.SX.sym("beta0", n), ca.SX.sym("w0", 3)
    # the gyros' equations (1) without their regulator (kappa = 0): beta'' = (-H d2.w - B (d2.w)(d3.w)) / A
    # at rest, so the moment that holds each gimbal still is Q = A beta'' (zero-order layout [H, A, B, c, kappa, q0, q1])
    pz = ca.vertcat(*[v for i in range(n) for v in (p[4 * i: 4 * i + 4], ca.DM.zeros(3))])
    z = ca.vertcat(*[v for i in range(n) for v in (b0[i], 0)])
    dd = gyro_dynamics_n_function((0,) * n)(theta, pz, z, w0, ca.DM.zeros(3))[2]
    A = ca.vertcat(*[p[4 * i + 1] for i in range(n)])
    return ca.Function("steady_Q_n", [theta, p, b0, w0], [A * dd], ["theta", "p", "beta0", "w0"], ["Q0"])


def steady_Q_n(theta: Any, p: Any, beta0: Any, w0: Any) -> Any:
    """Q (n,) at the steady state of (1) with beta = beta0, beta' = beta'' = 0 and rate w0:
    ``Q_i = -H_i d^i_2 . w0 - B_i (d^i_2 . w0)(d^i_3 . w0)`` (CasADi or numeric inputs)."""
    n = int(np.size(beta0)) if not isinstance(beta0, (ca.SX, ca.MX)) else beta0.numel()
    return _steady_Q_function(n)(theta, p, beta0, w0)


def compensated_n_model(theta: Any, p: Any, gw: Any, h: Any, beta0: Any, w0: Any, method: str = "backward_euler",
                        combination: str = "rate") -> LinearModel:
    """The discrete (2) of n gyros linearized at (beta0 (n,), w0 (3,)) (module docstring), CasADi SX."""
    th = METHOD_THETA[choice(method, "method", tuple(METHOD_THETA))]
    n = beta0.numel()
    f = inverse_problem_n_function(n, combination)
    x = ca.SX.sym("x", 3)
    b, db, ddb, q = (ca.SX.sym(s, n) for s in ("b", "db", "ddb", "q"))
    rhs = f(theta, p, gw, x, b, db, ddb, q)
    Q0 = steady_Q_n(theta, p, beta0, w0)
    at = [w0, beta0, ca.DM.zeros(n), ca.DM.zeros(n), Q0]
    Jx, Jb, Jdb, Jddb, JQ = (ca.substitute([ca.jacobian(rhs, v)], [x, b, db, ddb, q], at)[0]
                             for v in (x, b, db, ddb, q))
    return theta_scheme_model(Jx, Jb, Jdb, Jddb, JQ, h, th)


@cache
def compensated_n_model_function(n: int, method: str = "backward_euler", combination: str = "rate") -> ca.Function:
    """CasADi ``(theta, p, gw, h, beta0, w0) -> (Phi, Gamma, C)`` of :func:`compensated_n_model`."""
    theta, p, gw, h = ca.SX.sym("theta", 3 * n), ca.SX.sym("p", 4 * n), ca.SX.sym("gw", n), ca.SX.sym("h")
    beta0, w0 = ca.SX.sym("beta0", n), ca.SX.sym("w0", 3)
    m = compensated_n_model(theta, p, gw, h, beta0, w0, method, combination)
    return ca.Function(f"linear_compensated_n{n}_{method}_{combination}", [theta, p, gw, h, beta0, w0],
                       [m.Phi, m.Gamma, m.C], ["theta", "p", "gw", "h", "beta0", "w0"], ["Phi", "Gamma", "C"])


@cache
def _F_t_function(n: int, combination: str) -> ca.Function:
    theta, p, gw, x = ca.SX.sym("theta", 3 * n), ca.SX.sym("p", 4 * n), ca.SX.sym("gw", n), ca.SX.sym("x", 3)
    z = ca.DM.zeros(n)
    dx = inverse_problem_n_function(n, combination)(theta, p, gw, x, z, z, z, z)
    F = ca.substitute(ca.jacobian(dx, x), x, ca.DM.zeros(3))
    return ca.Function("F_t_n", [theta, p, gw], [F], ["theta", "p", "gw"], ["F"])


def linearized_F_t_n(theta: Any, p: Any, gw: Any, combination: str = "rate") -> np.ndarray:
    """F (3, 3), 1/s, of the proper motion (4) of (2) of n gyros in physical time: the Jacobian of the combined
    equations in x at x = 0 and zero signals (any gyros' parameters; for identical ones ``(H/A)`` times
    :func:`gyroblock.redundancy.model.linearized_F_n`)."""
    n = int(np.size(gw))
    return np.asarray(_F_t_function(n, combination)(theta, p, gw).full())
