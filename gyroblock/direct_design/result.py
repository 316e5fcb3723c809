"""The result of a direct design (:class:`DesignResult`) and the canonical form of a gyro's angles."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..orientation import BlockOrientation, dcm, euler_from_dcm

__all__ = ["DesignResult", "canonical_gyro", "failed_result"]


@dataclass(frozen=True)
class DesignResult:
    """An optimal orientation found by :func:`gyroblock.design`.

    Angles in degrees; P, F and eigenvalues in tau = (H/A) t units.

    Attributes
    ----------
    theta21_deg : float
    theta3_deg : (3,) ndarray
    theta2_deg : (3,) ndarray
        All three angles of gyro 2 (``(theta21, 0, 90)`` unless free="gyro2+gyro3").
    theta1_deg : (3,) ndarray
        Gyro 1, the block reference.
    free : str
    J : float
        Objective at the optimum (trace(P) by default); NaN when no stable orientation was found.
    P, F : (3, 3) ndarray
    eigenvalues : (3,) complex ndarray
    J_lqr : float
        The LQR lower bound of the reduced problem at theta21 (NaN for free="gyro2+gyro3").
    success : bool
        IPOPT succeeded *and* the result was verified (F Hurwitz, constraints met).
    status : str
        IPOPT's return status, or why no solve was possible.
    sigma_min_output, sigma_min_input : float
        Smallest singular values of M (output axes) and N_in (input axes).
    min_singular_value : float
        The conditioning bound imposed (0 when off).
    weights : tuple of 3 float
    n_starts : int
        Starts solved; ``n_distinct`` distinct local optima among them (equal F = same design).
    iterations : int
        IPOPT iterations over all starts.
    solve_time_s : float
        Wall time of the solves (not of the start search).
    """

    theta21_deg: float
    theta3_deg: np.ndarray
    theta2_deg: np.ndarray
    theta1_deg: np.ndarray
    free: str
    J: float
    P: np.ndarray
    F: np.ndarray
    eigenvalues: np.ndarray
    J_lqr: float
    success: bool
    status: str
    sigma_min_output: float
    sigma_min_input: float
    min_singular_value: float
    weights: tuple[float, float, float] = (1.0, 1.0, 1.0)
    n_starts: int = 0
    n_distinct: int = 0
    iterations: int = 0
    solve_time_s: float = 0.0

    @property
    def closed_form_gap(self) -> float:
        """J / J_lqr - 1 (0 where the LQR gain is realizable)."""
        return self.J / self.J_lqr - 1.0 if np.isfinite(self.J_lqr) else float("nan")

    @property
    def orientation(self) -> BlockOrientation:
        """The designed block."""
        return BlockOrientation(tuple(self.theta1_deg), tuple(self.theta2_deg), tuple(self.theta3_deg))

    @property
    def N3(self) -> np.ndarray:
        """N^3 of gyro 3: rows its output, input and spin axes in the body frame U."""
        return dcm(self.theta3_deg)

    def replace(self, **changes: Any) -> DesignResult:
        """A copy with some fields changed."""
        return replace(self, **changes)


def canonical_gyro(th_deg: np.ndarray) -> np.ndarray:
    """Pick one of a gyro's two equivalent orientations (same F).

    Turning a gyro 180 deg about its spin axis negates its output and input axes, which leaves
    its row of M y' = -N_in y, hence F, unchanged. The representative has n_13 <= 0
    (theta_2 >= 0); angles wrapped as by :func:`gyroblock.orientation.euler_from_dcm`.
    """
    N = dcm(th_deg)
    if N[0, 2] > 1e-12:
        N = np.vstack([-N[0], -N[1], N[2]])
    return euler_from_dcm(N)


def failed_result(problem: Any, status: str, J_lqr: float, n_starts: int = 0) -> DesignResult:
    """A result without design: ``success`` False, ``status`` saying why, NaN numbers."""
    nan3 = np.full(3, np.nan)
    nan33 = np.full((3, 3), np.nan)
    return DesignResult(
        theta21_deg=float(problem.theta2[0]), theta3_deg=nan3, theta2_deg=problem.theta2, theta1_deg=problem.theta1,
        free=problem.free, J=float("nan"), P=nan33, F=nan33, eigenvalues=np.full(3, np.nan + 0j), J_lqr=J_lqr,
        success=False, status=status, sigma_min_output=float("nan"), sigma_min_input=float("nan"),
        min_singular_value=problem.bound, weights=problem.weights, n_starts=n_starts,
    )
