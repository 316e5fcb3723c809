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
from ..validation import finite_array, finite_scalar, integer, memory_budget, positive_scalar
from .nlp import BARRIER_MU, FREE_IDX, NLP_P

__all__ = ["DEFAULT_MIN_SV_FREE", "EXHAUSTIVE_STEP_DEG", "DesignOptions", "DesignProblem", "conditioning_bounds",
           "objective_matrix_of"]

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
    """The start strategy of a design (see :func:`gyroblock.design`, Notes).

    Attributes
    ----------
    n_starts : int
        Best stable points of the deterministic start grid solved from (>= 1).
    grid_step_deg : float
        Step of that grid over a gyro's Euler angles, degrees (in (0, 90]).
    warm_starts : int
        In a sweep, grid starts added at every warm-started point (>= 0).
    fine_step_deg : float or None
        Exhaustive mode: the step of the fine grid scanned where the grid and phase 1 find no
        stable orientation (None: off).
    """

    n_starts: int = 4
    grid_step_deg: float = 15.0
    warm_starts: int = 0
    fine_step_deg: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_starts", integer(self.n_starts, "n_starts", minimum=1, maximum=10_000))
        object.__setattr__(self, "warm_starts", integer(self.warm_starts, "warm_starts", minimum=0, maximum=10_000))
        step = positive_scalar(self.grid_step_deg, "grid_step_deg")
        if step > 90.0:
            raise InvalidParameterError(f"grid_step_deg must be in (0, 90] deg, got {step!r}")
        object.__setattr__(self, "grid_step_deg", step)
        memory_budget(128.0 * (360.0 / step) * (360.0 / step) * (180.0 / step + 4), f"the start grid of grid_step_deg={step!r}")
        if self.fine_step_deg is not None:
            object.__setattr__(self, "fine_step_deg", positive_scalar(self.fine_step_deg, "fine_step_deg"))


def objective_matrix_of(y0: Any, objective_matrix: Any) -> np.ndarray:
    """W of J = trace(W P): ``y0 y0^T``, a given symmetric PSD matrix, or I.

    Raises
    ------
    InvalidParameterError
        Both given, y0 = 0, or W not symmetric positive semidefinite and non-zero.
    """
    if y0 is not None and objective_matrix is not None:
        raise InvalidParameterError("give at most one of y0 and objective_matrix")
    if y0 is not None:
        v = finite_array(y0, "y0", shape=(3,))
        if not np.any(v):
            raise InvalidParameterError("y0 must be non-zero")
        return np.outer(v, v)
    if objective_matrix is not None:
        W = finite_array(objective_matrix, "objective_matrix", shape=(3, 3))
        W = 0.5 * (W + W.T)
        ev = np.linalg.eigvalsh(W)
        if ev.min() < -1e-12 or ev.max() <= 0:
            raise InvalidParameterError("objective_matrix must be symmetric positive semidefinite and non-zero")
        return W
    return np.eye(3)


def conditioning_bounds(free: str, min_singular_value: Any, min_sv_output: Any, min_sv_input: Any
                        ) -> tuple[float, float]:
    """(bound on sigma_min(M), bound on sigma_min(N_in)); defaults :data:`DEFAULT_MIN_SV_FREE` for
    free="gyro2+gyro3", 0 (off) otherwise.

    Raises
    ------
    InvalidParameterError
        A bound outside (0, 1): the smallest singular value of a matrix of unit rows is at most 1.
    """

    def check(v: Any, name: str) -> float:
        x = finite_scalar(v, name)
        if not 0.0 < x < 1.0:
            raise InvalidParameterError(
                f"{name} must be in (0, 1) (smallest singular value of a matrix of unit rows), got {x!r}"
            )
        return x

    if min_singular_value is not None:
        b = check(min_singular_value, "min_singular_value")
        out = inn = b
    else:
        out = inn = DEFAULT_MIN_SV_FREE if free == "gyro2+gyro3" else 0.0
    if min_sv_output is not None:
        out = check(min_sv_output, "min_sv_output")
    if min_sv_input is not None:
        inn = check(min_sv_input, "min_sv_input")
    return out, inn
