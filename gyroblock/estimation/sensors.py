"""Sensor errors of the sampled signals: white noise and quantization of beta and Q.

The onboard computer measures each gyro's gimbal angle beta_i and feedback moment Q_i at its
sampling rate. :class:`SensorNoise` describes what it reads: the true sample plus white Gaussian
noise, rounded to the quantization step (:func:`measure`). Its rate-equivalent size, the noise a
gyro's static scale turns it into, is :func:`rate_equivalent_noise`:

    sigma_in = sqrt(mean_i [ (kappa_i s_beta / H_i)^2 + (s_Q / H_i)^2 ]),    s^2 = sigma^2 + q^2 / 12

(a steady beta_i reads ``-kappa_i beta_i / H_i`` rad/s, a steady Q_i reads ``-Q_i / H_i``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidParameterError
from ..params import GyroParams
from ..validation import positive_scalar

__all__ = ["SensorNoise", "as_noise", "measure", "rate_equivalent_noise"]


@dataclass(frozen=True)
class SensorNoise:
    """Noise and quantization of the sampled sensor signals.

    Attributes
    ----------
    beta_rad : float
        Standard deviation of white Gaussian noise on each sample of beta_i, rad (>= 0).
    Q : float
        Standard deviation of white noise on each sample of Q_i, units of Q (H rad/s) (>= 0).
    beta_quant_rad : float
        Quantization step of beta, rad (0 = none).
    Q_quant : float
        Quantization step of Q (0 = none).
    """

    beta_rad: float = 0.0
    Q: float = 0.0
    beta_quant_rad: float = 0.0
    Q_quant: float = 0.0

    def __post_init__(self) -> None:
        for name in ("beta_rad", "Q", "beta_quant_rad", "Q_quant"):
            object.__setattr__(self, name, positive_scalar(getattr(self, name), f"noise.{name}", allow_zero=True))

    @property
    def is_zero(self) -> bool:
        return not (self.beta_rad or self.Q or self.beta_quant_rad or self.Q_quant)

    @property
    def beta_total(self) -> float:
        """sqrt(sigma^2 + q^2/12) of beta, rad."""
        return math.sqrt(self.beta_rad**2 + self.beta_quant_rad**2 / 12.0)

    @property
    def Q_total(self) -> float:
        """sqrt(sigma^2 + q^2/12) of Q."""
        return math.sqrt(self.Q**2 + self.Q_quant**2 / 12.0)


def as_noise(noise: Any) -> SensorNoise | None:
    """Accept None, a :class:`SensorNoise` or a dict of its fields."""
    if noise is None:
        return None
    if isinstance(noise, SensorNoise):
        return noise
    if isinstance(noise, Mapping):
        unknown = set(noise) - {"beta_rad", "Q", "beta_quant_rad", "Q_quant"}
        if unknown:
            raise InvalidParameterError(
                f"noise has unknown keys {sorted(unknown)}; expected a subset of beta_rad, Q, beta_quant_rad, Q_quant"
            )
        return SensorNoise(**noise)
    raise InvalidParameterError(f"noise must be None, a SensorNoise or a dict of its fields, got {noise!r}")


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
    """
    bm, qm = np.array(beta, float, copy=True), np.array(Q, float, copy=True)
    if noise is None:
        return bm, qm
    bm = bm + noise.beta_rad * nb
    qm = qm + noise.Q * nq
    if noise.beta_quant_rad:
        bm = np.round(bm / noise.beta_quant_rad) * noise.beta_quant_rad
    if noise.Q_quant:
        qm = np.round(qm / noise.Q_quant) * noise.Q_quant
    return bm, qm


def rate_equivalent_noise(noise: SensorNoise, params: Sequence[GyroParams]) -> float:
    """sigma_in of the module docstring, rad/s: the injected noise at the gyros' static scale."""
    H = np.array([g.H for g in params])
    kap = np.array([g.kappa for g in params])
    return float(np.sqrt(np.mean((kap * noise.beta_total / H) ** 2 + (noise.Q_total / H) ** 2)))
