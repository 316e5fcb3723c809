"""Gyro 3's orientation against the paper's route: a given one evaluated, the closed form's taken.

:func:`evaluate_orientation` checks a given gyro 3 in a convention's block (F, stability, J, the
residual of (10)); :func:`closed_form_design` takes gyro 3 from an admissible closed-form branch,
a design function that needs no NLP.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..conventions import base_orientation, convention_setup
from ..errors import InvalidParameterError, UncontrollableError
from ..model import cost_matrix, linearized_F
from ..orientation import BlockOrientation, euler_from_dcm
from ..validation import angle_array_deg, angle_deg, finite_array
from .route import paper_route

__all__ = ["ClosedFormDesign", "OrientationCheck", "closed_form_design", "evaluate_orientation"]


@dataclass(frozen=True)
class OrientationCheck:
    """A given orientation of gyro 3 evaluated in one convention (see :func:`evaluate_orientation`)."""

    convention: str
    theta21_deg: float
    theta3_deg: np.ndarray
    F: np.ndarray
    eigenvalues: np.ndarray
    stable: bool
    J: float
    residual_10: float


def evaluate_orientation(theta21_deg: float, theta3_deg: Any = None, N3: Any = None, convention: str = "physical",
                         weights: Any = (1.0, 1.0, 1.0)) -> OrientationCheck:
    """Evaluate a gyro-3 orientation (angles or a proper N3) in a convention's block.

    Returns the linearized F, its eigenvalues, stability, J = trace(P) (NaN if unstable) and the
    residual of (10) against the convention's LQR gain.
    """
    if (theta3_deg is None) == (N3 is None):
        raise InvalidParameterError("give exactly one of theta3_deg or N3")
    if N3 is not None:
        theta3 = euler_from_dcm(finite_array(N3, "N3", shape=(3, 3)), tol=1e-3)
    else:
        theta3 = angle_array_deg(theta3_deg, "theta3_deg", shape=(3,))
    r = paper_route(theta21_deg, convention, weights)
    _, w_eff = convention_setup(convention, weights)
    o = base_orientation(r.theta21_deg, convention).with_gyro3(theta3)
    F = linearized_F(orientation=o)
    ev = np.linalg.eigvals(F)
    stable = bool(np.all(ev.real < 0))
    J = float(np.trace(cost_matrix(F, w_eff))) if stable else float("nan")
    n = o.dcms[2]
    r10 = float(np.max(np.abs(n[0] @ r.F_lqr + n[1])))
    return OrientationCheck(convention, r.theta21_deg, theta3, F, ev, stable, J, r10)


@dataclass(frozen=True, eq=False)
class ClosedFormDesign:
    """The J-optimal gyro 3 of the closed form (10)-(12), physical convention, where it exists.

    Attributes
    ----------
    theta21_deg : float
    theta3_deg : (3,) ndarray
        Gyro 3's angles, degrees (NaN without a design).
    success : bool
        An admissible branch exists (the LQR gain is realizable).
    J : float
        trace(A_LQR): the J optimum (no orientation does better); NaN without a design.
    status : str
        "" or why there is no design.
    """

    theta21_deg: float
    theta3_deg: np.ndarray
    success: bool
    J: float
    status: str = ""

    @property
    def orientation(self) -> BlockOrientation:
        """The block of Fig. 1 with this gyro 3."""
        return BlockOrientation.paper(self.theta21_deg, self.theta3_deg)


def closed_form_design(theta21_deg: float, branch: int = 0) -> ClosedFormDesign:
    """Gyro 3 from admissible closed-form branch ``branch`` at theta^2_1, physical convention.

    Branches in the order of :func:`closed_form_branches`: ``branch=0`` is the canonical, best
    conditioned one, the orientation :func:`gyroblock.design` reports there.

    Where an admissible branch exists it realizes the LQR closed loop exactly, so it is the J
    optimum (J = trace(A_LQR)); elsewhere ``success`` is False. A design function for
    :func:`gyroblock.overshoot_sweep` and :func:`gyroblock.simulate_step` (``design=``) that
    needs no NLP.
    """
    t = angle_deg(theta21_deg, "theta21_deg")
    nan3 = np.full(3, np.nan)
    try:
        r = paper_route(t, "physical")
    except UncontrollableError as exc:
        return ClosedFormDesign(t, nan3, False, math.nan, f"uncontrollable: {exc}")
    br = r.admissible_branches
    if len(br) <= branch:
        return ClosedFormDesign(t, nan3, False, math.nan,
                                f"{len(br)} admissible closed-form branches here; branch {branch} requested")
    return ClosedFormDesign(t, np.asarray(br[branch].theta3_deg, float), True, float(r.J_lqr))
