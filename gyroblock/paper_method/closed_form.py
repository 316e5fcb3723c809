"""The closed form (10)-(12): the orientations of gyro 3 that realize the LQR closed loop exactly.

:func:`closed_form_branches` finds every real solution of (10) with the orthogonality
conditions (6), each a :class:`Branch` with its residuals and admissibility, in the documented
order; :func:`branch_table` lists them as a DataFrame.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from ..matrix_equations import sylvester_criterion
from ..model import SINGULAR_M_TOL, axes_F, cross3
from ..orientation import BlockOrientation, dcm, euler_from_dcm
from ..symmetry import canonical_dcm, unit_conic_intersections

__all__ = ["BRANCH_TOL", "Branch", "branch_table", "closed_form_branches"]

#: residual below which a closed-form branch counts as a solution of (10) and (6)
BRANCH_TOL = 1e-10

@dataclass(frozen=True)
class Branch:
    """One real solution of (10) with the orthogonality conditions (6).

    Attributes
    ----------
    N3 : (3, 3) ndarray
        Rows: output, input, spin axes of gyro 3 in U.
    theta3_deg : (3,) ndarray
        Euler angles (12) of N3, degrees (NaN for an improper N3, which has none).
    residual : float
        max of :attr:`residual_10` and :attr:`residual_6`.
    residual_10, residual_6 : float
        max abs residual of (10) (``n_1 F* + n_2 = 0``) and of (6) (``N3 N3^T = I``).
    proper : bool
        det N3 = +1 (the frame Z^3 right-handed).
    F_gap : float
        max abs difference between F of the full linearized model at theta3_deg and the LQR
        closed loop F* (NaN when not proper or M singular).
    admissible : bool
        proper, residual < 1e-10, M non-singular, F_gap < 1e-8 and A passes Sylvester.
    reason : str
        Why a branch is not admissible ("" when it is).
    canonical : bool
        The canonical one of the pair {N3, gyro 3 turned 180 deg about its spin axis}, which give
        the same F (:func:`gyroblock.symmetry.canonical_dcm`: theta_2 > 0). Designs, tables and
        the CLI report the canonical member.
    twin : int
        Index, in :attr:`PaperRouteResult.branches`, of the spin-turned twin (-1 if none).
    sigma_min_output : float
        Smallest singular value of the output-axis matrix M with this gyro 3 (NaN if improper).
    """

    N3: np.ndarray
    theta3_deg: np.ndarray
    residual: float
    residual_10: float
    residual_6: float
    proper: bool
    F_gap: float
    admissible: bool
    reason: str = ""
    canonical: bool = False
    twin: int = -1
    sigma_min_output: float = float("nan")

    def __repr__(self) -> str:
        th = "improper" if not self.proper else "(" + ", ".join(f"{v:.4f}" for v in self.theta3_deg) + ") deg"
        what = "admissible" if self.admissible else f"not admissible: {self.reason}"
        tags = (", canonical" if self.canonical else "") + (
            f", sigma_min(M) {self.sigma_min_output:.4g}" if np.isfinite(self.sigma_min_output) else "")
        return f"Branch(theta3 {th}, residual {self.residual:.2e}{tags}, {what})"


def closed_form_branches(
    F_star: np.ndarray, base: BlockOrientation, A: np.ndarray | None = None
) -> list[Branch]:
    """All real branches of (10) + (6): the orientations of gyro 3 that realize ``F_star``.

    Derivation (replacing the partly illegible (11)): gyro 3 realizes the closed loop F* exactly
    when its own row of ``M F = -N_in`` holds, ``n_1 F* + n_2 = 0`` — which is (10) for the
    paper's placement. With (6), n_2 = -n_1 F* must be a unit vector orthogonal to the unit
    vector n_1: ``n_1^T n_1 = 1``, ``n_1^T S n_1 = 0``, ``n_1^T G n_1 = 1`` with
    ``S = (F* + F*^T)/2``, ``G = F* F*^T``, an intersection of two conics
    (:func:`gyroblock.symmetry.unit_conic_intersections`, up to four +-n_1 pairs). Each n_1
    gives n_2, and (6) leaves n_3 = +-(n_1 x n_2): up to 16 branches, of which those with
    n_3 = n_1 x n_2 are proper rotations; the two proper ones of a +-n_1 pair are the same
    design (the spin turn). Gyros 1 and 2 satisfy their own rows of ``M F* = -N_in``, so their
    frames are among the branches (rejected: M singular).

    Order: the admissible canonical branches first, by the direct design's tie-break between
    orientations of equal J (all realize F*, hence share J and the linearized overshoot): the
    largest sigma_min(M) first, then the smallest angles; each followed by its spin-turned twin;
    then the other branches. So ``branches[0]``, when admissible, is what
    :func:`gyroblock.design` reports where the closed form exists.
    """
    S = 0.5 * (F_star + F_star.T)
    G = F_star @ F_star.T
    sylv = True if A is None else sylvester_criterion(A)
    dcms = base.dcms
    M12 = np.vstack([dcms[0][0], dcms[1][0]])
    N12 = np.vstack([dcms[0][1], dcms[1][1]])
    branches: list[Branch] = []
    for x in unit_conic_intersections(S, G):
        n2_x = -x @ F_star
        for s1 in (1.0, -1.0):
            n1 = s1 * x
            n2 = s1 * n2_x
            for hand in (1.0, -1.0):
                n3 = hand * cross3(n1, n2)
                N3 = np.vstack([n1, n2, n3])
                r10 = float(np.max(np.abs(n1 @ F_star + n2)))
                r6 = float(np.max(np.abs(N3 @ N3.T - np.eye(3))))
                resid = max(r10, r6)
                proper = bool(np.linalg.det(N3) > 0)
                theta3 = np.full(3, np.nan)
                gap = np.nan
                smin = np.nan
                reason = ""
                if not proper:
                    reason = "improper (det N3 = -1: Z^3 left-handed)"
                elif resid >= BRANCH_TOL:
                    reason = f"residual {resid:.2e} >= {BRANCH_TOL:g}"
                else:
                    theta3 = euler_from_dcm(N3, tol=1e-9)
                    # substitute back into the full linearized model (4): F = -M^{-1} N_in
                    Nth = dcm(theta3)
                    M = np.vstack([M12, Nth[0]])
                    smin = float(np.linalg.svd(M, compute_uv=False)[-1])
                    if smin < SINGULAR_M_TOL:
                        reason = "output-axis matrix singular (n^3_1 orthogonal to b)"
                    else:
                        gap = float(np.max(np.abs(axes_F(M, np.vstack([N12, Nth[1]])) - F_star)))
                        if gap >= 1e-8:
                            reason = f"full model F differs from F* by {gap:.2e}"
                    if not reason and not sylv:
                        reason = "A fails Sylvester's criterion"
                branches.append(
                    Branch(N3=N3, theta3_deg=theta3, residual=resid, residual_10=r10, residual_6=r6,
                           proper=proper, F_gap=gap, admissible=reason == "", reason=reason,
                           canonical=proper and bool(np.abs(canonical_dcm(N3) - N3).max() == 0.0),
                           sigma_min_output=smin)
                )
    return _ordered(branches)


def _ordered(branches: list[Branch]) -> list[Branch]:
    """Branches in the documented order, with each proper branch's twin index."""

    def twin_of(b: Branch) -> int:
        for k, c in enumerate(branches):
            if (c is not b and c.proper and b.proper and np.abs(c.N3[:2] + b.N3[:2]).max() < 1e-12
                    and np.abs(c.N3[2] - b.N3[2]).max() < 1e-12):
                return k
        return -1

    twins = [twin_of(b) for b in branches]
    lead = sorted((k for k, b in enumerate(branches) if b.admissible and b.canonical),
                  key=lambda k: (-round(branches[k].sigma_min_output, 9), tuple(np.round(branches[k].theta3_deg, 9))))
    order: list[int] = []
    for k in lead:
        order.append(k)
        if twins[k] >= 0 and twins[k] not in order:
            order.append(twins[k])
    order += [k for k in range(len(branches)) if k not in order]
    pos = {k: i for i, k in enumerate(order)}
    return [replace(branches[k], twin=pos[twins[k]] if twins[k] >= 0 else -1) for k in order]

def branch_table(result):
    """The closed-form branches of a :class:`PaperRouteResult` as a DataFrame.

    Columns ``theta3_1``, ``theta3_2``, ``theta3_3`` (degrees, NaN when improper), ``residual``,
    ``residual_10``, ``residual_6``, ``proper``, ``F_gap``, ``admissible``, ``reason``.
    """
    rows = []
    for b in result.branches:
        rows.append({"theta3_1": b.theta3_deg[0], "theta3_2": b.theta3_deg[1], "theta3_3": b.theta3_deg[2],
                         "residual": b.residual, "residual_10": b.residual_10, "residual_6": b.residual_6,
                         "proper": b.proper, "F_gap": b.F_gap, "admissible": b.admissible, "reason": b.reason})
    columns = ["theta3_1", "theta3_2", "theta3_3", "residual", "residual_10", "residual_6", "proper", "F_gap",
               "admissible", "reason"]
    return pd.DataFrame(rows, columns=columns)
