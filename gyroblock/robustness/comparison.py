"""The candidate orientations of a real block, compared side by side by Monte Carlo.

:func:`candidates` names the four orientations a builder would consider (the paper's, the
J-optimal gyro 3, the joint optimum over theta^2_1, the free six-angle design);
:func:`compare_candidates` runs :func:`gyroblock.monte_carlo` on each with common random
numbers; :func:`summarize` and :func:`recommendation_table` reduce the runs to the statistics a
builder compares.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import pandas as pd

from ..direct_design import design
from ..error_budget import ErrorBudget, as_budget
from ..model import cost_matrix, linearized_F
from ..orientation import PAPER_PRINTED_GYRO1_DEG, BlockOrientation
from ..paper_data import STEP_RAD_S
from ..paper_method import paper_route
from ..validation import angle_deg, flag
from .trials import monte_carlo

__all__ = ["CANDIDATES_BUDGET", "Candidate", "candidates", "compare_candidates", "make_candidate", "recommendation_table", "summarize"]


@dataclass(frozen=True)
class Candidate:
    """A candidate orientation for the side-by-side comparison.

    Attributes
    ----------
    name : str
        Short key.
    label : str
        What it is.
    orientation : BlockOrientation
    J : float
        trace(P), weights (1, 1, 1), of the linearized inverse problem (tau units).
    sigma_min_output, sigma_min_input : float
        Smallest singular values of M and N_in.
    """

    name: str
    label: str
    orientation: BlockOrientation
    J: float
    sigma_min_output: float
    sigma_min_input: float


def make_candidate(name: str, label: str, o: BlockOrientation) -> Candidate:
    """A :class:`Candidate` of orientation ``o``: its J (weights 1, 1, 1) and conditioning."""
    F = linearized_F(orientation=o)
    return Candidate(name, label, o, float(np.trace(cost_matrix(F))),
                     float(np.linalg.svd(o.output_axes, compute_uv=False)[-1]),
                     float(np.linalg.svd(o.input_axes, compute_uv=False)[-1]))


@lru_cache(maxsize=None)
def _candidates_cached(theta21_deg: float, include_joint: bool) -> tuple[Candidate, ...]:
    out = []
    r = paper_route(220.0, "paper-printed")
    br = r.admissible_branches[0]  # the best-conditioned branch (sigma_min(M) 0.26 against 0.09)
    o = BlockOrientation(PAPER_PRINTED_GYRO1_DEG, (220.0, 0.0, 90.0), tuple(br.theta3_deg))
    out.append(make_candidate("paper", "paper's best theta21 = 220 deg, paper-printed convention "
                          "(gyro 1 turned to (180, 0, 0) deg), closed-form branch", o))
    d = design(theta21_deg)
    out.append(make_candidate("J-optimal", f"J-optimal gyro 3 at theta21 = {theta21_deg:g} deg (gb.design)", d.orientation))
    if include_joint:
        d = design(free="theta21+theta3")
        out.append(make_candidate("joint", f"joint optimum over theta21 and gyro 3 (theta21 = {d.theta21_deg:.2f} deg)",
                              d.orientation))
    d = design(free="gyro2+gyro3", min_singular_value=0.3)
    out.append(make_candidate("free6", "free six-angle design, sigma_min(M), sigma_min(N_in) >= 0.3", d.orientation))
    return tuple(out)


def candidates(theta21_deg: float = 40.0, include_joint: bool = True) -> list[Candidate]:
    """The four candidate orientations compared side by side (computed once per process).

    * ``paper``: the paper's best theta^2_1 = 220 deg. Its printed theta^3 gives an unstable
      inverse problem as printed (see :mod:`gyroblock.reports.audit`), and in the physical
      convention no orientation exists at 220 deg; the paper's own (printed) convention is a
      physical block with gyro 1 turned 180 deg about its output axis
      (:mod:`gyroblock.conventions`), so the candidate is that block with gyro 3
      from the admissible closed-form branch of the paper-printed route (weights (0, 1, 1) as
      the paper's Riccati equations; its J below is with weights (1, 1, 1)). Mapped to the
      physical convention the paper's 220 deg is 40 deg, i.e. the ``J-optimal`` candidate.
    * ``J-optimal``: ``gb.design(theta21_deg)``.
    * ``joint``: ``gb.design(free="theta21+theta3")`` (about 10 s; ``include_joint=False`` skips it).
    * ``free6``: ``gb.design(free="gyro2+gyro3", min_singular_value=0.3)``.
    """
    return list(_candidates_cached(angle_deg(theta21_deg, "theta21_deg"), flag(include_joint, "include_joint")))


#: the budget of :func:`compare_candidates`: an uncalibrated block's misalignment and spread, sampled at 2 kHz
CANDIDATES_BUDGET = ErrorBudget(misalignment_arcmin=2.0, param_spread=0.01, rate_hz=2000.0)


def compare_candidates(
    cands: Sequence[Candidate] | None = None,
    budget: ErrorBudget | None = None,
    runs: int = 200,
    seed: int | None = None,
    executor: Any = None,
    **kwargs: Any,
):
    """:func:`monte_carlo` for each candidate with the same seed (common random numbers).

    ``budget`` default :data:`CANDIDATES_BUDGET`; ``seed``, ``executor`` and ``kwargs`` as
    :func:`gyroblock.monte_carlo`. Returns one DataFrame: the runs of every candidate with a
    ``candidate`` column.
    """
    cands = candidates() if cands is None else list(cands)
    b = CANDIDATES_BUDGET if budget is None else as_budget(budget)
    parts = []
    for c in cands:
        df = monte_carlo(budget=b, runs=runs, seed=seed, executor=executor, orientation=c.orientation, **kwargs)
        df.insert(0, "candidate", c.name)
        df.insert(1, "J", c.J)
        parts.append(df)
    return pd.concat(parts, ignore_index=True)


def _worst(df: pd.DataFrame, prefix: str) -> np.ndarray:
    return np.abs(df[[f"{prefix}_{j}" for j in (1, 2, 3)]].to_numpy(float)).max(axis=1)


def summarize(mc: pd.DataFrame, amplitude: float = STEP_RAD_S) -> pd.DataFrame:
    """Per-candidate statistics of a :func:`compare_candidates` table (or one Monte Carlo).

    Columns: ``runs``, ``diverged_frac``, ``J``, median and 95th percentile of the worst-axis
    |static error| (%) of x and of the classic body-rate estimate, mean overshoot (median, %),
    worst-axis 5 % settling time (median, s), noise amplification (median) of x and of the classic
    readings, and ``error_budget_p95_pct``: the 95th percentile over runs of
    ``max_j |static error_j| + 3 noise_rms / |w| * 100`` (%; noise ignored when not simulated).
    """
    df = mc if "candidate" in mc else mc.assign(candidate="block", J=np.nan)
    rows = []
    for name, g in df.groupby("candidate", sort=False):
        st = _worst(g, "static_error_pct")
        cb = _worst(g, "classic_body_error_pct")
        ts = g[[f"settling_time_s_{j}" for j in (1, 2, 3)]].to_numpy(float).max(axis=1)
        nr = g["noise_rms_rad_s"].to_numpy(float)
        budget = st + np.where(np.isfinite(nr), 3.0 * nr / abs(amplitude) * 100.0, 0.0)
        rows.append({
            "candidate": name, "runs": len(g), "diverged_frac": float(g["diverged"].mean()), "J": float(g["J"].iloc[0]),
            "static_err_median_pct": float(np.nanmedian(st)), "static_err_p95_pct": float(np.nanpercentile(st, 95)),
            "classic_err_median_pct": float(np.nanmedian(cb)), "classic_err_p95_pct": float(np.nanpercentile(cb, 95)),
            "overshoot_median_pct": float(np.nanmedian(g["sigma_mean_pct"].to_numpy(float))),
            "settling_median_s": float(np.nanmedian(ts)),
            "noise_amp_median": float(np.nanmedian(g["noise_amplification"].to_numpy(float)))
            if np.any(np.isfinite(g["noise_amplification"].to_numpy(float))) else float("nan"),
            "classic_noise_amp_median": float(np.nanmedian(g["classic_noise_amplification"].to_numpy(float)))
            if np.any(np.isfinite(g["classic_noise_amplification"].to_numpy(float))) else float("nan"),
            "error_budget_p95_pct": float(np.nanpercentile(budget, 95)),
        })
    return pd.DataFrame(rows)


def recommendation_table(summary: pd.DataFrame) -> pd.DataFrame:
    """Rank the candidates of :func:`summarize` by ``error_budget_p95_pct`` (smaller is better).

    Adds ``rank``, ``better_than_classic`` (the candidate's p95 budget below the classic reading's
    p95 static error of the same runs) and a ``verdict`` that names the dominating error and
    compares it with the classic reading. The first row is marked "RECOMMENDED" only when it is
    better than the classic reading; otherwise "BEST OF THE CANDIDATES, WORSE THAN THE CLASSIC
    READING": with the unfiltered onboard algorithm (2) none of them should be built (the onboard
    estimators of :func:`gyroblock.compare_estimators` remove the noise).
    """
    t = summary.sort_values(["error_budget_p95_pct", "J"]).reset_index(drop=True)
    t.insert(0, "rank", np.arange(1, len(t) + 1))
    verdicts = []
    for _, r in t.iterrows():
        if r["diverged_frac"] > 0:
            verdicts.append(f"diverges in {100 * r['diverged_frac']:.0f} % of runs: not usable at this rate")
            continue
        noise_part = r["error_budget_p95_pct"] - r["static_err_p95_pct"]
        dom = "noise (differentiated beta)" if noise_part > r["static_err_p95_pct"] else "static error (mismatch)"
        better = "better" if r["error_budget_p95_pct"] < r["classic_err_p95_pct"] else "worse"
        verdicts.append(f"{dom} dominates; p95 budget {r['error_budget_p95_pct']:.3g} % is {better} than the classic "
                        f"reading's p95 static error {r['classic_err_p95_pct']:.3g} %")
    t["verdict"] = verdicts
    t["better_than_classic"] = (t["error_budget_p95_pct"] < t["classic_err_p95_pct"]) & (t["diverged_frac"] == 0)
    if len(t):
        head = "RECOMMENDED: " if bool(t.loc[0, "better_than_classic"]) else \
            "BEST OF THE CANDIDATES, WORSE THAN THE CLASSIC READING (do not build with this estimator): "
        t.loc[0, "verdict"] = head + t.loc[0, "verdict"]
    return t
