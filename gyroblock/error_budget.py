"""The errors of a real block in one object: sensor noise, misalignment, parameter spread, sampling.

:class:`SensorNoise` describes what the onboard computer reads of each gyro's gimbal angle beta_i
and feedback moment Q_i at each sample: the true value plus white Gaussian noise, rounded to a
quantization step. Its rate-equivalent size, the noise a gyro's static scale turns it into, is
:func:`rate_equivalent_noise`::

    sigma_in = sqrt(mean_i [ (kappa_i s_beta / H_i)^2 + (s_Q / H_i)^2 ]),    s^2 = sigma^2 + q^2 / 12

(a steady beta_i reads ``-kappa_i beta_i / H_i`` rad/s, a steady Q_i reads ``-Q_i / H_i``).

:class:`ErrorBudget` gathers every error the onboard computer does not know (the ``budget`` of
:func:`gyroblock.monte_carlo`, :func:`gyroblock.compare_estimators` and the noise-aware design):
the standard deviation of the mounting
misalignment (arc-minutes, each of the 9 small rotation angles of the three gyros about their
case axes), the relative spread of the gyro parameters (H, A, B, c, kappa), the sensor noise, and
the sampling rate of the onboard computer (None: continuous, exact signals).
:meth:`ErrorBudget.exact` is the paper's idealization; :meth:`ErrorBudget.reference` a
calibrated block (its docstring states and justifies the values).

A low-layer module (no model, no simulation), so that the direct design can take a budget.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .errors import InvalidParameterError
from .params import GyroParams
from .validation import finite_scalar, positive_scalar

__all__ = ["BETA_NOISE_LIMIT_RAD", "NOISE_FIELDS", "Q_NOISE_LIMIT", "ErrorBudget", "SensorNoise", "as_budget", "as_noise", "check_rate", "rate_equivalent_noise"]

#: the fields of :class:`SensorNoise` (the keys a dict of noise may have)
NOISE_FIELDS = ("beta_rad", "Q", "beta_quant_rad", "Q_quant")
#: Largest noise standard deviation or quantization step of the gimbal angle beta, rad: pi. beta
#: is an angle: a reading whose noise or step is half a turn says nothing about it (the gimbals
#: of a rate gyro stay within a few degrees), and every larger value means the same nothing.
BETA_NOISE_LIMIT_RAD = math.pi
#: Largest noise standard deviation or quantization step of Q (units of Q, H rad/s): 1e100, a
#: numerical bound. The noise model works with variances (``s^2``, ``q^2 / 12``, the
#: rate-equivalent ``(s / H)^2``) and carries them through Lyapunov and Riccati equations with
#: gains up to ``1 / h^2``; s <= 1e100 keeps s^2 at 1e200, leaving 1e108 of the double range
#: (1.8e308) to those factors, where 1e300 overflowed at once (OverflowError computing s^2).
Q_NOISE_LIMIT = 1e100
_NOISE_LIMITS = {"beta_rad": (BETA_NOISE_LIMIT_RAD, "rad (pi: half a turn of the gimbal angle)"),
                 "beta_quant_rad": (BETA_NOISE_LIMIT_RAD, "rad (pi: half a turn of the gimbal angle)"),
                 "Q": (Q_NOISE_LIMIT, "(units of Q; the noise model squares it)"),
                 "Q_quant": (Q_NOISE_LIMIT, "(units of Q; the noise model squares it)")}


@dataclass(frozen=True)
class SensorNoise:
    """Noise and quantization of the sampled sensor signals.

    Attributes
    ----------
    beta_rad : float
        Standard deviation of white Gaussian noise on each sample of beta_i, rad, in
        [0, :data:`BETA_NOISE_LIMIT_RAD`].
    Q : float
        Standard deviation of white noise on each sample of Q_i, units of Q (H rad/s), in
        [0, :data:`Q_NOISE_LIMIT`].
    beta_quant_rad : float
        Quantization step of beta, rad (0 = none), in [0, :data:`BETA_NOISE_LIMIT_RAD`].
    Q_quant : float
        Quantization step of Q (0 = none), in [0, :data:`Q_NOISE_LIMIT`].

    Raises
    ------
    InvalidParameterError
        A field that is not a finite real >= 0, or above its limit (the limits' docs say why).
    """

    beta_rad: float = 0.0
    Q: float = 0.0
    beta_quant_rad: float = 0.0
    Q_quant: float = 0.0

    def __post_init__(self) -> None:
        for name in NOISE_FIELDS:
            v = positive_scalar(getattr(self, name), f"noise.{name}", allow_zero=True)
            limit, unit = _NOISE_LIMITS[name]
            if v > limit:
                raise InvalidParameterError(f"noise.{name} must be in [0, {limit:.6g}] {unit}, got {v!r}")
            object.__setattr__(self, name, v)

    @property
    def is_zero(self) -> bool:
        """True when the samples are read exactly."""
        return not (self.beta_rad or self.Q or self.beta_quant_rad or self.Q_quant)

    @property
    def beta_total(self) -> float:
        """sqrt(sigma^2 + q^2/12) of beta, rad (quantization as white noise of variance q^2/12)."""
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
        unknown = set(noise) - set(NOISE_FIELDS)
        if unknown:
            raise InvalidParameterError(
                f"noise has unknown keys {sorted(unknown)}; expected a subset of beta_rad, Q, beta_quant_rad, Q_quant"
            )
        return SensorNoise(**noise)
    raise InvalidParameterError(f"noise must be None, a SensorNoise or a dict of its fields, got {noise!r}")


def check_rate(value: Any, allow_none: bool = True, name: str = "rate_hz") -> float | None:
    """A sampling rate in Hz (> 0), or None (the continuous onboard algorithm) when allowed."""
    if value is None and allow_none:
        return None
    if value is None:
        raise InvalidParameterError(f"{name} must be > 0 (Hz), got None")
    v = finite_scalar(value, name)
    if v <= 0:
        raise InvalidParameterError(f"{name} must be > 0 (Hz) or None for the continuous onboard algorithm, got {v!r}")
    return v


def rate_equivalent_noise(noise: SensorNoise, params: Sequence[GyroParams]) -> float:
    """sigma_in of the module docstring, rad/s: the injected noise at the gyros' static scale."""
    H = np.array([g.H for g in params])
    kap = np.array([g.kappa for g in params])
    return float(np.sqrt(np.mean((kap * noise.beta_total / H) ** 2 + (noise.Q_total / H) ** 2)))


@dataclass(frozen=True)
class ErrorBudget:
    """Every error of a real block that its onboard computer does not know.

    Attributes
    ----------
    misalignment_arcmin : float
        Standard deviation of each of the 9 mounting-rotation angles (3 per gyro, about its
        output, input and spin axes), arc-minutes (>= 0). The onboard computer keeps the nominal
        mounting.
    param_spread : float
        Relative standard deviation of each gyro's H, A, B, c, kappa (>= 0, log-normal factors
        ``exp(param_spread z)``). The onboard model keeps the nominal values.
    noise : SensorNoise
        Noise and quantization of each sample of beta and Q.
    rate_hz : float or None
        Sampling and computing rate of the onboard computer, Hz (> 0); None: continuous onboard
        algorithm fed with exact signals (then ``noise`` must be zero: noise is defined per sample).

    Raises
    ------
    InvalidParameterError
        A negative spread, a rate <= 0, noise without a rate, or a noise that is not a
        SensorNoise (or a dict of its fields).
    """

    misalignment_arcmin: float = 0.0
    param_spread: float = 0.0
    noise: SensorNoise = field(default_factory=SensorNoise)
    rate_hz: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "misalignment_arcmin", positive_scalar(self.misalignment_arcmin,
                                                                        "budget.misalignment_arcmin", allow_zero=True))
        object.__setattr__(self, "param_spread", positive_scalar(self.param_spread, "budget.param_spread",
                                                                 allow_zero=True))
        nz = as_noise(self.noise)
        object.__setattr__(self, "noise", SensorNoise() if nz is None else nz)
        object.__setattr__(self, "rate_hz", check_rate(self.rate_hz, name="budget.rate_hz"))
        if self.rate_hz is None and not self.noise.is_zero:
            raise InvalidParameterError(
                "budget.noise needs budget.rate_hz: sensor noise is defined per sample of the sampled onboard "
                "computer; expected rate_hz > 0 (e.g. 2000.0) or a zero noise"
            )

    @classmethod
    def exact(cls) -> ErrorBudget:
        """The paper's idealization: no misalignment, exact parameters, continuous exact signals."""
        return cls()

    @classmethod
    def reference(cls) -> ErrorBudget:
        """A calibrated block sampled at 2 kHz: the budget the recommendation is made for.

        * ``misalignment_arcmin = 1.0``: what remains of the mounting errors after a rate-table
          calibration of the block. Machining and mounting tolerances alone leave 5-10 arcmin;
          a calibration on a rate table whose axis is known to a few arc-seconds estimates the
          input axes to well under an arc-minute, and 1 arcmin (2.9e-4 rad) per angle leaves
          margin for thermal and ageing drift between calibrations.
        * ``param_spread = 3e-4``: the scale factor H (and A, B, c, kappa) known to 300 ppm
          (1 sigma), the order of the scale-factor stability of a calibrated mid-grade rate gyro
          (100-1000 ppm); uncalibrated values are known to about 1 %.
        * ``noise = SensorNoise(beta_rad=1e-6, Q=1e-6)``: 1 microradian (0.2 arcsec) of white
          noise on each gimbal-angle sample, the resolution of a good capacitive or inductive
          pick-off read by a 16-20 bit converter over the gimbal's +-1..2 deg range; 1e-6 H rad/s
          on each feedback-moment sample, i.e. a rate-equivalent 1e-6 rad/s (0.2 deg/h) per
          sample of the torque current, well below the rate resolution of the gyro itself.
        * ``rate_hz = 2000.0``: a usual strapdown computing rate, fast enough for the implicit
          onboard schemes (the inverse problem's poles are at 470..1000 1/s for the designs here)
          and for explicit Euler (stable above about 1.9 kHz at 40 deg).
        """
        return cls(misalignment_arcmin=1.0, param_spread=3e-4, noise=SensorNoise(beta_rad=1e-6, Q=1e-6),
                   rate_hz=2000.0)

    @property
    def is_exact(self) -> bool:
        """No error at all and continuous signals."""
        return self.misalignment_arcmin == 0 and self.param_spread == 0 and self.noise.is_zero and self.rate_hz is None

    @property
    def sampled(self) -> bool:
        """True when the onboard computer samples (``rate_hz`` is set)."""
        return self.rate_hz is not None

    @property
    def h(self) -> float | None:
        """Sampling period 1 / rate_hz, s (None when continuous)."""
        return None if self.rate_hz is None else 1.0 / self.rate_hz

    def replace(self, **changes: Any) -> ErrorBudget:
        """A copy with some fields changed (validated again)."""
        d = {"misalignment_arcmin": self.misalignment_arcmin, "param_spread": self.param_spread,
             "noise": self.noise, "rate_hz": self.rate_hz}
        unknown = set(changes) - set(d)
        if unknown:
            raise InvalidParameterError(f"ErrorBudget has no fields {sorted(unknown)}; expected some of {sorted(d)}")
        d.update(changes)
        return ErrorBudget(**d)

    def without_noise(self) -> ErrorBudget:
        """The same budget with the sensor noise switched off (same rate, misalignment, spread)."""
        return self.replace(noise=SensorNoise())

    def as_dict(self) -> dict[str, Any]:
        """Plain values (JSON-ready): the spreads, the noise fields and the rate."""
        return {"misalignment_arcmin": self.misalignment_arcmin, "param_spread": self.param_spread,
                "noise": asdict(self.noise), "rate_hz": self.rate_hz}


def as_budget(budget: Any, name: str = "budget") -> ErrorBudget:
    """``budget`` checked to be an :class:`ErrorBudget` (None: :meth:`ErrorBudget.reference`)."""
    if budget is None:
        return ErrorBudget.reference()
    if isinstance(budget, ErrorBudget):
        return budget
    raise InvalidParameterError(
        f"{name} must be a gyroblock.ErrorBudget (e.g. ErrorBudget.reference() or ErrorBudget.exact()), got {budget!r}"
    )
