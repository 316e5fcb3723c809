"""Sweeps: the optimal gyro 3 over a grid of theta^2_1, and the conditioning trade-off.

A sweep cuts the grid into contiguous blocks of :data:`~gyroblock.direct_design.designer.SWEEP_BLOCK`
points; within a block each point is warm-started from its neighbour's optima
(:func:`~gyroblock.direct_design.continuation.continuation`), the first point of a block from
the start grid. Blocks are independent, so an executor runs them in parallel and the rows are
identical to a serial run.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from ..errors import InvalidParameterError, UncontrollableError
from ..execution import check_executor, run_chunks
from ..paper_method import paper_route
from ..params import as_weights
from ..validation import choice, finite_array
from .continuation import continuation
from .designer import EXHAUSTIVE_STEP_DEG, SWEEP_BLOCK, design
from .problem import DesignOptions, DesignProblem, conditioning_bounds
from .result import DesignResult

__all__ = ["SWEEP_COLUMNS", "conditioning_tradeoff", "sweep", "sweep_block"]

SWEEP_COLUMNS = [
    "theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "J", "J_lqr", "realizable", "closed_form_gap",
    "success", "status", "eigenvalues", "max_real_eig", "sigma_min_output", "sigma_min_input", "n_starts",
    "n_distinct", "solve_time_s",
]


def _row(t21: float, d: DesignResult | None, status: str | None, realizable: bool, J_lqr: float) -> dict[str, Any]:
    if d is None:
        nan = float("nan")
        return dict(theta21_deg=t21, theta3_1_deg=nan, theta3_2_deg=nan, theta3_3_deg=nan, J=nan, J_lqr=J_lqr,
                    realizable=realizable, closed_form_gap=nan, success=False, status=status, eigenvalues=None,
                    max_real_eig=nan, sigma_min_output=nan, sigma_min_input=nan, n_starts=0, n_distinct=0,
                    solve_time_s=0.0)
    ok = d.success
    return dict(
        theta21_deg=t21, theta3_1_deg=d.theta3_deg[0], theta3_2_deg=d.theta3_deg[1], theta3_3_deg=d.theta3_deg[2],
        J=d.J, J_lqr=d.J_lqr, realizable=realizable, closed_form_gap=d.closed_form_gap, success=ok, status=d.status,
        eigenvalues=tuple(complex(v) for v in d.eigenvalues) if ok else None,
        max_real_eig=float(np.max(d.eigenvalues.real)) if ok else float("nan"),
        sigma_min_output=d.sigma_min_output, sigma_min_input=d.sigma_min_input, n_starts=d.n_starts,
        n_distinct=d.n_distinct, solve_time_s=d.solve_time_s,
    )


def sweep_block(args: tuple[np.ndarray, DesignProblem, DesignOptions]) -> list[dict[str, Any]]:
    """The rows of one continuation block of a sweep (top-level, so that executors can pickle it).

    ``args = (thetas, problem, options)``; the problem's gyro 2 is moved to each theta.
    """
    thetas, problem, options = args
    physical = tuple(problem.theta1) == (0.0, 0.0, 0.0)
    routes = {}
    J_lqrs = []
    for t in thetas:
        try:
            routes[float(t)] = paper_route(float(t), "physical", problem.weights) if physical else None
        except UncontrollableError:
            routes[float(t)] = None
        r = routes[float(t)]
        J_lqrs.append(None if r is None else r.J_lqr)
    designs = continuation(thetas, problem, options, J_lqrs=J_lqrs)
    rows = []
    for t, d in zip(thetas, designs):
        r = routes[float(t)]
        if d is None:
            rows.append(_row(float(t), None, "uncontrollable: rank W < 3 (theta21 multiple of 180 deg)", False,
                             float("nan")))
        else:
            rows.append(_row(float(t), d, None, bool(r is not None and r.realizable), d.J_lqr))
    return rows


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
    """Optimal gyro-3 orientation at each theta^2_1 (continuation: warm start from the neighbour).

    Parameters
    ----------
    theta21_deg : array_like
        The sweep points, degrees (default ``np.arange(0, 360, 1.0)``).
    free : {"theta3"}
        Only gyro 3 is optimized per point (use :func:`gyroblock.design` for the joint problems).
    weights : sequence of 3 float
        a_j of criterion (8).
    n_starts, warm_starts : int
        Grid starts at each block's first point (>= 1) and at every other point (>= 0).
    grid_step_deg : float
        Step of the deterministic start grid over gyro 3's angles, degrees.
    min_singular_value : float, optional
        Conditioning bound (off by default).
    exhaustive : bool
        As in :func:`gyroblock.design` (slow where no stable orientation exists).
    executor : None, "serial", "process" or concurrent.futures.Executor
        See :mod:`gyroblock.execution`; the rows do not depend on it.
    progress : bool, optional
        Progress report (default: a bar on a terminal for more than 50 points).

    Returns
    -------
    pandas.DataFrame
        One row per point, columns :data:`SWEEP_COLUMNS`. Points where rank W < 3 or no stable
        orientation exists have success False and a status saying why (numbers NaN).

    Examples
    --------
    >>> import numpy as np, gyroblock as gb
    >>> t = gb.sweep(np.array([40.0, 41.0]))
    >>> t[["theta21_deg", "success"]].values.tolist()
    [[40.0, True], [41.0, True]]
    """
    choice(free, "free", ("theta3",))
    t = np.arange(0.0, 360.0, 1.0) if theta21_deg is None else finite_array(theta21_deg, "theta21_deg")
    t = np.atleast_1d(t)
    if t.ndim != 1 or t.size == 0:
        raise InvalidParameterError(f"theta21_deg must be a non-empty 1-D array, got shape {t.shape}")
    w = as_weights(weights).a
    options = DesignOptions(n_starts=n_starts, grid_step_deg=grid_step_deg, warm_starts=warm_starts,
                            fine_step_deg=EXHAUSTIVE_STEP_DEG if exhaustive else None)
    b_out, b_in = conditioning_bounds("theta3", min_singular_value, None, None)
    check_executor(executor)
    problem = DesignProblem(theta1=np.zeros(3), theta2=np.array([t[0], 0.0, 90.0]), free="theta3", weights=w,
                            objective=np.eye(3), min_sv_output=b_out, min_sv_input=b_in)
    blocks = [t[k : k + SWEEP_BLOCK] for k in range(0, t.size, SWEEP_BLOCK)]
    show = (None if t.size > 50 else False) if progress is None else bool(progress)
    rows = run_chunks(sweep_block, [(b, problem, options) for b in blocks], executor=executor, progress=show,
                      desc="sweep theta21", sizes=[len(b) for b in blocks])
    return pd.DataFrame(rows, columns=SWEEP_COLUMNS)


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
