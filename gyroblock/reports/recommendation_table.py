"""The recommendation table: what to build at each theta^2_1, one unit per column.

:func:`recommendation_table` turns the recommendations of :func:`gyroblock.recommend` (one per
theta^2_1, e.g. the 10 deg grid of ``make run``) into a table whose every column holds one
quantity in one unit (:data:`RECOMMENDATION_COLUMNS`): gyro 3's Euler angles theta^3 to mount,
the mounting margin and verdict (:func:`gyroblock.mounting.mounting_margin`), the onboard
estimator's family, its tuning's value and, in a column of its own, the tuning's unit (Hz for a
filter's corner frequency, rad^2/s^3 for a Kalman filter's spectral density q), the settling
time it reaches against the gyros' own, its overshoot, its p95 total error, the block's
first-order static floor (the p95 bias of the budget's misalignment and parameter spread that no
estimator with the nominal model removes), their ratio, the classic reading's p95 total error on
the same runs, and whether the settling target is met. A theta^2_1 without a mountable design is
a row too: its numbers are empty and its ``reason`` (the recommendation's ``why``) is printed
once as a numbered note; rows with a recommendation carry no note (their numbers say it).

:func:`write_recommendation_table` writes it through the table writers
(:mod:`gyroblock.reports.writers`) as CSV (every column, round-trip floats), LaTeX (three parts
that fit a portrait page, numbers typeset, a caption with its symbols in math) and Markdown (the
same columns in one table), the three files as one atomic commit
(:func:`gyroblock.reports.commit.atomic_write_texts`).

Why the whole circle, not 0..180 deg: the mirror theta^2_1 -> 360 deg - theta^2_1 maps the J-optimal
design onto the J-optimal design (:mod:`gyroblock.symmetry`: the body frame reflected by
R = diag(1, 1, -1)), but the experiment is not mirrored with it: the paper's step is the same on
every body axis, w = (s, s, s), and its mirror image R w = (s, s, -s) is another step. The
mirrored block under the paper's step is the original block under (s, s, -s): its static floor,
its classic reading and its estimators' errors differ (over the 14 mirror pairs of the 10 deg grid
the first-order floors differ by up to 1.9 %; at 40 and 320 deg the classic reading's p95 is 1.24
and 3.0 % on 50 runs). So 190..350 deg are rows of their own.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..direct_design import design
from ..error_budget import ErrorBudget
from ..errors import GyroblockError, InvalidParameterError
from ..execution import run_chunks
from ..mounting import mounting_margin, verdict_words
from ..robustness.estimator_comparison import tuning_unit
from ..robustness.recommendation import recommend
from ..validation import finite_scalar
from .commit import atomic_write_texts
from .schema import Excerpt
from .writers import render_table, table_files

__all__ = ["RECOMMENDATION_COLUMNS", "RECOMMENDATION_EXCERPT", "RECOMMENDATION_FORMATS", "Unrecommended",
           "recommend_each", "recommendation_caption", "recommendation_table",
           "write_recommendation_table"]

#: the columns of :func:`recommendation_table`: name -> description [unit]
RECOMMENDATION_COLUMNS: dict[str, str] = {
    "theta21_deg": "theta^2_1 of gyro 2 [deg]",
    "design": "where theta^3 comes from: 'front design' (for the estimator's front), 'J-optimal', 'given block'; "
              "empty without a recommendation",
    "theta3_1_deg": "gyro 3's Euler angle theta^3_1 to mount [deg]",
    "theta3_2_deg": "theta^3_2 [deg]",
    "theta3_3_deg": "theta^3_3 [deg]",
    "mounting_margin_deg": "the largest mounting error that keeps F Hurwitz [deg]",
    "mounting": "the mounting verdict in words ('mountable', 'NOT MOUNTABLE', ', ILL-CONDITIONED'; 'no design')",
    "estimator": "the onboard estimator's family (a name of gyroblock.estimation.ESTIMATORS); empty without one",
    "tuning": "the value of its tuning, in tuning_unit; NaN for an untuned family",
    "tuning_unit": "the unit of tuning: 'Hz' (a filter's corner frequency), 'rad^2/s^3' (a Kalman filter's q; "
                   "typeset in LaTeX and Markdown)",
    "settling_time_s": "median 5 % settling time of the estimate over the clean runs [s]",
    "gyro_settling_time_s": "median settling time of the gyros themselves on the same runs [s]",
    "settling_target_s": "the settling target the estimator was chosen for (default: gyro_settling_time_s) [s]",
    "meets_target": "settling_time_s <= settling_target_s (empty without a recommendation)",
    "overshoot_pct": "median worst-axis overshoot of the estimate [%]",
    "total_error_p95_pct": "p95 over runs and steady samples of the worst axis' |x - w| / |w| [%]",
    "floor_pct": "the block's first-order static floor of the p95 total error [%]",
    "x_floor": "total_error_p95_pct / floor_pct [-]",
    "classic_total_error_p95_pct": "the classic reading's p95 total error on the same runs [%]",
    "runs": "Monte Carlo runs every configuration is judged on [-]",
    "reason": "why there is no recommendation (empty where there is one)",
}

#: what the LaTeX version shows: three parts that each fit a portrait page; the reasons as notes
RECOMMENDATION_EXCERPT = Excerpt(
    parts=(
        ("gyro 3 to mount and its mounting margin",
         ("theta21_deg", "design", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "mounting_margin_deg", "mounting")),
        ("the onboard estimator, its tuning and its speed",
         ("theta21_deg", "estimator", "tuning", "tuning_unit", "settling_time_s", "gyro_settling_time_s",
          "settling_target_s", "meets_target")),
        ("its overshoot, and its p95 total error against the block's floor and the classic reading",
         ("theta21_deg", "overshoot_pct", "total_error_p95_pct", "floor_pct", "x_floor", "classic_total_error_p95_pct")),
    ),
    note_column="reason",
    text_width_cm=(("design", 1.6), ("mounting", 3.4), ("estimator", 2.6), ("tuning_unit", 1.2), ("meets_target", 1.1)),
)

#: the formats of the recommendation table
RECOMMENDATION_FORMATS = ("csv", "tex", "md")



@dataclass(frozen=True)
class Unrecommended:
    """A theta^2_1 where :func:`gyroblock.recommend` raised instead of returning a row (:func:`recommend_each`):
    the design's angles and mounting margin, and the error in ``why``; no estimator, no numbers."""

    theta21_deg: float
    theta3_deg: tuple[float, float, float]
    mounting_margin_deg: float
    mounting_verdict: str
    runs: int
    why: str
    estimator: None = None
    meets_target: bool = False
    settling_time_s: float = math.nan
    gyro_settling_time_s: float = math.nan
    settling_target_s: float = math.nan
    overshoot_pct: float = math.nan
    total_error_p95_pct: float = math.nan
    floor_pct: float = math.nan
    x_floor: float = math.nan
    classic_total_error_p95_pct: float = math.nan


