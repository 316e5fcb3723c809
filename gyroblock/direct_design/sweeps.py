"""Sweeps: the optimal gyro 3 over a grid of theta^2_1, and the conditioning trade-off.

A sweep solves each point of the grid once up to symmetry: where the mirror
theta^2_1 -> 360 - theta^2_1 keeps J (:mod:`gyroblock.symmetry`; gyro 1 at (0, 0, 0), W = I)
and the grid holds both a point t in (180, 360) and exactly 360 - t, the row at t is the mirror
image of the row at 360 - t, verified again at t (its status says so). The points solved are cut
into contiguous blocks of :data:`~gyroblock.direct_design.designer.SWEEP_BLOCK` points; within a
block each point is continued from its neighbour's optima
(:class:`~gyroblock.direct_design.continuation.Walker`), the first point of a block solved from
the start grid. Blocks are independent, so an executor runs them in parallel and the rows are
identical to a serial run. Then, serially and deterministically: the branches of consecutive
blocks are joined (a warm solve from the last point of a block onto the first of the next), one
optimum per row is chosen (:func:`~gyroblock.direct_design.tiebreak.choose`, continuity with the
previous row as the last tie-break), and the branch numbers are assigned in row order.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..errors import InvalidParameterError, UncontrollableError
from ..execution import check_executor, run_chunks
from ..paper_method import LqrPoint, lqr_point
from ..params import as_weights
from ..symmetry import mirror_applies, mirror_gyro3
from ..validation import angle_array_deg, choice, flag
from .continuation import PointResult, Walker
from .designer import EXHAUSTIVE_STEP_DEG, SWEEP_BLOCK, design, point_result
from .problem import DesignOptions, DesignProblem, conditioning_bounds
from .result import DesignResult
from .solve import lqr_bound, verify

__all__ = ["ILL_CONDITIONED_SIGMA", "SWEEP_COLUMNS", "conditioning_tradeoff", "sweep", "sweep_block"]

#: a design with min(sigma_min(M), sigma_min(N_in)) below this is flagged ``ill_conditioned``:
#: the onboard algorithm inverts M (errors amplified by 1/sigma_min(M)), and a nearly singular
#: N_in leaves a direction of rotation almost unsensed (a slow eigenvalue of F); 0.01 is an
#: amplification of 100, about ten times the worst of the well-conditioned optima's range
ILL_CONDITIONED_SIGMA = 0.01

SWEEP_COLUMNS = [
    "theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "J", "J_lqr", "realizable", "closed_form_gap",
    "success", "status", "eigenvalues", "max_real_eig", "sigma_min_output", "sigma_min_input", "ill_conditioned",
    "branch", "n_equal_optima", "n_starts", "n_distinct", "solve_time_s",
]


@dataclass(frozen=True)
class BlockResult:
    """What one block of a sweep returns: its points, with the paper route's bound and band flag."""

    points: list[PointResult]
    realizable: list[bool]


def _route(t: float, physical: bool, weights: tuple[float, float, float]) -> LqrPoint | None:
    if not physical:
        return None
    try:
        return lqr_point(t, "physical", weights)
    except UncontrollableError:
        return None


def sweep_block(args: tuple[np.ndarray, DesignProblem, DesignOptions]) -> list[BlockResult]:
    """The points of one continuation block of a sweep (top-level, so that executors can pickle it).

    ``args = (thetas, problem, options)``; the problem's gyro 2 is moved to each theta. The
    paper's route at each point (:func:`gyroblock.paper_method.lqr_point`) gives J_lqr, the band
    flag and the controllability: the reduced system (7) is built once per point.
    """
    thetas, problem, options = args
    physical = tuple(problem.theta1) == (0.0, 0.0, 0.0) and np.array_equal(problem.objective, np.eye(3))
    routes = [_route(float(t), physical, problem.weights) for t in thetas]
    if physical:
        ctrl = [r is not None for r in routes]
        J_lqrs = [r.J_lqr if r is not None else float("nan") for r in routes]
    else:
        J_lqrs = [lqr_bound(problem.at_theta21(float(t))) for t in thetas]
        ctrl = [bool(np.isfinite(j)) for j in J_lqrs]
    walker = Walker(problem, options)
    points = walker.walk([float(t) for t in thetas], J_lqrs=J_lqrs, controllable=ctrl)
    return [BlockResult(points, [bool(r is not None and r.realizable) for r in routes])]


