"""The static error floor and the noise of the n-gyro estimate (first order, nominal onboard model).

At the steady state of a constant rate w the inverse problem (2) of n gyros, combined by L
(:mod:`gyroblock.redundancy.model`), reads ``L r(x) = 0`` with
``r_i(x) = (g^true_i(w) - H_i n^i_2 . x) / A_i`` and ``g^true_i(w) = -Q_i = H^true_i n^i_2,true . w``
(beta -> 0; the B term and the gimbal's beta enter at O(beta)). Hence, with
``Hs = diag(H_i / A_i) N_in`` and ``G = (L Hs)^{-1} L`` (3, n)::

    x - w = G diag(1 / A_i) (g^true - g^nom)(w),
    Cov(x - w) = G diag((H_i / A_i)^2 D_ii) G^T,
    D_ii = s_mis^2 ((n^i_1 . w)^2 + (n^i_3 . w)^2) + s_par^2 (n^i_2 . w)^2

(a mounting rotation (t_out, t_in, t_spin) of gyro i turns its input axis to
``n_2 - t_spin n_1 + t_out n_3``; a relative error of H_i scales its row). For n = 3,
``G = Hs^{-1}`` and this is :func:`gyroblock.estimation.static_error.static_error_covariance`.

The noise of the static least-squares estimate: each sample of gyro i's steady reading carries
the rate-equivalent noise ``sigma_i`` of :func:`gyroblock.error_budget.rate_equivalent_noise`, so
per sample ``Cov = G diag((H_i / A_i)^2 sigma_i^2) G^T``. For identical gyros and W = I both are
``s^2 (N_in^T N_in)^{-1}``-shaped: for a rate in a random direction, the mean per-axis variance is
``s^2 trace((N_in^T N_in)^{-1}) / 3`` with ``trace(N_in^T N_in) = n``, smallest (``3 s^2 / n``, the
sqrt(3/n) law) iff ``N_in^T N_in = (n/3) I``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..block import Block
from ..error_budget import ErrorBudget, as_budget, rate_equivalent_noise
from ..validation import finite_array, integer
from .model import InverseOptions, as_inverse_options, combination_matrix, require_designed

__all__ = ["estimate_gain", "isotropic_floor_coefficient", "noise_covariance_n", "static_error_covariance_n",
           "static_error_floor_pct_n", "without_gyro"]


def without_gyro(block: Block, k: int) -> Block:
    """The block of the n - 1 gyros left when gyro ``k`` (0-based) is lost."""
    keep = [i for i in range(block.n) if i != k]
    return Block(tuple(block.angles_deg[i] for i in keep), tuple(block.params[i] for i in keep), block.convention)


def estimate_gain(block: Block, options: InverseOptions | None = None) -> np.ndarray:
    """G = (L Hs)^{-1} L (3, n) of the module docstring: ``x - w = G diag(1/A) delta g``."""
    opts = as_inverse_options(options)
    b = require_designed(block, "estimate_gain")
    gw = opts.weights(b.n)
    HA = np.array([g.H / g.A for g in b.params])
    L = combination_matrix(b.output_axes, b.input_axes, gw, opts.combination)
    return np.linalg.solve(L @ (HA[:, None] * b.input_axes), L)


def _weighted_cov(block: Block, options: InverseOptions | None, d: np.ndarray) -> np.ndarray:
    G = estimate_gain(block, options)
    HA2 = np.array([(g.H / g.A) ** 2 for g in block.params])
    V = G @ np.diag(HA2 * d) @ G.T
    return 0.5 * (V + V.T)


def static_error_covariance_n(block: Any, budget: ErrorBudget | None, w: Any,
                              options: InverseOptions | None = None) -> np.ndarray:
    """First-order covariance (3, 3) of the static error of the n-gyro estimate, (rad/s)^2.

    Parameters
    ----------
    block : Block
        n designed gyros.
    budget : ErrorBudget
        Its misalignment (arcmin, rad below) and parameter spread enter.
    w : (3,) array_like
        The constant body rate, rad/s.
    options : InverseOptions, optional
        How (2) is combined (default: the weighted least-squares rate).
    """
    b = require_designed(block, "static_error_covariance_n")
    bud = as_budget(budget)
    sm = bud.misalignment_arcmin * math.pi / (180.0 * 60.0)
    ww = finite_array(w, "w", shape=(3,))
    N = b.dcms
    d = np.array([sm**2 * ((N[i][0] @ ww) ** 2 + (N[i][2] @ ww) ** 2) + bud.param_spread**2 * (N[i][1] @ ww) ** 2
                  for i in range(b.n)])
    return _weighted_cov(b, options, d)


def noise_covariance_n(block: Any, budget: ErrorBudget | None, options: InverseOptions | None = None) -> np.ndarray:
    """Per-sample covariance (3, 3) of the static least-squares estimate from the gyros' noisy readings, (rad/s)^2.

    ``G diag((H_i/A_i)^2 sigma_i^2) G^T``, sigma_i the rate-equivalent noise of gyro i's samples.
    """
    b = require_designed(block, "noise_covariance_n")
    bud = as_budget(budget)
    s2 = np.array([rate_equivalent_noise(bud.noise, [g]) ** 2 for g in b.params])
    return _weighted_cov(b, options, s2)


def static_error_floor_pct_n(block: Any, budget: ErrorBudget | None, w: Any, n_draws: int = 20000, seed: int = 0,
                             quantile: float = 95.0, options: InverseOptions | None = None) -> float:
    """The ``quantile`` of the worst axis' ``|x_j - w_j| / |w_j| * 100`` of the first-order static error.

    Seeded Gaussian draws of :func:`static_error_covariance_n` (the same draws as the three-gyro
    :func:`gyroblock.estimation.static_error.static_error_floor_pct`, which it equals for n = 3).
    """
    V = static_error_covariance_n(block, budget, w, options)
    ww = np.abs(np.asarray(w, float))
    L = np.linalg.cholesky(V + 1e-300 * np.eye(3)) if np.any(V) else np.zeros((3, 3))
    z = np.random.default_rng(np.random.SeedSequence(seed)).standard_normal((integer(n_draws, "n_draws", minimum=100), 3))
    e = z @ L.T
    return float(np.percentile(np.max(np.abs(e) / ww * 100.0, axis=1), quantile))


def isotropic_floor_coefficient(budget: ErrorBudget | None, w_norm: float) -> float:
    """Mean D_ii for a rate of norm ``w_norm`` in a uniformly random direction: ``(|w|^2/3)(2 s_mis^2 + s_par^2)``."""
    b = as_budget(budget)
    sm = b.misalignment_arcmin * math.pi / 10800.0
    return (w_norm**2 / 3.0) * (2 * sm**2 + b.param_spread**2)