def _unrecommended(t21: float, runs: int, exc: Exception) -> Unrecommended:
    d = design(t21)
    m = mounting_margin(d.orientation) if d.success else None
    th3 = tuple(float(v) for v in d.theta3_deg) if d.success else (math.nan,) * 3
    return Unrecommended(t21, th3, math.nan if m is None else float(m.margin_deg), verdict_words(m), runs,
                         f"gb.recommend raised {type(exc).__name__}: {exc} (a failure of gb.recommend at this angle, "
                         "not a verdict on the block)")


def recommend_each(theta21_deg: Sequence[float], budget: ErrorBudget | None = None, *, runs: int = 50,
                   seed: int = 0, executor: Any = None, n_workers: int | None = None) -> list[Any]:
    """:func:`gyroblock.recommend` at each theta^2_1 of ``theta21_deg`` (same budget, runs and seed), in order.

    Where ``recommend`` raises a builtin error instead of returning a row (not a
    :class:`~gyroblock.errors.GyroblockError`: those, bad input, propagate), the item is an
    :class:`Unrecommended` naming the error, so that one angle does not cost the table; the design's angles and
    mounting margin are in it. ``executor``/``n_workers`` as :func:`gyroblock.execution.run_chunks` (e.g.
    ``"process"``): one angle a chunk; every angle is seeded on its own, so the rows are the same on any
    executor.

    Returns
    -------
    list of Recommendation or Unrecommended
    """
    if isinstance(theta21_deg, (str, bytes)) or not hasattr(theta21_deg, "__iter__"):
        raise InvalidParameterError(f"theta21_deg must be a sequence of angles in degrees, got {theta21_deg!r}")
    b = ErrorBudget.reference() if budget is None else budget
    chunks = [[(finite_scalar(t, "theta21_deg"), b, int(runs), int(seed))] for t in theta21_deg]
    return run_chunks(_recommend_chunk, chunks, executor=executor, n_workers=n_workers, progress=False)


