"""Onboard estimation of the angular velocity on a sampled computer with real sensors.

* :mod:`~gyroblock.estimation.sensors` — what the computer reads: the samples of beta and Q with
  the noise of :class:`~gyroblock.error_budget.SensorNoise`;
* :mod:`~gyroblock.estimation.discrete` — the onboard algorithm (2) as a discrete-time
  integrator fed with sampled, differenced signals;
* :mod:`~gyroblock.estimation.readings` — the classic reading and its steady-state correction;
* :mod:`~gyroblock.estimation.filters` — the low-pass filter after (2);
* :mod:`~gyroblock.estimation.kalman` — the extended Kalman filter of the gyros (1);
* :mod:`~gyroblock.estimation.estimators` — the five estimator families behind one interface.
"""

from .discrete import METHODS, finite_differences, sampled_onboard
from .estimators import (
    DEFAULT_TUNINGS,
    ESTIMATOR_NAMES,
    Classic,
    ClassicStatic,
    Compensated,
    CompensatedFilter,
    Estimator,
    Kalman,
    Measurements,
    Onboard,
    make_estimator,
)
from .sensors import SensorNoise, as_noise, measure, rate_equivalent_noise

__all__ = [
    "DEFAULT_TUNINGS", "ESTIMATOR_NAMES", "METHODS", "Classic", "ClassicStatic", "Compensated", "CompensatedFilter",
    "Estimator", "Kalman", "Measurements", "Onboard", "SensorNoise", "as_noise", "finite_differences", "make_estimator",
    "measure", "rate_equivalent_noise", "sampled_onboard",
]
