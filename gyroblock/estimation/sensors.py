"""What the onboard computer reads: the true samples of beta and Q plus noise, quantized.

The noise model itself, :class:`~gyroblock.error_budget.SensorNoise`, and its rate-equivalent
size :func:`~gyroblock.error_budget.rate_equivalent_noise` live in the low-layer
:mod:`gyroblock.error_budget` (the direct design takes a budget); they are re-exported here.
:func:`measure` applies a noise to true samples with draws owned by the caller (reproducible runs).
"""

from __future__ import annotations

import numpy as np

from ..error_budget import SensorNoise, as_noise, rate_equivalent_noise

__all__ = ["SensorNoise", "as_noise", "measure", "rate_equivalent_noise"]


def measure(beta: np.ndarray, Q: np.ndarray, noise: SensorNoise | None, nb: np.ndarray | None,
            nq: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """The measured samples: ``beta + s_beta nb`` and ``Q + s_Q nq``, then quantized.

    Parameters
    ----------
    beta, Q : (n, 3) ndarray
        True samples (rad; units of Q).
    noise : SensorNoise or None
        None: exact samples (copies).
    nb, nq : (n, 3) ndarray or None
        Standard normal draws (the caller owns the random stream, so runs are reproducible).

    Returns
    -------
    beta_m, Q_m : (n, 3) ndarray
    """
    bm, qm = np.array(beta, float, copy=True), np.array(Q, float, copy=True)
    if noise is None:
        return bm, qm
    if noise.beta_rad:
        bm = bm + noise.beta_rad * nb
    if noise.Q:
        qm = qm + noise.Q * nq
    if noise.beta_quant_rad:
        bm = np.round(bm / noise.beta_quant_rad) * noise.beta_quant_rad
    if noise.Q_quant:
        qm = np.round(qm / noise.Q_quant) * noise.Q_quant
    return bm, qm
