"""gyroblock: optimal orientation of a block of three rate gyros (CasADi models and NLP design).

Reproduces and extends V. V. Aleshkin's optimization of the orientation of rate gyroscopes in a
block with algorithmic compensation of their errors. Angles in the public API are in degrees,
time of the linearized models in tau = (H/A) t.

The functions ``design``, ``sweep``, ``simulate`` and ``paper_route`` share their names with the
modules that define them and shadow them at package level: import a module's other names with
``from gyroblock.design import batch_cost`` (or ``importlib.import_module("gyroblock.design")``),
not with ``import gyroblock.design as m``, which yields the function.
"""

from .errors import (
    ConvergenceError,
    GyroblockError,
    InvalidParameterError,
    ShapeError,
    SingularOrientationError,
    UncontrollableError,
)
from .model import cost_matrix, criterion_matrix, linearized_F, linearized_F_t, reduced_system
from .orientation import BlockOrientation, dcm, euler_from_dcm, gimbal_matrix, is_orthonormal, is_proper_rotation
from .paper_route import evaluate_orientation, paper_route
from .design import DesignResult, design, sweep
from .simulate import Simulation, overshoot_sweep, simulate, simulate_step
from .robust import SensorNoise, candidates, monte_carlo, noise_amplification, pareto_front, robust_design
from .params import PAPER_GYRO, GyroParams, Weights

__version__ = "0.1.0"

__all__ = [
    "BlockOrientation", "ConvergenceError", "DesignResult", "GyroParams", "GyroblockError", "InvalidParameterError",
    "PAPER_GYRO", "SensorNoise", "ShapeError", "Simulation", "SingularOrientationError", "UncontrollableError",
    "Weights", "candidates", "cost_matrix", "criterion_matrix", "dcm", "design", "euler_from_dcm",
    "evaluate_orientation", "gimbal_matrix", "is_orthonormal", "is_proper_rotation", "linearized_F",
    "linearized_F_t", "monte_carlo", "noise_amplification", "overshoot_sweep", "paper_route", "pareto_front",
    "reduced_system", "robust_design", "simulate", "simulate_step", "sweep",
]

