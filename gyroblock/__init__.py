"""gyroblock: optimal orientation of a block of rate gyros, 3 (the paper) to 12 (CasADi models, NLP design).

Reproduces and extends V. V. Aleshkin's optimization of the orientation of rate gyroscopes in a
block with algorithmic compensation of their errors. Angles in the public API are in degrees,
time of the linearized models in tau = (H/A) t.

The package reads as its data flow (see the README's "Architecture"): orientation and
parameters -> the block's equations (:mod:`gyroblock.model`) -> matrix equations ->
the paper's method (:mod:`gyroblock.paper_method`) and the direct design
(:mod:`gyroblock.direct_design`) as siblings -> simulation -> estimation -> robustness ->
reports -> CLI and notebook runner. The names below are the public API.
"""

from .block import Block, UnsupportedBlockError
from .direct_design import DesignOptions, DesignResult, design, sweep
from .errors import (
    ConvergenceError,
    GyroblockError,
    InvalidParameterError,
    OutOfMemoryError,
    ResourceLimitError,
    ShapeError,
    SingularOrientationError,
    Terminated,
    UncontrollableError,
)
from .error_budget import ErrorBudget, SensorNoise
from .execution import RunOptions
from .model import cost_matrix, criterion_matrix, linearized_F, linearized_F_t, reduced_system
from .mounting import MountingMargin, mounting_margin, mounting_margins
from .orientation import BlockOrientation, dcm, euler_from_dcm, gimbal_matrix, is_orthonormal, is_proper_rotation
from .paper_method import evaluate_orientation, paper_route
from .redundancy import RedundantDesign, RedundantDesignOptions, design_redundant, fdi
from .params import PAPER_GYRO, GyroParams, Weights
from .robustness import (
    EstimatorFrontier,
    Recommendation,
    candidates,
    compare_estimators,
    estimator_frontier,
    monte_carlo,
    noise_amplification,
    pareto_front,
    robust_design,
)
from .robustness import recommend_block as recommend
from .experiments import overshoot_sweep, simulate_step
from .simulation import Simulation, simulate
from .version import __version__ as __version__

__all__ = [
    "Block", "BlockOrientation", "DesignOptions", "UnsupportedBlockError", "ConvergenceError", "DesignResult", "ErrorBudget", "GyroParams", "GyroblockError", "InvalidParameterError",
    "MountingMargin", "OutOfMemoryError", "PAPER_GYRO", "ResourceLimitError", "RunOptions", "SensorNoise", "ShapeError", "Simulation",
    "SingularOrientationError", "Terminated", "UncontrollableError",
    "Weights", "candidates", "compare_estimators", "cost_matrix", "criterion_matrix", "dcm", "design", "euler_from_dcm",
    "evaluate_orientation", "gimbal_matrix", "is_orthonormal", "is_proper_rotation", "linearized_F",
    "linearized_F_t", "monte_carlo", "mounting_margin", "mounting_margins", "noise_amplification", "overshoot_sweep", "paper_route", "pareto_front",
    "reduced_system", "robust_design", "simulate", "simulate_step", "sweep",
    "RedundantDesign", "RedundantDesignOptions", "design_redundant", "fdi",
    "EstimatorFrontier", "Recommendation", "estimator_frontier", "recommend",
]
