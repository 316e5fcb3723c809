"""Sweeps: the optimal gyro 3 over a grid of theta^2_1, and the conditioning trade-off.

A sweep is the design of :func:`gyroblock.design` at every point of its grid, nothing else: each
row is :func:`~gyroblock.direct_design.search.search_point` at that point, which depends on the
point, the problem and the options alone, so a row never depends on the other points of the
grid, their order, the executor or the chunking. What a sweep shares is work, not answers: the
points are cut into chunks that an executor may run in parallel; within a process the designs at
the lattice points that near-singular points are continued from are computed once; where the
mirror theta^2_1 -> 360 - theta^2_1 keeps J (:mod:`gyroblock.symmetry`), the rows at t and
360 - t come from one search.

Then, serially: the ``branch`` column. Two consecutive rows are on one branch when the optimum
reported at the first, continued to the second point by a warm solve
(:meth:`~gyroblock.direct_design.continuation.Walker.continue_branch`), lands on the
orientation reported there; a branch id changes where that fails (a jump to another local
optimum, or to another orientation of equal J).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pandas as pd

from ..block import Block, UnsupportedBlockError, as_block, require_gyros
from ..errors import ConvergenceError, InvalidParameterError, UncontrollableError
from ..execution import RunOptions, run_chunks
from ..model import controllability_rank, reduced_system
from ..mounting import ILL_CONDITIONED_SIGMA, mounting_margins, verdict_words
from ..paper_method import LqrPoint, lqr_point
from ..params import criterion_weights
from ..validation import angle_array_deg, choice, memory_budget
from .continuation import PointResult, Walker
from .designer import design, point_result
from .problem import DesignOptions, DesignProblem, as_design_options, conditioning_bounds
from .result import DesignResult
from .search import canonical_point, mirror_point, search_point
from .solve import SOLVED_ORIGINS, Candidate, equal_optima, lqr_bound, swap_for

__all__ = ["BYTES_PER_POINT", "ILL_CONDITIONED_SIGMA", "SWEEP_CHUNK", "SWEEP_COLUMNS", "conditioning_tradeoff", "sweep",
           "sweep_chunk"]


SWEEP_COLUMNS = [
    "theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "J", "J_lqr", "realizable", "closed_form_gap",
    "success", "status", "eigenvalues", "max_real_eig", "sigma_min_output", "sigma_min_input", "ill_conditioned",
    "mounting_margin_deg", "mountable", "mounting", "branch", "n_equal_optima", "n_starts", "n_distinct", "solve_time_s",
]


#: points per chunk of a sweep's work (the rows do not depend on it)
SWEEP_CHUNK = 60
#: memory a sweep holds per point until its table is built: the row (20 columns, about 2 kB as
#: Python objects), the reported candidate (angles, P, F, eigenvalues and their wrappers, about
#: 3 kB) and its share of the remembered lattice designs (measured: 4.6 kB a point over a 1 deg
#: sweep, peak RSS over the 360 rows); 8 kB leaves a margin
BYTES_PER_POINT = 8192.0


@dataclass(frozen=True)
class _Solved:
    """The search at one canonical point of a sweep, with the paper route's bound and band flag."""

    point: PointResult
    realizable: bool


def _route(t: float, weights: tuple[float, float, float]) -> tuple[bool, LqrPoint | None]:
    """(controllable, the paper route's point or None where its Riccati equation has no stabilizing solution)."""
    try:
        return True, lqr_point(t, "physical", weights)
    except UncontrollableError:
        return False, None
    except ConvergenceError:  # within ~1e-6 deg of 180: controllable, no finite LQR bound
        return True, None


