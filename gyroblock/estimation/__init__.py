"""Onboard estimation of the angular velocity on a sampled computer with real sensors.

* :mod:`~gyroblock.estimation.sensors` — noise and quantization of the measured beta and Q;
* :mod:`~gyroblock.estimation.discrete` — the onboard algorithm (2) as a discrete-time
  integrator fed with sampled, differenced signals.
"""

from .discrete import METHODS, finite_differences, sampled_onboard
from .sensors import SensorNoise, as_noise, measure, rate_equivalent_noise

__all__ = ["METHODS", "SensorNoise", "as_noise", "finite_differences", "measure", "rate_equivalent_noise",
           "sampled_onboard"]
