"""The audit's rows of the printed orientation numbers: A_ij, N^3, its Euler angles, the best theta^3, the band.

One function per printed result, each comparing it with the project's in both conventions
(:func:`~gyroblock.reports.audit_checks.audit_row`): :func:`riccati_rows` (A_ij at 140 deg),
:func:`n3_rows` (the printed N^3, against the nearest admissible branch and relabelled by
:func:`best_relabelling`), :func:`euler_rows` (its Euler angles (12)),
:func:`best_orientation_rows` (theta^3 at 220 deg) and :func:`band_rows` (the existence band,
whose edges :func:`band_limits` gives). Assembled by :func:`gyroblock.reports.audit.audit`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import paper_data as pdat
from ..conventions import CONVENTIONS, convention_setup
from ..direct_design import design
from ..model import controllability_rank, reduced_system
from ..orientation import PAPER_PRINTED_GYRO1_DEG, BlockOrientation, dcm, euler_from_dcm
from ..paper_method import evaluate_orientation, paper_route
from .audit_checks import TOL_4_DECIMALS, TOL_ANGLE_DEG, TOL_BAND_DEG, Check, audit_row

__all__ = [
    "Relabelling", "band_limits", "band_rows", "best_orientation_rows", "best_relabelling", "euler_rows", "n3_rows",
    "riccati_rows",
]


@dataclass(frozen=True)
class Relabelling:
    """The signed row permutation of a printed N^3 closest to a computed admissible branch.

    Attributes
    ----------
    perm : tuple of int
        Row k of the relabelled matrix is ``signs[k]`` times printed row ``perm[k]`` (0-based).
    signs : tuple of int
    distance : float
        max |relabelled - branch| over the entries (inf when there is no admissible branch).
    N3 : (3, 3) ndarray
        The relabelled matrix.
    branch_theta3_deg : (3,) ndarray
        Euler angles of the nearest branch.
    """

    perm: tuple[int, int, int]
    signs: tuple[int, int, int]
    distance: float
    N3: np.ndarray
    branch_theta3_deg: np.ndarray

    @property
    def description(self) -> str:
        names = ("output", "input", "spin")
        parts = [f"{names[k]} axis = {'+' if self.signs[k] > 0 else '-'}printed row {self.perm[k] + 1}" for k in range(3)]
        return ", ".join(parts)


def best_relabelling(N3_printed: Any, theta21_deg: float, convention: str) -> Relabelling:
    """The proper signed row permutation of ``N3_printed`` nearest an admissible closed-form branch.

    Tries the 24 signed permutations with det = +1 against every admissible branch of
    :func:`gyroblock.paper_route` at ``theta21_deg`` in ``convention``.
    """
    N = np.asarray(N3_printed, float)
    branches = paper_route(theta21_deg, convention).admissible_branches
    best = Relabelling((0, 1, 2), (1, 1, 1), math.inf, N.copy(), np.full(3, np.nan))
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            M = np.diag(signs) @ N[list(perm)]
            if np.linalg.det(M) < 0:
                continue
            for b in branches:
                d = float(np.max(np.abs(M - b.N3)))
                if d < best.distance:
                    best = Relabelling(tuple(perm), tuple(signs), d, M, np.asarray(b.theta3_deg, float))
    return best


def _nearest_branch(N: np.ndarray, theta21_deg: float, convention: str) -> tuple[np.ndarray, np.ndarray, float]:
    """(N3, theta3) of the admissible branch nearest N (max-abs), and the distance; NaN if none."""
    branches = paper_route(theta21_deg, convention).admissible_branches
    if not branches:
        return np.full((3, 3), np.nan), np.full(3, np.nan), math.nan
    d = [float(np.max(np.abs(N - b.N3))) for b in branches]
    b = branches[int(np.argmin(d))]
    return b.N3, np.asarray(b.theta3_deg, float), min(d)


def _angle_dist(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs((np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0)))


def _nearest_theta3(printed: np.ndarray, theta21_deg: float, convention: str) -> tuple[np.ndarray, str]:
    """The J-optimal theta^3 nearest the printed one: an admissible branch, else the NLP design."""
    branches = paper_route(theta21_deg, convention).admissible_branches
    if branches:
        th = [np.asarray(b.theta3_deg, float) for b in branches]
        k = int(np.argmin([_angle_dist(t, printed) for t in th]))
        return th[k], f"nearest of {len(th)} admissible closed-form branches"
    kw = {} if convention == "physical" else {"weights": (0.0, 1.0, 1.0), "gyro1_deg": PAPER_PRINTED_GYRO1_DEG}
    d = design(theta21_deg, **kw)
    if not d.success:
        return np.full(3, np.nan), f"no design ({d.status})"
    return np.asarray(d.theta3_deg, float), f"direct NLP design (no admissible branch), J = {d.J:.4g} vs J_lqr = {d.J_lqr:.4g}"


def band_limits(bands: list[tuple[float, float]]) -> tuple[float, float]:
    """(first, last) angle of the widest realizable band (NaN, NaN without one)."""
    if not bands:
        return math.nan, math.nan
    lo, hi = max(bands, key=lambda b: (b[1] - b[0]) % 360.0)
    return float(lo), float(hi)


# --------------------------------------------------------------------------------------------
# Section 2, and the best orientation of Section 3


def riccati_rows(routes: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The printed A_ij at 140 deg against the stabilizing Riccati solution (9) of each convention."""
    sec = "Sec. 2: Riccati (9) at theta21 = 140 deg, a_j = 1"
    dev = {c: float(np.max(np.abs(routes[c].A - pdat.EXAMPLE_A))) for c in CONVENTIONS}
    reason = (f"paper-printed convention (gyro 1 turned 180 deg about its output axis, a_1 = 0, i.e. y1' = +y2 and no "
              f"a_1 term) matches all six to {dev['paper-printed']:.1e}; the physical convention (y1' = -y2 from (1), (4), "
              f"which (7) and (9) are written for, full (8)) gives A11 = {routes['physical'].A[0, 0]:.4f} "
              f"(max deviation {dev['physical']:.3g}): the printed A_ij solve (9) only in the paper-printed reading")
    return [audit_row(sec, name, pdat.EXAMPLE_A[i, j], routes["physical"].A[i, j], routes["paper-printed"].A[i, j],
                 Check("abs", TOL_4_DECIMALS), reason)
            for name, (i, j) in zip(("A11", "A22", "A33", "A12", "A13", "A23"),
                                    ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)))]


