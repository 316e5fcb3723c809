"""Simulation of the gyro block and of the onboard algorithm (the paper's Section 3).

Modules, in the order of the data flow:

* :mod:`~gyroblock.simulation.profiles` — the angular velocity w(t) (step, ramp, sines, samples);
* :mod:`~gyroblock.simulation.integrators` — gyros (1) + onboard algorithm (2) as one CVODES
  integrator per structure, and the gyros' steady state;
* :mod:`~gyroblock.simulation.metrics` — overshoot, settling times, settling ratio, static
  errors (shared with the sampled onboard computer of :mod:`gyroblock.robustness`);
* :mod:`~gyroblock.simulation.simulator` — :func:`simulate` and its result :class:`Simulation`;
* :mod:`~gyroblock.simulation.experiments` — the paper's step (:func:`simulate_step`) and the
  Fig. 2 sweep (:func:`overshoot_sweep`).
"""

from .experiments import PAPER_STEP_RAD_S, auto_t_end, overshoot_sweep, simulate_step
from .metrics import BAND_2PCT, BAND_5PCT, last_exit_time
from .profiles import Profile, Sine, as_profile, ramp_profile, sampled_profile, sine_profile, step_profile
from .simulator import Simulation, simulate

__all__ = [
    "BAND_2PCT", "BAND_5PCT", "PAPER_STEP_RAD_S", "Profile", "Simulation", "Sine", "as_profile", "auto_t_end",
    "last_exit_time", "overshoot_sweep", "ramp_profile", "sampled_profile", "simulate", "simulate_step",
    "sine_profile", "step_profile",
]