def sweep_chunk(args: tuple[np.ndarray, DesignProblem, DesignOptions]) -> list[_Solved]:
    """The searches of one chunk of a sweep's canonical points (top-level, so that executors can pickle it).

    ``args = (thetas, problem, options)``. The paper's route at each point
    (:func:`gyroblock.paper_method.lqr_point`) gives J_lqr, the band flag and the
    controllability in the physical convention (the reduced system (7) built once per point).
    """
    thetas, problem, options = args
    physical = tuple(problem.theta1) == (0.0, 0.0, 0.0) and np.array_equal(problem.objective, np.eye(3))
    out = []
    for t in thetas:
        t = float(t)
        route = None
        if physical:
            controllable, route = _route(t, problem.weights)
            J_lqr = route.J_lqr if route is not None else float("nan")
        else:
            J_lqr = lqr_bound(problem.at_theta21(t))
            controllable = bool(np.isfinite(J_lqr)) or _controllable(problem, t)
        if not controllable:
            out.append(_Solved(PointResult(t, controllable=False), False))
            continue
        p = replace(search_point(problem, options, t), J_lqr=J_lqr)
        out.append(_Solved(p, bool(route is not None and route.realizable)))
    return out


def _controllable(problem: DesignProblem, t: float) -> bool:
    return controllability_rank(reduced_system(problem.at_theta21(t).base_orientation(), problem.weights)) == 3


def _nan_row(t21: float, status: str, J_lqr: float, realizable: bool) -> dict[str, Any]:
    nan = float("nan")
    return dict(theta21_deg=t21, theta3_1_deg=nan, theta3_2_deg=nan, theta3_3_deg=nan, J=nan, J_lqr=J_lqr,
                realizable=realizable, closed_form_gap=nan, success=False, status=status, eigenvalues=None,
                max_real_eig=nan, sigma_min_output=nan, sigma_min_input=nan, ill_conditioned=False,
                mounting_margin_deg=nan, mountable=False, mounting="no design", branch=-1,
                n_equal_optima=0, n_starts=0, n_distinct=0, solve_time_s=0.0)


def _row(t21: float, d: DesignResult, realizable: bool) -> dict[str, Any]:
    if not d.success:
        row = _nan_row(t21, d.status, d.J_lqr, realizable)
        row.update(n_starts=d.n_starts, solve_time_s=d.solve_time_s)
        return row
    return dict(
        theta21_deg=t21, theta3_1_deg=d.theta3_deg[0], theta3_2_deg=d.theta3_deg[1], theta3_3_deg=d.theta3_deg[2],
        J=d.J, J_lqr=d.J_lqr, realizable=realizable, closed_form_gap=d.closed_form_gap, success=True, status=d.status,
        eigenvalues=tuple(complex(v) for v in d.eigenvalues), max_real_eig=float(np.max(d.eigenvalues.real)),
        sigma_min_output=d.sigma_min_output, sigma_min_input=d.sigma_min_input,
        ill_conditioned=bool(min(d.sigma_min_output, d.sigma_min_input) < ILL_CONDITIONED_SIGMA),
        mounting_margin_deg=float("nan"), mountable=False, mounting="", branch=-1,  # by _add_mounting, all at once
        n_equal_optima=d.n_equal_optima, n_starts=d.n_starts, n_distinct=d.n_distinct, solve_time_s=d.solve_time_s,
    )


def _add_mounting(rows: list[dict[str, Any]], gyro1_deg: np.ndarray) -> None:
    """The mounting margin and verdict of every row with a design (gyro 1 at ``gyro1_deg``), computed for all at once."""
    ok = [k for k, r in enumerate(rows) if r["success"]]
    g1 = [float(v) for v in gyro1_deg]
    blocks = [np.array([*g1, rows[k]["theta21_deg"], 0.0, 90.0, rows[k]["theta3_1_deg"],
                        rows[k]["theta3_2_deg"], rows[k]["theta3_3_deg"]]) for k in ok]
    for k, m in zip(ok, mounting_margins(blocks)):
        rows[k].update(mounting_margin_deg=m.margin_deg, mountable=m.mountable, mounting=verdict_words(m))


def _continued_member(problem: DesignProblem, options: DesignOptions, cands: Sequence[Candidate], a: Candidate,
                      t: float) -> Candidate | None:
    """``a`` (one of its point's ``cands``) continued to ``t``.

    A solved optimum is continued by warm sqpmethod solves (substeps where the direct step fails;
    no IPOPT fallback: a branch that sqpmethod cannot follow is a new branch); an orientation derived by symmetry (which
    often has no stable neighbour of its own in the sliver near 180 deg) through its family's
    solved optimum: that one continued, its equal-J orientations derived at ``t``, and the one
    nearest ``a`` taken (the members of a family are 0.3 or more apart in N^3, a branch moves by
    0.01-0.03 per degree).
    """
    walker = Walker(problem, options)
    prob = problem.at_theta21(t)
    if a.origin in SOLVED_ORIGINS:
        return walker.continue_branch(prob, a, fallback=False)
    source = next((c for c in cands if c.family == a.family and c.origin in SOLVED_ORIGINS), None)
    if source is None:
        return None
    r = walker.continue_branch(prob, source, fallback=False)
    if r is None:
        return None
    family = [r, *equal_optima(prob, r, swap_for(prob))]
    return min(family, key=lambda c: float(np.abs(c.N3 - a.N3).max()))


