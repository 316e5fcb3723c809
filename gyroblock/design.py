"""Direct NLP design of the block orientation (CasADi + IPOPT).

The orientation is the optimizer's free variable. For the linearized closed loop y' = F y
(tau units, F = -M^{-1} N_in from :mod:`gyroblock.model`) the quadratic transient cost (8) from
y(0) = y0 is ``J(y0) = y0^T P y0`` with

    F^T P + P F + (I + F^T diag(a) F) = 0                      (reproduction-notes.md item 8)

and the default objective is ``J = trace(P)`` (3 x the mean of J over unit y0); ``y0=`` gives
``y0^T P y0`` and ``objective_matrix=`` a weighted ``trace(W P)``.

Stability is a constraint: P is required positive definite through its Sylvester minors, which
(Q > 0) is equivalent to F Hurwitz; a finite P of an unstable F is never accepted. Conditioning
constraints bound the smallest singular values of the output-axis matrix M and the input-axis
matrix N_in from below (reproduction-notes item 7c). One CasADi NLP over all nine Euler angles
is built once; the free set is chosen by the bounds (fixed angles have lbx = ubx) and weights,
objective matrix and conditioning bounds are NLP parameters, so nothing is rebuilt per point.

The LQR bound ``J_lqr`` is trace(W A) of the stabilizing Riccati solution of the reduced problem
(7) (:mod:`gyroblock.paper_route`): no orientation of gyro 3 can do better (notes item 6).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from functools import cache, lru_cache
from typing import Any

import casadi as ca
import numpy as np
import pandas as pd

from ._compile import compile_nlp
from ._validate import choice, finite_array, finite_scalar
from .errors import InvalidParameterError, UncontrollableError
from .model import (
    SINGULAR_M_TOL,
    controllability_rank,
    cost_matrix,
    linearized_F_function,
    lyapunov_sym,
    reduced_system,
    sylvester_minors_sym,
)
from .orientation import BlockOrientation, dcm, euler_from_dcm
from .params import as_weights

__all__ = ["FREE_SETS", "DesignResult", "design", "sweep", "conditioning_tradeoff", "stable_start_grid", "batch_cost"]

FREE_SETS = ("theta3", "theta21+theta3", "gyro2+gyro3")
DEFAULT_MIN_SV_FREE = 0.3  # default conditioning bound of free="gyro2+gyro3"
_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


# ------------------------------------------------------------------------------------------
# the NLP, built once


#: indices, in the 9 stacked angles, of the free variables of each free set
FREE_IDX = {"theta3": (6, 7, 8), "theta21+theta3": (3, 6, 7, 8), "gyro2+gyro3": (3, 4, 5, 6, 7, 8)}


def _angles(free: str) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(x, theta_p, theta): the free angles, the 9 given angles and the 9 angles used."""
    idx = FREE_IDX[free]
    x = ca.SX.sym("x", len(idx))
    theta_p = ca.SX.sym("theta_p", 9)
    th = [theta_p[i] for i in range(9)]
    for k, i in enumerate(idx):
        th[i] = x[k]
    return x, theta_p, ca.vertcat(*th)


@cache
def _nlp_parts(free: str = "theta3", conditioning: bool = False) -> dict[str, Any]:
    """The NLP over the free angles (radians); the other angles, weights and bounds in ``p``."""
    x, theta_p, theta = _angles(free)
    a = ca.SX.sym("a", 3)
    Wj = ca.SX.sym("W", 3, 3)
    s_out = ca.SX.sym("s_out")
    s_in = ca.SX.sym("s_in")
    mu = ca.SX.sym("mu")
    F, M, Nin = linearized_F_function()(theta)
    Q = ca.SX.eye(3) + ca.mtimes([F.T, ca.diag(a), F])
    P = lyapunov_sym(F, Q)
    J = ca.sum1(ca.sum2(Wj * P))
    # The stability constraint as a barrier: the log of P's Sylvester minors is NaN outside the
    # stable set (and where M is singular), so IPOPT's line search cuts back every step that
    # would leave it and the iterates stay Hurwitz. Its weight mu (1e-12) moves J by far less
    # than the solver tolerance. Every result is verified again in numpy (:func:`_verify`).
    barrier = -mu * ca.sum1(ca.log(ca.vertcat(*sylvester_minors_sym(P))))
    g = ca.vertcat(
        *sylvester_minors_sym(ca.mtimes(M, M.T) - s_out**2 * ca.SX.eye(3)),
        *sylvester_minors_sym(ca.mtimes(Nin, Nin.T) - s_in**2 * ca.SX.eye(3)),
    ) if conditioning else ca.SX(0, 1)
    p = ca.vertcat(theta_p, a, ca.vec(Wj), s_out, s_in, mu)
    return {"x": x, "p": p, "J": J, "f": J + barrier, "g": g, "P": P, "F": F}


_IPOPT = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    # tol 1e-10 converges well-conditioned points to J/J_lqr - 1 ~ 1e-12; near-singular
    # optima (n13 -> 0, J ~ 1e3) need the acceptable exit (measured: 40-80 iterations);
    "ipopt.tol": 1e-10,
    "ipopt.acceptable_tol": 1e-7,
    "ipopt.acceptable_iter": 5,
    "ipopt.max_iter": 150,  # measured: the slowest successful solves take ~80 iterations
    "error_on_fail": False,
    "show_eval_warnings": False,  # NaN outside the stable set is the barrier, not an error
    "calc_lam_p": False,  # parameter multipliers are not used (and fail at NaN-cut iterates)
}