def n3_rows(physical_band: tuple[float, float]) -> tuple[list[dict[str, Any]], Relabelling]:
    """The printed N^3 at 140 deg: against the nearest admissible branch, relabelled, and its stability."""
    sec = "Sec. 2: printed N^3 at theta21 = 140 deg"
    t_ex = pdat.EXAMPLE_THETA21_DEG
    N = pdat.EXAMPLE_N3
    near = {c: _nearest_branch(N, t_ex, c) for c in CONVENTIONS}
    rel = {c: best_relabelling(N, t_ex, c) for c in CONVENTIONS}
    chk = {c: evaluate_orientation(t_ex, N3=N, convention=c) for c in CONVENTIONS}
    rl = rel["paper-printed"]
    reason = (f"no admissible closed-form branch at 140 deg in the physical convention (its realizable band is "
              f"{physical_band[0]:g}..{physical_band[1]:g} deg); the nearest paper-printed branch is "
              f"{near['paper-printed'][2]:.3g} away (max entry). As printed (rows = output, input, spin axes) N^3 makes "
              f"the inverse problem unstable (max Re eig F = {np.max(chk['physical'].eigenvalues.real):+.3g} physical, "
              f"{np.max(chk['paper-printed'].eigenvalues.real):+.3g} paper-printed). Relabelled ({rl.description}) it "
              f"matches a computed admissible branch to {rl.distance:.1e}: the paper's matrix appears to list the input "
              "axis before the output axis, one of them reversed")
    rows = [audit_row(sec, f"n3_{i + 1}{j + 1}", N[i, j], near["physical"][0][i, j], near["paper-printed"][0][i, j],
                 Check("abs", TOL_4_DECIMALS), reason) for i in range(3) for j in range(3)]
    dist = {c: rel[c].distance if math.isfinite(rel[c].distance) else math.nan for c in CONVENTIONS}  # NaN: no branch
    rows.append(audit_row(sec, "distance of the relabelled printed N^3 to an admissible branch", 0.0, dist["physical"],
                     dist["paper-printed"], Check("abs", 1e-4),
                     f"best proper signed row permutation of the printed matrix: {rl.description} (paper-printed); "
                     f"distance {rl.distance:.1e} <= 1e-4 (four printed decimals); in the physical convention there is "
                     "no branch at 140 deg"))
    rows.append(audit_row(sec, "max Re eig F of the printed N^3 (an optimum must be stable: < 0)", 0.0,
                     float(np.max(chk["physical"].eigenvalues.real)), float(np.max(chk["paper-printed"].eigenvalues.real)),
                     Check("lt"), "taken literally the printed N^3 gives an unstable inverse problem in both conventions "
                                  "(evaluate_orientation); see the relabelling row"))
    return rows, rl


