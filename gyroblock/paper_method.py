"""The paper's method: Riccati equations (9), Sylvester's criterion and the closed form (10)-(12).

Kept as an independent cross-check of the direct NLP (:mod:`gyroblock.direct_design`), its
sibling: both start from the reduced system (7) of :mod:`gyroblock.model` and share the matrix
equations of :mod:`gyroblock.matrix_equations`. The two sign conventions ("physical", the
default, and "paper-printed", which reproduces the printed numbers) are placements plus weights,
see :mod:`gyroblock.conventions`.

:func:`paper_route` runs the method at one theta^2_1; :func:`band_scan` runs it over a grid and
:func:`realizable_intervals` reads off where the LQR gain is exactly realizable by an orthonormal
N^3 (the paper's band 140..220 deg in the paper-printed convention).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from .conventions import CONVENTIONS, base_orientation, convention_setup
from .errors import ConvergenceError, InvalidParameterError, UncontrollableError
from .matrix_equations import solve_care, sylvester_criterion
from .model import (
    SINGULAR_M_TOL,
    ReducedSystem,
    cost_matrix,
    linearized_F,
    linearized_F_function,
    reduced_system,
    require_controllable,
)
from .orientation import BlockOrientation, euler_from_dcm
from .params import as_weights
from .validation import choice, finite_array, finite_scalar

__all__ = [
    "riccati_rhs",
    "riccati_ode_solution",
    "riccati_are_solution",
    "lqr_gain",
    "Branch",
    "closed_form_branches",
    "PaperRouteResult",
    "paper_route",
    "OrientationCheck",
    "evaluate_orientation",
    "ClosedFormDesign",
    "closed_form_design",
    "band_scan",
    "realizable_intervals",
    "realizable_bands",
    "branch_table",
]

#: residual below which a closed-form branch counts as a solution of (10) and (6)
BRANCH_TOL = 1e-10


def riccati_rhs(A: np.ndarray, system: ReducedSystem) -> np.ndarray:
    """Right-hand side of the Riccati equations (9) in matrix form.

    ``A' = C^T A + A C + Q - (A b + N)(A b + N)^T / R``; for the paper's placement and a_j
    weights this is, entry by entry, the six printed equations (9).
    """
    Ab = A @ system.b + system.N
    return system.C.T @ A + A @ system.C + system.Q - np.outer(Ab, Ab) / system.R


_IU = np.triu_indices(3)


def _sym_from_vec(v: np.ndarray) -> np.ndarray:
    A = np.zeros((3, 3))
    A[_IU] = v
    return A + np.triu(A, 1).T


def riccati_ode_solution(
    system: ReducedSystem, tol: float = 1e-12, segment: float = 25.0, max_time: float = 5000.0
) -> tuple[np.ndarray, float]:
    """Integrate (9) from A(0) = 0 to steady state, as the paper did.

    Integration proceeds in segments of ``segment`` (tau units) until
    ``max |A'| < tol * max(1, max |A|)^2`` (relative to the quadratic term of (9): near
    rank W < 3 the entries of A grow large and A'= 0 is met only to rounding of |A|^2).

    Returns
    -------
    A : (3, 3) ndarray
    tau_end : float
        Integration time needed.

    Raises
    ------
    ConvergenceError
        If no steady state is reached by ``max_time``.
    """

    def f(_t: float, v: np.ndarray) -> np.ndarray:
        return riccati_rhs(_sym_from_vec(v), system)[_IU]

    v = np.zeros(6)
    t = 0.0
    while t < max_time:
        sol = solve_ivp(f, (t, t + segment), v, method="DOP853", rtol=1e-13, atol=1e-14)
        if not sol.success:  # pragma: no cover - scipy failure path
            raise ConvergenceError(f"Riccati integration failed at tau={t}: {sol.message}")
        v = sol.y[:, -1]
        t += segment
        if not np.all(np.isfinite(v)):
            raise ConvergenceError(f"Riccati integration diverged by tau={t}")
        if np.max(np.abs(f(t, v))) < tol * max(1.0, np.max(np.abs(v))) ** 2:
            return _sym_from_vec(v), t
    raise ConvergenceError(f"Riccati equations (9) did not reach steady state (|A'| < {tol} max|A|^2) by tau={max_time}")


def riccati_are_solution(system: ReducedSystem) -> np.ndarray:
    """Stabilizing solution of the algebraic Riccati equation (9) with A' = 0.

    ``C^T A + A C + Q - (A b + N)(A b + N)^T / R = 0`` (:func:`gyroblock.matrix_equations.solve_care`).

    Raises
    ------
    ConvergenceError
        If the Hamiltonian has eigenvalues on the imaginary axis (no stabilizing solution).
    """
    return solve_care(system.C, system.b, system.Q, system.R, system.N)


def lqr_gain(A: np.ndarray, system: ReducedSystem) -> np.ndarray:
    """K with U = -K y = -(1/R)(b^T A + N^T) y (for a_3 = R: U = -(1/a3)(A13 y1 + A23 y2 + A33 y3))."""
    return (system.b @ A + system.N) / system.R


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


_ROT = None


def _generic_rotation() -> np.ndarray:
    """A fixed rotation putting the conic intersection in general position (seeded)."""
    global _ROT
    if _ROT is None:
        rng = np.random.default_rng(20261212)
        q, r = np.linalg.qr(rng.normal(size=(3, 3)))
        q = q * np.sign(np.diag(r))
        _ROT = q if np.linalg.det(q) > 0 else -q
    return _ROT


def _intersect_unit_conics(S: np.ndarray, G: np.ndarray) -> list[np.ndarray]:
    """Real unit vectors x with ``x^T S x = 0`` and ``x^T G x = 1`` (one per +-x pair).

    Homogeneous form: two conics ``x^T S x = 0``, ``x^T (G - I) x = 0`` in the projective plane;
    their (at most four) common points come from the quartic resultant in general position,
    and are then polished by Newton's method on the three equations.
    """
    R = _generic_rotation()
    Q1 = R.T @ S @ R
    Q2 = R.T @ (G - np.eye(3)) @ R
    P = np.polynomial.Polynomial

    def parts(Qm: np.ndarray) -> tuple[float, Any, Any]:
        a = Qm[1, 1]
        b = P([2 * Qm[1, 2], 2 * Qm[0, 1]])
        c = P([Qm[2, 2], 2 * Qm[0, 2], Qm[0, 0]])
        return a, b, c

    a1, b1, c1 = parts(Q1)
    a2, b2, c2 = parts(Q2)
    e = a1 * c2 - a2 * c1
    g = a1 * b2 - a2 * b1
    res = e * e - g * (b1 * c2 - b2 * c1)
    coef = res.coef
    candidates: list[np.ndarray] = []
    if np.max(np.abs(coef)) == 0:
        return []
    roots = res.roots()
    for u in roots:
        if abs(u.imag) > 1e-6 * (1 + abs(u)):
            continue
        u = u.real
        den = g(u)
        vs: list[float] = []
        if abs(den) > 1e-12:
            vs.append(-e(u) / den)
        else:  # both quadratics in v share both roots or a tangency: try the roots of the first
            vs += [v.real for v in np.roots([a1, b1(u), c1(u)]) if abs(v.imag) < 1e-6 * (1 + abs(v))]
        for v in vs:
            x = R @ np.array([u, v, 1.0])
            candidates.append(x / np.linalg.norm(x))
    out: list[np.ndarray] = []
    for x in candidates:
        x = _polish(x, S, G)
        if x is None:
            continue
        k = np.argmax(np.abs(x))
        x = x * np.sign(x[k])
        if not any(np.linalg.norm(x - y) < 1e-8 for y in out):
            out.append(x)
    return out


def _polish(x: np.ndarray, S: np.ndarray, G: np.ndarray, iters: int = 60) -> np.ndarray | None:
    for _ in range(iters):
        f = np.array([x @ x - 1.0, x @ S @ x, x @ G @ x - 1.0])
        if np.max(np.abs(f)) < 1e-15:
            break
        J = 2.0 * np.vstack([x, S @ x, G @ x])
        try:
            dx = np.linalg.lstsq(J, -f, rcond=None)[0]
        except np.linalg.LinAlgError:  # pragma: no cover
            return None
        x = x + dx
    f = np.array([x @ x - 1.0, x @ S @ x, x @ G @ x - 1.0])
    return x if np.max(np.abs(f)) < 1e-12 else None


def closed_form_branches(
    F_star: np.ndarray, base: BlockOrientation, A: np.ndarray | None = None
) -> list[Branch]:
    """All real branches of (10) + (6): the orientations of gyro 3 that realize ``F_star``.

    Derivation (replacing the partly illegible (11)): gyro 3 realizes the closed loop F* exactly
    when its own row of ``M F = -N_in`` holds, ``n_1 F* + n_2 = 0`` — which is (10) for the
    paper's placement. With (6), n_2 = -n_1 F* must be a unit vector orthogonal to the unit
    vector n_1: ``n_1^T n_1 = 1``, ``n_1^T S n_1 = 0``, ``n_1^T G n_1 = 1`` with
    ``S = (F* + F*^T)/2``, ``G = F* F*^T``, an intersection of two conics (up to four +-n_1
    pairs). Each n_1 gives n_2, and (6) leaves n_3 = +-(n_1 x n_2): up to 16 branches, of which
    those with n_3 = n_1 x n_2 are proper rotations.
    """
    S = 0.5 * (F_star + F_star.T)
    G = F_star @ F_star.T
    sylv = True if A is None else sylvester_criterion(A)
    Ffun = linearized_F_function()
    base12 = np.concatenate([base.theta1_deg, base.theta2_deg])
    branches = []
    for x in _intersect_unit_conics(S, G):
        for s1 in (1.0, -1.0):
            n1 = s1 * x
            n2 = -n1 @ F_star
            for hand in (1.0, -1.0):
                n3 = hand * np.cross(n1, n2)
                N3 = np.vstack([n1, n2, n3])
                r10 = float(np.max(np.abs(n1 @ F_star + n2)))
                r6 = float(np.max(np.abs(N3 @ N3.T - np.eye(3))))
                resid = max(r10, r6)
                proper = bool(np.linalg.det(N3) > 0)
                theta3 = np.full(3, np.nan)
                gap = np.nan
                reason = ""
                if not proper:
                    reason = "improper (det N3 = -1: Z^3 left-handed)"
                elif resid >= BRANCH_TOL:
                    reason = f"residual {resid:.2e} >= {BRANCH_TOL:g}"
                else:
                    theta3 = euler_from_dcm(N3, tol=1e-9)
                    # substitute back into the full linearized model (4)
                    F, M, _ = (v.full() for v in Ffun(np.radians(np.concatenate([base12, theta3]))))
                    if np.linalg.svd(M, compute_uv=False)[-1] < SINGULAR_M_TOL:
                        reason = "output-axis matrix singular (n^3_1 orthogonal to b)"
                    else:
                        gap = float(np.max(np.abs(F - F_star)))
                        if gap >= 1e-8:
                            reason = f"full model F differs from F* by {gap:.2e}"
                    if not reason and not sylv:
                        reason = "A fails Sylvester's criterion"
                branches.append(
                    Branch(N3=N3, theta3_deg=theta3, residual=resid, residual_10=r10, residual_6=r6,
                           proper=proper, F_gap=gap, admissible=reason == "", reason=reason)
                )
    return branches


@dataclass(frozen=True)
class PaperRouteResult:
    """Result of :func:`paper_route`.

    Attributes
    ----------
    theta21_deg : float
    convention : str
    weights : tuple of 3 float
        The weights as given (the effective ones of the convention are in :attr:`system`).
    system : ReducedSystem
        The reduced system (7) of the convention's placement.
    A : (3, 3) ndarray
        Stabilizing solution of the ARE (9) (the matrix of the Lyapunov function V = y^T A y).
    A_ode : (3, 3) ndarray or None
        Steady state of the Riccati ODE (9) integrated from A = 0 (``integrate=True``).
    K : (3,) ndarray
        LQR gain, U = -K y.
    F_lqr : (3, 3) ndarray
        Closed loop C - b K.
    J_lqr : float
        trace(A): the lower bound of J = trace(P) over all orientations of gyro 3.
    sylvester : bool
    branches : list of Branch
    """

    theta21_deg: float
    convention: str
    weights: tuple[float, float, float]
    system: ReducedSystem
    A: np.ndarray
    A_ode: np.ndarray | None
    K: np.ndarray
    F_lqr: np.ndarray
    J_lqr: float
    sylvester: bool
    branches: list[Branch] = field(default_factory=list)

    @property
    def realizable(self) -> bool:
        """True when at least one admissible closed-form branch exists."""
        return any(b.admissible for b in self.branches)

    @property
    def admissible_branches(self) -> list[Branch]:
        return [b for b in self.branches if b.admissible]

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the LQR closed loop, tau units."""
        return np.linalg.eigvals(self.F_lqr)