@cache
def _solver(free: str = "theta3", conditioning: bool = False) -> ca.Function:
    """The IPOPT solver of a free set, built once per process (compiled when possible)."""
    parts = _nlp_parts(free, conditioning)
    nlp = {"x": parts["x"], "p": parts["p"], "f": parts["f"], "g": parts["g"]}
    name = f"gyroblock_design_{free.replace('+', '_')}{'_cond' if conditioning else ''}"
    S = ca.nlpsol(name, "ipopt", nlp, dict(_IPOPT))
    C = compile_nlp(S, name, _IPOPT)
    SOLVER_KIND[(free, conditioning)] = "symbolic" if C is None else "compiled C (cached)"
    return C or S


#: how each built solver evaluates its functions: "compiled C (cached)" or "symbolic"
SOLVER_KIND: dict[tuple[str, bool], str] = {}


@cache
def _phase1_solver() -> ca.Function:
    """Phase 1: find a stable orientation of gyro 3 by minimizing the spectral abscissa.

    ``min s`` over (theta3, s) with ``(F - s I)^T P + P (F - s I) + I = 0`` and P > 0 (barrier
    as in the main NLP): s decreases to just above max Re lambda(F); s < 0 gives a stable start.
    """
    x, theta_p, theta = _angles("theta3")
    s = ca.SX.sym("s")
    F = linearized_F_function()(theta)[0]
    P = lyapunov_sym(F - s * ca.SX.eye(3), ca.SX.eye(3))
    f = s - 1e-6 * ca.sum1(ca.log(ca.vertcat(*sylvester_minors_sym(P))))
    opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-8,
            "ipopt.max_iter": 200, "error_on_fail": False, "show_eval_warnings": False, "calc_lam_p": False}
    return ca.nlpsol("gyroblock_phase1", "ipopt", {"x": ca.vertcat(x, s), "p": theta_p, "f": f}, opts)


_BARRIER_MU = 1e-12


# ------------------------------------------------------------------------------------------
# batched evaluation (start grids)


@lru_cache(maxsize=8)
def _mapped_F(n: int) -> ca.Function:
    return linearized_F_function().map(n)


