"""The direct design: minimize the transient cost J over the orientation (CasADi NLP, IPOPT).

:func:`design` is the entry point for one problem: gyro 3 at a fixed theta^2_1 (free="theta3"),
theta^2_1 joining gyro 3 (free="theta21+theta3", started from a coarse continuation sweep), or
all six angles of gyros 2 and 3 with conditioning constraints (free="gyro2+gyro3").
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InvalidParameterError, UncontrollableError
from ..model import controllability_rank, reduced_system
from ..params import as_weights
from ..validation import choice, finite_array, finite_scalar
from .continuation import continuation, design_theta3
from .nlp import FREE_SETS
from .problem import EXHAUSTIVE_STEP_DEG, DesignOptions, DesignProblem, conditioning_bounds, objective_matrix_of
from .result import DesignResult, failed_result
from .solve import lqr_bound, run
from .starts import grid_starts

__all__ = ["JOINT_COARSE_STEP_DEG", "SWEEP_BLOCK", "design", "design_free", "design_joint"]

#: points per continuation block: the block structure, not the executor, fixes the warm starts,
#: so serial and parallel sweeps give identical rows
SWEEP_BLOCK = 24
#: step of the coarse theta21 sweep that starts the joint design, degrees
JOINT_COARSE_STEP_DEG = 2.0


def design(
    theta21_deg: float = 40.0,
    free: str = "theta3",
    weights: Any = (1.0, 1.0, 1.0),
    *,
    x0_deg: Any = None,
    n_starts: int = 4,
    min_singular_value: float | None = None,
    min_sv_output: float | None = None,
    min_sv_input: float | None = None,
    y0: Any = None,
    objective_matrix: Any = None,
    gyro1_deg: Any = (0.0, 0.0, 0.0),
    grid_step_deg: float = 15.0,
    exhaustive: bool = False,
    conditioning: bool = True,
) -> DesignResult:
    """Minimize the transient cost J over the orientation (direct NLP, IPOPT).

    J = trace(W P) with ``F^T P + P F + (I + F^T diag(a) F) = 0`` for the linearized inverse
    problem y' = F y, F = -M^{-1} N_in (tau = (H/A) t units); W = I unless ``y0`` or
    ``objective_matrix`` says otherwise. Stability (F Hurwitz) is a constraint.

    Parameters
    ----------
    theta21_deg : float
        theta^2_1, degrees (fixed for free="theta3"; the start of free="gyro2+gyro3"; ignored for
        free="theta21+theta3", which searches it).
    free : {"theta3", "theta21+theta3", "gyro2+gyro3"}
        Which angles are free. Gyro 1 is always the block reference.
    weights : sequence of 3 float
        a_j of criterion (8).
    x0_deg : array_like, shape (3,), optional
        An extra start for gyro 3 (for instance the neighbour's optimum in a sweep), degrees.
    n_starts : int
        Number of best stable points of the deterministic start grid to solve from (>= 1).
    min_singular_value : float in (0, 1), optional
        Lower bound on the smallest singular values of M and N_in; default 0.3 for
        free="gyro2+gyro3" and off otherwise. ``min_sv_output``/``min_sv_input`` set them apart.
    min_sv_output, min_sv_input : float in (0, 1), optional
    y0 : array_like (3,), optional
        Minimize y0^T P y0 instead of trace(P).
    objective_matrix : (3, 3) array_like, optional
        Minimize trace(W P) for a symmetric PSD W.
    gyro1_deg : array_like (3,)
        Gyro 1's angles, degrees ((180, 0, 0) with weights a_1 = 0 gives the paper-printed
        convention).
    grid_step_deg : float
        Step of the deterministic start grid over gyro 3's angles, degrees (in (0, 90]).
    exhaustive : bool
        Where the start grid and phase 1 find no stable orientation, also scan a 6 deg grid
        (about 0.6 s a point): finds the thin slivers of the stable set near n13 = 0.
    conditioning : bool
        False drops every conditioning constraint (to show the degenerate designs they
        prevent); the bounds above must then be left at None.

    Returns
    -------
    DesignResult
        ``success`` False (with IPOPT's status or the reason) when no verified optimum exists.

    Raises
    ------
    InvalidParameterError
        Unknown ``free``, NaN angles or starts, a conditioning bound outside (0, 1), bad
        ``n_starts`` or ``grid_step_deg``.
    UncontrollableError
        free="theta3" at a theta21 where rank W < 3.

    Notes
    -----
    Start strategy: the ``n_starts`` best stable points of the grid (near-duplicates removed);
    where there are none, phase 1 minimizes the spectral abscissa from the least unstable ones;
    optima with equal F are one design (the gyro's 180 deg turn about its spin axis gives the
    same F) and are reported once, in the canonical form theta_2 >= 0.

    Examples
    --------
    >>> import gyroblock as gb
    >>> d = gb.design(40.0)
    >>> d.success, round(d.J, 4), round(d.closed_form_gap, 9)
    (True, 12.3522, 0.0)
    """
    choice(free, "free", FREE_SETS)
    w = as_weights(weights).a
    t21 = finite_scalar(theta21_deg, "theta21_deg")
    th1 = finite_array(gyro1_deg, "gyro1_deg", shape=(3,))
    options = DesignOptions(n_starts=n_starts, grid_step_deg=grid_step_deg,
                            fine_step_deg=EXHAUSTIVE_STEP_DEG if exhaustive else None)
    extra = None if x0_deg is None else finite_array(x0_deg, "x0_deg", shape=(3,))
    W = objective_matrix_of(y0, objective_matrix)
    if conditioning:
        b_out, b_in = conditioning_bounds(free, min_singular_value, min_sv_output, min_sv_input)
    elif any(v is not None for v in (min_singular_value, min_sv_output, min_sv_input)):
        raise InvalidParameterError("conditioning=False takes no min_singular_value/min_sv_output/min_sv_input")
    else:
        b_out = b_in = 0.0
    problem = DesignProblem(theta1=th1, theta2=np.array([t21, 0.0, 90.0]), free=free, weights=w, objective=W,
                            min_sv_output=b_out, min_sv_input=b_in)
    if free == "theta3":
        rs = reduced_system(problem.base_orientation(), w)
        if controllability_rank(rs) < 3:
            raise UncontrollableError(
                f"theta21_deg={t21!r}: rank W = rank[b, Cb, C^2 b] < 3 (theta^2_1 a multiple of 180 deg for the "
                "paper's placement); expected a controllable reduced system (7)"
            )
        return design_theta3(problem, options, None if extra is None else [extra])[0]
    if free == "theta21+theta3":
        return design_joint(problem, options)
    return design_free(problem, options, extra)


def design_joint(problem: DesignProblem, options: DesignOptions) -> DesignResult:
    """theta21 joins the free set; started from the best points of a coarse (2 deg) continuation sweep."""
    coarse = np.arange(1.0, 360.0, JOINT_COARSE_STEP_DEG)
    prob = problem.at_theta21(coarse[0])
    point = prob.with_free("theta3")
    cands: list[DesignResult] = []
    for k in range(0, coarse.size, SWEEP_BLOCK):
        cands += [d for d in continuation(coarse[k : k + SWEEP_BLOCK], point, DesignOptions(
            options.n_starts, options.grid_step_deg, 1)) if d is not None and d.success]
    if not cands:
        return failed_result(prob, "no stable orientation found on the coarse theta21 sweep", float("nan"),
                             coarse.size)
    cands.sort(key=lambda d: d.J)
    top = cands[: options.n_starts]
    starts = [np.concatenate([prob.theta1, d.theta2_deg, d.theta3_deg]) for d in top]
    res, _ = run(prob, starts, float("nan"))
    if not res.success or res.J > top[0].J:
        # the NLP did not improve on the best start, itself a verified feasible point of the joint problem
        res = top[0].replace(free=prob.free, status=top[0].status)
    return res.replace(J_lqr=lqr_bound(prob.at_theta21(res.theta2_deg[0])), n_starts=coarse.size + len(starts))


def design_free(problem: DesignProblem, options: DesignOptions, extra: np.ndarray | None = None) -> DesignResult:
    """All six angles of gyros 2 and 3 free, with the conditioning constraints."""
    th1, th2 = problem.theta1, problem.theta2
    grid, note = grid_starts(problem.with_free("theta3", conditioning=False), options.n_starts, options.grid_step_deg)
    starts = [np.concatenate([th1, th2, g[6:]]) for g in grid]
    rng = np.random.default_rng(0)  # seeded perturbations of gyro 2 widen the search, reproducibly
    starts += [np.concatenate([th1, th2 + rng.uniform(-30.0, 30.0, 3), g[6:]]) for g in grid]
    if extra is not None:
        starts.insert(0, np.concatenate([th1, th2, extra]))
    res, _ = run(problem, starts, float("nan"), note)
    return res