def _nan_row(t21: float, status: str, J_lqr: float, realizable: bool) -> dict[str, Any]:
    nan = float("nan")
    return dict(theta21_deg=t21, theta3_1_deg=nan, theta3_2_deg=nan, theta3_3_deg=nan, J=nan, J_lqr=J_lqr,
                realizable=realizable, closed_form_gap=nan, success=False, status=status, eigenvalues=None,
                max_real_eig=nan, sigma_min_output=nan, sigma_min_input=nan, ill_conditioned=False, branch=-1,
                n_equal_optima=0, n_starts=0, n_distinct=0, solve_time_s=0.0)


def _row(t21: float, d: DesignResult, realizable: bool, branch: int) -> dict[str, Any]:
    if not d.success:
        row = _nan_row(t21, d.status, d.J_lqr, realizable)
        row.update(n_starts=d.n_starts, solve_time_s=d.solve_time_s)
        return row
    return dict(
        theta21_deg=t21, theta3_1_deg=d.theta3_deg[0], theta3_2_deg=d.theta3_deg[1], theta3_3_deg=d.theta3_deg[2],
        J=d.J, J_lqr=d.J_lqr, realizable=realizable, closed_form_gap=d.closed_form_gap, success=True, status=d.status,
        eigenvalues=tuple(complex(v) for v in d.eigenvalues), max_real_eig=float(np.max(d.eigenvalues.real)),
        sigma_min_output=d.sigma_min_output, sigma_min_input=d.sigma_min_input,
        ill_conditioned=bool(min(d.sigma_min_output, d.sigma_min_input) < ILL_CONDITIONED_SIGMA), branch=branch,
        n_equal_optima=d.n_equal_optima, n_starts=d.n_starts, n_distinct=d.n_distinct, solve_time_s=d.solve_time_s,
    )


def _mirror_source(t: np.ndarray, problem: DesignProblem) -> dict[int, int]:
    """index of a grid point -> index of the point whose mirror image it is (see the module docstring)."""
    if not mirror_applies(problem.theta1, problem.objective):
        return {}
    red = [math.fmod(float(x), 360.0) % 360.0 for x in t]  # exact remainders in [0, 360)
    first: dict[float, int] = {}
    for k, r in enumerate(red):
        first.setdefault(r, k)
    out = {}
    for k, r in enumerate(red):
        if 180.0 < r < 360.0 and first.get(r) == k:
            m = 360.0 - r  # exact (Sterbenz)
            if m in first and first[m] != k:
                out[k] = first[m]
    return out


class _Union:
    def __init__(self) -> None:
        self.parent: dict[Any, Any] = {}

    def find(self, a: Any) -> Any:
        self.parent.setdefault(a, a)
        while self.parent[a] != a:
            self.parent[a] = self.parent[self.parent[a]]
            a = self.parent[a]
        return a

    def join(self, a: Any, b: Any) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[max(ra, rb)] = min(ra, rb)


def _join_blocks(blocks: list[list[PointResult]], problem: DesignProblem, options: DesignOptions, uf: _Union) -> None:
    """Branches continuing across block boundaries: a warm solve from each candidate of a block's
    last point onto the next block's first point; landing on one of its candidates joins them."""
    for b in range(1, len(blocks)):
        last, first = blocks[b - 1][-1], blocks[b][0]
        if not (last.success and first.success):
            continue
        w = Walker(problem, options, homotopy=False, phase1=False)
        prob = problem.at_theta21(first.theta21_deg)
        for c in last.candidates:
            r = w.continue_branch(prob, c)
            if r is None:
                continue
            for d in first.candidates:
                if d.same_orientation(r):
                    uf.join((b - 1, c.lineage), (b, d.lineage))
                    break


