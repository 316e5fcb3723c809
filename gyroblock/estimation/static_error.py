"""The static error the budget leaves an estimator with the nominal model (first order).

At the steady state of a constant rate w every estimator that inverts the nominal steady form of
(1) (classic-static, the compensated ones, filtered or not, the Kalman filter) is off by what
the onboard computer does not know: the budget's misalignment and parameter spread
(:func:`static_error_covariance`). No tuning removes it (:func:`static_error_floor_pct`); the
orientation enters through the input axes' conditioning (:func:`isotropic_static_variance`,
the term of the design criterion).
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from ..error_budget import ErrorBudget, as_budget
from ..orientation import BlockOrientation
from ..validation import integer

__all__ = ["isotropic_static_coefficient", "isotropic_static_variance", "static_error_covariance",
           "static_error_floor_pct"]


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


def isotropic_static_coefficient(budget: ErrorBudget, w_norm: float) -> float:
    """``c`` with :func:`isotropic_static_variance` ``= c ||N_in^{-1}||_F^2``: ``(|w|^2 / 3)(2 s_mis^2 + s_par^2) / 3``."""
    b = as_budget(budget)
    sm = b.misalignment_arcmin * math.pi / 10800.0
    return (w_norm**2 / 3.0) * (2 * sm**2 + b.param_spread**2) / 3.0
