"""Onboard estimation of the angular velocity on a sampled computer with real sensors.

* :mod:`~gyroblock.estimation.sensors` — what the computer reads: the samples of beta and Q with
  the noise of :class:`~gyroblock.error_budget.SensorNoise`;
* :mod:`~gyroblock.estimation.computer` — the onboard computer (:class:`Onboard`: nominal block,
  rate, sensor noise) and its :class:`Measurements`;
* :mod:`~gyroblock.estimation.models` — the estimators linearized: discrete linear systems driven
  by the sensor noises (CasADi building blocks);
* :mod:`~gyroblock.estimation.noise` — their stationary noise (discrete Lyapunov and Riccati equations);
* :mod:`~gyroblock.estimation.static_error` — the static error the budget leaves (first order);
* :mod:`~gyroblock.estimation.discrete` — the onboard algorithm (2) as a discrete-time
  integrator fed with sampled, differenced signals;
* :mod:`~gyroblock.estimation.readings` — the classic reading and its steady-state correction;
* :mod:`~gyroblock.estimation.filters` — the low-pass filter after (2);
* :mod:`~gyroblock.estimation.kalman` — the extended Kalman filter of the gyros (1), Q an input;
* :mod:`~gyroblock.estimation.regulated_kalman` — the Kalman filter of the block as it is (its
  regulator modelled, beta and Q both measured);
* :mod:`~gyroblock.estimation.base` — the estimator interface every family implements;
* :mod:`~gyroblock.estimation.estimators` — the estimator concept: six families behind one
  interface, each owning its model, noise, bandwidth and tuning, and the registry of their names.
"""

from .computer import Measurements, Onboard
from .discrete import METHODS, finite_differences, sampled_onboard
from .estimators import (
    DEFAULT_TUNINGS,
    ESTIMATOR_NAMES,
    ESTIMATORS,
    Classic,
    ClassicStatic,
    Compensated,
    CompensatedFilter,
    Estimator,
    Kalman,
    RegulatedKalman,
    as_estimator,
    as_estimators,
    make_estimator,
)
from .sensors import SensorNoise, as_noise, measure, rate_equivalent_noise

__all__ = [
    "DEFAULT_TUNINGS", "ESTIMATORS", "ESTIMATOR_NAMES", "METHODS", "Classic", "ClassicStatic", "Compensated",
    "CompensatedFilter", "Estimator", "Kalman", "Measurements", "RegulatedKalman", "Onboard", "SensorNoise", "as_estimator",
    "as_estimators", "as_noise", "finite_differences", "make_estimator", "measure", "rate_equivalent_noise",
    "sampled_onboard",
]
