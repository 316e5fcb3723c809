"""Simulation of the gyro block and of the onboard algorithm (the paper's Section 3).

Modules, in the order of the data flow:

* :mod:`~gyroblock.simulation.profiles` — the angular velocity w(t) (step, ramp, sines, samples);
* :mod:`~gyroblock.simulation.integrators` — gyros (1) + onboard algorithm (2) as one CVODES
  integrator per structure, the gyros' steady state and the equilibria of (2);
* :mod:`~gyroblock.simulation.metrics` — overshoot, settling times, settling ratio, static
  errors, located as events independent of the output grid (shared with the sampled onboard
  computer of :mod:`gyroblock.robustness`);
* :mod:`~gyroblock.simulation.simulator` — :func:`simulate` and its result :class:`Simulation`
  (with its outcome: converged, not settled, too short, other equilibrium, unstable
  equilibrium, diverged); :func:`simulate_gyros` (:class:`GyroResponse`), the gyros alone, for
  estimators that run on their samples;
* :mod:`~gyroblock.simulation.experiments` — the paper's step (:func:`simulate_step`) and the
  Fig. 2 sweep (:func:`overshoot_sweep`), with the overshoot over step directions.
"""

from .experiments import PAPER_STEP_RAD_S, auto_t_end, direction_columns, overshoot_sweep, simulate_step, sweep_columns
from .metrics import BAND_2PCT, BAND_5PCT, clip_overshoot, last_exit_time
from .profiles import Profile, Sine, as_profile, ramp_profile, sampled_profile, sine_profile, step_profile
from .simulator import (
    METRIC_KEYS, OUTCOMES, GyroResponse, Simulation, describe_orientation, simulate, simulate_gyros, steady_state_modes,
)

__all__ = [
    "BAND_2PCT", "BAND_5PCT", "METRIC_KEYS", "OUTCOMES", "PAPER_STEP_RAD_S", "GyroResponse", "Profile", "Simulation",
    "Sine", "as_profile",
    "auto_t_end", "clip_overshoot", "describe_orientation", "direction_columns", "last_exit_time", "overshoot_sweep",
    "ramp_profile", "sampled_profile", "simulate", "simulate_gyros", "simulate_step", "sine_profile", "steady_state_modes", "step_profile", "sweep_columns",
]