def _branches(problem: DesignProblem, options: DesignOptions, points: Sequence[PointResult | None],
              chosen: Sequence[Candidate | None], canon: Sequence[float]) -> list[int]:
    """Branch ids in row order (-1 without design): a new id wherever a row is not linked to the previous one.

    The link of two rows is computed from the row of the smaller canonical angle to the other, so
    the rows at 360 - t, mirror images of those at t, get the links of their sources without
    another solve.
    """
    ids: list[int] = []
    n = -1
    done: dict[tuple[float, float, int, int], bool] = {}
    for k, c in enumerate(chosen):
        if c is None:
            ids.append(-1)
            continue
        linked = False
        if k and chosen[k - 1] is not None:
            i, j = (k - 1, k) if canon[k - 1] <= canon[k] else (k, k - 1)
            pi, pj = points[i], points[j]
            key = (canon[i], canon[j], _index(pi, chosen[i]), _index(pj, chosen[j]))
            if key not in done:
                r = _continued_member(problem, options, pi.candidates, chosen[i], float(chosen[j].angles[3]))
                done[key] = r is not None and r.same_orientation(chosen[j])
            linked = done[key]
        if not linked:
            n += 1
        ids.append(n)
    return ids


def _index(p: PointResult, c: Candidate) -> int:
    return next(k for k, d in enumerate(p.candidates) if d is c)


