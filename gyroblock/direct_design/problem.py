"""What one direct design solves (:class:`DesignProblem`) and how it searches (:class:`DesignOptions`).

A problem is the placement of the fixed gyros, the free set, the weights a_j of (8), the
objective matrix W (J = trace(W P)) and the conditioning bounds; the options are the start
strategy. Both are frozen, validated once by :func:`gyroblock.design` / :func:`gyroblock.sweep`,
and passed whole to the internals instead of long positional argument lists.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any

import numpy as np

from ..errors import InvalidParameterError
from ..orientation import BlockOrientation, dcm_rad
from ..validation import finite_array, flag, integer, memory_budget, positive_scalar
from .nlp import BARRIER_MU, FREE_IDX, NLP_P

__all__ = ["DEFAULT_MIN_SV_FREE", "EXHAUSTIVE_STEP_DEG", "DesignOptions", "DesignProblem", "as_design_options",
           "conditioning_bounds", "objective_matrix_of"]

#: default conditioning bound of free="gyro2+gyro3" (reproduction of the paper needs none for theta3)
DEFAULT_MIN_SV_FREE = 0.3
#: step of the fine start grid of exhaustive mode, degrees
EXHAUSTIVE_STEP_DEG = 6.0


@dataclass(frozen=True, eq=False)
class DesignProblem:
    """One design problem: fixed gyros, free angles, criterion and conditioning bounds.

    Attributes
    ----------
    theta1 : (3,) ndarray
        Gyro 1's Euler angles, degrees (the block reference, never free).
    theta2 : (3,) ndarray
        Gyro 2's angles, degrees ((theta21, 0, 90) for the paper's placement); the start of the
        free ones.
    free : {"theta3", "theta21+theta3", "gyro2+gyro3"}
    weights : tuple of 3 float
        a_j of criterion (8).
    objective : (3, 3) ndarray
        W of J = trace(W P) (I by default; y0 y0^T for J(y0)).
    min_sv_output, min_sv_input : float
        Lower bounds on sigma_min(M) and sigma_min(N_in) (0 = no constraint).
    """

    theta1: np.ndarray
    theta2: np.ndarray
    free: str
    weights: tuple[float, float, float]
    objective: np.ndarray
    min_sv_output: float = 0.0
    min_sv_input: float = 0.0

    @property
    def conditioning(self) -> bool:
        """True when a conditioning constraint is imposed (the NLP with g is used)."""
        return self.min_sv_output > 0 or self.min_sv_input > 0

    @property
    def bound(self) -> float:
        """The larger of the two conditioning bounds (reported in the result)."""
        return max(self.min_sv_output, self.min_sv_input)

    @property
    def free_index(self) -> tuple[int, ...]:
        """Indices of the free angles among the nine stacked ones."""
        return FREE_IDX[self.free]

    @cached_property
    def base_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """(output axes, input axes) of gyros 1 and 2 as rows, (2, 3) each: the fixed rows of M and N_in."""
        r = np.radians(np.concatenate([self.theta1, self.theta2]).reshape(2, 3))
        N = dcm_rad(r[:, 0], r[:, 1], r[:, 2])
        return N[:, 0, :].copy(), N[:, 1, :].copy()

    def given(self) -> np.ndarray:
        """The nine angles with gyro 3 at zero (degrees): the fixed part of every start."""
        return np.concatenate([self.theta1, self.theta2, np.zeros(3)])

    def base_orientation(self) -> BlockOrientation:
        """Gyros 1 and 2 of the problem, gyro 3 a placeholder (for the reduced system (7))."""
        return BlockOrientation(tuple(self.theta1), tuple(self.theta2), (0.0, 45.0, 0.0))

    def nlp_parameters(self, angles_deg: np.ndarray, J_scale: float = 1.0) -> np.ndarray:
        """The NLP's ``p`` (:data:`~gyroblock.direct_design.nlp.NLP_P`): the 9 angles (free ones
        overwritten by x), weights, vec(W), bounds, mu, J_scale."""
        return NLP_P.pack(theta=np.radians(angles_deg), a=self.weights, W=self.objective.reshape(-1, order="F"),
                          s_out=self.min_sv_output, s_in=self.min_sv_input, mu=BARRIER_MU, J_scale=float(J_scale))

    def at_theta21(self, theta21_deg: float) -> DesignProblem:
        """The same problem with gyro 2 at (theta21_deg, 0, 90)."""
        return replace(self, theta2=np.array([float(theta21_deg), 0.0, 90.0]))

    def with_free(self, free: str, conditioning: bool = True) -> DesignProblem:
        """The same problem over another free set (without conditioning bounds when ``conditioning`` is False)."""
        if conditioning:
            return replace(self, free=free)
        return replace(self, free=free, min_sv_output=0.0, min_sv_input=0.0)


@dataclass(frozen=True)
class DesignOptions:
    """How a design searches (:mod:`gyroblock.direct_design.search`).

    Attributes
    ----------
    n_starts : int
        Best stable points of the deterministic start grid solved from (>= 1; default 4).
    grid_step_deg : float
        Step of that grid over a gyro's Euler angles, degrees (in (0, 90]; default 15).
    exhaustive : bool
        Where the grid, continuation and phase 1 find no stable orientation, also scan a
        :data:`EXHAUSTIVE_STEP_DEG` grid (about 0.6 s a point).
    """

    n_starts: int = 4
    grid_step_deg: float = 15.0
    exhaustive: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_starts", integer(self.n_starts, "n_starts", minimum=1, maximum=10_000))
        step = positive_scalar(self.grid_step_deg, "grid_step_deg")
        if step > 90.0:
            raise InvalidParameterError(f"grid_step_deg must be in (0, 90] deg, got {step!r}")
        object.__setattr__(self, "grid_step_deg", step)
        memory_budget(128.0 * (360.0 / step) * (360.0 / step) * (180.0 / step + 4), f"the start grid of grid_step_deg={step!r}")
        object.__setattr__(self, "exhaustive", flag(self.exhaustive, "exhaustive"))

    @property
    def fine_step_deg(self) -> float | None:
        """The fine grid's step in exhaustive mode (None: off)."""
        return EXHAUSTIVE_STEP_DEG if self.exhaustive else None


