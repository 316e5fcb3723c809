"""What to build: the orientation to mount, the onboard estimator and its tuning, and what they achieve.

:func:`recommend` takes a block (or theta^2_1) and an error budget and returns a
:class:`Recommendation`: gyro 3's angles theta^3 and its DCM N^3, the mounting margin and verdict
(:func:`gyroblock.mounting.mounting_margin`), the estimator of least p95 total error among those
that settle within the target (default: the gyros' own settling time) on the block's front
(:func:`~gyroblock.robustness.estimator_front.frontier_of`), refined by the continuous tuning of its
family for that target (:func:`~gyroblock.robustness.estimator_tuning.tune`), its settling time,
overshoot and p95 total error against the block's static floor and the classic reading, and
``why``: a sentence made of those numbers.

Which orientation. Given theta^2_1, two blocks are candidates: the J-optimal one (criterion (8),
:func:`gyroblock.design`) and the one designed for the estimator's front
(:func:`~gyroblock.robustness.front_design.front_design` at the same target). Both are judged on the
same Monte Carlo runs (the same seed: the same misalignment, spread and noise draws), the J-optimal
block with the estimator chosen on its front of every family as above, the front-designed one with
the filter it is designed for (:class:`~gyroblock.estimation.estimators.RegulatedKalman`, its front
and its tuning for the target); the front-designed block is recommended when it is
mountable, its estimator meets the target, and its p95 total error is below the J-optimal block's
(or the J-optimal block's misses the target); otherwise the J-optimal block, and ``why`` says which
and why. A given :class:`~gyroblock.block.Block` is evaluated as it is (no redesign).

A theta^2_1 without a mountable design gives a Recommendation that says so (``mountable`` False,
no estimator, ``why`` the design's status or the mounting verdict), not an exception.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

import numpy as np
import pandas as pd

from ..block import Block
from ..direct_design import design
from ..error_budget import ErrorBudget, as_budget
from ..errors import InvalidParameterError, UncontrollableError
from ..estimation import Estimator, RegulatedKalman
from ..mounting import mounting_margin, verdict_words
from ..orientation import dcm
from ..validation import finite_scalar, integer, positive_scalar
from .engine import step_experiment
from .estimator_front import frontier_of
from .estimator_tuning import RunSet, tune
from .front_design import FrontDesign, FrontDesignOptions, front_design

__all__ = ["FRONT", "FRONT_RUNS", "GIVEN", "J_OPTIMAL", "Recommendation", "recommend", "recommendation_rows"]

#: :attr:`Recommendation.design` of the block designed for the estimator's front
FRONT = "front design"
#: of the J-optimal block
J_OPTIMAL = "J-optimal"
#: of a block passed in
GIVEN = "given block"
#: the most Monte Carlo runs the front design's fixed point on the tuning is run on (the candidates
#: are then compared on all of the recommendation's runs)
FRONT_RUNS = 50


@dataclass(frozen=True)
class Recommendation:
    """The recommendation for one block under one budget (:func:`recommend`).

    Attributes
    ----------
    theta21_deg : float
        theta^2_1 of the block (NaN for a block not in the paper's placement).
    theta3_deg : tuple of 3 float
        Gyro 3's Euler angles to mount, degrees.
    N3 : tuple of 3 tuples of 3 float
        Gyro 3's DCM: rows its output, input and spin axes in the body frame.
    angles_deg : tuple of 9 float
        The block's nine Euler angles.
    mountable : bool
        The block can be mounted (its mounting verdict); False also without a design. A mountable
        block on which no configuration settles has no estimator (``estimator`` None, ``why`` says so).
    mounting_margin_deg : float
    mounting_verdict : str
    estimator : Estimator or None
        The configuration to run on board (None without a mountable block).
    settling_time_s, overshoot_pct, total_error_p95_pct : float
        What it achieves on the Monte Carlo runs (median 5 % settling of the clean runs, median worst-axis
        overshoot, p95 total error: the definitions of :func:`gyroblock.compare_estimators`).
    floor_pct : float
        The block's first-order static floor (no estimator with the nominal model goes below it).
    classic_total_error_p95_pct, gyro_settling_time_s : float
        The classic reading's p95 total error and the gyros' settling time on the same runs.
    settling_target_s : float
    meets_target : bool
    runs : int
    why : str
        The reason, in the numbers above.
    design : str
        Where the orientation comes from: :data:`FRONT` (the front design), :data:`J_OPTIMAL`, or
        :data:`GIVEN` (the block passed in).
    j_optimal_total_error_p95_pct, front_total_error_p95_pct : float
        The p95 total error of each candidate block's chosen estimator on the same runs (NaN: not evaluated).
    front_design_status : str
        The front design's status (and, when it was not evaluated or not chosen, why).
    """

    theta21_deg: float
    theta3_deg: tuple[float, float, float]
    N3: tuple[tuple[float, float, float], ...]
    angles_deg: tuple[float, ...]
    mountable: bool
    mounting_margin_deg: float
    mounting_verdict: str
    estimator: Estimator | None
    settling_time_s: float
    overshoot_pct: float
    total_error_p95_pct: float
    floor_pct: float
    classic_total_error_p95_pct: float
    gyro_settling_time_s: float
    settling_target_s: float
    meets_target: bool
    runs: int
    why: str
    design: str = ""
    j_optimal_total_error_p95_pct: float = math.nan
    front_total_error_p95_pct: float = math.nan
    front_design_status: str = ""

    @property
    def x_floor(self) -> float:
        """The p95 total error over the block's static floor."""
        return self.total_error_p95_pct / self.floor_pct if self.floor_pct > 0 else math.nan

    @property
    def x_classic(self) -> float:
        """The p95 total error over the classic reading's."""
        c = self.classic_total_error_p95_pct
        return self.total_error_p95_pct / c if c > 0 else math.nan

    def as_dict(self) -> dict[str, Any]:
        """The recommendation as JSON-ready values (the estimator as its family, tuning and label; NaN as None)."""
        out: dict[str, Any] = {}
        for k, v in self.__dict__.items():
            if k == "estimator":
                e = v
                out["estimator"] = None if e is None else {"family": e.name, "tuning": _num(e.tuning), "label": e.label}
            elif isinstance(v, float):
                out[k] = _num(v)
            elif isinstance(v, tuple):
                out[k] = [[_num(x) for x in r] if isinstance(r, tuple) else _num(r) for r in v]
            else:
                out[k] = v
        out["x_floor"], out["x_classic"] = _num(self.x_floor), _num(self.x_classic)
        return out


def _num(v: Any) -> Any:
    v = float(v)
    return v if math.isfinite(v) else None


def _block_of(block_or_theta21: Any) -> tuple[Block | None, float, str]:
    """(the block, theta^2_1, why there is none)."""
    if isinstance(block_or_theta21, Block):
        if any(not np.all(np.isfinite(a)) for a in block_or_theta21.angles_deg) or len(block_or_theta21.angles_deg) != 3:
            raise InvalidParameterError("block_or_theta21 must be a Block of three gyros with every angle given "
                                        "(e.g. gb.design(40).block) or theta^2_1 in degrees")
        blk = block_or_theta21
        return blk, blk.theta21_deg if blk.is_paper_placement else math.nan, ""
    if isinstance(block_or_theta21, bool):
        raise InvalidParameterError(f"block_or_theta21 must be a Block or theta^2_1 in degrees, got {block_or_theta21!r}")
    t21 = finite_scalar(block_or_theta21, "block_or_theta21")
    try:
        d = design(t21)
    except UncontrollableError as exc:  # a multiple of 180 deg: no block to design
        return None, t21, f"no design at theta^2_1 = {t21:g} deg: {exc}"
    if not d.success:
        return None, t21, f"no design at theta^2_1 = {t21:g} deg: {d.status}"
    return d.block, t21, ""


def _none(t21: float, why: str, block: Block | None, margin: Any, budget: ErrorBudget, runs: int,
          target: float, mountable: bool = False) -> Recommendation:
    nan = math.nan
    a = block.angles_deg if block is not None else ((nan,) * 3,) * 3
    th3 = tuple(float(v) for v in a[2])
    N3 = tuple(tuple(float(x) for x in r) for r in (dcm(th3) if block is not None else np.full((3, 3), nan)))
    return Recommendation(t21, th3, N3, tuple(float(v) for r in a for v in r), mountable,
                          nan if margin is None else float(margin.margin_deg), verdict_words(margin), None, nan, nan, nan,
                          nan, nan, nan, target, False, runs, why)


def _why(e: Estimator, row: dict[str, Any], front: Any, target: float, n_points: int, met: bool) -> str:
    ts, err, fl = row["settling_time_s"], row["total_error_p95_pct"], front.floor_pct
    cl, g = front.classic_total_error_p95_pct, front.gyro_settling_time_s
    within = (f"the least p95 total error among the {n_points} configurations evaluated that settle within "
              f"{target * 1e3:.3g} ms" if met else
              f"no configuration of the {n_points} evaluated settles within {target * 1e3:.3g} ms: this is the fastest")
    below = ("" if err >= fl else f"; below it only by the sampling error of a p95 over {front.runs} runs"
             if err >= 0.9 * fl else "; far below it: on this block the first-order floor is no lower bound (its bias "
             "is not linear in the errors)")
    pace = f"{g / ts:.3g} x faster than" if ts <= g else f"{ts / g:.3g} x slower than"
    return (f"{e.label} settles in {ts * 1e3:.3g} ms ({pace} the gyros' {g * 1e3:.3g} ms) with a "
            f"p95 total error of {err:.4g} %, {err / fl:.3g} x the block's first-order static floor {fl:.4g} % (the p95 "
            f"bias of the budget's misalignment and spread, which no estimator with the nominal model removes{below}) "
            f"and {cl / err:.3g} x below the classic reading's {cl:.4g} %: {within}.")


@dataclass(frozen=True)
class _Candidate:
    """One block judged on the recommendation's runs: its front, its chosen estimator and row."""

    block: Block
    margin: Any
    front: Any
    estimator: Estimator
    row: dict[str, Any]
    met: bool


def _judged(block: Block, margin: Any, b: ErrorBudget, n: int, seed: int, target: float | None,
            families: tuple[str, ...] | None = None) -> _Candidate:
    """The block's front on ``n`` runs (``seed``) over ``families`` (None: every one) and the estimator of
    least p95 total error within the target (None: the gyros' settling time), refined by its family's
    continuous tuning."""
    return _Candidate(block, margin, *_judgement(block, b, n, seed, target, families))


#: the runs' simulated span, s, and the longer spans tried on a block where nothing settles within it
SPANS_S = (0.1, 0.3, 0.9)


@lru_cache(maxsize=8)
def _front_of(block: Block, b: ErrorBudget, n: int, seed: int, families: tuple[str, ...] | None) -> tuple[RunSet, Any]:
    """The block's run set and front (seeded: cached, so that another target on the same runs reuses them): on
    the first span of :data:`SPANS_S` within which some configuration settles (a slow, ill-conditioned
    block gets a longer span, not a blank row), else on the longest."""
    for t_end in SPANS_S:
        rs = RunSet(step_experiment(block, None, b, seed=seed, t_end=t_end), n)
        front = frontier_of(rs, None if families is None else list(families))
        if any(math.isfinite(p.settling_time_s) for p in front.points):
            break
    return rs, front


@lru_cache(maxsize=32)
def _judgement(block: Block, b: ErrorBudget, n: int, seed: int, target: float | None,
               families: tuple[str, ...] | None) -> tuple[Any, Estimator, dict[str, Any], bool]:
    """(front, estimator, row, met) of :func:`_judged` (seeded: cached)."""
    rs, front = _front_of(block, b, n, seed, families)
    T = front.gyro_settling_time_s if target is None else target
    ok = [p for p in front.points if math.isfinite(p.total_error_p95_pct) and p.settling_time_s <= T]
    settled = [p for p in front.points if math.isfinite(p.settling_time_s)]
    if not ok and not settled:  # no configuration settles within the runs' span: nothing to recommend
        return front, None, None, False
    best = min(ok, key=lambda p: p.total_error_p95_pct) if ok else min(settled, key=lambda p: p.settling_time_s)
    e, row = best.estimator, rs.evaluate(best.estimator)
    if ok and type(e).tuning_field is not None:
        r = tune(type(e), rs, settling_s=T)
        if r.met and r.row["total_error_p95_pct"] < row["total_error_p95_pct"]:
            e, row = r.estimator, r.row
    return front, e, row, bool(row["settling_time_s"] <= T)


def _front_candidate(t21: float, b: ErrorBudget, n: int, seed: int, T: float, front: Any
                     ) -> tuple[_Candidate | None, FrontDesign | None, str]:
    """The front-designed block judged like the J-optimal one, or None and why not."""
    if front is False:
        return None, None, "not designed (front=False)"
    opts = front if isinstance(front, FrontDesignOptions) else FrontDesignOptions(runs=min(n, FRONT_RUNS), seed=seed)
    fd = front_design(t21, b, replace(opts, settling_s=T))
    if not fd.success:
        return None, fd, f"the front design failed: {fd.status}"
    if not fd.mountable:
        return None, fd, (f"the front-designed block (theta3 = ({', '.join(f'{v:.3f}' for v in fd.theta3_deg)}) deg) "
                          f"is {fd.mounting_verdict}: mounting margin {fd.mounting_margin_deg:.3g} deg")
    m = mounting_margin(fd.block.orientation)
    f = _judged(fd.block, m, b, n, seed, T, (RegulatedKalman.name,))
    if f.estimator is None:
        return None, fd, "no tuning of the filter settles within the runs' simulated span on the front-designed block"
    return f, fd, fd.status


def _choice_words(c: _Candidate, j: _Candidate, f: _Candidate | None, fd: FrontDesign | None, why_not: str,
                  runs: int, seed: int) -> str:
    """Which orientation and why, in the candidates' numbers."""
    ej = j.row["total_error_p95_pct"]
    if f is None:
        return f"The J-optimal orientation is mounted: {why_not}. "
    ef = f.row["total_error_p95_pct"]
    th = ", ".join(f"{v:.3f}" for v in fd.theta3_deg)
    same = f"on the same {runs} runs (seed {seed})"
    if c is f:
        return (f"The orientation designed for the estimator's front is mounted (theta3 = ({th}) deg, static floor "
                f"{f.front.floor_pct:.4g} % against the J-optimal block's {j.front.floor_pct:.4g} %, mounting margin "
                f"{f.margin.margin_deg:.3g} deg): at the target its p95 total error {ef:.4g} % is {ej / ef:.3g} x below "
                f"the J-optimal block's {ej:.4g} % {same}. ")
    reason = ("its estimator does not settle within the target" if not f.met else
              f"its p95 total error {ef:.4g} % is not below the J-optimal block's {ej:.4g} % {same}")
    return f"The J-optimal orientation is mounted: the front-designed block (theta3 = ({th}) deg) is mountable, but {reason}. "


def recommend(block_or_theta21: Any, budget: ErrorBudget | None = None, settling_s: float | None = None, *,
              runs: int = 50, seed: int = 0, front: Any = None) -> Recommendation:
    """The orientation, the estimator and its tuning to build, and what they achieve (module docstring).

    Parameters
    ----------
    block_or_theta21 : Block or float
        A block of three gyros with every angle given (evaluated as it is), or theta^2_1 in degrees
        (the J-optimal block and the front-designed one compete).
    budget : ErrorBudget, optional
        Default :meth:`ErrorBudget.reference`.
    settling_s : float, optional
        The settling target, s (default: the gyros' own settling time on the runs).
    runs, seed :
        The Monte Carlo runs every configuration is judged on (the same runs for all).
    front : FrontDesignOptions, False or None
        How the front design searches (its ``settling_s`` is replaced by the target); None: the defaults
        with ``runs = min(runs, FRONT_RUNS)`` and ``seed``; False: the J-optimal block only.

    Returns
    -------
    Recommendation
        With ``mountable`` False (and no estimator) when the design fails or is not mountable.
    """
    b = ErrorBudget.reference() if budget is None else as_budget(budget)
    if not b.sampled:
        raise InvalidParameterError("budget.rate_hz is None: a recommendation is for a sampled onboard computer; "
                                    "expected a budget with rate_hz > 0 (e.g. ErrorBudget.reference())")
    n = integer(runs, "runs", minimum=1)
    sd = integer(seed, "seed", minimum=0)
    if not (front is None or front is False or isinstance(front, FrontDesignOptions)):
        raise InvalidParameterError(f"front must be None, False or a FrontDesignOptions(...), got {front!r}")
    target = math.nan if settling_s is None else positive_scalar(settling_s, "settling_s")
    if isinstance(block_or_theta21, bool):
        raise InvalidParameterError(f"block_or_theta21 must be a Block or theta^2_1 in degrees, got {block_or_theta21!r}")
    key = block_or_theta21 if isinstance(block_or_theta21, Block) else finite_scalar(block_or_theta21,
                                                                                      "block_or_theta21")
    return _recommended(key, b, None if settling_s is None else target, n, sd, front)


@lru_cache(maxsize=64)
def _recommended(block_or_theta21: Any, b: ErrorBudget, settling_s: float | None, n: int, sd: int, front: Any
                 ) -> Recommendation:
    """:func:`recommend` of checked arguments (seeded: the same arguments give the same recommendation)."""
    target = math.nan if settling_s is None else settling_s
    block, t21, why = _block_of(block_or_theta21)
    if block is None:
        return _none(t21, why, None, None, b, n, target)
    margin = mounting_margin(block.orientation)
    if not margin.mountable:
        return _none(t21, f"the block is {verdict_words(margin)}: {margin.reason}", block, margin, b, n, target)
    j = _judged(block, margin, b, n, sd, None if settling_s is None else target)
    if j.estimator is None:
        return _none(t21, f"no estimator configuration of the {len(j.front.points)} evaluated settles within "
                          f"{SPANS_S[-1]:g} s of simulated time on this block (mounting margin {margin.margin_deg:.3g} deg)",
                     block, margin, b, n, target, mountable=True)
    T = j.front.gyro_settling_time_s if settling_s is None else target
    given = isinstance(block_or_theta21, Block)
    f, fd, why_not = (None, None, "a given block is not redesigned") if given else _front_candidate(t21, b, n, sd, T,
                                                                                                    front)
    c = f if f is not None and f.met and (f.row["total_error_p95_pct"] < j.row["total_error_p95_pct"] or not j.met) \
        else j
    lead = "" if given else _choice_words(c, j, f, fd, why_not, n, sd)
    a = c.block.angles_deg
    row, e = c.row, c.estimator
    return Recommendation(t21, tuple(float(v) for v in a[2]), tuple(tuple(float(x) for x in r) for r in dcm(a[2])),
                          tuple(float(v) for r in a for v in r), True, float(c.margin.margin_deg),
                          verdict_words(c.margin), e, float(row["settling_time_s"]), float(row["overshoot_pct"]),
                          float(row["total_error_p95_pct"]), c.front.floor_pct, c.front.classic_total_error_p95_pct,
                          c.front.gyro_settling_time_s, T, c.met, n,
                          lead + _why(e, row, c.front, T, len(c.front.points), c.met),
                          GIVEN if given else FRONT if c is f else J_OPTIMAL, float(j.row["total_error_p95_pct"]),
                          math.nan if f is None else float(f.row["total_error_p95_pct"]),
                          why_not if fd is None else fd.status if c is f else why_not)


def recommendation_rows(theta21_deg: Any, budget: ErrorBudget | None = None, settling_s: float | None = None, *,
                        runs: int = 50, seed: int = 0, front: Any = None) -> pd.DataFrame:
    """:func:`recommend` at each theta^2_1 of ``theta21_deg``: one row each (:meth:`Recommendation.as_dict`,
    the estimator as ``estimator`` (its label), ``family`` and ``tuning``; the angles and N^3 as lists).

    A theta^2_1 without a mountable design is a row too: ``mountable`` False, ``why`` the reason.
    """
    vals = np.atleast_1d(np.asarray(theta21_deg, dtype=object))
    if vals.ndim != 1 or vals.size == 0:
        raise InvalidParameterError(f"theta21_deg must be a non-empty sequence of angles in degrees, got {theta21_deg!r}")
    rows = []
    for t in vals:
        d = recommend(finite_scalar(t, "theta21_deg"), budget, settling_s, runs=runs, seed=seed, front=front).as_dict()
        e = d.pop("estimator")
        d.update(estimator=None if e is None else e["label"], family=None if e is None else e["family"],
                 tuning=None if e is None else e["tuning"])
        rows.append(d)
    return pd.DataFrame(rows)