def sweep(
    theta21_deg: Any = None,
    free: str = "theta3",
    weights: Any = (1.0, 1.0, 1.0),
    *,
    options: DesignOptions | None = None,
    min_singular_value: Any = None,
    executor: Any = None,
    progress: bool | None = None,
    block: Block | None = None,
    run: RunOptions | None = None,
) -> pd.DataFrame:
    """Optimal gyro-3 orientation at each theta^2_1: the design of :func:`gyroblock.design` at each point.

    Parameters
    ----------
    theta21_deg : array_like
        The sweep points, degrees (default ``np.arange(0, 360, 1.0)``); rows in the order given.
    free : {"theta3"}
        Only gyro 3 is optimized per point (use :func:`gyroblock.design` for the joint problems).
    weights : sequence of 3 float
        a_j of criterion (8).
    options : DesignOptions, optional
        The start grid and exhaustive mode, as in :func:`gyroblock.design`.
    min_singular_value : float or (float, float), optional
        Conditioning bound (none by default), as in :func:`gyroblock.design`.
    executor : None, "serial", "process" or concurrent.futures.Executor
        See :mod:`gyroblock.execution`; the rows do not depend on it.
    progress : bool, optional
        Progress report (default: a bar on a terminal for more than 50 points).
    run : RunOptions, optional
        ``executor``, ``n_workers``, ``chunk_size`` (canonical points a chunk, default
        :data:`SWEEP_CHUNK`) and ``progress`` in one object (:class:`gyroblock.RunOptions`),
        instead of the two keywords above.
    block : Block, optional
        The block swept: the paper's placement with gyro 3 free (:meth:`gyroblock.Block.paper`;
        its gyro 1 and convention are used, gyro 2 goes to each theta^2_1). Default: the
        physical convention's.

    Returns
    -------
    pandas.DataFrame
        One row per point, columns :data:`SWEEP_COLUMNS`: at each point the design that
        ``gyroblock.design(t, ...)`` returns with the same options (success, J, angles, status),
        plus ``ill_conditioned`` (min(sigma_min(M), sigma_min(N_in)) < :data:`ILL_CONDITIONED_SIGMA`),
        ``mounting_margin_deg``, ``mountable`` and ``mounting`` (the margin and the verdict in
        words, :mod:`gyroblock.mounting`),
        ``branch`` (module docstring; -1 without a design) and ``n_equal_optima``. Points where
        rank W < 3 or no stable orientation was found have success False and a status saying why
        and what was searched (numbers NaN).

    Raises
    ------
    InvalidParameterError
        Bad points or options.
    ResourceLimitError
        More points than the memory limit allows (:data:`BYTES_PER_POINT` each).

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
    memory_budget(BYTES_PER_POINT * t.size, f"a sweep of {t.size} points (theta21_deg)")
    w = criterion_weights(weights).a
    settings = RunOptions.resolve(run, executor=executor, progress=progress)
    options = DesignOptions() if options is None else as_design_options(options)
    b_out, b_in = conditioning_bounds("theta3", min_singular_value)
    template = Block.paper(0.0) if block is None else _sweep_block(block)
    problem = DesignProblem(theta1=np.array(template.angles_deg[0]), theta2=np.array([0.0, 0.0, 90.0]), free="theta3",
                            weights=w, objective=np.eye(3), min_sv_output=b_out, min_sv_input=b_in)
    reduced = [math.fmod(float(x), 360.0) % 360.0 for x in t]  # exact remainders in [0, 360)
    canon = [canonical_point(problem, r) for r in reduced]
    todo = sorted(set(canon))
    size = settings.chunk_size or SWEEP_CHUNK
    cuts = [np.array(todo[k : k + size]) for k in range(0, len(todo), size)]
    given = run is not None or progress is not None
    show = settings.progress if given else (None if t.size > 50 else False)
    results = run_chunks(sweep_chunk, [(c, problem, options) for c in cuts], executor=settings.executor,
                         n_workers=settings.n_workers, progress=show, desc="sweep theta21", sizes=[len(c) for c in cuts])
    df = pd.DataFrame(_rows(problem, options, reduced, canon, dict(zip(todo, results))), columns=SWEEP_COLUMNS)
    df.attrs["block"] = template.to_dict()
    return df


def _rows(problem: DesignProblem, options: DesignOptions, reduced: Sequence[float], canon: Sequence[float],
          solved: dict[float, _Solved]) -> list[dict[str, Any]]:
    """The table's rows in grid order: each point's design (the mirror image where its canonical
    point is 360 - t), the mounting margins of all rows at once, then the branch ids."""
    rows: list[dict[str, Any]] = []
    points: list[PointResult | None] = []
    chosen: list[Candidate | None] = []
    for r, c in zip(reduced, canon):
        s = solved[c]
        if not s.point.controllable:
            rows.append(_nan_row(r, s.point.status, float("nan"), s.realizable))
            points.append(None)
            chosen.append(None)
            continue
        p = s.point if c == r else mirror_point(problem, s.point, r)
        d, cand = point_result(problem, p)
        rows.append(_row(r, d, s.realizable))
        points.append(p)
        chosen.append(cand)
    _add_mounting(rows, problem.theta1)
    for row, b in zip(rows, _branches(problem, options, points, chosen, canon)):
        row["branch"] = b
    return rows


def _sweep_block(block: Any) -> Block:
    b = require_gyros(as_block(block), 3, "gb.sweep", identical=True)
    if not b.is_paper_placement or not b.free_mask[2].all():
        raise UnsupportedBlockError("gb.sweep sweeps theta^2_1 of the paper's placement with gyro 3 free "
                                    f"(gb.Block.paper(theta21_deg)), got {b!r}")
    return b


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
        d = design(theta21_deg, "gyro2+gyro3", weights, min_singular_value=b if cond else 0.0)
        rows.append(dict(
            min_singular_value=b if cond else 0.0, constrained=cond, J=d.J, sigma_min_output=d.sigma_min_output,
            sigma_min_input=d.sigma_min_input, theta2_1_deg=d.theta2_deg[0], theta2_2_deg=d.theta2_deg[1],
            theta2_3_deg=d.theta2_deg[2], theta3_1_deg=d.theta3_deg[0], theta3_2_deg=d.theta3_deg[1],
            theta3_3_deg=d.theta3_deg[2], success=d.success, status=d.status,
        ))
    return pd.DataFrame(rows)
