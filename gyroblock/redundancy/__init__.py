"""Redundant blocks of n = 3..12 gyros: the model, the static floor and noise, the design, FDI.

* :mod:`.gyros` — the gyros' equations (1) for n gyros and the block's step (the gyros and (2) together);
* :mod:`.model` — the inverse problem (2) of n gyros combined into three equations by least
  squares, its linearization F and criterion (8) J (exactly the three-gyro ones for n = 3);
* :mod:`.floor` — the first-order static error floor and the per-sample noise of the estimate;
* :mod:`.geometry` — the classical geometries (cones at 54.7356 deg, the dodecahedron's normals),
  gyro frames about given input axes, invariants that recognize equivalent geometries;
* :mod:`.nlp` -> :mod:`.design` — every free Euler angle by IPOPT for the criteria "floor",
  "transient" and "one-failure";
* :mod:`.comparison` — the n = 3..6 table of floors, noise, J and failure tolerance;
* :mod:`.compensated_n` -> :mod:`.onboard_n` — the onboard computer of n gyros (:class:`OnboardN`) running
  the registry's estimators on the n gyros' samples: the least-squares classic reading, the sampled
  (2) of n gyros, its filter, the regulated Kalman filter (its least-squares static combination);
* :mod:`.parity` -> :mod:`.fault_simulation` — parity residuals, thresholds for a stated false-alarm rate,
  isolation, and the seeded fault simulation behind ``gb.fdi``.
"""

from . import comparison, compensated_n, design, fault_simulation, floor, geometry, gyros, model, nlp, onboard_n, parity
from .comparison import floor_comparison
from .design import (
           RedundantDesign,
           RedundantDesignOptions,
           design_redundant,
           failure_factor,
           floor_factor,
           static_optimum,
)
from .fault_simulation import FAULTS, FDI_COLUMNS, FDIOptions, fdi
from .floor import noise_covariance_n, static_error_covariance_n, static_error_floor_pct_n, without_gyro
from .geometry import MAGIC_ANGLE_DEG, block_from_axes, cone_axes, dodecahedron_axes, geometry_invariants, same_geometry
from .gyros import StepN, gyro_dynamics_n_function, settling_time, step_n
from .onboard_n import OnboardN
from .model import (
           InverseOptions,
           inverse_problem_n_function,
           linearized_F_n,
           linearized_F_n_function,
           n_gyro_cost,
           n_gyro_J,
)

__all__ = [
           "FAULTS",
           "FDI_COLUMNS",
           "MAGIC_ANGLE_DEG",
           "FDIOptions",
           "InverseOptions",
           "OnboardN",
           "RedundantDesign",
           "RedundantDesignOptions",
           "StepN",
           "block_from_axes",
           "comparison",
           "compensated_n",
           "cone_axes",
           "design",
           "design_redundant",
           "dodecahedron_axes",
           "failure_factor",
           "fault_simulation",
           "fdi",
           "floor",
           "floor_comparison",
           "floor_factor",
           "geometry",
           "geometry_invariants",
           "gyro_dynamics_n_function",
           "gyros",
           "inverse_problem_n_function",
           "linearized_F_n",
           "linearized_F_n_function",
           "model",
           "n_gyro_J",
           "n_gyro_cost",
           "nlp",
           "onboard_n",
           "noise_covariance_n",
           "parity",
           "same_geometry",
           "settling_time",
           "static_error_covariance_n",
           "static_error_floor_pct_n",
           "static_optimum",
           "step_n",
           "without_gyro",
]
