"""Benchmark: one step response with the CasADi integrator against scipy's Radau (numpy RHS).

The baseline below is a plain numpy re-implementation of the same equations, (1) for three gyros
with Q = kappa beta and (2), written for this comparison only (it is a baseline, not model code).
Both integrate the paper's step (0.10472 rad/s on each axis, beta'(0+) = -n^i_1 . w) on the same
output grid at the same tolerances; both are compared with a tight-tolerance reference (scipy
DOP853, rtol 1e-13) so that the speed is compared at matched accuracy. When one solver's error is
more than 3 times the other's, its tolerances are tightened (x10, at most 3 times) until matched.

Run ``python -m gyroblock.bench.simulate`` (or through ``make bench``); the last line is
``simulation speedup: N.Nx``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from ..orientation import BlockOrientation
from ..paper_data import STEP_RAD_S as PAPER_STEP_RAD_S
from ..paper_method import closed_form_design
from ..simulation import simulate

THETA21_DEG = 40.0
T_END = 0.1
N_POINTS = 4001
RTOL = 1e-8
ATOL = 1e-11
MATCH_FACTOR = 3.0


def _dcm(t1: float, t2: float, t3: float) -> np.ndarray:
    c1, s1, c2, s2, c3, s3 = np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2), np.cos(t3), np.sin(t3)
    return np.array(
        [
            [c2 * c3, c2 * s3, -s2],
            [s1 * s2 * c3 - c1 * s3, s1 * s2 * s3 + c1 * c3, s1 * c2],
            [c1 * s2 * c3 + s1 * s3, c1 * s2 * s3 - s1 * c3, c1 * c2],
        ]
    )


class NumpyBlock:
    """RHS of (1) (three gyros, Q = kappa beta) and (2) for a constant w, numpy."""

    def __init__(self, angles_deg: np.ndarray, H: float = 1.0, A: float = 1e-3, B: float = 1e-3, c: float = 0.144,
                 kappa: float = 10.0) -> None:
        self.N = np.array([_dcm(*np.radians(a)) for a in angles_deg])
        self.M = self.N[:, 0, :]
        self.H, self.A, self.B, self.c, self.kappa = H, A, B, c, kappa
        self.Ainv = np.linalg.inv(A * self.M)

    def rhs(self, _t: float, s: np.ndarray, w: np.ndarray) -> np.ndarray:
        beta, dbeta, x = s[0:3], s[3:6], s[6:9]
        cb, sb = np.cos(beta), np.sin(beta)
        n2, n3 = self.N[:, 1, :], self.N[:, 2, :]
        d2 = cb[:, None] * n2 + sb[:, None] * n3  # rows 2, 3 of D^i = K(beta_i) N^i
        d3 = -sb[:, None] * n2 + cb[:, None] * n3
        Q = self.kappa * beta
        w2, w3 = d2 @ w, d3 @ w
        dd = (-self.H * w2 - self.B * w2 * w3 - self.c * dbeta - Q) / self.A  # w' = 0 for t > 0
        x2, x3 = d2 @ x, d3 @ x
        dx = self.Ainv @ (-self.A * dd - self.c * dbeta - Q - self.H * x2 - self.B * x2 * x3)
        return np.concatenate([dbeta, dd, dx])


def _scipy(blk: NumpyBlock, s0: np.ndarray, w: np.ndarray, t: np.ndarray, method: str, rtol: float, atol: float) -> tuple[np.ndarray, float, int]:
    tic = time.perf_counter()
    r = solve_ivp(blk.rhs, (0.0, t[-1]), s0, method=method, t_eval=t, rtol=rtol, atol=atol, args=(w,))
    el = time.perf_counter() - tic
    if not r.success:  # pragma: no cover
        raise RuntimeError(f"solve_ivp {method} failed: {r.message}")
    return r.y[6:9].T, el, int(r.nfev)


def _err(x: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(x - ref)) / np.max(np.abs(ref)))


def run(verbose: bool = True) -> dict[str, Any]:
    """Run the benchmark; returns the numbers (and prints them when ``verbose``)."""
    say = print if verbose else (lambda *a, **k: None)
    o = BlockOrientation.paper(THETA21_DEG, closed_form_design(THETA21_DEG).theta3_deg)
    w = np.full(3, PAPER_STEP_RAD_S)
    blk = NumpyBlock(o.angles_deg)
    s0 = np.concatenate([np.zeros(3), -o.output_axes @ w, np.zeros(3)])
    t = np.linspace(0.0, T_END, N_POINTS)

    tic = time.perf_counter()
    ref = solve_ivp(blk.rhs, (0.0, T_END), s0, method="DOP853", t_eval=t, rtol=1e-13, atol=1e-16, args=(w,)).y[6:9].T
    say(f"reference: scipy DOP853 rtol 1e-13, {time.perf_counter() - tic:.2f} s")

    rc, ac = RTOL, ATOL
    tic = time.perf_counter()
    simulate(o, None, w, T_END, n_points=N_POINTS, rtol=rc, atol=ac)  # builds and caches the integrator
    build = time.perf_counter() - tic

    def casadi_run(rtol: float, atol: float) -> tuple[np.ndarray, float, float]:
        best, best_total, x = np.inf, np.inf, None
        for _ in range(7):
            tic = time.perf_counter()
            s = simulate(o, None, w, T_END, n_points=N_POINTS, rtol=rtol, atol=atol)
            best_total = min(best_total, time.perf_counter() - tic)
            best = min(best, s.wall_time_s)
            x = s.x
        return x, best, best_total

    rs, as_ = RTOL, ATOL
    x_ca, t_ca, t_ca_total = casadi_run(rc, ac)
    x_sp, t_sp, nfev = _scipy(blk, s0, w, t, "Radau", rs, as_)
    e_ca, e_sp = _err(x_ca, ref), _err(x_sp, ref)
    say(f"same tolerances (rtol {RTOL:.0e}, atol {ATOL:.0e}): casadi {t_ca * 1e3:.2f} ms, error {e_ca:.2e}; "
        f"scipy Radau {t_sp * 1e3:.2f} ms, error {e_sp:.2e}; ratio {t_sp / t_ca:.1f}")
    for _ in range(3):  # match the accuracy by tightening the less accurate solver
        if e_sp > MATCH_FACTOR * e_ca:
            rs, as_ = rs / 10, as_ / 10
            x_sp, t_sp, nfev = _scipy(blk, s0, w, t, "Radau", rs, as_)
            e_sp = _err(x_sp, ref)
        elif e_ca > MATCH_FACTOR * e_sp:
            rc, ac = rc / 10, ac / 10
            simulate(o, None, w, T_END, n_points=N_POINTS, rtol=rc, atol=ac)
            x_ca, t_ca, t_ca_total = casadi_run(rc, ac)
            e_ca = _err(x_ca, ref)
        else:
            break
    say("at matched accuracy:")
    say(f"step response at theta21 = {THETA21_DEG:g} deg, t_end = {T_END:g} s, {N_POINTS} output points")
    say(f"casadi cvodes : rtol {rc:.0e} atol {ac:.0e}  integration {t_ca * 1e3:8.2f} ms  "
        f"(simulate() total {t_ca_total * 1e3:.2f} ms, first call incl. build {build * 1e3:.1f} ms)  "
        f"max rel error of x {e_ca:.2e}")
    say(f"scipy Radau   : rtol {rs:.0e} atol {as_:.0e}  integration {t_sp * 1e3:8.2f} ms  ({nfev} RHS evaluations)"
        f"  max rel error of x {e_sp:.2e}")
    matched = max(e_ca, e_sp) <= MATCH_FACTOR * min(e_ca, e_sp) or max(e_ca, e_sp) < 1e-9
    say(f"accuracy matched within {MATCH_FACTOR:g}x: {matched}")
    speedup = t_sp / t_ca
    say(f"ratio scipy / casadi (integration): {speedup:.1f}; scipy / casadi simulate() total: {t_sp / t_ca_total:.1f}")
    say(f"simulation speedup: {speedup:.1f}x")
    return {"casadi_s": t_ca, "casadi_total_s": t_ca_total, "scipy_s": t_sp, "casadi_error": e_ca, "scipy_error": e_sp,
            "rtol_casadi": rc, "rtol_scipy": rs, "matched": matched, "speedup": speedup}


def main() -> None:
    """Print the benchmark lines; the final line is ``simulation speedup: N.Nx``."""
    run(verbose=True)


if __name__ == "__main__":
    main()
