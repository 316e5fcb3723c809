"""Simulation of the gyro block and of the onboard algorithm (the paper's Section 3).

Modules, in the order of the data flow:

* :mod:`~gyroblock.simulation.profiles` — the angular velocity w(t) (step, ramp, sines, samples);
* :mod:`~gyroblock.simulation.integrators` — gyros (1) + onboard algorithm (2) as one CVODES
  integrator per structure, the gyros' steady state and the equilibria of (2);
* :mod:`~gyroblock.simulation.metrics` — the definitions of overshoot, settling times, settling
  ratio, static errors, located as events independent of the output grid (shared with the
  sampled onboard computer of :mod:`gyroblock.robustness`);
* :mod:`~gyroblock.simulation.arguments` — the checked arguments of a run and its memory;
* :mod:`~gyroblock.simulation.run` — the block integrated from t = 0+ onto the output grid;
* :mod:`~gyroblock.simulation.steady_state` — the steady state of a step, the equilibria of (2),
  the block's modes there (:func:`steady_state_modes`) and a span to settle (:func:`auto_t_end`);
* :mod:`~gyroblock.simulation.result` — :class:`Simulation` and its groups :class:`Setup`,
  :class:`Signals`, :class:`Measures`, :class:`Verdict` (with the shorthands ``s.outcome``,
  ``s.overshoot_pct``, ...);
* :mod:`~gyroblock.simulation.verdict` — the outcome of a run (:data:`OUTCOMES`: converged, not
  settled, too short, other equilibrium, unstable equilibrium, diverged) and its status;
* :mod:`~gyroblock.simulation.measurement` — the metrics of a response, on a grid that resolves
  the modes;
* :mod:`~gyroblock.simulation.simulator` — :func:`simulate`, the block;
* :mod:`~gyroblock.simulation.gyros` — :func:`simulate_gyros` (:class:`GyroResponse`), the gyros
  alone, for estimators that run on their samples.

The paper's experiments that need a design of gyro 3 (:func:`gyroblock.simulate_step`,
:func:`gyroblock.overshoot_sweep`) are in :mod:`gyroblock.experiments`, above this package.
"""

from .arguments import DEFAULT_N_POINTS
from .gyros import GyroResponse, simulate_gyros
from .metrics import BAND_2PCT, BAND_5PCT, clip_overshoot, last_exit_time
from .profiles import Profile, Sine, as_profile, ramp_profile, sampled_profile, sine_profile, step_profile
from .result import METRIC_KEYS, Measures, Setup, Signals, Simulation, Verdict, describe_orientation
from .simulator import simulate
from .steady_state import auto_t_end, steady_state_modes
from .verdict import OUTCOMES

__all__ = [
    "BAND_2PCT", "BAND_5PCT", "DEFAULT_N_POINTS", "METRIC_KEYS", "OUTCOMES", "GyroResponse", "Measures", "Profile",
    "Setup", "Signals", "Simulation", "Sine", "Verdict", "as_profile", "auto_t_end", "clip_overshoot",
    "describe_orientation", "last_exit_time", "ramp_profile", "sampled_profile", "simulate", "simulate_gyros",
    "sine_profile", "steady_state_modes", "step_profile",
]
