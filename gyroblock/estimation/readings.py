"""Static readings of the block: the classic reading and its steady-state correction (no derivatives).

* :func:`classic_reading`: each gyro's feedback moment read at its static scale, ``-Q_i / H_i``,
  the estimate of the rate about its input axis, resolved to the body axes with the nominal
  input axes: ``x = N_in^{-1} (-Q / H)``.
* :func:`static_reading`: the steady form of (1) solved for the rate with the measured beta,
  ``H_i d^i_2(beta_i) . x + B_i (d^i_2 . x)(d^i_3 . x) = -Q_i`` (beta' = beta'' = w' = 0), by
  Newton's method from the classic reading (:data:`STATIC_NEWTON_ITERS` iterations; the classic
  reading is within ~2 % of the root, so the error after three is below 1e-12 of it). It removes
  the cross-coupling and scale-factor nonlinearity of the classic reading at steady state but not
  the gyros' transient: the fair static baseline.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ..casadi_io import evaluate_in_chunks
from .models import static_residual
from ..model import gyro_param_len, theta_rad, zero_order_vector
from ..orientation import BlockOrientation
from ..params import GyroParams

__all__ = ["STATIC_NEWTON_ITERS", "classic_reading", "static_reading", "static_reading_function"]

#: Newton iterations of the classic-static reading per sample
STATIC_NEWTON_ITERS = 3


def classic_reading(orientation: BlockOrientation, params: tuple[GyroParams, GyroParams, GyroParams],
                    Q: np.ndarray) -> np.ndarray:
    """``x = N_in^{-1} (-Q / H)`` per sample, rad/s (n, 3); N_in and H nominal."""
    H = np.array([g.H for g in params])
    return np.linalg.solve(orientation.input_axes, (-np.asarray(Q, float) / H[None, :]).T).T


@lru_cache(maxsize=16)
def static_reading_function(n: int) -> ca.Function:
    """``(beta (3, n), Q (3, n), theta, p) -> (x (3, n), residual (1, n))`` of :func:`static_reading`."""
    x0, b, q = ca.SX.sym("x0", 3), ca.SX.sym("b", 3), ca.SX.sym("q", 3)
    theta, p = ca.SX.sym("theta", 9), ca.SX.sym("p", 3 * gyro_param_len(0))
    xs = ca.SX.sym("x", 3)
    g = static_residual(theta, p, xs, b, q)
    G = ca.Function("g", [xs, b, q, theta, p], [g, ca.jacobian(g, xs)])
    x = x0
    for _ in range(STATIC_NEWTON_ITERS):
        gv, Jv = G(x, b, q, theta, p)
        x = x - ca.solve(Jv, gv)
    res = ca.norm_inf(G(x, b, q, theta, p)[0])
    f = ca.Function("static_reading", [x0, b, q, theta, p], [x, res])
    return f.map(f"static_reading_{n}", "serial", n, [3, 4], [])  # 1 kB of CasADi a point: run in chunks


def static_reading(orientation: BlockOrientation, params: tuple[GyroParams, GyroParams, GyroParams],
                   beta: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, float]:
    """The classic-static reading (module docstring), rad/s (n, 3), and the largest residual of g.

    The residual is in units of Q (H rad/s); NaN samples stay NaN.
    """
    b = np.asarray(beta, float)
    q = np.asarray(Q, float)
    x0 = classic_reading(orientation, params, q)
    n = b.shape[0]
    if not n:
        return np.zeros((0, 3)), 0.0
    x, r = evaluate_in_chunks(static_reading_function, n, [x0.T, b.T, q.T, theta_rad(orientation),
                                                           zero_order_vector(params)], per_step=[0, 1, 2])
    return np.ascontiguousarray(x.T), float(np.nanmax(r))