def _recommend_chunk(chunk: list[tuple[float, ErrorBudget, int, int]]) -> list[Any]:
    """:func:`recommend_each`'s work on one chunk (top-level: picklable for a process pool)."""
    out: list[Any] = []
    for t21, b, runs, seed in chunk:
        try:
            out.append(recommend(t21, b, runs=runs, seed=seed))
        except (ValueError, ArithmeticError) as exc:
            if isinstance(exc, GyroblockError):
                raise
            out.append(_unrecommended(t21, runs, exc))
    return out


def _row(rec: Any) -> dict[str, Any]:
    """One row of the table from a :class:`~gyroblock.robustness.recommendation.Recommendation`."""
    e = rec.estimator
    family = "" if e is None else e.name
    th3 = [float(v) for v in rec.theta3_deg]
    return {
        "theta21_deg": float(rec.theta21_deg), "design": str(getattr(rec, "design", "")), "theta3_1_deg": th3[0], "theta3_2_deg": th3[1], "theta3_3_deg": th3[2],
        "mounting_margin_deg": float(rec.mounting_margin_deg), "mounting": str(rec.mounting_verdict),
        "estimator": family, "tuning": math.nan if e is None else float(e.tuning),
        "tuning_unit": "" if e is None else tuning_unit(e.tuning_name),
        "settling_time_s": float(rec.settling_time_s), "gyro_settling_time_s": float(rec.gyro_settling_time_s),
        "settling_target_s": float(rec.settling_target_s), "meets_target": None if e is None else bool(rec.meets_target),
        "overshoot_pct": float(rec.overshoot_pct), "total_error_p95_pct": float(rec.total_error_p95_pct),
        "floor_pct": float(rec.floor_pct), "x_floor": float(rec.x_floor),
        "classic_total_error_p95_pct": float(rec.classic_total_error_p95_pct), "runs": int(rec.runs),
        "reason": "" if e is not None else str(rec.why).replace("theta^2_1", "theta21"),
    }