def paper_route(
    theta21_deg: float = 140.0,
    convention: str = "physical",
    weights: Any = (1.0, 1.0, 1.0),
    integrate: bool = False,
) -> PaperRouteResult:
    """The paper's method at one theta^2_1: ARE (9), Sylvester, closed form (10)-(12).

    Parameters
    ----------
    theta21_deg : float
        theta^2_1, degrees; multiples of 180 deg make rank W < 3.
    convention : {"physical", "paper-printed"}
    weights : sequence of 3 float
        a_j of (8); a_3 > 0.
    integrate : bool
        Also integrate the Riccati ODE (9) to steady state (slower), into ``A_ode``.

    Raises
    ------
    UncontrollableError
        rank W < 3.
    InvalidParameterError
        Bad convention, weights or angle.
    """
    t21 = finite_scalar(theta21_deg, "theta21_deg")
    choice(convention, "convention", CONVENTIONS)
    w_given = as_weights(weights)
    _, w_eff = convention_setup(convention, w_given)
    if w_eff.a[2] <= 0:
        raise InvalidParameterError(f"weights[2] (a_3) must be > 0 for the LQR problem, got {w_eff.a[2]!r}")
    base = base_orientation(t21, convention)
    system = reduced_system(base, w_eff)
    require_controllable(system, "theta21_deg", t21)
    A = riccati_are_solution(system)
    A_ode = riccati_ode_solution(system)[0] if integrate else None
    K = lqr_gain(A, system)
    F_lqr = system.C - np.outer(system.b, K)
    branches = closed_form_branches(F_lqr, base, A)
    return PaperRouteResult(
        theta21_deg=t21, convention=convention, weights=w_given.a, system=system, A=A, A_ode=A_ode,
        K=K, F_lqr=F_lqr, J_lqr=float(np.trace(A)), sylvester=sylvester_criterion(A), branches=branches,
    )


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
        theta3 = finite_array(theta3_deg, "theta3_deg", shape=(3,))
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

    Where an admissible branch exists it realizes the LQR closed loop exactly, so it is the J
    optimum (J = trace(A_LQR)); elsewhere ``success`` is False. A design function for
    :func:`gyroblock.overshoot_sweep` and :func:`gyroblock.simulate_step` (``design=``) that
    needs no NLP.
    """
    t = finite_scalar(theta21_deg, "theta21_deg")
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


# --------------------------------------------------------------------------------------------
# the method over a grid of theta^2_1




def band_scan(theta21_deg: Iterable[float], convention: str = "physical", weights: Any = (1.0, 1.0, 1.0)):
    """:func:`paper_route` over a grid of theta^2_1, as a DataFrame.

    Angles where the reduced system is not controllable (multiples of 180 deg) are kept as rows
    with ``controllable = False`` and NaN / False results.

    Parameters
    ----------
    theta21_deg : iterable of float
        Grid of theta^2_1, degrees.
    convention : {"physical", "paper-printed"}
    weights : sequence of 3 float

    Returns
    -------
    pandas.DataFrame
        Columns ``theta21_deg``, ``controllable``, ``J_lqr`` (trace A), ``sylvester``,
        ``realizable``, ``n_admissible``, ``max_re_eig`` (LQR closed loop).
    """
    choice(convention, "convention", CONVENTIONS)
    grid = finite_array(list(theta21_deg), "theta21_deg")
    if grid.ndim != 1 or grid.size == 0:
        raise InvalidParameterError(f"theta21_deg must be a non-empty 1-D grid of angles, got shape {grid.shape}")
    rows = []
    for t in grid:
        try:
            r = paper_route(float(t), convention, weights)
        except UncontrollableError:
            rows.append({"theta21_deg": float(t), "controllable": False, "J_lqr": math.nan, "sylvester": False,
                             "realizable": False, "n_admissible": 0, "max_re_eig": math.nan})
            continue
        rows.append({"theta21_deg": float(t), "controllable": True, "J_lqr": r.J_lqr, "sylvester": r.sylvester,
                         "realizable": r.realizable, "n_admissible": len(r.admissible_branches),
                         "max_re_eig": float(np.max(r.eigenvalues.real))})
    return pd.DataFrame(rows)


def realizable_intervals(scan, period: float = 360.0) -> list[tuple[float, float]]:
    """Contiguous runs of ``realizable`` in a :func:`band_scan` table, as (first, last) angles.

    The grid is read in increasing angle. Non-controllable points (0 or 180 deg) inside a run do
    not break it and are never reported as an edge. When the grid covers the full circle, a run
    touching both ends is joined across 0 deg and returned with first > last, e.g. (313, 47).
    """
    df = scan.sort_values("theta21_deg").reset_index(drop=True)
    th = df["theta21_deg"].to_numpy(dtype=float)
    real = df["realizable"].to_numpy(dtype=bool)
    ctrl = df["controllable"].to_numpy(dtype=bool)
    ok = real | ~ctrl
    runs: list[list[int]] = []
    for i in np.flatnonzero(ok):
        if runs and runs[-1][1] == i - 1:
            runs[-1][1] = int(i)
        else:
            runs.append([int(i), int(i)])
    n = len(th)
    step = float(np.min(np.diff(th))) if n > 1 else period
    circle = n > 1 and th[-1] - th[0] + step >= period - 1e-9
    if circle and len(runs) > 1 and runs[0][0] == 0 and runs[-1][1] == n - 1:
        runs = [[runs[-1][0], runs[0][1] + n]] + runs[1:-1]
    out = []
    for a, b in runs:
        idx = [k % n for k in range(a, b + 1)]
        idx = [k for k in idx if real[k]]
        if idx:
            out.append((float(th[idx[0]]), float(th[idx[-1]])))
    return out


def realizable_bands(convention: str = "physical", step_deg: float = 1.0, weights: Any = (1.0, 1.0, 1.0)
                     ) -> list[tuple[float, float]]:
    """The realizable bands of theta^2_1 on the grid ``0, step_deg, ... < 360`` deg.

    :func:`realizable_intervals` of :func:`band_scan` over the full circle: each band as its
    (first, last) realizable grid angle, a band across 0 deg with first > last.
    """
    step = finite_scalar(step_deg, "step_deg")
    if not 0 < step <= 90:
        raise InvalidParameterError(f"step_deg must be in (0, 90] deg, got {step!r}")
    return realizable_intervals(band_scan(np.arange(0.0, 360.0, step), convention, weights))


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
