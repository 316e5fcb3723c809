"""The estimator front of a block: settling time against p95 total error, over estimators and tunings.

:func:`estimator_frontier` evaluates every estimator family on one set of Monte Carlo runs
(:class:`~gyroblock.robustness.estimator_tuning.RunSet`: the same blocks and samples for every
point, the definitions of :func:`gyroblock.compare_estimators`): the untuned families once, each
tuned family over a geometric grid of its ``tuning_bounds`` (one point a decade for q, twelve
cutoffs) plus its continuous optimum (:func:`~gyroblock.robustness.estimator_tuning.tune`, least p95
total error). A point is on the **front** when no other point settles no slower with no larger
error, and is strictly better in one. The limit is the block's first-order static floor
(:func:`gyroblock.estimation.static_error.static_error_floor_pct`): no estimator with the nominal
model goes below it, whatever its speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..block import Block
from ..error_budget import ErrorBudget, as_budget
from ..errors import InvalidParameterError
from ..estimation import ESTIMATORS, Classic, Estimator, make_estimator
from ..estimation.static_error import static_error_floor_pct
from ..validation import integer
from .estimator_comparison import tuning_unit
from .engine import StepExperiment, experiment_keywords, step_experiment
from .estimator_tuning import RunSet, tune, tuning_range

__all__ = ["EstimatorFrontier", "FrontierPoint", "estimator_frontier", "pareto_mask"]


@dataclass(frozen=True)
class FrontierPoint:
    """One estimator and tuning on the block: its configuration and what it achieves.

    Attributes
    ----------
    estimator : Estimator
        The configuration (family, tuning, options): ``estimator.label`` names it.
    settling_time_s, total_error_p95_pct, overshoot_pct, bias_p95_pct, noise_rms_rad_s : float
        Its row on the run set (:meth:`~gyroblock.robustness.estimator_tuning.RunSet.evaluate`).
    optimum : bool
        The family's continuous optimum (least p95 total error), not a grid point.
    front : bool
        Not dominated by any other point (module docstring).
    """

    estimator: Estimator
    settling_time_s: float
    total_error_p95_pct: float
    overshoot_pct: float
    bias_p95_pct: float
    noise_rms_rad_s: float
    optimum: bool = False
    front: bool = False


def pareto_mask(settling: np.ndarray, error: np.ndarray) -> np.ndarray:
    """True for the points no other finite point dominates (settles no slower with no larger error, one strictly)."""
    ts, te = np.asarray(settling, float), np.asarray(error, float)
    ok = np.isfinite(ts) & np.isfinite(te)
    out = np.zeros(ts.size, bool)
    for i in np.flatnonzero(ok):
        dom = ok & (ts <= ts[i]) & (te <= te[i]) & ((ts < ts[i]) | (te < te[i]))
        out[i] = not dom.any()
    return out


@dataclass(frozen=True)
class EstimatorFrontier:
    """The front of one block under one budget (:func:`estimator_frontier`).

    Attributes
    ----------
    points : tuple of FrontierPoint
        Every point evaluated, in the registry's order, slow to fast within a family.
    floor_pct : float
        The block's first-order static floor of the p95 total error, %.
    classic_total_error_p95_pct, gyro_settling_time_s : float
        The classic reading's p95 total error and the gyros' settling time on the same runs.
    angles_deg : tuple of float
        The block's nine Euler angles, degrees.
    budget : ErrorBudget
    runs : int
    """

    points: tuple[FrontierPoint, ...]
    floor_pct: float
    classic_total_error_p95_pct: float
    gyro_settling_time_s: float
    angles_deg: tuple[float, ...]
    budget: ErrorBudget
    runs: int

    @property
    def front(self) -> tuple[FrontierPoint, ...]:
        """The points on the front, fastest first."""
        return tuple(sorted((p for p in self.points if p.front), key=lambda p: p.settling_time_s))

    def best(self, settling_s: float | None = None) -> FrontierPoint:
        """The point of least p95 total error that settles within ``settling_s`` (None: the gyros' settling time).

        Raises
        ------
        InvalidParameterError
            No point settles within it.
        """
        target = self.gyro_settling_time_s if settling_s is None else float(settling_s)
        ok = [p for p in self.points if math.isfinite(p.total_error_p95_pct) and p.settling_time_s <= target]
        if not ok:
            raise InvalidParameterError(f"no estimator settles within {target * 1e3:.3g} ms on this block; the fastest "
                                        f"settles in {min(p.settling_time_s for p in self.front) * 1e3:.3g} ms")
        return min(ok, key=lambda p: (p.total_error_p95_pct, p.settling_time_s))

    def table(self) -> pd.DataFrame:
        """One row a point: ``estimator``, ``tuning`` and its ``tuning_unit``, ``label``, the numbers, ``x_floor``
        (error over the floor), ``optimum``, ``front``."""
        rows = [{"estimator": p.estimator.name, "tuning": p.estimator.tuning,
                 "tuning_unit": tuning_unit(p.estimator.tuning_name), "label": p.estimator.label,
                 "settling_time_s": p.settling_time_s, "total_error_p95_pct": p.total_error_p95_pct,
                 "x_floor": p.total_error_p95_pct / self.floor_pct if self.floor_pct > 0 else math.nan,
                 "overshoot_pct": p.overshoot_pct, "bias_p95_pct": p.bias_p95_pct, "noise_rms_rad_s": p.noise_rms_rad_s,
                 "optimum": p.optimum, "front": p.front} for p in self.points]
        df = pd.DataFrame(rows)
        df.attrs.update(floor_pct=self.floor_pct, classic_total_error_p95_pct=self.classic_total_error_p95_pct,
                        gyro_settling_time_s=self.gyro_settling_time_s, angles_deg=list(self.angles_deg),
                        budget=self.budget.as_dict(), runs=self.runs)
        return df


def _grid(family: type[Estimator], exp: StepExperiment) -> list[float]:
    lo, hi = tuning_range(family, exp)
    n = max(2, round(math.log10(hi / lo)) + 1) if hi / lo > 1e3 else 12
    return [float(v) for v in np.geomspace(lo, hi, n)]


def _point(e: Estimator, row: dict[str, Any], optimum: bool = False) -> FrontierPoint:
    return FrontierPoint(e, float(row["settling_time_s"]), float(row["total_error_p95_pct"]), float(row["overshoot_pct"]),
                         float(row["bias_p95_pct"]), float(row["noise_rms_rad_s"]), optimum)


def frontier_of(runs: RunSet, families: Any = None) -> EstimatorFrontier:
    """The front on a drawn run set (:func:`estimator_frontier` without the drawing)."""
    exp = runs.experiment
    fams = [ESTIMATORS[n] for n in (families or ESTIMATORS)]
    if not exp.sampled:
        fams = [f for f in fams if not f.sampled_only]
    pts: list[FrontierPoint] = []
    for fam in fams:
        if fam.tuning_field is None:
            e = fam()
            pts.append(_point(e, runs.evaluate(e)))
            continue
        for t in _grid(fam, exp):
            e = make_estimator(fam.name, t)
            pts.append(_point(e, runs.evaluate(e)))
        r = tune(fam, runs)
        pts.append(_point(r.estimator, r.row, optimum=True))
    mask = pareto_mask(np.array([p.settling_time_s for p in pts]), np.array([p.total_error_p95_pct for p in pts]))
    pts = [FrontierPoint(**{**p.__dict__, "front": bool(m)}) for p, m in zip(pts, mask)]
    cl = runs.evaluate(Classic())
    floor = static_error_floor_pct(exp.orientation, exp.budget, np.asarray(exp.amplitude))
    return EstimatorFrontier(tuple(pts), floor, float(cl["total_error_p95_pct"]), runs.gyro_settling_time_s,
                             tuple(float(v) for v in np.ravel(exp.orientation.angles_deg)), exp.budget, runs.runs)


def estimator_frontier(block: Any, budget: ErrorBudget | None = None, *, runs: int = 50, seed: int = 0,
                       families: Any = None, **experiment: Any) -> EstimatorFrontier:
    """The Pareto front of settling time against p95 total error of ``block`` under ``budget`` (module docstring).

    Parameters
    ----------
    block : Block
        A block of three gyros with every angle given (``gb.design(40).block``).
    budget : ErrorBudget, optional
        Default :meth:`ErrorBudget.reference` (a sampled computer: the filters need one).
    runs : int
        Monte Carlo runs of the run set (the issue's goals use 1000; p95 stable to about 2 % there).
    seed : int
    families : sequence of str, optional
        Registered family names (default: every one).
    **experiment :
        The step's keywords of :func:`gyroblock.compare_estimators` (``t_end``, ``start``, ...).

    Returns
    -------
    EstimatorFrontier
    """
    if not isinstance(block, Block):
        raise InvalidParameterError(f"block must be a gyroblock.Block (e.g. gb.design(40).block), got {block!r}")
    kw = experiment_keywords("estimator_frontier", experiment)
    b = ErrorBudget.reference() if budget is None else as_budget(budget)
    if families is not None:
        if not isinstance(families, (list, tuple)) or not families:
            raise InvalidParameterError(f"families must be None or a non-empty list of names in {tuple(ESTIMATORS)}, "
                                        f"got {families!r}")
        for n in families:
            if not isinstance(n, str) or n not in ESTIMATORS:
                raise InvalidParameterError(f"families must hold names in {tuple(ESTIMATORS)}, got {n!r}")
    exp = step_experiment(block, None, b, seed=integer(seed, "seed", minimum=0), **kw)
    return frontier_of(RunSet(exp, integer(runs, "runs", minimum=1)), families)
