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

import html
import math
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import pandas as pd

from .conventions import CONVENTIONS, base_orientation, convention_setup
from .block import Block, UnsupportedBlockError, require_gyros
from .errors import ConvergenceError, InvalidParameterError, UncontrollableError
from .matrix_equations import solve_care, sylvester_criterion
from .model import (
    SINGULAR_M_TOL,
    ReducedSystem,
    axes_F,
    cost_matrix,
    cross3,
    linearized_F,
    reduced_system,
    require_controllable,
)
from .orientation import BlockOrientation, dcm, dcm_rad, euler_from_dcm
from .symmetry import canonical_dcm, unit_conic_intersections
from .params import as_weights, criterion_weights
from .validation import angle_array_deg, angle_deg, choice, finite_array, finite_scalar, flag

__all__ = [
    "riccati_rhs",
    "riccati_ode_solution",
    "riccati_are_solution",
    "lqr_gain",
    "Branch",
    "closed_form_branches",
    "PaperRouteResult",
    "paper_route",
    "LqrPoint",
    "lqr_point",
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

    from scipy.integrate import solve_ivp  # lazy: scipy.integrate takes 0.25 s of every import gyroblock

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

    @property
    def designs(self) -> list[Branch]:
        """The distinct closed-form designs: the canonical admissible branches, best conditioned first."""
        return [b for b in self.branches if b.admissible and b.canonical]

    def _summary(self) -> list[tuple[str, str]]:
        rows = [("theta21", f"{self.theta21_deg:.4f} deg ({self.convention})"),
                ("J_lqr", f"{self.J_lqr:.6g} (tau units)"), ("Sylvester", str(self.sylvester)),
                ("max Re eig(F_lqr)", f"{float(np.max(self.eigenvalues.real)):.4g}"),
                ("branches", (f"{len(self.branches)}, admissible {len(self.admissible_branches)}"
                              f" ({len(self.designs)} designs and their spin-turned twins)"))]
        for k, b in enumerate(self.designs):
            rows.append((f"design {k}", "theta3 (" + ", ".join(f"{v:.4f}" for v in b.theta3_deg)
                         + f") deg, sigma_min(M) {b.sigma_min_output:.4g}"))
        return rows

    def __repr__(self) -> str:
        return "PaperRouteResult(" + ", ".join(f"{k}: {v}" for k, v in self._summary()) + ")"

    def _repr_html_(self) -> str:
        body = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th><td style='text-align:left'>"
                       f"{html.escape(v)}</td></tr>" for k, v in self._summary())
        return f"<table><caption>PaperRouteResult</caption>{body}</table>"


def _route_core(theta21_deg: Any, convention: str, weights: Any
                ) -> tuple[float, Any, BlockOrientation, ReducedSystem, np.ndarray, np.ndarray, np.ndarray]:
    """(theta21, weights as given, base, system (7), A of (9), K, F_lqr): the paper's route up to the closed form."""
    t21 = angle_deg(theta21_deg, "theta21_deg")
    choice(convention, "convention", CONVENTIONS)
    w_given = criterion_weights(weights)
    _, w_eff = convention_setup(convention, w_given)
    if w_eff.a[2] <= 0:
        raise InvalidParameterError(f"weights[2] (a_3) must be > 0 for the LQR problem, got {w_eff.a[2]!r}")
    base = base_orientation(t21, convention)
    system = reduced_system(base, w_eff)
    require_controllable(system, "theta21_deg", t21)
    try:
        A = riccati_are_solution(system)
    except ConvergenceError as exc:
        raise ConvergenceError(
            f"theta21_deg={t21!r}: the Riccati equation (9) has no finite stabilizing solution ({exc}); within a few "
            "1e-6 deg of 180 deg the reduced system (7) is numerically uncontrollable (the bound exceeds 1e15 there)"
        ) from exc
    K = lqr_gain(A, system)
    F_lqr = system.C - np.outer(system.b, K)
    return t21, w_given, base, system, A, K, F_lqr


def _block_route(block: Any, convention: str | None) -> tuple[Any, str]:
    """(theta21, convention) of the paper's route asked for as a float or as a :class:`~gyroblock.block.Block`."""
    if not isinstance(block, Block):
        return block, "physical" if convention is None else convention
    require_gyros(block, 3, "gb.paper_route")
    if not block.is_paper_placement or not block.free_mask[2].all():
        raise UnsupportedBlockError("gb.paper_route takes a block of the paper's placement with gyro 3 free "
                                    f"(gb.Block.paper(theta21_deg)), got {block!r}")
    if convention is not None and convention != block.convention:
        raise InvalidParameterError(f"convention={convention!r} contradicts the block's {block.convention!r}")
    return block.theta21_deg, block.convention