def batch_cost(angles_deg: np.ndarray, weights: Any = (1.0, 1.0, 1.0), objective_matrix: np.ndarray | None = None,
               max_real: bool = True, preselect: int | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """J = trace(W P) of many orientations at once.

    Stability by the Routh-Hurwitz conditions on det(sI - F) = s^3 + c2 s^2 + c1 s + c0
    (c2 > 0, c0 > 0, c2 c1 > c0); P of the stable ones by one batched 9x9 solve.

    Parameters
    ----------
    angles_deg : (n, 9) ndarray
        The nine Euler angles (gyros 1, 2, 3) of n blocks, degrees.
    weights : sequence of 3 float
    objective_matrix : (3, 3) ndarray, optional
        W (default I).
    max_real : bool
        Also return the spectral abscissa (costs an eigenvalue computation per point).
    preselect : int, optional
        With ``max_real``, compute eigenvalues only for the ``preselect`` points closest to
        stability by the normalized Routh-Hurwitz margin (the others get inf): enough to rank
        the least unstable points.

    Returns
    -------
    J : (n,) ndarray
        Cost, ``inf`` where F is not Hurwitz or M is singular.
    max_real : (n,) ndarray or None
        Largest real part of the eigenvalues of F (tau units); inf where M is singular.
    """
    a = as_weights(weights).diag
    Wj = np.eye(3) if objective_matrix is None else objective_matrix
    n = angles_deg.shape[0]
    F = np.asarray(_mapped_F(n)(np.radians(angles_deg).T)[0].full()).reshape(3, n, 3).transpose(1, 0, 2)
    ok = np.all(np.isfinite(F), axis=(1, 2))
    F = np.where(ok[:, None, None], F, 0.0)
    c2 = -np.trace(F, axis1=1, axis2=2)
    c1 = (F[:, 0, 0] * F[:, 1, 1] - F[:, 0, 1] * F[:, 1, 0] + F[:, 0, 0] * F[:, 2, 2] - F[:, 0, 2] * F[:, 2, 0]
          + F[:, 1, 1] * F[:, 2, 2] - F[:, 1, 2] * F[:, 2, 1])
    c0 = -np.linalg.det(F)
    margin = 1e-12 * (1.0 + np.abs(c2 * c1))
    stable = ok & (c2 > 0) & (c0 > 0) & (c2 * c1 - c0 > margin)
    J = np.full(n, np.inf)
    if np.any(stable):
        Ft = np.transpose(F[stable], (0, 2, 1))
        m = Ft.shape[0]
        Q = np.eye(3) + Ft @ a @ F[stable]
        I3 = np.eye(3)
        # vec(F^T P + P F) = (F^T kron I + I kron F^T) vec(P) (row-major vec)
        L = np.einsum("ij,nkl->nikjl", I3, Ft).reshape(m, 9, 9) + np.einsum("nij,kl->nikjl", Ft, I3).reshape(m, 9, 9)
        P = np.linalg.solve(L, -Q.reshape(m, 9, 1)).reshape(m, 3, 3)
        J[stable] = np.einsum("ij,nij->n", Wj, P)
    mr = None
    if max_real:
        mr = np.full(n, np.inf)
        pick = ok
        if preselect is not None and ok.sum() > preselect:
            scale = 1.0 + np.abs(c2) + np.abs(c1) + np.abs(c0)
            rh = np.minimum(np.minimum(c2, c0), c2 * c1 - c0) / scale
            rh = np.where(ok, rh, -np.inf)
            pick = np.zeros(n, bool)
            pick[np.argsort(-rh)[:preselect]] = True
        mr[pick] = np.linalg.eigvals(F[pick]).real.max(axis=1)
    return J, mr


@cache
def stable_start_grid(step_deg: float = 15.0) -> np.ndarray:
    """Deterministic grid over one gyro's Euler angles: (n, 3) degrees.

    theta_1, theta_3 on [0, 360) at ``step_deg``; theta_2 on (-90, 90) at ``step_deg`` plus
    +-1, +-3 deg. The extra values matter: where the stable set is a thin sliver it lies near
    n_13 = -sin(theta_2) = 0, the high-gain limit of the third row of (7).
    """
    t1 = np.arange(0.0, 360.0, step_deg)
    t2 = np.union1d(np.arange(-90.0 + step_deg / 2, 90.0, step_deg), [-3.0, -1.0, 1.0, 3.0])
    g = np.stack(np.meshgrid(t1, t2, t1, indexing="ij"), axis=-1).reshape(-1, 3)
    g.setflags(write=False)
    return g


# ------------------------------------------------------------------------------------------
# results


@dataclass(frozen=True)
class DesignResult:
    """An optimal orientation found by :func:`design`.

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
        return BlockOrientation(tuple(self.theta1_deg), tuple(self.theta2_deg), tuple(self.theta3_deg))

    @property
    def N3(self) -> np.ndarray:
        return dcm(self.theta3_deg)


def _canonical_gyro(th_deg: np.ndarray) -> np.ndarray:
    """Pick one of a gyro's two equivalent orientations (same F).

    Turning a gyro 180 deg about its spin axis negates its output and input axes, which leaves
    its row of M y' = -N_in y, hence F, unchanged. The representative has n_13 <= 0
    (theta_2 >= 0); angles wrapped as by :func:`gyroblock.orientation.euler_from_dcm`.
    """
    N = dcm(th_deg)
    if N[0, 2] > 1e-12:
        N = np.vstack([-N[0], -N[1], N[2]])
    return euler_from_dcm(N)


def _failed(theta1: np.ndarray, theta2: np.ndarray, free: str, status: str, J_lqr: float, bound: float,
            weights: tuple[float, float, float], n_starts: int = 0) -> DesignResult:
    nan3 = np.full(3, np.nan)
    nan33 = np.full((3, 3), np.nan)
    return DesignResult(
        theta21_deg=float(theta2[0]), theta3_deg=nan3, theta2_deg=theta2, theta1_deg=theta1, free=free,
        J=float("nan"), P=nan33, F=nan33, eigenvalues=np.full(3, np.nan + 0j), J_lqr=J_lqr, success=False,
        status=status, sigma_min_output=float("nan"), sigma_min_input=float("nan"), min_singular_value=bound,
        weights=weights, n_starts=n_starts,
    )


# ------------------------------------------------------------------------------------------
# the solve


@dataclass
class _Problem:
    theta1: np.ndarray
    theta2: np.ndarray
    free: str
    weights: tuple[float, float, float]
    Wj: np.ndarray
    bound_out: float
    bound_in: float

    @property
    def conditioning(self) -> bool:
        return self.bound_out > 0 or self.bound_in > 0

    def p(self, angles_deg: np.ndarray) -> np.ndarray:
        """NLP parameters: the 9 angles (the free ones are overwritten by x), weights, bounds, mu."""
        return np.concatenate([np.radians(angles_deg), np.asarray(self.weights, float), self.Wj.reshape(-1, order="F"),
                               [self.bound_out, self.bound_in, _BARRIER_MU]])

    def given(self) -> np.ndarray:
        return np.concatenate([self.theta1, self.theta2, np.zeros(3)])


def _solve_one(prob: _Problem, x0_deg: np.ndarray) -> tuple[np.ndarray, float, str, int]:
    """One IPOPT solve from the 9 angles ``x0_deg`` (the fixed ones are taken from prob)."""
    idx = list(FREE_IDX[prob.free])
    given = prob.given()
    start = given.copy()
    start[idx] = np.asarray(x0_deg, float)[idx]
    S = _solver(prob.free, prob.conditioning)
    lbg = np.zeros(6) if prob.conditioning else np.zeros(0)
    if prob.conditioning:
        lbg[:3] = 0.0 if prob.bound_out > 0 else -np.inf
        lbg[3:] = 0.0 if prob.bound_in > 0 else -np.inf
    try:
        sol = S(x0=np.radians(start[idx]), p=prob.p(start), lbg=lbg, ubg=np.inf)
        stats = S.stats()
        status = str(stats.get("return_status", "unknown"))
        out = start.copy()
        out[idx] = np.degrees(sol["x"].full().ravel())
        return out, float(sol["f"]), status, int(stats.get("iter_count", 0))
    except RuntimeError as exc:  # CasADi raises on evaluation errors it cannot recover from
        return start, float("nan"), f"casadi error: {str(exc).splitlines()[0][:120]}", 0


def _verify(prob: _Problem, x_deg: np.ndarray) -> tuple[bool, str, dict[str, Any]]:
    """Check an IPOPT result independently: M non-singular, F Hurwitz, bounds met; J in numpy."""
    F, M, Nin = (v.full() for v in linearized_F_function()(np.radians(x_deg)))
    info: dict[str, Any] = {
        "sigma_min_output": float(np.linalg.svd(M, compute_uv=False)[-1]),
        "sigma_min_input": float(np.linalg.svd(Nin, compute_uv=False)[-1]),
    }
    if info["sigma_min_output"] < SINGULAR_M_TOL or not np.all(np.isfinite(F)):
        return False, "singular output-axis matrix", info
    ev = np.linalg.eigvals(F)
    info.update(F=F, eigenvalues=ev)
    if not np.all(ev.real < 0):
        return False, "unstable (F not Hurwitz)", info
    P = cost_matrix(F, prob.weights)
    info.update(P=P, J=float(np.sum(prob.Wj * P)))
    tol = 1e-6
    if prob.bound_out > 0 and info["sigma_min_output"] < prob.bound_out - tol:
        return False, f"conditioning bound violated (sigma_min(M) = {info['sigma_min_output']:.4g})", info
    if prob.bound_in > 0 and info["sigma_min_input"] < prob.bound_in - tol:
        return False, f"conditioning bound violated (sigma_min(N_in) = {info['sigma_min_input']:.4g})", info
    return True, "", info


def _grid_candidates(prob: _Problem, grid: np.ndarray, chunk: int = 40000) -> tuple[np.ndarray, np.ndarray]:
    """(angles (n, 9), J (n,)) of gyro 3 at every row of ``grid``, the other gyros from ``prob``.

    Evaluated in chunks, so that the batched 9x9 Lyapunov systems of a fine grid fit in memory.
    """
    base = np.concatenate([prob.theta1, prob.theta2])
    ang = np.hstack([np.broadcast_to(base, (grid.shape[0], 6)), grid])
    J = np.concatenate([batch_cost(ang[k : k + chunk], prob.weights, prob.Wj, max_real=False)[0]
                        for k in range(0, ang.shape[0], chunk)])
    return ang, J


def _best_stable(ang: np.ndarray, J: np.ndarray, n: int, distinct: bool = True) -> list[np.ndarray]:
    """The n lowest-J stable rows of ``ang``; with ``distinct``, near-duplicates in J (a gyro's two
    equivalent orientations) are skipped."""
    starts: list[np.ndarray] = []
    Js: list[float] = []
    for k in np.argsort(J):
        if not np.isfinite(J[k]) or len(starts) >= n:
            break
        if distinct and any(abs(J[k] - j) < 1e-6 * j for j in Js):
            continue
        starts.append(ang[k])
        Js.append(float(J[k]))
    return starts


def _grid_starts(prob: _Problem, n: int, step_deg: float, phase1_from: Sequence[np.ndarray] = (),
                 fine_step_deg: float | None = None) -> tuple[list[np.ndarray], str]:
    """The n best stable points of the start grid (gyro 3 varied), else phase-1 starts.

    Phase 1 (:func:`_phase1_solver`) runs from ``phase1_from`` (e.g. the neighbour's optima in
    a sweep, just outside the moving stable set) and from the least unstable grid points.
    Returns the starts and a note on how they were found ("" for the grid).
    """
    ang, J = _grid_candidates(prob, stable_start_grid(step_deg))
    starts = _best_stable(ang, J, n)
    if starts:
        return starts, ""
    # no stable grid point: minimize the spectral abscissa from the least unstable ones
    max_real = batch_cost(ang, prob.weights, prob.Wj, preselect=256)[1]
    S = _phase1_solver()
    best_s = np.inf
    cands = [np.asarray(x, float) for x in phase1_from]
    cands += [ang[k] for k in np.argsort(max_real)[: max(2, n // 2)] if np.isfinite(max_real[k])]
    for c in cands:
        F = linearized_F_function()(np.radians(c))[0].full()
        if not np.all(np.isfinite(F)):
            continue
        x0 = np.concatenate([np.radians(c[6:]), [np.max(np.linalg.eigvals(F).real) + 0.05]])
        try:
            sol = S(x0=x0, p=np.radians(c))
        except RuntimeError:  # pragma: no cover
            continue
        x = sol["x"].full().ravel()
        best_s = min(best_s, x[-1])
        if x[-1] < -1e-6:
            starts.append(np.concatenate([c[:6], np.degrees(x[:3])]))
            if len(starts) >= n:
                break
    note = f"spectral abscissa minimized from the least unstable grid points: min max Re(lambda) = {best_s:.3g}"
    if not starts and fine_step_deg:
        # exhaustive mode: a fine grid (thin slivers of the stable set near n13 = 0)
        starts = _best_stable(*_grid_candidates(prob, stable_start_grid(float(fine_step_deg))), n, distinct=False)
        note += f"; fine grid ({fine_step_deg:g} deg): {'no' if not starts else len(starts)} stable points"
    return starts, note


def _solve_starts(prob: _Problem, starts: list[np.ndarray]) -> tuple[list[tuple[float, np.ndarray, str, dict]], list[str], int]:
    """Solve from every start; the verified optima, distinct in F, best first."""
    optima: list[tuple[float, np.ndarray, str, dict]] = []
    statuses: list[str] = []
    iters_total = 0
    for x0 in starts:
        x, f, status, iters = _solve_one(prob, x0)
        iters_total += iters
        if status not in _SUCCESS:
            statuses.append(status)
            continue
        ok, why, info = _verify(prob, x)
        if not ok:
            statuses.append(f"{status}; rejected: {why}")
            continue
        statuses.append(status)
        same = [k for k, o in enumerate(optima) if np.abs(o[3]["F"] - info["F"]).max() < 1e-6 * max(1.0, np.abs(info["F"]).max())]
        if same:
            k = same[0]
            if info["J"] < optima[k][0]:
                optima[k] = (info["J"], x, status, info)
        else:
            optima.append((info["J"], x, status, info))
    optima.sort(key=lambda o: o[0])
    return optima, statuses, iters_total


def _result(prob: _Problem, optimum: tuple[float, np.ndarray, str, dict], n_starts: int, n_distinct: int,
            iterations: int, dt: float, J_lqr: float) -> DesignResult:
    J, x, status, info = optimum
    th1, th2, th3 = x[:3], x[3:6].copy(), x[6:]
    if prob.free == "gyro2+gyro3":
        th2 = _canonical_gyro(th2)
    else:
        th2[0] = th2[0] % 360.0
    return DesignResult(
        theta21_deg=float(th2[0]), theta3_deg=_canonical_gyro(th3), theta2_deg=th2, theta1_deg=th1.copy(),
        free=prob.free, J=J, P=info["P"], F=info["F"], eigenvalues=info["eigenvalues"], J_lqr=J_lqr, success=True,
        status=status, sigma_min_output=info["sigma_min_output"], sigma_min_input=info["sigma_min_input"],
        min_singular_value=max(prob.bound_out, prob.bound_in), weights=prob.weights, n_starts=n_starts,
        n_distinct=n_distinct, iterations=iterations, solve_time_s=dt,
    )


def _run(prob: _Problem, starts: list[np.ndarray], J_lqr: float, note: str = "") -> tuple[DesignResult, list[np.ndarray]]:
    """Solve from the starts; the best verified optimum (or a failed result) and all optima's x."""
    t0 = time.perf_counter()
    optima, statuses, iters = _solve_starts(prob, starts)
    dt = time.perf_counter() - t0
    bound = max(prob.bound_out, prob.bound_in)
    if not optima:
        why = "; ".join(dict.fromkeys(statuses)) if statuses else "no start"
        if not starts:
            why = "no stable orientation found" + (f" ({note})" if note else "")
        return _failed(prob.theta1, prob.theta2, prob.free, why, J_lqr, bound, prob.weights, len(starts)), []
    return _result(prob, optima[0], len(starts), len(optima), iters, dt, J_lqr), [o[1] for o in optima]


def _design_theta3(th1, th2, w, Wj, b_out, b_in, extra, n_starts, grid_step_deg, J_lqr=None, use_grid=True,
                   fine=None):
    prob = _Problem(th1, th2, "theta3", w, Wj, b_out, b_in)
    if J_lqr is None:
        J_lqr = _lqr_bound(th1, th2, w, Wj)
    starts = [np.concatenate([th1, th2, np.asarray(e, float)[-3:]]) for e in (extra or [])]
    note = ""
    if use_grid or not starts:
        grid, note = _grid_starts(prob, n_starts, grid_step_deg, phase1_from=starts, fine_step_deg=fine)
        starts += grid
    res, branches = _run(prob, starts, J_lqr, note)
    if not res.success and not use_grid:  # the warm starts were lost: full restart, phase 1 from them
        return _design_theta3(th1, th2, w, Wj, b_out, b_in, extra, n_starts, grid_step_deg, J_lqr, True, fine)
    return res, branches


def _lqr_bound(theta1: np.ndarray, theta2: np.ndarray, weights: tuple[float, float, float], Wj: np.ndarray) -> float:
    from .paper_route import riccati_are_solution

    base = BlockOrientation(tuple(theta1), tuple(theta2), (0.0, 45.0, 0.0))
    rs = reduced_system(base, weights)
    if controllability_rank(rs) < 3 or rs.R <= 0:
        return float("nan")
    A = riccati_are_solution(rs)
    return float(np.sum(Wj * A))


def _objective_matrix(y0: Any, objective_matrix: Any) -> np.ndarray:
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


def _conditioning(free: str, min_singular_value: Any, min_sv_output: Any, min_sv_input: Any) -> tuple[float, float]:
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


def design(
    theta21_deg: float = 40.0,
    free: str = "theta3",
    weights: Any = (1.0, 1.0, 1.0),
    *,
    x0_deg: Any = None,
    n_starts: int = 4,
    min_singular_value: float | None = None,
    min_sv_output: float | None = None,
    min_sv_input: float | None = None,
    y0: Any = None,
    objective_matrix: Any = None,
    gyro1_deg: Any = (0.0, 0.0, 0.0),
    grid_step_deg: float = 15.0,
    exhaustive: bool = False,
    conditioning: bool = True,
) -> DesignResult:
    """Minimize the transient cost J over the orientation (direct NLP, IPOPT).

    Parameters
    ----------
    theta21_deg : float
        theta^2_1, degrees (fixed for free="theta3"; the start of free="gyro2+gyro3"; ignored for
        free="theta21+theta3", which searches it).
    free : {"theta3", "theta21+theta3", "gyro2+gyro3"}
        Which angles are free. Gyro 1 is always the block reference.
    weights : sequence of 3 float
        a_j of criterion (8).
    x0_deg : array_like, shape (3,), optional
        An extra start for gyro 3 (for instance the neighbour's optimum in a sweep).
    n_starts : int
        Number of best stable points of the deterministic start grid to solve from.
    min_singular_value : float in (0, 1), optional
        Lower bound on the smallest singular values of M and N_in; default 0.3 for
        free="gyro2+gyro3" and off otherwise. ``min_sv_output``/``min_sv_input`` set them apart.
    y0 : array_like (3,), optional
        Minimize y0^T P y0 instead of trace(P).
    objective_matrix : (3, 3) array_like, optional
        Minimize trace(W P) for a symmetric PSD W.
    gyro1_deg : array_like (3,)
        Gyro 1's angles ((180, 0, 0) with weights a_1 = 0 gives the paper-printed convention).
    grid_step_deg : float
        Step of the deterministic start grid over gyro 3's angles.
    conditioning : bool
        False drops every conditioning constraint (to show the degenerate designs they prevent,
        reproduction-notes item 7c); the bounds above must then be left at None.
    exhaustive : bool
        Where the start grid and phase 1 find no stable orientation, also scan a 6 deg grid
        (about 0.6 s a point): finds the thin slivers of the stable set near n13 = 0.

    Notes
    -----
    Start strategy: the ``n_starts`` best stable points of the grid (near-duplicates removed);
    where there are none, phase 1 minimizes the spectral abscissa from the least unstable ones
    (:func:`_phase1_solver`); optima with equal F are one design (the gyro's 180 deg turn about
    its spin axis gives the same F) and are reported once, in the canonical form theta_2 >= 0.

    Returns
    -------
    DesignResult
        ``success`` False (with IPOPT's status or the reason) when no verified optimum exists.

    Raises
    ------
    InvalidParameterError
        Unknown ``free``, NaN angles or starts, a non-positive conditioning bound.
    UncontrollableError
        free="theta3" at a theta21 where rank W < 3.
    """
    choice(free, "free", FREE_SETS)
    w = as_weights(weights).a
    t21 = finite_scalar(theta21_deg, "theta21_deg")
    th1 = finite_array(gyro1_deg, "gyro1_deg", shape=(3,))
    if not isinstance(n_starts, (int, np.integer)) or n_starts < 1:
        raise InvalidParameterError(f"n_starts must be an integer >= 1, got {n_starts!r}")
    extra = None if x0_deg is None else finite_array(x0_deg, "x0_deg", shape=(3,))
    Wj = _objective_matrix(y0, objective_matrix)
    if conditioning:
        b_out, b_in = _conditioning(free, min_singular_value, min_sv_output, min_sv_input)
    elif any(v is not None for v in (min_singular_value, min_sv_output, min_sv_input)):
        raise InvalidParameterError("conditioning=False takes no min_singular_value/min_sv_output/min_sv_input")
    else:
        b_out = b_in = 0.0
    th2 = np.array([t21, 0.0, 90.0])

    if free == "theta3":
        rs = reduced_system(BlockOrientation(tuple(th1), tuple(th2), (0.0, 45.0, 0.0)), w)
        if controllability_rank(rs) < 3:
            raise UncontrollableError(
                f"theta21_deg={t21!r}: rank W = rank[b, Cb, C^2 b] < 3 (theta^2_1 a multiple of 180 deg for the "
                "paper's placement); expected a controllable reduced system (7)"
            )
        return _design_theta3(th1, th2, w, Wj, b_out, b_in, None if extra is None else [extra], n_starts,
                              grid_step_deg, fine=6.0 if exhaustive else None)[0]
    if free == "theta21+theta3":
        return _design_joint(th1, w, Wj, b_out, b_in, n_starts, grid_step_deg)
    return _design_free(th1, th2, w, Wj, b_out, b_in, extra, n_starts, grid_step_deg)


def _with(res: DesignResult, **changes: Any) -> DesignResult:
    from dataclasses import replace

    return replace(res, **changes)


def _design_joint(th1, w, Wj, b_out, b_in, n_starts, grid_step_deg) -> DesignResult:
    """theta21 joins the free set; started from the best points of a coarse (2 deg) sweep."""
    coarse = np.arange(1.0, 360.0, 2.0)
    th2_0 = np.array([coarse[0], 0.0, 90.0])
    prob = _Problem(th1, th2_0, "theta21+theta3", w, Wj, b_out, b_in)
    cands: list[DesignResult] = []
    for blk in [coarse[k : k + SWEEP_BLOCK] for k in range(0, coarse.size, SWEEP_BLOCK)]:
        cands += [d for d in _continuation(blk, w, th1, n_starts, grid_step_deg, 1, b_out, b_in, Wj) if d.success]
    if not cands:
        return _failed(th1, th2_0, prob.free, "no stable orientation found on the coarse theta21 sweep", float("nan"),
                       max(b_out, b_in), w, coarse.size)
    cands.sort(key=lambda d: d.J)
    top = cands[:n_starts]
    starts = [np.concatenate([th1, d.theta2_deg, d.theta3_deg]) for d in top]
    res, _ = _run(prob, starts, float("nan"))
    if not res.success or res.J > top[0].J:
        # the NLP did not improve on the best start, itself a verified feasible point of the joint problem
        res = _with(top[0], free=prob.free, status=top[0].status)
    return _with(res, J_lqr=_lqr_bound(th1, res.theta2_deg, w, Wj), n_starts=coarse.size + len(starts))


def _design_free(th1, th2, w, Wj, b_out, b_in, extra, n_starts, grid_step_deg) -> DesignResult:
    """All six angles of gyros 2 and 3 free, with the conditioning constraints."""
    prob = _Problem(th1, th2, "gyro2+gyro3", w, Wj, b_out, b_in)
    grid, note = _grid_starts(_Problem(th1, th2, "theta3", w, Wj, 0.0, 0.0), n_starts, grid_step_deg)
    starts = [np.concatenate([th1, th2, g[6:]]) for g in grid]
    rng = np.random.default_rng(0)  # seeded perturbations of gyro 2 widen the search, reproducibly
    starts += [np.concatenate([th1, th2 + rng.uniform(-30.0, 30.0, 3), g[6:]]) for g in grid]
    if extra is not None:
        starts.insert(0, np.concatenate([th1, th2, extra]))
    res, _ = _run(prob, starts, float("nan"), note)
    return res


def _continuation(thetas, w, th1, n_starts, grid_step, warm_starts, b_out, b_in, Wj, on_point=None, J_lqrs=None,
                  fine=None):
    """Designs along a contiguous block of theta21, each warm-started from the neighbour's optima.

    Every distinct local optimum of the previous point is continued (a branch); ``warm_starts``
    grid starts are added at each point, and a full grid restart is made where all branches fail.
    """
    out: list[DesignResult | None] = []
    branches: list[np.ndarray] = []
    for k, t in enumerate(thetas):
        th2 = np.array([float(t), 0.0, 90.0])
        rs = reduced_system(BlockOrientation(tuple(th1), tuple(th2), (0.0, 45.0, 0.0)), w)
        if controllability_rank(rs) < 3:
            out.append(None)
            branches = []
        else:
            J_lqr = None if J_lqrs is None else J_lqrs[k]
            if branches:
                prob = _Problem(th1, th2, "theta3", w, Wj, b_out, b_in)
                extra = [np.concatenate([th1, th2, b[6:]]) for b in branches]
                if warm_starts:
                    extra += _grid_starts(prob, warm_starts, grid_step)[0]
                d, branches = _design_theta3(th1, th2, w, Wj, b_out, b_in, extra, n_starts, grid_step, J_lqr,
                                             use_grid=False, fine=fine)
            else:
                d, branches = _design_theta3(th1, th2, w, Wj, b_out, b_in, None, n_starts, grid_step, J_lqr, fine=fine)
            out.append(d)
        if on_point is not None:
            on_point(1)
    return out


def conditioning_tradeoff(bounds: Sequence[float] = (0.5, 0.4, 0.3, 0.2, 0.1, 0.05), weights: Any = (1.0, 1.0, 1.0),
                          theta21_deg: float = 40.0, include_unconstrained: bool = True) -> pd.DataFrame:
    """Free six-angle designs (free="gyro2+gyro3") for a range of conditioning bounds.

    One row per bound (and one without any conditioning constraint): the bound, J, the smallest
    singular values of M and N_in, the angles and the status. Shows how J falls as the block is
    allowed to degenerate (gyros nearly parallel, reproduction-notes item 7c).
    """
    rows = []
    cases: list[tuple[float | None, bool]] = [(float(b), True) for b in bounds]
    if include_unconstrained:
        cases.append((None, False))
    for b, cond in cases:
        d = design(theta21_deg, "gyro2+gyro3", weights, min_singular_value=b, conditioning=cond)
        rows.append(dict(
            min_singular_value=b if cond else 0.0, constrained=cond, J=d.J, sigma_min_output=d.sigma_min_output,
            sigma_min_input=d.sigma_min_input, theta2_1_deg=d.theta2_deg[0], theta2_2_deg=d.theta2_deg[1],
            theta2_3_deg=d.theta2_deg[2], theta3_1_deg=d.theta3_deg[0], theta3_2_deg=d.theta3_deg[1],
            theta3_3_deg=d.theta3_deg[2], success=d.success, status=d.status,
        ))
    return pd.DataFrame(rows)


# ------------------------------------------------------------------------------------------
# sweeps

SWEEP_COLUMNS = [
    "theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "J", "J_lqr", "realizable", "closed_form_gap",
    "success", "status", "eigenvalues", "max_real_eig", "sigma_min_output", "sigma_min_input", "n_starts",
    "n_distinct", "solve_time_s",
]


def _row(t21: float, d: DesignResult | None, status: str | None, realizable: bool, J_lqr: float) -> dict[str, Any]:
    if d is None:
        nan = float("nan")
        return dict(theta21_deg=t21, theta3_1_deg=nan, theta3_2_deg=nan, theta3_3_deg=nan, J=nan, J_lqr=J_lqr,
                    realizable=realizable, closed_form_gap=nan, success=False, status=status, eigenvalues=None,
                    max_real_eig=nan, sigma_min_output=nan, sigma_min_input=nan, n_starts=0, n_distinct=0,
                    solve_time_s=0.0)
    ok = d.success
    return dict(
        theta21_deg=t21, theta3_1_deg=d.theta3_deg[0], theta3_2_deg=d.theta3_deg[1], theta3_3_deg=d.theta3_deg[2],
        J=d.J, J_lqr=d.J_lqr, realizable=realizable, closed_form_gap=d.closed_form_gap, success=ok, status=d.status,
        eigenvalues=tuple(complex(v) for v in d.eigenvalues) if ok else None,
        max_real_eig=float(np.max(d.eigenvalues.real)) if ok else float("nan"),
        sigma_min_output=d.sigma_min_output, sigma_min_input=d.sigma_min_input, n_starts=d.n_starts,
        n_distinct=d.n_distinct, solve_time_s=d.solve_time_s,
    )


def _sweep_chunk(args: tuple, on_point: Callable[[int], Any] | None = None) -> list[dict[str, Any]]:
    """One continuation block of a sweep (top-level, so executors can pickle it)."""
    thetas, w, gyro1, n_starts, grid_step, warm_starts, min_sv, exhaustive = args
    from .paper_route import paper_route

    b_out, b_in = _conditioning("theta3", min_sv, None, None)
    th1 = np.asarray(gyro1, float)
    physical = tuple(gyro1) == (0.0, 0.0, 0.0)
    routes = {}
    J_lqrs = []
    for t in thetas:
        try:
            routes[float(t)] = paper_route(float(t), "physical", w) if physical else None
        except UncontrollableError:
            routes[float(t)] = None
        r = routes[float(t)]
        J_lqrs.append(None if r is None else r.J_lqr)
    designs = _continuation(thetas, w, th1, n_starts, grid_step, warm_starts, b_out, b_in, np.eye(3), on_point, J_lqrs,
                            6.0 if exhaustive else None)
    rows = []
    for t, d in zip(thetas, designs):
        r = routes[float(t)]
        if d is None:
            rows.append(_row(float(t), None, "uncontrollable: rank W < 3 (theta21 multiple of 180 deg)", False, float("nan")))
        else:
            rows.append(_row(float(t), d, None, bool(r is not None and r.realizable), d.J_lqr))
    return rows


#: points per continuation block: the block structure, not the executor, fixes the warm starts,
#: so serial and parallel sweeps give identical rows
SWEEP_BLOCK = 24


def sweep(
    theta21_deg: Any = None,
    free: str = "theta3",
    weights: Any = (1.0, 1.0, 1.0),
    *,
    n_starts: int = 4,
    warm_starts: int = 0,
    grid_step_deg: float = 15.0,
    min_singular_value: float | None = None,
    exhaustive: bool = False,
    executor: Executor | None = None,
    progress: bool | None = None,
) -> pd.DataFrame:
    """Optimal gyro-3 orientation at each theta^2_1 (continuation: warm start from the neighbour).

    The points are cut into contiguous blocks of :data:`SWEEP_BLOCK`; within a block each point
    is warm-started from its neighbour's optimum (plus ``warm_starts`` grid starts), the first
    point of a block from ``n_starts`` grid starts. Blocks are independent, so an executor runs
    them in parallel and the rows are identical to a serial run.

    Parameters
    ----------
    theta21_deg : array_like
        The sweep points, degrees (default ``np.arange(0, 360, 1.0)``).
    free : {"theta3"}
        Only gyro 3 is optimized per point (use :func:`design` for the joint problems).
    weights : sequence of 3 float
    n_starts, warm_starts : int
    grid_step_deg : float
        Step of the deterministic start grid over gyro 3's angles.
    min_singular_value : float, optional
        Conditioning bound (off by default).
    exhaustive : bool
        As in :func:`design` (slow where no stable orientation exists).
    executor : concurrent.futures.Executor, optional
        Any executor (process pool, Dask ``Client.get_executor()``...).
    progress : bool, optional
        tqdm progress bar; default on for more than 50 points.

    Returns
    -------
    pandas.DataFrame
        One row per point, columns :data:`SWEEP_COLUMNS`. Points where rank W < 3 or no stable
        orientation exists have success False and a status saying why (numbers NaN).
    """
    choice(free, "free", ("theta3",))
    t = np.arange(0.0, 360.0, 1.0) if theta21_deg is None else finite_array(theta21_deg, "theta21_deg")
    t = np.atleast_1d(t)
    if t.ndim != 1 or t.size == 0:
        raise InvalidParameterError(f"theta21_deg must be a non-empty 1-D array, got shape {t.shape}")
    w = as_weights(weights).a
    for name, v in (("n_starts", n_starts), ("warm_starts", warm_starts)):
        if not isinstance(v, (int, np.integer)) or v < (1 if name == "n_starts" else 0):
            raise InvalidParameterError(f"{name} must be an integer >= {1 if name == 'n_starts' else 0}, got {v!r}")
    show = (t.size > 50) if progress is None else bool(progress)
    blocks = [t[k : k + SWEEP_BLOCK] for k in range(0, t.size, SWEEP_BLOCK)]
    args = [(b, w, (0.0, 0.0, 0.0), n_starts, grid_step_deg, warm_starts, min_singular_value, bool(exhaustive))
            for b in blocks]
    bar = None
    if show:
        from tqdm.auto import tqdm

        bar = tqdm(total=t.size, desc="sweep theta21")
    rows: list[dict[str, Any]] = []
    try:
        if executor is None:
            for a in args:
                rows.extend(_sweep_chunk(a, bar.update if bar is not None else None))
        else:
            futures = [executor.submit(_sweep_chunk, a) for a in args]
            for f, a in zip(futures, args):
                rows.extend(f.result())
                if bar is not None:
                    bar.update(len(a[0]))
    finally:
        if bar is not None:
            bar.close()
    return pd.DataFrame(rows, columns=SWEEP_COLUMNS)
