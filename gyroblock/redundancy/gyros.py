"""The gyros' equations (1) for n gyros, and the block's step: the gyros and (2) integrated together.

Equation (1) of each gyro i, derived from its DCMs exactly as :func:`gyroblock.model.gyro_dynamics_function`
does for three (``D^i = K(beta_i) N^i``)::

    A_i (d^i_1 . w' + beta_i'') + c_i beta_i' + Q_i = -H_i d^i_2 . w - B_i (d^i_2 . w)(d^i_3 . w),
    Q_i = kappa_i (q0 beta_i + q1 beta_i' + r^T xi_i),  xi_i' = A_c xi_i + e_l beta_i

(the regulator realization of :func:`gyroblock.model.regulator_realization`). :func:`step_n`
integrates the n gyros under a rate step w (w = 0 for t < 0, constant after) together with the
onboard inverse problem (2) of :mod:`.model` fed with their exact signals, from t = 0+: the
impulse of w' at t = 0 gives ``beta_i'(0+) = -n^i_1 . w``, x(0+) = 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any

import casadi as ca
import numpy as np

from ..block import Block
from ..interrupts import interrupt_safe
from ..model import gyro_param_len, regulator_realization
from ..orientation import dcm_rad, gimbal_matrix
from ..validation import finite_array, positive_scalar
from .model import (
    InverseOptions,
    as_inverse_options,
    block_theta,
    inverse_problem_n_function,
    n_gyro_param_vector,
    require_designed,
)

__all__ = ["StepN", "gyro_dynamics_n_function", "gyro_param_vector_n", "settling_time", "step_n"]


def gyro_param_vector_n(block: Block) -> tuple[np.ndarray, tuple[int, ...]]:
    """Per gyro ``[H, A, B, c, kappa, q0, q1, d_0..d_{l-1}, r_0..r_{l-1}]`` stacked, and the orders l."""
    parts, orders = [], []
    for g in block.params:
        q0, q1, d, r = regulator_realization(g)
        parts.append(np.concatenate([[g.H, g.A, g.B, g.c, g.kappa, q0, q1], d, r]))
        orders.append(len(d))
    return np.concatenate(parts), tuple(orders)


@cache
def gyro_dynamics_n_function(orders: tuple[int, ...]) -> ca.Function:
    """Nonlinear gimbal dynamics (1) of n = len(orders) gyros with their regulators.

    Inputs: ``theta`` (3n,) rad, ``p`` (:func:`gyro_param_vector_n`), ``z`` (per gyro beta, beta',
    xi), ``w`` (3,) rad/s, ``dw`` (3,) rad/s^2. Outputs: ``dz``, ``Q`` (n,), ``ddbeta`` (n,).
    """
    n = len(orders)
    theta = ca.SX.sym("theta", 3 * n)
    p = ca.SX.sym("p", sum(gyro_param_len(ell) for ell in orders))
    z = ca.SX.sym("z", sum(2 + ell for ell in orders))
    w, dw = ca.SX.sym("w", 3), ca.SX.sym("dw", 3)
    dz, Qs, dds = [], [], []
    k = kp = 0
    for i, ell in enumerate(orders):
        v = p[kp: kp + gyro_param_len(ell)]
        kp += gyro_param_len(ell)
        H, A, B, c, kappa, q0, q1 = (v[j] for j in range(7))
        beta, dbeta, xi = z[k], z[k + 1], z[k + 2: k + 2 + ell]
        k += 2 + ell
        D = ca.mtimes(gimbal_matrix(beta), dcm_rad(theta[3 * i], theta[3 * i + 1], theta[3 * i + 2]))
        Q = kappa * (q0 * beta + q1 * dbeta) + (kappa * ca.dot(v[7 + ell: 7 + 2 * ell], xi) if ell else 0)
        w2, w3 = ca.dot(D[1, :].T, w), ca.dot(D[2, :].T, w)
        ddbeta = (-H * w2 - B * w2 * w3 - c * dbeta - Q) / A - ca.dot(D[0, :].T, dw)
        dz += [dbeta, ddbeta]
        if ell:
            dz += [xi[j + 1] for j in range(ell - 1)] + [-ca.dot(v[7: 7 + ell], xi) + beta]
        Qs.append(Q)
        dds.append(ddbeta)
    return ca.Function("gyro_dynamics_n", [theta, p, z, w, dw], [ca.vertcat(*dz), ca.vertcat(*Qs), ca.vertcat(*dds)],
                       ["theta", "p", "z", "w", "dw"], ["dz", "Q", "ddbeta"])


@dataclass(frozen=True)
class StepN:
    """The step response of an n-gyro block: the estimate x of (2) and the gyros' signals.

    Attributes
    ----------
    t : (k,) s
    x : (k, 3) rad/s, the onboard estimate
    beta, Q : (k, n), the gimbal angles (rad) and feedback moments
    w : (3,) rad/s, the step
    """

    t: np.ndarray
    x: np.ndarray
    beta: np.ndarray
    Q: np.ndarray
    w: np.ndarray

    def classic(self, block: Block) -> np.ndarray:
        """(k, 3) the gyros' classic reading of ``block`` (the one simulated): each ``-Q_i / H_i``, resolved by
        least squares with its input axes."""
        H = np.array([g.H for g in block.params])
        return np.linalg.lstsq(block.input_axes, -(self.Q / H).T, rcond=None)[0].T


def _dae(block: Block, orders: tuple[int, ...], options: InverseOptions) -> tuple[dict[str, Any], int]:
    n = block.n
    gyro = gyro_dynamics_n_function(orders)
    inv = inverse_problem_n_function(n, options.combination)
    nz = sum(2 + ell for ell in orders)
    z, x, w = ca.SX.sym("z", nz), ca.SX.sym("x", 3), ca.SX.sym("w", 3)
    theta = ca.DM(block_theta(block))
    pg, _ = gyro_param_vector_n(block)
    dz, Q, ddbeta = gyro(theta, ca.DM(pg), z, w, ca.DM.zeros(3))
    idx = np.cumsum([0] + [2 + ell for ell in orders])[:-1]
    beta = ca.vertcat(*[z[int(k)] for k in idx])
    dbeta = ca.vertcat(*[z[int(k) + 1] for k in idx])
    dx = inv(theta, ca.DM(n_gyro_param_vector(block)), ca.DM(options.weights(n)), x, beta, dbeta, ddbeta, Q)
    return {"x": ca.vertcat(z, x), "p": w, "ode": ca.vertcat(dz, dx)}, nz


def step_n(block: Any, w: Any = (0.10472, 0.10472, 0.10472), t_end: float = 0.06, n_points: int = 121,
           options: InverseOptions | None = None, rtol: float = 1e-10, atol: float = 1e-12) -> StepN:
    """Integrate the n gyros (1) and the onboard algorithm (2) (exact signals) over a rate step.

    Parameters
    ----------
    block : Block
        Every angle given.
    w : (3,) rad/s
        The step (w = 0 before t = 0).
    t_end : float
        s (> 0); ``n_points`` output times from 0+ to it.
    options : InverseOptions, optional
    rtol, atol : float
        CVODES tolerances.
    """
    b = require_designed(block, "step_n")
    ww = finite_array(w, "w", shape=(3,))
    T = positive_scalar(t_end, "t_end")
    _, orders = gyro_param_vector_n(b)
    dae, nz = _dae(b, orders, as_inverse_options(options))
    grid = np.linspace(0.0, T, int(n_points))
    F = interrupt_safe(ca.integrator("gyroblock_step_n", "cvodes", dae, 0.0, grid[1:],
                                     {"reltol": rtol, "abstol": atol, "max_num_steps": 200000}))
    X0 = np.zeros(nz + 3)
    k = 0
    for i, ell in enumerate(orders):
        X0[k + 1] = -b.dcms[i][0] @ ww  # beta_i'(0+) = -n^i_1 . w from the impulse of w'
        k += 2 + ell
    X = np.column_stack([X0, F(x0=X0, p=ww)["xf"].full()]).T
    idx = np.cumsum([0] + [2 + ell for ell in orders])[:-1]
    Qf = gyro_dynamics_n_function(orders)
    pg, _ = gyro_param_vector_n(b)
    Q = np.array([Qf(block_theta(b), pg, row[:nz], ww, np.zeros(3))[1].full().ravel() for row in X])
    return StepN(t=grid, x=X[:, nz:], beta=X[:, idx], Q=Q, w=ww)


def settling_time(t: Any, y: Any, w: Any, tol: float = 0.02) -> float:
    """The first time after which every axis of ``y`` (k, 3) stays within ``tol * max|w|`` of ``w``, s.

    ``t[-1]`` or later is not resolved: NaN when y is still outside the band at the last sample.
    """
    tt, yy, ww = np.asarray(t, float), np.asarray(y, float), np.asarray(w, float)
    bad = np.flatnonzero(np.max(np.abs(yy - ww), axis=1) > tol * np.max(np.abs(ww)))
    if bad.size == 0:
        return float(tt[0])
    return float(tt[bad[-1] + 1]) if bad[-1] + 1 < tt.size else float("nan")
