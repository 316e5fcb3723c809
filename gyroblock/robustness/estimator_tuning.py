"""Continuous tuning of an onboard estimator, on a fixed set of Monte Carlo runs.

An estimator family with a tuning (the filter's cutoff, the Kalman filters' q) trades settling time
against the p95 total error (:mod:`gyroblock.robustness.estimator_comparison`). A coarse grid of
tunings (q steps of 100x) misses the best one; here the tuning is a continuous variable:

* :class:`RunSet` draws ``runs`` runs of the experiment once (the true blocks, their samples with and
  without noise: :func:`~gyroblock.robustness.estimator_comparison.run_measurements`) and evaluates
  any estimator on them (:meth:`RunSet.evaluate`: the row of
  :func:`~gyroblock.robustness.estimator_comparison.compare_estimators`, the same definitions): every
  tuning is judged on the same runs (common random numbers), so the objective is a deterministic
  function of the tuning;
* :func:`tune` minimizes the p95 total error over ``u = log10(tuning)`` within the family's
  ``tuning_bounds`` (``scipy.optimize.minimize_scalar``, bounded Brent) and, given a settling target
  T, returns the tuning of least error among those that settle within T: with the error unimodal in
  u and the settling time decreasing in u, that is the optimum ``u_e`` if it settles within T, else
  the slowest tuning that does: the first crossing of ``settling(u) = T`` above ``u_e``, bracketed by
  a scan of :data:`SCAN_STEP` decades (the settling time of a fragile block is not monotone in u: a
  faster tuning can settle slower) and found by ``scipy.optimize.brentq``; of every tuning the search
  evaluated that settles within T, the one of least error is returned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InvalidParameterError
from ..estimation import Estimator, make_estimator
from ..validation import integer, memory_budget, positive_scalar
from .engine import StepExperiment, guarded_run
from .estimator_comparison import (
    ComparisonTrial,
    estimator_row,
    failed_estimate,
    median_or_nan,
    one_estimate,
    run_measurements,
)
from .memory import BUILD_BYTES_PER_POINT, CONTINUOUS_POINTS

__all__ = ["SCAN_STEP", "RunSet", "TuningResult", "tune", "tuning_range"]

#: the step in log10 of the tuning of the scan for the first tuning that meets a settling target
SCAN_STEP = 0.5


@dataclass(eq=False)
class RunSet:
    """``runs`` runs of ``experiment`` drawn once; any estimator evaluated on them (module docstring).

    Attributes
    ----------
    experiment : StepExperiment
    runs : int
    """

    experiment: StepExperiment
    runs: int
    _data: list[Any] = field(default_factory=list, repr=False)
    _memo: dict[Estimator, dict[str, Any]] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        trial = ComparisonTrial(self.experiment, ())
        n_runs = integer(self.runs, "runs", minimum=1)
        exp = self.experiment
        n = (exp.n_samples or CONTINUOUS_POINTS) + exp.n_pre
        # kept a run: the clean and noisy beta and Q and the truth (t, w, classic), 8 B each, 19 doubles a
        # sample; while drawing one run, the simulation's peak (BUILD_BYTES_PER_POINT a point)
        memory_budget(n_runs * 8.0 * 19 * n + BUILD_BYTES_PER_POINT * n, f"RunSet(runs={n_runs}, {n} samples a run)",
                      lower="runs, rate_hz or t_end")
        data = []
        for i in range(n_runs):  # the simulation's own arrays are not kept
            sim, clean, noisy, truth = run_measurements(trial, i)
            data.append((float(np.nanmax(sim.gyro_settling_time_s)), clean, noisy, truth))
        self._data = data

    @property
    def gyro_settling_time_s(self) -> float:
        """The median over the runs of the slowest gyro's 5 % settling time, s."""
        return median_or_nan(np.array([d[0] for d in self._data]))

    def evaluate(self, e: Estimator) -> dict[str, Any]:
        """The :func:`~gyroblock.robustness.estimator_comparison.compare_estimators` row of ``e`` on these runs
        (its Lyapunov noise and bandwidth NaN: not computed here), plus ``overshoot_pct``: the median over
        the runs of the worst axis' peak of the clean estimate above the final rate, %."""
        if e in self._memo:
            return self._memo[e]
        onboard = self.experiment.onboard
        per = []
        for i, (_, clean, noisy, truth) in enumerate(self._data):
            per.append(guarded_run(f"tuning run {i} ({e.label})",
                                   lambda t=truth, c=clean, n=noisy: one_estimate(e, t, c, n, onboard),
                                   failed_estimate))
        res = [{"run": i} for i in range(len(self._data))]
        row = estimator_row(e, per, res, (math.nan, math.nan), self.gyro_settling_time_s)
        ov = np.array([p["overshoot"] for p in per])
        row["overshoot_pct"] = float(np.median(ov[np.isfinite(ov)])) if np.isfinite(ov).any() else math.nan
        self._memo[e] = row
        return row


