"""Benchmark: Monte Carlo throughput (runs per second) on 1 worker and on a pool of 2.

The same Monte Carlo (J-optimal block at 40 deg, misalignment 2 arcmin, spread 1 %, sensor noise,
sampled onboard algorithm at 2 kHz) runs serially (``executor=None``) and on a
ProcessPoolExecutor(2); both give identical rows (checked). The pool is started and warmed up
(CasADi functions built in each worker) before timing. The last line is
``monte carlo scaling: N.Nx``.
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from ..direct_design import design
from ..error_budget import ErrorBudget
from ..execution import RunOptions
from ..robustness import monte_carlo

RUNS = 240


def _kw() -> dict:
    d = design(40.0)
    budget = ErrorBudget(misalignment_arcmin=2.0, param_spread=0.01, noise={"beta_rad": 1e-6, "Q": 1e-6}, rate_hz=2000.0)
    return dict(theta21_deg=40.0, theta3_deg=d.theta3_deg, budget=budget, seed=0)


def main() -> dict:
    kw = _kw()
    monte_carlo(runs=2, **kw)  # build the CasADi functions in this process
    t = time.perf_counter()
    serial = monte_carlo(runs=RUNS, **kw)
    t1 = time.perf_counter() - t
    with ProcessPoolExecutor(2) as ex:
        warm = {k: v for k, v in kw.items() if k != "seed"}
        monte_carlo(runs=4, options=RunOptions(executor=ex, chunk_size=1), **warm)  # warm up both workers
        t = time.perf_counter()
        par = monte_carlo(runs=RUNS, executor=ex, **kw)
        t2 = time.perf_counter() - t
    cols = [c for c in serial.columns if c != "wall_time_s"]
    same = serial[cols].equals(par[cols])
    r1, r2 = RUNS / t1, RUNS / t2
    print(f"monte carlo {RUNS} runs (2 kHz sampled, noise, misalignment, spread): identical rows: {same}")
    print(f"1 worker : {r1:8.1f} runs/s ({t1:.2f} s)")
    print(f"2 workers: {r2:8.1f} runs/s ({t2:.2f} s)")
    print(f"monte carlo scaling: {r2 / r1:.1f}x")
    return {"runs_per_s_1": r1, "runs_per_s_2": r2, "scaling": r2 / r1, "identical": bool(same),
            "max_wall_s": float(np.max(serial["wall_time_s"]))}


if __name__ == "__main__":
    main()
