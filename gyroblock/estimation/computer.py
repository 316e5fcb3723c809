"""The onboard computer an estimator runs on, and what it reads.

:class:`Onboard` is what the computer knows: the nominal mounting and gyros it believes the block
to be, its sampling rate (the one sample period of every estimator: ``h = 1 / rate_hz``; None is
the paper's continuous computer fed with exact signals) and the sensor noise its filters are
designed for. :meth:`Onboard.of` makes it from an :class:`~gyroblock.error_budget.ErrorBudget`
(the budget's rate and noise; its misalignment and parameter spread are what the computer does
*not* know). :class:`Measurements` are the samples it reads.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..error_budget import ErrorBudget, SensorNoise, as_budget, as_noise, check_rate
from ..errors import InvalidParameterError
from ..orientation import BlockOrientation
from ..params import GyroParams, as_gyro_triple

__all__ = ["Measurements", "Onboard"]


@dataclass(frozen=True)
class Onboard:
    """What the onboard computer is: the block it believes in, its rate and its sensors' noise.

    Attributes
    ----------
    orientation : BlockOrientation
        The nominal mounting.
    params : tuple of 3 GyroParams
        The nominal gyros.
    rate_hz : float or None
        Sampling and computing rate, Hz; None: the continuous computer with exact signals.
    noise : SensorNoise
        The noise of each sample of beta and Q (what the filters are designed for, and what the
        noise models are driven by).
    """

    orientation: BlockOrientation
    params: tuple[GyroParams, GyroParams, GyroParams]
    rate_hz: float | None = None
    noise: SensorNoise = field(default_factory=SensorNoise)

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", as_gyro_triple(self.params))
        object.__setattr__(self, "rate_hz", check_rate(self.rate_hz, name="budget.rate_hz"))
        nz = as_noise(self.noise)
        object.__setattr__(self, "noise", SensorNoise() if nz is None else nz)

    @classmethod
    def of(cls, orientation: BlockOrientation, params: Any = None, budget: ErrorBudget | None = None) -> Onboard:
        """The computer of ``budget`` (its rate and noise; None: the exact continuous computer)."""
        b = ErrorBudget.exact() if budget is None else as_budget(budget)
        return cls(orientation, as_gyro_triple(params), b.rate_hz, b.noise)

    @property
    def h(self) -> float | None:
        """The sample period 1 / rate_hz, s (None: the continuous computer)."""
        return None if self.rate_hz is None else 1.0 / self.rate_hz

    def sample_period(self, what: str) -> float:
        """h, or a named error saying that ``what`` needs a sampled computer."""
        if self.rate_hz is None:
            raise InvalidParameterError(
                f"budget.rate_hz is None: {what} needs a sampling rate; expected a budget with rate_hz > 0 "
                "(e.g. ErrorBudget.reference())"
            )
        return 1.0 / self.rate_hz

    def estimate(self, estimator: Any, data: Measurements) -> np.ndarray:
        """``estimator``'s estimate x (n, 3), rad/s, from ``data`` on this computer (its ``estimate``; the
        computer of a block of n gyros, :class:`gyroblock.redundancy.onboard_n.OnboardN`, answers the same call)."""
        return estimator.estimate(data, self)

    def with_orientation(self, orientation: BlockOrientation) -> Onboard:
        """The same computer on another nominal mounting."""
        return Onboard(orientation, self.params, self.rate_hz, self.noise)


@dataclass(frozen=True, eq=False)
class Measurements:
    """What an estimator reads, at the sample times ``t`` (one row per sample).

    On a sampled computer the rows are its samples, ``t_k = k h`` with h the computer's period
    (:attr:`Onboard.h`: the only sample period); on the continuous computer they are exact
    signals on the simulation's output grid, with the continuous algorithm (2) in ``x_exact``.

    Attributes
    ----------
    t : (n,) ndarray
        s, uniform from 0.
    beta, Q : (n, 3) ndarray
        Measured gimbal angles (rad) and feedback moments (H rad/s).
    dbeta0 : (3,) ndarray or None
        beta' before the first sample (the differentiator's history; None: at rest).
    x_exact : (n, 3) ndarray or None
        The continuous algorithm (2) integrated with the gyros (continuous computer only).
    """

    t: np.ndarray
    beta: np.ndarray
    Q: np.ndarray
    dbeta0: np.ndarray | None = None
    x_exact: np.ndarray | None = None

    @property
    def grid_step(self) -> float:
        """Spacing of the rows, s (on the continuous computer: the output grid's)."""
        return float(self.t[1] - self.t[0])