def tuning_range(family: type[Estimator], experiment: StepExperiment) -> tuple[float, float]:
    """The family's ``tuning_bounds`` on the experiment's computer (a cutoff below the Nyquist frequency)."""
    lo, hi = family.tuning_bounds
    if family.tuning_field is None or not (math.isfinite(lo) and lo > 0):
        raise InvalidParameterError(f"estimator {family.name!r} has no continuous tuning; expected a tuned family")
    rate = experiment.budget.rate_hz
    if not math.isfinite(hi):
        hi = 0.45 * rate if rate else 1e4
    return float(lo), float(hi)


@dataclass(frozen=True)
class TuningResult:
    """The continuous tuning of one family (:func:`tune`).

    Attributes
    ----------
    estimator : Estimator
        The family at the tuning found.
    row : dict
        Its evaluation on the run set (:meth:`RunSet.evaluate`): ``settling_time_s``,
        ``total_error_p95_pct``, ``overshoot_pct``, ...
    settling_target_s : float
        The target (NaN: the minimum p95 total error was asked for).
    min_error_tuning : float
        The tuning of least p95 total error within the bounds.
    met : bool
        The target is met (True without a target).
    evaluations : int
        Estimator evaluations the search made.
    status : str
    """

    estimator: Estimator
    row: dict[str, Any]
    settling_target_s: float
    min_error_tuning: float
    met: bool
    evaluations: int
    status: str

    @property
    def tuning(self) -> float:
        """The tuning found."""
        return self.estimator.tuning


def tune(family: type[Estimator], runs: RunSet, settling_s: float | None = None, xatol: float = 0.02) -> TuningResult:
    """The tuning of ``family`` of least p95 total error on ``runs``, within ``settling_s`` if given (module docstring).

    Parameters
    ----------
    family : Estimator subclass
        A tuned family (its ``tuning_bounds``).
    runs : RunSet
    settling_s : float, optional
        The settling target T, s (the median 5 % settling time of the clean runs).
    xatol : float
        Tolerance of the search in log10 of the tuning (0.02: 5 % of the tuning).
    """
    import scipy.optimize as so  # lazy: scipy.optimize costs ~0.3 s at import, for the tuning only

    lo, hi = tuning_range(family, runs.experiment)
    count = [0]
    seen: dict[float, dict[str, Any]] = {}

    def row(u: float) -> dict[str, Any]:
        count[0] += 1
        seen[u] = runs.evaluate(make_estimator(family.name, float(10.0 ** u)))
        return seen[u]

    def err(u: float) -> float:
        v = row(u)["total_error_p95_pct"]
        return v if math.isfinite(v) else 1e30

    def settle(u: float) -> float:
        v = row(u)["settling_time_s"]
        return v if math.isfinite(v) else 1e30

    ua, ub = math.log10(lo), math.log10(hi)
    opt = so.minimize_scalar(err, bounds=(ua, ub), method="bounded", options={"xatol": xatol})
    ue = float(opt.x)
    target = math.nan if settling_s is None else positive_scalar(settling_s, "settling_s")
    u, met, status = ue, True, "minimum p95 total error"
    if settling_s is not None and settle(ue) > target:
        if settle(ub) > target:
            u, met = ub, False
            status = (f"no tuning within the bounds settles within {target * 1e3:.3g} ms: the fastest "
                      f"({10 ** ub:.3g}) settles in {settle(ub) * 1e3:.3g} ms")
        else:  # the first crossing above u_e: a fragile block's settling is not monotone in the tuning
            grid = [*np.arange(ue, ub, SCAN_STEP)[1:], ub]
            k = next(j for j, v in enumerate(grid) if settle(v) <= target)
            u = float(so.brentq(lambda v: settle(v) - target, grid[k - 1] if k else ue, grid[k], xtol=xatol))
            if settle(u) > target:  # brentq's end on the slow side: step to the side that meets it
                settle(min(u + xatol, ub))
            # a flat, wavy settling curve (a fragile block) can cross T more than once: the least error of
            # every tuning the search evaluated within T
            u = min((v for v, r in seen.items() if r["settling_time_s"] <= target),
                    key=lambda v: (seen[v]["total_error_p95_pct"], -v))
            status = f"the least p95 total error of the tunings searched that settle within {target * 1e3:.3g} ms"
    elif settling_s is not None:
        status = f"minimum p95 total error, which settles within {target * 1e3:.3g} ms"
    e = make_estimator(family.name, float(10.0 ** u))
    return TuningResult(e, runs.evaluate(e), target, float(10.0 ** ue), met, count[0], status)
