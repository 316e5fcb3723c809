"""gyroblock: optimal orientation of a block of three rate gyros (CasADi models and NLP design).

Reproduces and extends V. V. Aleshkin's optimization of the orientation of rate gyroscopes in a
block with algorithmic compensation of their errors. Angles in the public API are in degrees,
time of the linearized models in tau = (H/A) t.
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
from .params import PAPER_GYRO, GyroParams, Weights

__version__ = "0.1.0"

