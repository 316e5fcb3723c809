"""Benchmark: the onboard-estimator comparison and the noise-aware design, and the issue's goals.

* ``compare_estimators`` runs per second under the reference budget (every family, the default
  tunings: 17 estimator rows per run), against :func:`gyroblock.monte_carlo`'s runs per second of
  the same block and budget measured in the same process (one estimator per run): the ratio says
  what the 15 extra estimators cost on top of the shared simulation.
* The noise-aware design (``design_transient_noise``, noise weight 1e-3, 2 starts) against the
  transient-only design from the same starts (noise weight 0, same code path) and against
  ``gb.design(40)``, timed in this run.
* The goals at theta21 = 40 deg under the reference budget, on the J-optimal block and on the
  Kalman-optimal one (:func:`gyroblock.direct_design.noise_criterion.design_kalman` with the static
  term): met or not, with the numbers.

The last line is ``estimation: N.N runs/s``.
"""

from __future__ import annotations

import time

from ..direct_design import DesignOptions, design
from ..direct_design.noise_criterion import design_kalman, design_transient_noise
from ..error_budget import ErrorBudget
from ..estimation import Kalman
from ..robustness import compare_estimators, goals, monte_carlo
from ..robustness.noise_design import paper_problem

RUNS = 20


def _timed(f, *a, **kw):
    t = time.perf_counter()
    out = f(*a, **kw)
    return out, time.perf_counter() - t


def _goal_lines(name: str, df) -> list[str]:
    g = goals(df)
    head = (f"{name}: classic total error p95 {g['classic_total_error_p95_pct']:.3g} %, gyros settle in "
            f"{1e3 * g['gyro_settling_time_s']:.1f} ms")
    out = [head]
    for key, what in (("accurate", "settle <= gyros, error <= classic/10"), ("fast", "settle <= gyros/3, error < classic")):
        r = g[key]
        best = "none" if r.get("best") is None else \
            f"{r['best']} ({r['total_error_p95_pct']:.3g} %, {1e3 * r['settling_time_s']:.1f} ms)"
        out.append(f"  goal {key} ({what}): {'MET' if r['met'] else 'not met'}; best: {best}")
    return out


def main() -> dict:
    b = ErrorBudget.reference()
    d = design(40.0)
    kw = {"orientation": d.orientation, "budget": b, "seed": 0}
    compare_estimators(runs=1, **kw)  # build (and load the compiled) CasADi functions
    monte_carlo(orientation=d.orientation, budget=b, runs=1)
    df, t_cmp = _timed(compare_estimators, runs=RUNS, **kw)
    _, t_mc = _timed(monte_carlo, orientation=d.orientation, budget=b, runs=RUNS)
    r_cmp, r_mc = RUNS / t_cmp, RUNS / t_mc
    print(f"compare_estimators, {len(df)} estimator rows per run, reference budget: {r_cmp:6.2f} runs/s")
    print(f"monte_carlo (one estimator), same block and budget       : {r_mc:6.2f} runs/s")
    print(f"cost of the whole comparison per run against one Monte Carlo run: {r_mc / r_cmp:.1f}x")

    prob = paper_problem(40.0)
    opt = DesignOptions(n_starts=2)
    design_transient_noise(prob, opt, 0.0, b)  # build the solvers
    design_transient_noise(prob, opt, 1e-3, b)
    _, t_d = _timed(design, 40.0)
    _, t0 = _timed(design_transient_noise, prob, opt, 0.0, b)
    dn, t1 = _timed(design_transient_noise, prob, opt, 1e-3, b)
    print(f"transient-only design gb.design(40)          : {t_d:6.3f} s")
    print(f"transient+noise NLP, noise_weight 0 (same starts): {t0:6.3f} s")
    print(f"transient+noise NLP, noise_weight 1e-3       : {t1:6.3f} s (J {dn.J:.4g})")
    print(f"noise-aware design against the transient-only design: {t1 / t_d:.1f}x (same NLP, weight 0: {t1 / t0:.1f}x)")

    kd = design_kalman(prob, DesignOptions(n_starts=2), b, Kalman(q=1e-6), include_static=True)
    dk = compare_estimators(orientation=kd.orientation, budget=b, runs=RUNS, seed=0)
    def angles(th):
        return "(" + ", ".join(f"{float(v):.2f}" for v in th) + ") deg"

    lines = _goal_lines(f"J-optimal gyro 3 {angles(d.theta3_deg)}", df)
    lines += _goal_lines(f"Kalman-optimal gyro 3 {angles(kd.orientation.theta3_deg)}", dk)
    for line in lines:
        print(line)
    print(f"estimation: {r_cmp:.1f} runs/s")
    return {"runs_per_s": r_cmp, "monte_carlo_runs_per_s": r_mc, "design_ratio": t1 / t_d,
            "goals_J_optimal": goals(df), "goals_kalman_optimal": goals(dk)}


if __name__ == "__main__":
    main()