def sweep(
    theta21_deg: Any = None,
    free: str = "theta3",
    weights: Any = (1.0, 1.0, 1.0),
    *,
    n_starts: int = 4,
    warm_starts: int = 0,
    grid_step_deg: float = 15.0,
    min_singular_value: float | None = None,
    exhaustive: bool = False,
    executor: Any = None,
    progress: bool | None = None,
) -> pd.DataFrame:
    """Optimal gyro-3 orientation at each theta^2_1 (continuation along the branches of optima).

    Parameters
    ----------
    theta21_deg : array_like
        The sweep points, degrees (default ``np.arange(0, 360, 1.0)``), processed in the order
        given.
    free : {"theta3"}
        Only gyro 3 is optimized per point (use :func:`gyroblock.design` for the joint problems).
    weights : sequence of 3 float
        a_j of criterion (8).
    n_starts, warm_starts : int
        Grid starts where the start grid is screened (first point of a block, a lost branch)
        (>= 1), and at every other point (>= 0).
    grid_step_deg : float
        Step of the deterministic start grid over gyro 3's angles, degrees.
    min_singular_value : float, optional
        Conditioning bound (off by default).
    exhaustive : bool
        As in :func:`gyroblock.design`.
    executor : None, "serial", "process" or concurrent.futures.Executor
        See :mod:`gyroblock.execution`; the rows do not depend on it.
    progress : bool, optional
        Progress report (default: a bar on a terminal for more than 50 points).

    Returns
    -------
    pandas.DataFrame
        One row per point, columns :data:`SWEEP_COLUMNS`: the design of :func:`gyroblock.design`
        at each point (canonical angles, tie-break among equal-J orientations), plus
        ``ill_conditioned`` (min(sigma_min(M), sigma_min(N_in)) < :data:`ILL_CONDITIONED_SIGMA`),
        ``branch`` (an id that changes only where the reported optimum leaves the branch of the
        previous row; -1 without a design) and ``n_equal_optima``. Points where rank W < 3 or no
        stable orientation was found have success False and a status saying why and what was
        searched (numbers NaN).

    Examples
    --------
    >>> import numpy as np, gyroblock as gb
    >>> t = gb.sweep(np.array([40.0, 41.0]))
    >>> t[["theta21_deg", "success", "branch"]].values.tolist()
    [[40.0, True, 0], [41.0, True, 0]]
    """
    choice(free, "free", ("theta3",))
    t = np.arange(0.0, 360.0, 1.0) if theta21_deg is None else angle_array_deg(theta21_deg, "theta21_deg")
    t = np.atleast_1d(t)
    if t.ndim != 1 or t.size == 0:
        raise InvalidParameterError(f"theta21_deg must be a non-empty 1-D array, got shape {t.shape}")
    w = as_weights(weights).a
    exhaustive = flag(exhaustive, "exhaustive")
    if progress is not None:
        progress = flag(progress, "progress")
    options = DesignOptions(n_starts=n_starts, grid_step_deg=grid_step_deg, warm_starts=warm_starts,
                            fine_step_deg=EXHAUSTIVE_STEP_DEG if exhaustive else None)
    b_out, b_in = conditioning_bounds("theta3", min_singular_value, None, None)
    check_executor(executor)
    problem = DesignProblem(theta1=np.zeros(3), theta2=np.array([t[0], 0.0, 90.0]), free="theta3", weights=w,
                            objective=np.eye(3), min_sv_output=b_out, min_sv_input=b_in)
    mirrored = _mirror_source(t, problem)
    solved = [k for k in range(t.size) if k not in mirrored]
    cuts = [solved[k : k + SWEEP_BLOCK] for k in range(0, len(solved), SWEEP_BLOCK)]
    show = (None if t.size > 50 else False) if progress is None else progress
    results = run_chunks(sweep_block, [(t[c], problem, options) for c in cuts], executor=executor, progress=show,
                         desc="sweep theta21", sizes=[len(c) for c in cuts])
    blocks = [r.points for r in results]
    uf = _Union()
    _join_blocks(blocks, problem, options, uf)
    designs: dict[int, tuple[DesignResult, Any, bool]] = {}
    prev_key = None
    for b, (idx, res) in enumerate(zip(cuts, results)):
        for k, p, real in zip(idx, res.points, res.realizable):
            if not p.controllable:
                designs[k] = (None, None, real)  # type: ignore[assignment]
                prev_key = None
                continue
            prev_lineage = None
            if prev_key is not None and prev_key[0] == b:
                prev_lineage = prev_key[1]
            elif prev_key is not None:
                # across a block boundary: the lineage of this block joined to the previous choice
                same = [c.lineage for c in p.candidates if uf.find((b, c.lineage)) == uf.find(prev_key)]
                prev_lineage = same[0] if same else None
            d, c = point_result(problem, p, prev_lineage)
            designs[k] = (d, None if c is None else (b, c.lineage), real)
            prev_key = None if c is None else (b, c.lineage)
    rows: list[dict[str, Any]] = [{} for _ in range(t.size)]
    keys: list[Any] = [None] * t.size
    for k in range(t.size):
        if k in mirrored:
            continue
        d, key, real = designs[k]
        if d is None:
            rows[k] = _nan_row(float(t[k]), "uncontrollable: rank W < 3 (theta21 multiple of 180 deg)", float("nan"),
                               real)
        else:
            rows[k] = _row(float(t[k]), d, real, -1)
            keys[k] = None if key is None else ("solved", uf.find(key))
    for k, m in mirrored.items():
        src = rows[m]
        d, key, real = designs[m]
        if d is None:
            rows[k] = dict(src, theta21_deg=float(t[k]))
            continue
        rows[k] = _mirror_row(float(t[k]), d, problem, real)
        keys[k] = None if key is None or not rows[k]["success"] else ("mirror", uf.find(key))
    ids: dict[Any, int] = {}
    for k in range(t.size):
        if keys[k] is not None:
            rows[k]["branch"] = ids.setdefault(keys[k], len(ids))
    return pd.DataFrame(rows, columns=SWEEP_COLUMNS)


