"""Benchmark of the direct design against a scipy-only baseline, measured in the same run.

The baseline minimizes the same J = trace(P) (``scipy.linalg.solve_continuous_lyapunov``) over
gyro 3's angles with ``scipy.optimize.minimize`` (BFGS, finite-difference gradients), from the
same four grid starts as :func:`gyroblock.design`, rejecting unstable points with a large
penalty. Printed ratios:

* ``design speedup``: the baseline's median time per point over the IPOPT solves from the same
  starts (:func:`gyroblock.direct_design.solve.solve_starts`);
* ``sweep speedup``: the baseline's time per point times 360 over the serial 1 deg sweep
  (:func:`gyroblock.sweep`), whose rows are checked against independent cold single-point designs
  at every 10th point (equal J within 1e-10 relative, or lower);
* ``joint design: N x single point``: ``gb.design(free="theta21+theta3")`` over one cold
  single-point design;
* ``fine sweep: N.N ms/point (0.1 deg) vs M.M ms/point (1 deg)``: both sweeps from an empty
  lattice memory, and the check that every point of the 0.1 deg grid gets one answer: the row of
  the 0.1 deg sweep, the row of the 1 deg sweep (where it has the point) and ``gb.design(t)``
  agree in success and J (1e-9 relative; 1e-6 where J >= 1e3).
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize

from ..direct_design import SOLVER_KIND, DesignProblem, design, search, sweep
from ..direct_design.solve import solve_starts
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


def _median_time(fn, n: int) -> float:
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def main(points: np.ndarray | None = None) -> dict[str, float]:
    points = np.arange(5.0, 360.0, 10.0) if points is None else points
    w = (1.0, 1.0, 1.0)
    design(40.0)  # build the solvers once, outside the timings
    sweep(np.array([40.0, 41.0]), progress=False)
    print(f"NLP functions: IPOPT {SOLVER_KIND[('theta3', False)]}, sqpmethod {SOLVER_KIND.get(('sqp:theta3', False))}")
    t_nlp, t_sp, J_nlp, J_sp = [], [], [], []
    for t in points:
        prob = DesignProblem(np.zeros(3), np.array([t, 0.0, 90.0]), "theta3", w, np.eye(3))
        starts, _ = grid_starts(prob, 4, 15.0)
        if not starts:
            continue
        t0 = time.perf_counter()
        optima, _, _ = solve_starts(prob, starts)
        t_nlp.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        J_sp.append(_scipy_point(float(t), starts))
        t_sp.append(time.perf_counter() - t0)
        J_nlp.append(optima[0].J if optima else np.inf)
    J_nlp, J_sp = np.array(J_nlp), np.array(J_sp)
    tol = 1e-9 * np.abs(J_sp)
    nlp_better = int(np.sum(J_nlp < J_sp - tol))
    sp_better = int(np.sum(J_sp < J_nlp - tol))
    med_nlp, med_sp = float(np.median(t_nlp)), float(np.median(t_sp))
    print(f"points with stable grid starts: {len(t_nlp)} (the same 4 grid starts for both)")
    print(f"median per point: casadi/ipopt {1e3 * med_nlp:.2f} ms, scipy BFGS {1e3 * med_sp:.2f} ms")
    print(f"lower J found: ipopt at {nlp_better} points, scipy at {sp_better}, "
          f"equal at {len(t_nlp) - nlp_better - sp_better}")
    # the serial 1 deg sweep
    grid = np.arange(0.0, 360.0, 1.0)
    t0 = time.perf_counter()
    tab = sweep(grid, progress=False)
    t_sweep = time.perf_counter() - t0
    print(f"full 1 deg sweep, serial: {t_sweep:.3f} s for 360 points, {int(tab.success.sum())} succeeded "
          f"({int(tab.ill_conditioned.sum())} ill-conditioned), {int(tab.branch.max()) + 1} branches")
    # its rows against independent cold single-point designs (no continuation, no mirror)
    check = [k for k in range(0, 360, 10) if tab.success[k]]
    agree = 0
    for k in check:
        d = design(float(grid[k]))
        agree += bool(d.success and tab.J[k] <= d.J * (1 + 1e-10))
    print(f"sweep rows checked against cold single-point designs: {agree}/{len(check)} with J equal "
          "(1e-10 relative) or lower")
    t0 = time.perf_counter()
    with ProcessPoolExecutor(2) as ex:
        tab2 = sweep(grid, progress=False, executor=ex)
    t_par = time.perf_counter() - t0
    cols = ["theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "J", "branch"]
    same = bool((tab2[cols].fillna(-1) == tab[cols].fillna(-1)).all().all())
    print(f"full 1 deg sweep, 2 processes (pool start-up included): {t_par:.3f} s, rows identical to serial: {same}")
    # the joint design against one cold single-point design
    def cold_single() -> None:  # a fresh search: no remembered lattice design helps it
        search.clear_memo()
        design(40.0)

    t_single = _median_time(cold_single, 5)
    search.clear_memo()
    t0 = time.perf_counter()
    joint = design(free="theta21+theta3", progress=False)
    t_joint = time.perf_counter() - t0
    print(f"joint design: theta21 = {joint.theta21_deg:.4f} deg, J = {joint.J:.9g} (best sweep row "
          f"{tab.J.min():.9g}), {t_joint:.3f} s; one cold single-point design {1e3 * t_single:.2f} ms")
    fine = fine_sweep_check()
    out = {
        "fine ms/point": fine[0], "coarse ms/point": fine[1],
        "design speedup": med_sp / med_nlp,
        "sweep speedup": med_sp * 360.0 / t_sweep,
        "joint ratio": t_joint / t_single,
    }
    print(f"design speedup: {out['design speedup']:.1f}x")
    print(f"sweep speedup: {out['sweep speedup']:.1f}x")
    print(f"joint design: {out['joint ratio']:.1f} x single point")
    return out


def _agree(a_ok: bool, a_J: float, b_ok: bool, b_J: float) -> bool:
    if a_ok != b_ok:
        return False
    return not a_ok or abs(a_J - b_J) <= (1e-9 if a_J < 1e3 else 1e-6) * abs(a_J)


def fine_sweep_check(step: float = 0.1) -> tuple[float, float]:
    """The 0.1 deg and 1 deg sweeps timed from an empty lattice memory; every 0.1 deg point's answer compared."""
    coarse = np.arange(0.0, 360.0, 1.0)
    fine = np.arange(round(360.0 / step)) * step
    t1s = []
    for _ in range(3):  # the median of three (a 1 deg sweep takes a few seconds: noise matters)
        search.clear_memo()
        t0 = time.perf_counter()
        tab1 = sweep(coarse, progress=False)
        t1s.append((time.perf_counter() - t0) / coarse.size)
    t1 = float(np.median(t1s))
    search.clear_memo()
    t0 = time.perf_counter()
    tab01 = sweep(fine, progress=False)
    t01 = (time.perf_counter() - t0) / fine.size
    rows1 = {float(r.theta21_deg): (bool(r.success), float(r.J)) for r in tab1.itertuples()}
    n_sweeps = n_design = 0
    disagree = []
    for r in tab01.itertuples():
        t = float(r.theta21_deg)
        if t in rows1:
            n_sweeps += 1
            if not _agree(*rows1[t], bool(r.success), float(r.J)):
                disagree.append(f"{t:g} (1 deg sweep)")
        if t in (0.0, 180.0):
            continue  # rank W < 3: design() raises UncontrollableError, the rows say so
        d = design(t)
        n_design += 1
        if not _agree(d.success, d.J, bool(r.success), float(r.J)):
            disagree.append(f"{t:g} (design)")
    print(f"fine sweep: {1e3 * t01:.1f} ms/point ({step:g} deg) vs {1e3 * t1:.1f} ms/point (1 deg); "
          f"{int(tab01.success.sum())}/{fine.size} rows with a design ({int(tab01.mountable.sum())} mountable)")
    print(f"one answer per block: {n_sweeps} points of both sweeps and {n_design} designs compared with the "
          f"{step:g} deg rows, {len(disagree)} disagree" + (f": {', '.join(disagree[:10])}" if disagree else ""))
    return 1e3 * t01, 1e3 * t1


if __name__ == "__main__":
    main()
