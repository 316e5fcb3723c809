"""Solving the design NLP from a list of starts, verifying every optimum independently.

Every IPOPT result is checked again in numpy before it counts (:func:`verify`): M non-singular,
F Hurwitz, conditioning bounds met, J recomputed with :func:`gyroblock.model.cost_matrix`. Optima
with equal F are one design (a gyro turned 180 deg about its spin axis gives the same F) and
are reported once, in the canonical form of :func:`~gyroblock.direct_design.result.canonical_gyro`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..matrix_equations import solve_care
from ..model import SINGULAR_M_TOL, controllability_rank, cost_matrix, linearized_F_function, reduced_system
from ..solver_options import solve, succeeded
from .nlp import solver
from .problem import DesignProblem
from .result import DesignResult, canonical_gyro, failed_result

__all__ = ["Optimum", "lqr_bound", "run", "solve_one", "solve_starts", "verify"]

#: (J, the nine angles in degrees, IPOPT status, verification info)
Optimum = tuple[float, np.ndarray, str, dict[str, Any]]


def solve_one(problem: DesignProblem, x0_deg: np.ndarray) -> tuple[np.ndarray, float, str, int]:
    """One IPOPT solve from the 9 angles ``x0_deg`` (the fixed ones are taken from ``problem``).

    Returns
    -------
    angles : (9,) ndarray
        degrees.
    f : float
        NLP objective (NaN if CasADi raised).
    status : str
        IPOPT return status, or the CasADi error.
    iterations : int
    """
    idx = list(problem.free_index)
    start = problem.given()
    start[idx] = np.asarray(x0_deg, float)[idx]
    S = solver(problem.free, problem.conditioning)
    lbg = np.zeros(6) if problem.conditioning else np.zeros(0)
    if problem.conditioning:
        lbg[:3] = 0.0 if problem.min_sv_output > 0 else -np.inf
        lbg[3:] = 0.0 if problem.min_sv_input > 0 else -np.inf
    try:
        sol, status, iterations = solve(S, x0=np.radians(start[idx]), p=problem.nlp_parameters(start), lbg=lbg,
                                        ubg=np.inf)
        out = start.copy()
        out[idx] = np.degrees(sol["x"].full().ravel())
        return out, float(sol["f"]), status, iterations
    except RuntimeError as exc:  # CasADi raises on evaluation errors it cannot recover from
        return start, float("nan"), f"casadi error: {str(exc).splitlines()[0][:120]}", 0


def verify(problem: DesignProblem, x_deg: np.ndarray) -> tuple[bool, str, dict[str, Any]]:
    """Check an IPOPT result independently: M non-singular, F Hurwitz, bounds met; J in numpy.

    Returns
    -------
    ok : bool
    why : str
        The failed check ("" when ok).
    info : dict
        sigma_min_output, sigma_min_input, and (as far as computed) F, eigenvalues, P, J.
    """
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
    P = cost_matrix(F, problem.weights)
    info.update(P=P, J=float(np.sum(problem.objective * P)))
    tol = 1e-6
    if problem.min_sv_output > 0 and info["sigma_min_output"] < problem.min_sv_output - tol:
        return False, f"conditioning bound violated (sigma_min(M) = {info['sigma_min_output']:.4g})", info
    if problem.min_sv_input > 0 and info["sigma_min_input"] < problem.min_sv_input - tol:
        return False, f"conditioning bound violated (sigma_min(N_in) = {info['sigma_min_input']:.4g})", info
    return True, "", info


def solve_starts(problem: DesignProblem, starts: list[np.ndarray]) -> tuple[list[Optimum], list[str], int]:
    """Solve from every start; the verified optima, distinct in F, best first; statuses; iterations."""
    optima: list[Optimum] = []
    statuses: list[str] = []
    iters_total = 0
    for x0 in starts:
        x, _, status, iters = solve_one(problem, x0)
        iters_total += iters
        if not succeeded(status):
            statuses.append(status)
            continue
        ok, why, info = verify(problem, x)
        if not ok:
            statuses.append(f"{status}; rejected: {why}")
            continue
        statuses.append(status)
        scale = 1e-6 * max(1.0, np.abs(info["F"]).max())
        same = [k for k, o in enumerate(optima) if np.abs(o[3]["F"] - info["F"]).max() < scale]
        if same:
            k = same[0]
            if info["J"] < optima[k][0]:
                optima[k] = (info["J"], x, status, info)
        else:
            optima.append((info["J"], x, status, info))
    optima.sort(key=lambda o: o[0])
    return optima, statuses, iters_total


def _result(problem: DesignProblem, optimum: Optimum, n_starts: int, n_distinct: int, iterations: int, dt: float,
            J_lqr: float) -> DesignResult:
    J, x, status, info = optimum
    th1, th2, th3 = x[:3], x[3:6].copy(), x[6:]
    if problem.free == "gyro2+gyro3":
        th2 = canonical_gyro(th2)
    else:
        th2[0] = th2[0] % 360.0
    return DesignResult(
        theta21_deg=float(th2[0]), theta3_deg=canonical_gyro(th3), theta2_deg=th2, theta1_deg=th1.copy(),
        free=problem.free, J=J, P=info["P"], F=info["F"], eigenvalues=info["eigenvalues"], J_lqr=J_lqr, success=True,
        status=status, sigma_min_output=info["sigma_min_output"], sigma_min_input=info["sigma_min_input"],
        min_singular_value=problem.bound, weights=problem.weights, n_starts=n_starts, n_distinct=n_distinct,
        iterations=iterations, solve_time_s=dt,
    )


def run(problem: DesignProblem, starts: list[np.ndarray], J_lqr: float, note: str = ""
        ) -> tuple[DesignResult, list[np.ndarray]]:
    """Solve from the starts: the best verified optimum (or a failed result) and every optimum's angles."""
    t0 = time.perf_counter()
    optima, statuses, iters = solve_starts(problem, starts)
    dt = time.perf_counter() - t0
    if not optima:
        why = "; ".join(dict.fromkeys(statuses)) if statuses else "no start"
        if not starts:
            why = "no stable orientation found" + (f" ({note})" if note else "")
        return failed_result(problem, why, J_lqr, len(starts)), []
    return _result(problem, optima[0], len(starts), len(optima), iters, dt, J_lqr), [o[1] for o in optima]


def lqr_bound(problem: DesignProblem) -> float:
    """trace(W A) of the stabilizing Riccati solution of the reduced problem (7) (NaN if undefined).

    No orientation of gyro 3 does better: with n^3_13 != 0 the third line of (7) is some linear
    feedback U = k.y, so J(theta^3) >= the LQR optimum for every initial condition.
    """
    rs = reduced_system(problem.base_orientation(), problem.weights)
    if controllability_rank(rs) < 3 or rs.R <= 0:
        return float("nan")
    A = solve_care(rs.C, rs.b, rs.Q, rs.R, rs.N)
    return float(np.sum(problem.objective * A))