def _mirror_row(t21: float, d: DesignResult, problem: DesignProblem, realizable: bool) -> dict[str, Any]:
    """The row at ``t21`` as the mirror image of the design ``d`` at 360 - t21, verified at t21."""
    if not d.success:
        row = _nan_row(t21, d.status, d.J_lqr, realizable)
        row.update(n_starts=0)
        return row
    th3 = mirror_gyro3(d.theta3_deg)
    prob = problem.at_theta21(t21)
    x = np.concatenate([prob.theta1, prob.theta2, th3])
    ok, why, info = verify(prob, x)
    if not ok:  # cannot happen for an exact symmetry; reported, never hidden
        return _nan_row(t21, f"mirror image of the design at {d.theta21_deg:g} deg rejected: {why}", d.J_lqr,
                        realizable)
    md = d.replace(theta21_deg=t21, theta3_deg=th3, theta2_deg=prob.theta2.copy(), J=info["J"], P=info["P"],
                   F=info["F"], eigenvalues=info["eigenvalues"], sigma_min_output=info["sigma_min_output"],
                   sigma_min_input=info["sigma_min_input"],
                   status=f"{d.status}; mirror image of theta21 = {d.theta21_deg:g} deg", n_starts=0,
                   iterations=0, solve_time_s=0.0)
    return _row(t21, md, realizable, -1)


def conditioning_tradeoff(bounds: Sequence[float] = (0.5, 0.4, 0.3, 0.2, 0.1, 0.05), weights: Any = (1.0, 1.0, 1.0),
                          theta21_deg: float = 40.0, include_unconstrained: bool = True) -> pd.DataFrame:
    """Free six-angle designs (free="gyro2+gyro3") for a range of conditioning bounds.

    Parameters
    ----------
    bounds : sequence of float in (0, 1)
        Bounds on sigma_min(M) and sigma_min(N_in).
    weights : sequence of 3 float
    theta21_deg : float
        The start of gyro 2, degrees.
    include_unconstrained : bool
        Add a row without any conditioning constraint.

    Returns
    -------
    pandas.DataFrame
        One row per bound: the bound, J, the smallest singular values of M and N_in, the angles
        and the status. Shows how J falls as the block is allowed to degenerate (gyros nearly
        parallel, which a real block cannot afford: it amplifies noise).
    """
    rows = []
    cases: list[tuple[float | None, bool]] = [(float(b), True) for b in bounds]
    if include_unconstrained:
        cases.append((None, False))
    for b, cond in cases:
        d = design(theta21_deg, "gyro2+gyro3", weights, min_singular_value=b, conditioning=cond)
        rows.append(dict(
            min_singular_value=b if cond else 0.0, constrained=cond, J=d.J, sigma_min_output=d.sigma_min_output,
            sigma_min_input=d.sigma_min_input, theta2_1_deg=d.theta2_deg[0], theta2_2_deg=d.theta2_deg[1],
            theta2_3_deg=d.theta2_deg[2], theta3_1_deg=d.theta3_deg[0], theta3_2_deg=d.theta3_deg[1],
            theta3_3_deg=d.theta3_deg[2], success=d.success, status=d.status,
        ))
    return pd.DataFrame(rows)