def recommendation_table(recommendations: Sequence[Any]) -> pd.DataFrame:
    """The recommendation table (module docstring) of ``recommendations``, one row each, in their order.

    Parameters
    ----------
    recommendations : sequence of Recommendation or Unrecommended
        :func:`gyroblock.recommend` at each theta^2_1 (e.g. :func:`recommend_each` of ``range(0, 360, 10)``).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`RECOMMENDATION_COLUMNS`; ``attrs["parameters"]``: the runs and settling targets.

    Raises
    ------
    InvalidParameterError
        An empty sequence, or an item that is not a Recommendation.
    """
    recs = list(recommendations) if isinstance(recommendations, (list, tuple)) else None
    if not recs:
        raise InvalidParameterError(f"recommendations must be a non-empty list of gb.recommend results, got "
                                    f"{recommendations!r}")
    need = ("theta21_deg", "theta3_deg", "mounting_verdict", "estimator", "why", "x_floor")
    bad = [r for r in recs if not all(hasattr(r, a) for a in need)]
    if bad:
        raise InvalidParameterError(f"recommendations must hold gb.recommend results (Recommendation), got {bad[0]!r}")
    df = pd.DataFrame([_row(r) for r in recs], columns=list(RECOMMENDATION_COLUMNS))
    df.attrs["parameters"] = {"runs": sorted({int(r.runs) for r in recs}),
                              "theta21_deg": [float(r.theta21_deg) for r in recs]}
    return df


def recommendation_caption(table: pd.DataFrame, budget_text: str, seed: int = 0) -> str:
    """The caption of the table: what each row is, the budget (``budget_text``, in words), runs and seed.

    The settling target is named from the table: the gyros' own settling time when every row's
    target is its gyros' settling time, else the one value or the range of the rows' targets (a
    column of the table); the runs are those of the rows with a recommendation (a row without one
    evaluated no configuration).
    """
    ok = table["estimator"] != ""
    runs = sorted(set(int(v) for v in table.loc[ok if ok.any() else slice(None), "runs"]))
    own = bool(np.allclose(table.loc[ok, "settling_target_s"], table.loc[ok, "gyro_settling_time_s"], rtol=0,
                           atol=1e-12, equal_nan=True))
    targets = sorted(set(float(v) for v in table.loc[ok, "settling_target_s"]))
    target = ("the gyros' own settling time" if own else "none" if not targets else
              f"{1e3 * targets[0]:.3g} ms" if len(targets) == 1 else
              f"the row's target, {1e3 * targets[0]:.3g} to {1e3 * targets[-1]:.3g} ms: by default the settling time "
              f"of the gyros of the angle's J-optimal block")
    return (f"What to build at each theta21 (physical convention, the paper's step on every body axis): gyro 3's "
            f"theta3 to mount, the onboard estimator of least p95 total error that settles within the target "
            f"({target}) and its tuning; {budget_text}; {'/'.join(map(str, runs))} Monte Carlo runs per angle, "
            f"seed {int(seed)}")


def write_recommendation_table(table: pd.DataFrame, folder: str | Path, stem: str, caption: str,
                               formats: Sequence[str] = RECOMMENDATION_FORMATS) -> dict[str, Path]:
    """Write ``table`` (:func:`recommendation_table`) as ``folder/stem.{csv,tex,md}``, one atomic commit.

    CSV: every column. LaTeX: :data:`RECOMMENDATION_EXCERPT` (three parts, reasons as notes).
    Markdown: the same columns in one table (a page width does not bind it), the same notes.

    Returns
    -------
    dict
        format -> written path.
    """
    if not isinstance(table, pd.DataFrame) or list(table.columns) != list(RECOMMENDATION_COLUMNS):
        raise InvalidParameterError("table must be a recommendation_table (columns RECOMMENDATION_COLUMNS)")
    fs = tuple(dict.fromkeys(formats))
    if not fs or any(f not in RECOMMENDATION_FORMATS for f in fs):
        raise InvalidParameterError(f"formats must be a non-empty subset of {RECOMMENDATION_FORMATS}, got {formats!r}")
    wide = Excerpt(parts=(("", tuple(RECOMMENDATION_EXCERPT.columns)),), note_column="reason")
    texts: dict[str, str] = {}
    for f in fs:
        shown = wide if f == "md" else RECOMMENDATION_EXCERPT
        texts.update(render_table(table, stem, (f,), display_columns=shown, caption=caption, metadata={}))
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    paths = table_files(out, stem, fs)
    atomic_write_texts({paths[f]: texts[f] for f in fs})
    return paths
