"""Parity relations of a redundant block: residuals, their covariance, thresholds, isolation.

The gyros' steady readings ``m_i = -Q_i / H_i`` (rate-equivalent, rad/s) of a constant rate w are
``m = H w + b(w) + e``: H the nominal input axes (n, 3), ``b(w)`` what the misalignment and the
parameter spread of this block make of w (unknown to the computer, fixed for a block), e white
noise of variance ``sigma_i^2 = (s_Q / H_i)^2`` per sample. The parity vector

    p = V m,      V H = 0,  V V^T = I   (V: (n - 3, n), an orthonormal basis of H's left null space)

does not depend on w, but the misalignment leaves it a rate-dependent bias ``V b(w)``. Over the
blocks of a budget, ``b(w)`` is Gaussian with covariance ``diag(D(w))`` (the D_ii of
:mod:`gyroblock.redundancy.floor`), so a moving average of ``n_avg`` samples of p has

    S(w) = V (diag(sigma^2) / n_avg + diag(D(w))) V^T,

evaluated at the computer's estimate of w. The detector alarms when ``p^T S^{-1} p`` exceeds the
chi-square quantile of ``n - 3`` degrees of freedom at the stated false-alarm probability per
sample (exact over the budget's blocks for Gaussian errors). A fault f on gyro i moves p by
``f V e_i``; its size is counted in units of ``sigma_f,i = (v_i^T S^{-1} v_i)^{-1/2}``, the
standard deviation of the best (generalized-likelihood) estimate of f. Isolation (n >= 5: two
columns of V are then never parallel for a block whose parity is of rank >= 2) picks the gyro of
largest ``(v_i^T S^{-1} p)^2 / (v_i^T S^{-1} v_i)``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.linalg import null_space

from ..error_budget import ErrorBudget, as_budget
from ..errors import InvalidParameterError
from ..validation import finite_array
from .model import require_designed

__all__ = ["detection_threshold", "fault_sigma", "isolate", "isolate_window", "parity_covariance", "parity_matrix", "reading_noise",
           "statistic"]


def parity_matrix(H: Any) -> np.ndarray:
    """V (n - 3, n) with ``V H = 0`` and ``V V^T = I`` for input axes H (n, 3) of rank 3, n >= 4."""
    Hn = finite_array(H, "H")
    if Hn.ndim != 2 or Hn.shape[1] != 3 or Hn.shape[0] < 4:
        raise InvalidParameterError(f"H must be (n, 3) with n >= 4 gyros (parity needs redundancy), got {Hn.shape}")
    if np.linalg.svd(Hn, compute_uv=False)[-1] < 1e-9:
        raise InvalidParameterError("H: the input axes do not span the body frame (rank < 3)")
    return null_space(Hn.T).T


def reading_noise(block: Any, budget: ErrorBudget | None) -> np.ndarray:
    """(n,) per-sample noise sigma_i of the readings ``-Q_i / H_i``, rad/s."""
    b = require_designed(block, "reading_noise")
    bud = as_budget(budget)
    return np.array([bud.noise.Q_total / g.H for g in b.params])


def _bias_variances(block: Any, budget: ErrorBudget | None, w: np.ndarray) -> np.ndarray:
    bud = as_budget(budget)
    sm = bud.misalignment_arcmin * math.pi / 10800.0
    N = block.dcms
    return np.array([sm**2 * ((Ni[0] @ w) ** 2 + (Ni[2] @ w) ** 2) + bud.param_spread**2 * (Ni[1] @ w) ** 2 for Ni in N])


def parity_covariance(block: Any, budget: ErrorBudget | None, w: Any, n_avg: int = 1) -> np.ndarray:
    """S(w) (n - 3, n - 3) of the module docstring, (rad/s)^2."""
    b = require_designed(block, "parity_covariance")
    V = parity_matrix(b.input_axes)
    ww = finite_array(w, "w", shape=(3,))
    d = reading_noise(b, budget) ** 2 / max(int(n_avg), 1) + _bias_variances(b, budget, ww)
    S = V @ np.diag(d) @ V.T
    return 0.5 * (S + S.T)


def detection_threshold(dof: int, false_alarm: float) -> float:
    """The chi-square quantile of ``dof`` degrees of freedom exceeded with probability ``false_alarm``."""
    if not 0.0 < float(false_alarm) < 1.0:
        raise InvalidParameterError(f"false_alarm must be a probability in (0, 1), got {false_alarm!r}")
    from scipy.stats import chi2  # lazy: scipy.stats costs 0.7 s at import, for this one quantile

    return float(chi2.isf(float(false_alarm), int(dof)))


def statistic(p: np.ndarray, S: np.ndarray) -> np.ndarray:
    """``p^T S^{-1} p`` for parity vectors p (..., n - 3)."""
    Si = np.linalg.inv(S)
    return np.einsum("...i,ij,...j->...", p, Si, p)


def fault_sigma(V: np.ndarray, S: np.ndarray) -> np.ndarray:
    """(n,) sigma_f,i = (v_i^T S^{-1} v_i)^{-1/2}: the unit of a fault's size on gyro i, rad/s."""
    Si = np.linalg.inv(S)
    return 1.0 / np.sqrt(np.einsum("ji,jk,ki->i", V, Si, V))


def isolate(p: np.ndarray, V: np.ndarray, S: np.ndarray) -> np.ndarray:
    """The gyro (0-based) of largest ``(v_i^T S^{-1} p)^2 / (v_i^T S^{-1} v_i)`` for parity vectors p (..., n - 3)."""
    Si = np.linalg.inv(S)
    num = (p @ Si @ V) ** 2
    den = np.einsum("ji,jk,ki->i", V, Si, V)
    return np.argmax(num / den, axis=-1)


def isolate_window(P: np.ndarray, V: np.ndarray, S: np.ndarray) -> int:
    """The gyro (0-based) of largest summed ``(v_i^T S^{-1} p_k)^2 / (v_i^T S^{-1} v_i)`` over parity vectors P (k, n - 3).

    The generalized likelihood of a fault of unknown size on each sample (a noise burst as well
    as a step); for one sample it is :func:`isolate`.
    """
    Si = np.linalg.inv(S)
    num = (np.atleast_2d(P) @ Si @ V) ** 2
    den = np.einsum("ji,jk,ki->i", V, Si, V)
    return int(np.argmax((num / den).sum(axis=0)))
