"""The paper's route at one theta^2_1: reduced system (7), ARE (9), Sylvester, closed form (10)-(12).

:func:`paper_route` gives everything (a :class:`PaperRouteResult`, with every closed-form
branch); :func:`lqr_point` only the bound and the band flag a sweep needs, at a fraction of the
cost.
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..block import Block, UnsupportedBlockError, require_gyros
from ..conventions import CONVENTIONS, base_orientation, convention_setup
from ..errors import ConvergenceError, InvalidParameterError
from ..matrix_equations import sylvester_criterion
from ..model import SINGULAR_M_TOL, ReducedSystem, axes_F, cross3, reduced_system, require_controllable
from ..orientation import BlockOrientation, dcm_rad, euler_from_dcm
from ..params import criterion_weights
from ..symmetry import canonical_dcm, unit_conic_intersections
from ..validation import angle_deg, choice, flag
from .closed_form import BRANCH_TOL, Branch, closed_form_branches
from .riccati import lqr_gain, riccati_are_solution, riccati_ode_solution

__all__ = ["LqrPoint", "PaperRouteResult", "lqr_point", "paper_route"]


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
    require_gyros(block, 3, "gb.paper_route", identical=True)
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