def euler_rows(relabelling: Relabelling) -> list[dict[str, Any]]:
    """The printed Euler angles (12) at 140 deg: against the J-optimal theta^3, and against the printed N^3."""
    sec = "Sec. 2: Euler angles (12) of gyro 3 at theta21 = 140 deg"
    t_ex = pdat.EXAMPLE_THETA21_DEG
    th_printed = pdat.EXAMPLE_THETA3_DEG
    th_of_N = euler_from_dcm(pdat.EXAMPLE_N3, tol=1e-3)
    opt = {c: _nearest_theta3(th_printed, t_ex, c) for c in CONVENTIONS}
    rows = [audit_row(sec, f"theta3_{k + 1} (deg)", th_printed[k], opt["physical"][0][k], opt["paper-printed"][0][k],
                 Check("angle", TOL_ANGLE_DEG),
                 f"project: the J-optimal theta^3 at 140 deg nearest the printed one (physical: {opt['physical'][1]}; "
                 f"paper-printed: {opt['paper-printed'][1]}). The printed angles are those of the printed, mislabelled "
                 f"matrix (next rows); the relabelled matrix is the branch "
                 f"{np.round(relabelling.branch_theta3_deg, 3).tolist()} deg") for k in range(3)]
    rows += [audit_row(sec, f"theta3_{k + 1} (deg) from the printed N^3 by (12)", th_printed[k], th_of_N[k], th_of_N[k],
                  Check("angle", TOL_ANGLE_DEG),
                  f"internal consistency, independent of the convention: (12) applied to the printed N^3 gives "
                  f"{np.round(th_of_N, 3).tolist()} deg (largest difference {_angle_dist(th_of_N, th_printed):.3f} deg, "
                  "a little more than the 4-digit rounding of N^3 explains, within the check)") for k in range(3)]
    return rows


def best_orientation_rows() -> list[dict[str, Any]]:
    """The printed 'best' theta^3 at 220 deg: against the J-optimal one, and its stability as printed."""
    sec = "Sec. 3: best orientation theta^3 at theta21 = 220 deg"
    t_best = pdat.BEST_THETA21_DEG
    bt = pdat.BEST_THETA3_DEG
    opt = {c: _nearest_theta3(bt, t_best, c) for c in CONVENTIONS}
    chk = {c: evaluate_orientation(t_best, theta3_deg=bt, convention=c) for c in CONVENTIONS}
    rel = best_relabelling(dcm(bt), t_best, "paper-printed")
    rows = [audit_row(sec, f"theta3_{k + 1} (deg)", bt[k], opt["physical"][0][k], opt["paper-printed"][0][k],
                 Check("angle", TOL_ANGLE_DEG),
                 f"project: the J-optimal theta^3 at 220 deg nearest the printed one (physical: {opt['physical'][1]}; "
                 f"paper-printed: {opt['paper-printed'][1]}). The printed angles, taken literally, make the inverse "
                 f"problem unstable (max Re eig F = {np.max(chk['physical'].eigenvalues.real):+.3g} physical, "
                 f"{np.max(chk['paper-printed'].eigenvalues.real):+.3g} paper-printed); unlike N^3 at 140 deg, no "
                 f"relabelling of their rows reaches a branch (best distance {rel.distance:.2g})") for k in range(3)]
    rows.append(audit_row(sec, "max Re eig F of the printed theta^3 (< 0 for a usable orientation)", 0.0,
                     float(np.max(chk["physical"].eigenvalues.real)), float(np.max(chk["paper-printed"].eigenvalues.real)),
                     Check("lt"), "the printed best orientation is unstable as printed in both conventions "
                                  "(evaluate_orientation)"))
    return rows


def band_rows(bands: Mapping[str, list[tuple[float, float]]], step: float) -> list[dict[str, Any]]:
    """The printed existence band 140..220 deg against the realizable bands, and rank W at 0 deg."""
    sec = "Sec. 2: existence band 140 <= theta21 <= 220 deg (180 excluded)"
    limits = {c: band_limits(bands[c]) for c in CONVENTIONS}
    rows = [audit_row(sec, label, printed, limits["physical"][k], limits["paper-printed"][k], Check("abs", TOL_BAND_DEG),
                 f"realizable bands on a {step:g} deg grid: physical {bands['physical']}, paper-printed "
                 f"{bands['paper-printed']} (first, last realizable angle); the paper's 10 deg steps cannot resolve "
                 "137 vs 140 deg. With a_1 = 0 the physical reduced system at theta equals the paper-printed one at "
                 "theta + 180 deg (y2 -> -y2): the physical band is the paper-printed one moved by 180 deg")
            for k, (label, printed) in enumerate((("lower edge (deg)", pdat.PRINTED_BAND_DEG[0]),
                                                  ("upper edge (deg)", pdat.PRINTED_BAND_DEG[1])))]
    ranks = {}
    for c in CONVENTIONS:
        g1, w = convention_setup(c)
        ranks[c] = controllability_rank(reduced_system(BlockOrientation.paper(0.0, (0.0, 45.0, 0.0), g1), w))
    rows.append(audit_row(sec, "rank W at theta21 = 0", 1.0, float(ranks["physical"]), float(ranks["paper-printed"]),
                     Check("abs", 0.0), "rank [b, Cb, C^2 b] of the reduced system (7) at theta21 = 0: no solution there"))
    return rows