def as_design_options(value: Any) -> DesignOptions:
    """``value``, checked to be a :class:`DesignOptions`."""
    if not isinstance(value, DesignOptions):
        raise InvalidParameterError(f"options must be a gb.DesignOptions(n_starts=..., grid_step_deg=..., exhaustive=...), "
                                    f"got {type(value).__name__}")
    return value


def objective_matrix_of(objective: Any) -> np.ndarray:
    """W of J = trace(W P): ``y0 y0^T`` for a vector y0 (3,), a symmetric PSD matrix (3, 3), or I.

    Raises
    ------
    InvalidParameterError
        Another shape, y0 = 0, or W not symmetric positive semidefinite and non-zero.
    """
    if objective is None:
        return np.eye(3)
    arr = finite_array(objective, "objective")
    if arr.shape == (3,):
        if not np.any(arr):
            raise InvalidParameterError("objective y0 must be non-zero")
        return np.outer(arr, arr)
    if arr.shape != (3, 3):
        raise InvalidParameterError(f"objective must be y0 (3,) or W (3, 3), got shape {arr.shape}")
    W = 0.5 * (arr + arr.T)
    ev = np.linalg.eigvalsh(W)
    if ev.min() < -1e-12 or ev.max() <= 0:
        raise InvalidParameterError("objective W must be symmetric positive semidefinite and non-zero")
    return W


def conditioning_bounds(free: str, min_singular_value: Any) -> tuple[float, float]:
    """(bound on sigma_min(M), bound on sigma_min(N_in)) of ``min_singular_value``: one bound for
    both or a pair, each in [0, 1) (0: none); default :data:`DEFAULT_MIN_SV_FREE` for
    free="gyro2+gyro3", none otherwise.

    Raises
    ------
    InvalidParameterError
        A bound outside [0, 1): the smallest singular value of a matrix of unit rows is at most 1.
    """
    if min_singular_value is None:
        b = DEFAULT_MIN_SV_FREE if free == "gyro2+gyro3" else 0.0
        return b, b
    arr = finite_array(min_singular_value, "min_singular_value")
    pair = np.broadcast_to(arr, (2,)) if arr.ndim == 0 else arr
    if pair.shape != (2,) or not np.all((pair >= 0.0) & (pair < 1.0)):
        raise InvalidParameterError(
            "min_singular_value must be a bound in [0, 1) or a pair (output axes, input axes) of them (the smallest "
            f"singular value of a matrix of unit rows is at most 1; 0: no bound), got {min_singular_value!r}")
    return float(pair[0]), float(pair[1])