def paper_route(
    theta21_deg: float | Block = 140.0,
    convention: str | None = None,
    weights: Any = (1.0, 1.0, 1.0),
    integrate: bool = False,
) -> PaperRouteResult:
    """The paper's method at one theta^2_1: ARE (9), Sylvester, closed form (10)-(12).

    Parameters
    ----------
    theta21_deg : float or Block
        theta^2_1, degrees; multiples of 180 deg make rank W < 3. Or a block of the paper's
        placement with gyro 3 free (:meth:`gyroblock.Block.paper`), which also gives the
        convention.
    convention : {"physical", "paper-printed"}, optional
        Default "physical" (or the block's).
    weights : sequence of 3 float
        a_j of (8); a_3 > 0.
    integrate : bool
        Also integrate the Riccati ODE (9) to steady state (slower), into ``A_ode``.

    Returns
    -------
    PaperRouteResult
        A, the LQR gain and closed loop, J_lqr, Sylvester, and every closed-form branch with its
        residuals and admissibility.

    Raises
    ------
    UncontrollableError
        rank W < 3.
    InvalidParameterError
        Bad convention, weights or angle.

    Examples
    --------
    The printed A_ij at 140 deg (3.2468, 0.7536, 0.6575 in the first row) are the stabilizing
    Riccati solution in the paper-printed convention:

    >>> import numpy as np, gyroblock as gb
    >>> r = gb.paper_route(140.0, "paper-printed")
    >>> np.round(r.A[0], 3).tolist(), r.realizable, len(r.admissible_branches)
    ([3.247, 0.754, 0.657], True, 4)
    """
    theta21_deg, convention = _block_route(theta21_deg, convention)
    t21, w_given, base, system, A, K, F_lqr = _route_core(theta21_deg, convention, weights)
    A_ode = riccati_ode_solution(system)[0] if flag(integrate, "integrate") else None
    branches = closed_form_branches(F_lqr, base, A)
    return PaperRouteResult(
        theta21_deg=t21, convention=convention, weights=w_given.a, system=system, A=A, A_ode=A_ode,
        K=K, F_lqr=F_lqr, J_lqr=float(np.trace(A)), sylvester=sylvester_criterion(A), branches=branches,
    )


@dataclass(frozen=True)
class LqrPoint:
    """The paper's route at one theta^2_1 without the list of branches (what a sweep needs).

    Attributes
    ----------
    theta21_deg : float
    convention : str
    J_lqr : float
        trace(A), the LQR lower bound of J.
    sylvester : bool
    n_admissible : int
        Admissible closed-form branches, as ``len(paper_route(...).admissible_branches)``
        (each design counted with its spin-turned twin).
    max_re_eig : float
        Largest real part of the LQR closed loop's eigenvalues (tau units).
    """

    theta21_deg: float
    convention: str
    J_lqr: float
    sylvester: bool
    n_admissible: int
    max_re_eig: float

    @property
    def realizable(self) -> bool:
        """True when an admissible closed-form branch exists."""
        return self.n_admissible > 0


def lqr_point(theta21_deg: float, convention: str = "physical", weights: Any = (1.0, 1.0, 1.0)) -> LqrPoint:
    """:func:`paper_route`'s bound and band flag at one theta^2_1, at a fraction of its cost.

    The same reduced system, Riccati solution and admissibility test of the closed form
    (:func:`closed_form_branches`), applied only to the canonical proper branch of each +-n_1
    pair (its spin-turned twin shares every tested quantity and is counted with it).

    Raises
    ------
    UncontrollableError, InvalidParameterError
        As :func:`paper_route`.
    """
    t21, _, base, _, A, _, F_lqr = _route_core(theta21_deg, convention, weights)
    sylv = sylvester_criterion(A)
    dcms = base.dcms
    M12 = np.vstack([dcms[0][0], dcms[1][0]])
    N12 = np.vstack([dcms[0][1], dcms[1][1]])
    n_adm = 0
    if sylv:
        for x in unit_conic_intersections(0.5 * (F_lqr + F_lqr.T), F_lqr @ F_lqr.T):
            n2 = -x @ F_lqr
            N3 = canonical_dcm(np.vstack([x, n2, cross3(x, n2)]))
            if np.max(np.abs(N3 @ N3.T - np.eye(3))) >= BRANCH_TOL:
                continue
            if abs(np.linalg.det(np.vstack([M12, N3[0]]))) < SINGULAR_M_TOL:
                continue
            th = np.radians(euler_from_dcm(N3, tol=1e-9))
            Nth = dcm_rad(th[0], th[1], th[2])
            M = np.vstack([M12, Nth[0]])
            if np.linalg.svd(M, compute_uv=False)[-1] < SINGULAR_M_TOL:
                continue
            if np.max(np.abs(axes_F(M, np.vstack([N12, Nth[1]])) - F_lqr)) < 1e-8:
                n_adm += 2
    return LqrPoint(theta21_deg=t21, convention=convention, J_lqr=float(np.trace(A)), sylvester=sylv,
                    n_admissible=n_adm, max_re_eig=float(np.max(np.linalg.eigvals(F_lqr).real)))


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


# --------------------------------------------------------------------------------------------
# the method over a grid of theta^2_1




def band_scan(theta21_deg: Iterable[float], convention: str = "physical", weights: Any = (1.0, 1.0, 1.0)):
    """:func:`paper_route` over a grid of theta^2_1, as a DataFrame (by :func:`lqr_point`).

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
    grid = angle_array_deg(np.atleast_1d(theta21_deg), "theta21_deg")
    if grid.ndim != 1 or grid.size == 0:
        raise InvalidParameterError(f"theta21_deg must be a non-empty 1-D grid of angles, got shape {grid.shape}")
    rows = []
    for t in grid:
        try:
            r = lqr_point(float(t), convention, weights)
        except UncontrollableError:
            rows.append({"theta21_deg": float(t), "controllable": False, "J_lqr": math.nan, "sylvester": False,
                         "realizable": False, "n_admissible": 0, "max_re_eig": math.nan})
            continue
        rows.append({"theta21_deg": float(t), "controllable": True, "J_lqr": r.J_lqr, "sylvester": r.sylvester,
                     "realizable": r.realizable, "n_admissible": r.n_admissible, "max_re_eig": r.max_re_eig})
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
