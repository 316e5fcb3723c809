"""Gyro 3's design at one theta^2_1 and its continuation along theta^2_1.

:func:`design_theta3` solves one point from grid starts (or from warm starts, falling back to a
full grid restart with phase 1 from them when they are lost). :func:`continuation` walks a
contiguous block of theta^2_1, continuing every distinct local optimum of the previous point (a
branch) into the next.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..model import controllability_rank, reduced_system
from .problem import DesignOptions, DesignProblem
from .result import DesignResult
from .solve import lqr_bound, run
from .starts import grid_starts

__all__ = ["continuation", "design_theta3"]


def design_theta3(problem: DesignProblem, options: DesignOptions, warm: Sequence[np.ndarray] | None = None,
                  J_lqr: float | None = None, use_grid: bool = True) -> tuple[DesignResult, list[np.ndarray]]:
    """The optimal gyro 3 of ``problem`` (free="theta3") and the angles of every optimum found.

    Parameters
    ----------
    problem : DesignProblem
    options : DesignOptions
    warm : sequence of (9,) or (3,) arrays, optional
        Extra starts for gyro 3 (their last three entries are gyro 3's angles, degrees).
    J_lqr : float, optional
        The LQR bound if already known.
    use_grid : bool
        Also solve from the ``n_starts`` best grid points; without them, and when every warm
        start is lost, the point is solved again with the grid (phase 1 started from the warm
        starts).
    """
    if J_lqr is None:
        J_lqr = lqr_bound(problem)
    fixed = np.concatenate([problem.theta1, problem.theta2])
    starts = [np.concatenate([fixed, np.asarray(e, float)[-3:]]) for e in (warm or [])]
    note = ""
    if use_grid or not starts:
        grid, note = grid_starts(problem, options.n_starts, options.grid_step_deg, phase1_from=starts,
                                 fine_step_deg=options.fine_step_deg)
        starts += grid
    res, branches = run(problem, starts, J_lqr, note)
    if not res.success and not use_grid:  # the warm starts were lost: full restart, phase 1 from them
        return design_theta3(problem, options, warm, J_lqr, use_grid=True)
    return res, branches


def continuation(thetas: Sequence[float], problem: DesignProblem, options: DesignOptions,
                 on_point: Callable[[int], Any] | None = None, J_lqrs: Sequence[float | None] | None = None
                 ) -> list[DesignResult | None]:
    """Designs along a contiguous block of theta21, each warm-started from the neighbour's optima.

    Every distinct local optimum of the previous point is continued (a branch);
    ``options.warm_starts`` grid starts are added at each warm-started point, and a full grid
    restart is made where all branches fail. Points where rank W < 3 give None (and cut the
    branches).
    """
    out: list[DesignResult | None] = []
    branches: list[np.ndarray] = []
    for k, t in enumerate(thetas):
        prob = problem.at_theta21(float(t))
        rs = reduced_system(prob.base_orientation(), prob.weights)
        if controllability_rank(rs) < 3:
            out.append(None)
            branches = []
        else:
            J_lqr = None if J_lqrs is None else J_lqrs[k]
            if branches:
                warm = [np.concatenate([prob.theta1, prob.theta2, b[6:]]) for b in branches]
                if options.warm_starts:
                    warm += grid_starts(prob, options.warm_starts, options.grid_step_deg)[0]
                d, branches = design_theta3(prob, options, warm, J_lqr, use_grid=False)
            else:
                d, branches = design_theta3(prob, options, None, J_lqr)
            out.append(d)
        if on_point is not None:
            on_point(1)
    return out
