"""Benchmark of the direct NLP (CasADi + IPOPT) against a scipy-only baseline.

The baseline minimizes the same J = trace(P) (``scipy.linalg.solve_continuous_lyapunov``) over
gyro 3's angles with ``scipy.optimize.minimize`` (BFGS, finite-difference gradients), from the
same starts, rejecting unstable points with a large penalty. Both are timed in this run.
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize

from ..direct_design import SOLVER_KIND, SWEEP_BLOCK, DesignProblem, design, sweep
from ..direct_design.solve import run
from ..direct_design.starts import grid_starts
from ..errors import GyroblockError
from ..model import linearized_F


def _scipy_J(th3_deg: np.ndarray, t21: float) -> float:
    try:
        F = linearized_F(t21, th3_deg)
    except GyroblockError:  # singular M
        return 1e12
    if np.max(np.linalg.eigvals(F).real) >= 0:
        return 1e12
    Q = np.eye(3) + F.T @ F
    return float(np.trace(sla.solve_continuous_lyapunov(F.T, -Q)))


def _scipy_point(t21: float, starts: list[np.ndarray]) -> float:
    best = np.inf
    for s in starts:
        r = minimize(_scipy_J, s[6:], args=(t21,), method="BFGS", options={"gtol": 1e-8, "maxiter": 500})
        if r.fun < 1e11:
            best = min(best, float(r.fun))
    return best


def main(points: np.ndarray | None = None) -> float:
    points = np.arange(5.0, 360.0, 10.0) if points is None else points
    w = (1.0, 1.0, 1.0)
    design(40.0)  # build the solver once, outside the timings
    print(f"NLP functions: {SOLVER_KIND[('theta3', False)]}")
    t_nlp, t_sp, J_nlp, J_sp = [], [], [], []
    for t in points:
        prob = DesignProblem(np.zeros(3), np.array([t, 0.0, 90.0]), "theta3", w, np.eye(3))
        starts, _ = grid_starts(prob, 4, 15.0)
        if not starts:
            continue
        t0 = time.perf_counter()
        res, _ = run(prob, starts, float("nan"))
        t_nlp.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        J_sp.append(_scipy_point(float(t), starts))
        t_sp.append(time.perf_counter() - t0)
        J_nlp.append(res.J if res.success else np.inf)
    J_nlp, J_sp = np.array(J_nlp), np.array(J_sp)
    tol = 1e-9 * np.abs(J_sp)
    nlp_better = int(np.sum(J_nlp < J_sp - tol))
    sp_better = int(np.sum(J_sp < J_nlp - tol))
    med_nlp, med_sp = np.median(t_nlp), np.median(t_sp)
    print(f"points with stable starts: {len(t_nlp)} (same 4 grid starts for both)")
    print(f"median per point: casadi/ipopt {1e3 * med_nlp:.2f} ms, scipy BFGS {1e3 * med_sp:.2f} ms")
    print(f"lower J found: ipopt at {nlp_better} points, scipy at {sp_better}, equal at {len(t_nlp) - nlp_better - sp_better}")
    # warm-started continuation and the full 1 deg sweep
    t0 = time.perf_counter()
    tab = sweep(np.arange(0.0, 360.0, 1.0), progress=False)
    t_sweep = time.perf_counter() - t0
    # warm-started points: not the first of a continuation block (those start from the grid)
    not_first = np.arange(len(tab)) % SWEEP_BLOCK != 0
    warm = tab[tab.success & not_first]
    print(f"warm-started sweep point (IPOPT time): median {1e3 * warm.solve_time_s.median():.2f} ms over {len(warm)} points")
    print(f"full 1 deg sweep, serial: {t_sweep:.2f} s for 360 points, {int(tab.success.sum())} succeeded")
    t0 = time.perf_counter()
    with ProcessPoolExecutor(2) as ex:
        tab2 = sweep(np.arange(0.0, 360.0, 1.0), progress=False, executor=ex)
    t_par = time.perf_counter() - t0
    same = bool((tab2.J.fillna(-1) == tab.J.fillna(-1)).all())
    print(f"full 1 deg sweep, 2 processes (pool start-up included): {t_par:.2f} s, rows identical to serial: {same}")
    speedup = med_sp / med_nlp
    print(f"design speedup: {speedup:.1f}x")
    return speedup


if __name__ == "__main__":
    main()
