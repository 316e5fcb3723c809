"""The direct design: minimize the transient cost J over the orientation (CasADi NLP).

:func:`design` is the entry point for one problem: gyro 3 at a fixed theta^2_1 (free="theta3"),
theta^2_1 joining gyro 3 (free="theta21+theta3", started from a coarse continuation over
theta^2_1), or all six angles of gyros 2 and 3 with conditioning constraints (free="gyro2+gyro3").
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ..error_budget import as_budget
from ..block import Block, UnsupportedBlockError, require_gyros
from ..errors import InvalidParameterError, UncontrollableError
from ..execution import progress_bar
from ..model import controllability_rank, reduced_system
from ..estimation import Onboard, as_estimator
from ..params import criterion_weights
from ..redundancy import RedundantDesign, RedundantDesignOptions, design_redundant
from ..redundancy.nlp import CRITERIA as REDUNDANT_CRITERIA
from ..symmetry import mirror_applies
from ..validation import angle_array_deg, angle_deg, choice, flag, positive_scalar
from .continuation import PointResult, Walker
from .nlp import FREE_SETS
from .noise_criterion import design_transient_noise
from .problem import DesignOptions, DesignProblem, as_design_options, conditioning_bounds, objective_matrix_of
from .result import DesignResult, failed_result
from .search import search_point
from .solve import Candidate, lqr_bound, merge, solve_ipopt
from .starts import grid_starts
from .tiebreak import choose

__all__ = ["CRITERIA", "JOINT_COARSE_STEP_DEG", "JOINT_POLISH", "block_problem", "design", "design_free", "design_joint",
           "design_problem", "point_result", "redundant_block_design"]

#: step of the coarse theta21 continuation that starts the joint design, degrees
JOINT_COARSE_STEP_DEG = 3.0
#: local minima of the coarse J(theta21) profile polished by the joint NLP
JOINT_POLISH = 3
#: the criteria of :func:`design`
CRITERIA = ("transient", "transient+noise")


def point_result(problem: DesignProblem, point: PointResult) -> tuple[DesignResult, Candidate | None]:
    """The :class:`DesignResult` of one point's candidates (chosen by the tie-break) and the choice."""
    prob = problem.at_theta21(point.theta21_deg)
    if not point.candidates:
        return failed_result(prob, point.status, point.J_lqr, point.n_starts, point.iterations, point.search), None
    c, n_eq = choose(point.candidates)
    x = c.angles
    record = replace(point.search, solver_status=c.status) if point.search is not None else None
    return DesignResult(
        theta21_deg=float(point.theta21_deg), theta3_deg=x[6:].copy(), theta2_deg=x[3:6].copy(),
        theta1_deg=x[:3].copy(), free=problem.free, J=c.J, P=c.P.copy(), F=c.F.copy(),
        eigenvalues=c.eigenvalues.copy(), J_lqr=point.J_lqr, success=True,
        status=record.status if record is not None else c.status, sigma_min_output=c.sigma_min_output,
        sigma_min_input=c.sigma_min_input, min_singular_value=problem.bound, weights=problem.weights,
        n_starts=point.n_starts, n_distinct=point.n_distinct, iterations=point.iterations,
        solve_time_s=point.solve_time_s, n_equal_optima=n_eq, search=record,
    ), c


def design(
    block: float | Block = 40.0,
    free: str | None = None,
    weights: Any = (1.0, 1.0, 1.0),
    *,
    x0_deg: Any = None,
    min_singular_value: Any = None,
    objective: Any = None,
    options: DesignOptions | None = None,
    progress: bool | None = None,
    criterion: str = "transient",
    noise_weight: float = 0.0,
    budget: Any = None,
    estimator: Any = None,
    cutoff_hz: float | None = None,
    include_static: bool = False,
) -> DesignResult | RedundantDesign:
    """Minimize the transient cost J over the orientation (direct NLP), optionally plus noise.

    J = trace(W P) with ``F^T P + P F + (I + F^T diag(a) F) = 0`` for the linearized inverse
    problem y' = F y, F = -M^{-1} N_in (tau = (H/A) t); stability (F Hurwitz) is a constraint.

    Parameters
    ----------
    block : float or Block
        theta^2_1 in degrees (the paper's placement, physical convention; the start of
        free="gyro2+gyro3", ignored by free="theta21+theta3"), or a :class:`gyroblock.Block` of
        three gyros whose free angles say what to design (:func:`block_problem`). A block of
        n != 3 gyros goes to :func:`redundant_block_design`.
    free : {"theta3", "theta21+theta3", "gyro2+gyro3"}, optional
        Which angles are free (default "theta3", or the block's). Gyro 1 is the reference.
    weights : sequence of 3 float
        a_j of criterion (8) (:func:`gyroblock.params.criterion_weights`).
    x0_deg : array_like (3,), optional
        An extra start for gyro 3, degrees (:mod:`~gyroblock.direct_design.search`).
    min_singular_value : float or (float, float), optional
        Lower bound on sigma_min(M) and sigma_min(N_in) (or one each), in [0, 1); 0 drops it;
        default 0.3 for free="gyro2+gyro3", none otherwise.
    objective : array_like (3,) or (3, 3), optional
        y0 (minimize y0^T P y0) or a symmetric PSD W (minimize trace(W P)); default I.
    options : DesignOptions, optional
        The start grid (``n_starts``, ``grid_step_deg``) and ``exhaustive`` mode.
    progress : bool, optional
        Progress of the joint and six-angle designs (default: a bar on a terminal only).
    criterion : {"transient", "transient+noise"}
        "transient+noise": ``J + noise_weight * E``, E the stationary noise variance of the
        onboard estimate at the budget's rate (:mod:`gyroblock.direct_design.noise_criterion`).
    noise_weight : float
        >= 0, the weight of E.
    budget : ErrorBudget, optional
        Needed by "transient+noise"; with any criterion the result reports ``noise_rms_rad_s``
        of ``estimator`` for the designed orientation.
    estimator : Estimator or str, optional
        Whose noise (:mod:`gyroblock.estimation.estimators`): an estimator object, or a name of
        the registry with ``cutoff_hz`` as its tuning; default the paper's algorithm (2).
        "transient+noise" takes one that integrates (2), e.g. ``CompensatedFilter(cutoff_hz=50.0)``.
    cutoff_hz : float, optional
        The tuning of an estimator given by name (the filter's cutoff, Hz).
    include_static : bool
        "transient+noise": add the budget's first-order static error to E.

    Returns
    -------
    DesignResult
        ``success`` False (the record says what was searched) when no verified optimum exists;
        ``block``, ``search``, and the mounting margin and verdict (``mounting``, ``mountable``).

    Raises
    ------
    InvalidParameterError
        A bad argument, named; :class:`~gyroblock.block.UnsupportedBlockError` for a block it
        cannot design; UncontrollableError at a theta21 where rank W < 3 (free="theta3").

    Examples
    --------
    >>> import gyroblock as gb
    >>> d = gb.design(40.0)
    >>> d.success, round(d.J, 4), abs(d.closed_form_gap) < 1e-9
    (True, 12.3522, True)
    """
    if isinstance(block, Block) and block.n != 3:
        return redundant_block_design(block, criterion, weights, options, free=free, x0_deg=x0_deg,
                                      min_singular_value=min_singular_value, objective=objective, budget=budget,
                                      estimator=estimator, cutoff_hz=cutoff_hz, noise_weight=noise_weight,
                                      include_static=include_static)
    problem, template = design_problem(block, free, weights, min_singular_value, objective)
    options = DesignOptions() if options is None else as_design_options(options)
    bud, noise_weight, include_static = _criterion_args(criterion, budget, noise_weight, include_static)
    if progress is not None:
        progress = flag(progress, "progress")
    extra = None if x0_deg is None else angle_array_deg(x0_deg, "x0_deg", shape=(3,))
    est = as_estimator(estimator, cutoff_hz)
    if criterion == "transient+noise":
        starts = None if extra is None else [np.concatenate([problem.theta1, problem.theta2, extra])]
        return design_transient_noise(problem, options, noise_weight, bud, est, include_static=include_static,
                                      extra_starts=starts).replace(template=template)
    result = _transient_design(problem, options, extra, progress).replace(template=template)
    if bud is None or not result.success:
        return result
    return result.replace(noise_rms_rad_s=est.noise_rms_rad_s(Onboard.of(result.orientation, None, bud)))


def redundant_block_design(block: Block, criterion: str, weights: Any, options: Any, **others: Any) -> RedundantDesign:
    """:func:`design` of a block of n != 3 gyros: :func:`gyroblock.redundancy.design_redundant`.

    ``criterion`` one of :data:`gyroblock.redundancy.nlp.CRITERIA` ("transient" J, "floor" the
    static floor and noise, "one-failure"), ``options`` None or a
    :class:`~gyroblock.redundancy.RedundantDesignOptions` (its weights replaced by ``weights``);
    the arguments of the three-gyro design (``others``) must keep their defaults.
    """
    defaults = {"free": None, "x0_deg": None, "min_singular_value": None, "objective": None, "budget": None,
                "estimator": None, "cutoff_hz": None, "noise_weight": 0.0, "include_static": False}
    given = sorted(k for k, v in others.items() if v is not defaults[k] and v != defaults[k])
    if given:
        raise UnsupportedBlockError(f"gb.design of a block of {block.n} gyros takes criterion, weights and options "
                                    f"(a RedundantDesignOptions) only, got {', '.join(given)}")
    if criterion not in REDUNDANT_CRITERIA:
        raise UnsupportedBlockError(f"gb.design of a block of {block.n} gyros supports criteria "
                                    f"{', '.join(REDUNDANT_CRITERIA)}, got {criterion!r}")
    if options is not None and not isinstance(options, RedundantDesignOptions):
        raise UnsupportedBlockError(f"gb.design of a block of {block.n} gyros takes options=RedundantDesignOptions(...), "
                                    f"got {type(options).__name__}")
    opts = replace(options or RedundantDesignOptions(), weights=tuple(float(v) for v in criterion_weights(weights).a))
    return design_redundant(block, criterion, opts)


def _criterion_args(criterion: str, budget: Any, noise_weight: Any, include_static: Any
                    ) -> tuple[Any, float, bool]:
    """(budget, noise weight, include_static) of :func:`design`'s criterion, checked together."""
    choice(criterion, "criterion", CRITERIA)
    include_static = flag(include_static, "include_static")
    bud = None if budget is None else as_budget(budget)
    if criterion == "transient+noise":
        if bud is None:
            raise InvalidParameterError('criterion="transient+noise" needs budget=gb.ErrorBudget(...) (its rate and noise)')
        return bud, positive_scalar(noise_weight, "noise_weight", allow_zero=True), include_static
    if noise_weight != 0.0 or include_static:
        raise InvalidParameterError('noise_weight and include_static apply to criterion="transient+noise" only')
    return bud, 0.0, include_static


def design_problem(block: Any, free: str | None, weights: Any, min_singular_value: Any, objective: Any
                   ) -> tuple[DesignProblem, Block | None]:
    """The validated :class:`DesignProblem` of :func:`design`'s arguments, and the block asked for (None: a float)."""
    template = None
    if isinstance(block, Block):
        t21, free, gyro1, template = block_problem(block, free)
    else:
        t21, gyro1 = angle_deg(block, "theta21_deg"), (0.0, 0.0, 0.0)
    free = "theta3" if free is None else free
    choice(free, "free", FREE_SETS)
    b_out, b_in = conditioning_bounds(free, min_singular_value)
    return DesignProblem(theta1=np.asarray(gyro1, float), theta2=np.array([t21, 0.0, 90.0]), free=free,
                         weights=criterion_weights(weights).a, objective=objective_matrix_of(objective),
                         min_sv_output=b_out, min_sv_input=b_in), template


def block_problem(block: Block, free: str | None) -> tuple[float, str, tuple[float, float, float], Block]:
    """(theta21, free set, gyro 1's angles, the block) of a design asked for as a :class:`~gyroblock.block.Block`.

    The free set follows from the block's free angles: gyro 3 alone ("theta3"), theta^2_1 with
    gyro 3 ("theta21+theta3"), or gyros 2 and 3 ("gyro2+gyro3", started from gyro 2 at
    (40, 0, 90) deg where its angles are free); gyro 1 is the fixed reference.

    Raises
    ------
    UnsupportedBlockError
        Not three gyros, gyro 1 free, another pattern of free angles, or a ``free`` that says
        otherwise than the block.
    """
    require_gyros(block, 3, "gb.design", identical=True)
    if not block.is_free:
        raise UnsupportedBlockError("gb.design chooses a block's free angles (NaN, or null in its JSON), got a block "
                                    "with every angle given: nothing to design; expected e.g. "
                                    "gb.Block.paper(theta21_deg) (gyro 3 free)")
    mask = block.free_mask
    g2 = block.angles_deg[1]
    pattern = {(False, False, False): "theta3", (True, False, False): "theta21+theta3", (True, True, True): "gyro2+gyro3"}
    kind = pattern.get(tuple(bool(v) for v in mask[1])) if not mask[0].any() and mask[2].all() else None
    if kind == "theta21+theta3" and g2[1:] != (0.0, 90.0):
        kind = None
    if kind is None:
        raise UnsupportedBlockError(
            "gb.design designs gyro 3, theta^2_1 with gyro 3 (gyro 2 at (free, 0, 90) deg) or all angles of gyros 2 "
            f"and 3, gyro 1 fixed: got {block!r}")
    if free is not None and free != kind:
        raise InvalidParameterError(f"free={free!r} contradicts the block's free angles, which ask for free={kind!r}")
    t21 = 40.0 if kind != "theta3" else float(g2[0])
    return t21, kind, block.angles_deg[0], block


def _transient_design(problem: DesignProblem, options: DesignOptions, extra: np.ndarray | None,
                      progress: bool | None) -> DesignResult:
    """The design of criterion "transient" for each free set."""
    t21, free = float(problem.theta2[0]), problem.free
    if free == "theta3":
        rs = reduced_system(problem.base_orientation(), problem.weights)
        if controllability_rank(rs) < 3:
            raise UncontrollableError(
                f"theta21_deg={t21!r}: rank W = rank[b, Cb, C^2 b] < 3 (theta^2_1 a multiple of 180 deg for the "
                "paper's placement); expected a controllable reduced system (7)"
            )
        point = search_point(problem, options, t21 % 360.0, () if extra is None else [extra])
        return point_result(problem, replace(point, J_lqr=lqr_bound(problem)))[0]
    if free == "theta21+theta3":
        return design_joint(problem, options, progress)
    return design_free(problem, options, extra, progress)


def _coarse_grid(problem: DesignProblem) -> np.ndarray:
    """theta21 of the joint design's coarse continuation: (0, 180) where the mirror holds, else (0, 360)."""
    top = 180.0 if mirror_applies(problem.theta1, problem.objective) else 360.0
    s = JOINT_COARSE_STEP_DEG
    g = np.arange(s / 2, top, s)
    return g[np.abs(np.sin(np.radians(g))) > 1e-9]


def design_joint(problem: DesignProblem, options: DesignOptions, progress: bool | None = None) -> DesignResult:
    """theta21 joins the free set.

    A coarse continuation of gyro 3's optima over theta21 (:data:`JOINT_COARSE_STEP_DEG`; over
    (0, 180) deg only where the mirror theta21 -> 360 - theta21 keeps J, see
    :mod:`gyroblock.symmetry`) gives the profile min J(theta21); the joint NLP (IPOPT over
    theta21 and gyro 3) is solved from its :data:`JOINT_POLISH` lowest local minima. The result
    is the best verified optimum, never worse than the best coarse point (itself a verified
    feasible point of the joint problem).
    """
    coarse = _coarse_grid(problem)
    point_prob = problem.at_theta21(float(coarse[0])).with_free("theta3")
    walker = Walker(point_prob, DesignOptions(options.n_starts, options.grid_step_deg))
    best: list[tuple[float, Candidate]] = []
    with progress_bar(coarse.size + JOINT_POLISH, "joint design", progress) as bar:
        prev: list[Candidate] = []
        for t in coarse:
            p = walker.warm(float(t), prev, float("nan")) if prev else walker.cold(float(t), float("nan"))
            prev = p.candidates
            best.append((p.candidates[0].J if p.candidates else np.inf, p.candidates[0] if p.candidates else None))
            bar.update(1)
        Js = np.array([b[0] for b in best])
        if not np.any(np.isfinite(Js)):
            return failed_result(problem.at_theta21(float(coarse[0])),
                                 f"no stable orientation found on the coarse theta21 grid ({coarse.size} points, "
                                 f"{JOINT_COARSE_STEP_DEG:g} deg)", float("nan"), walker.n_solves)
        left = np.concatenate([[np.inf], Js[:-1]])
        right = np.concatenate([Js[1:], [np.inf]])
        interior = [k for k in range(Js.size) if np.isfinite(Js[k]) and Js[k] <= left[k] and Js[k] <= right[k]]
        picks = sorted(interior, key=lambda k: Js[k])[:JOINT_POLISH]
        prob = problem.at_theta21(float(coarse[picks[0]]))
        found: list[Candidate] = []
        n_polish = 0
        for k in picks:
            c = best[k][1]
            r, _, _ = solve_ipopt(prob, c.angles)
            n_polish += 1
            merge(found, r)
            merge(found, c.with_(lineage=-1))
            bar.update(1)
        bar.update(JOINT_POLISH - len(picks))
    chosen, n_eq = choose(found)
    x = chosen.angles
    t21 = float(x[3])
    return DesignResult(
        theta21_deg=t21, theta3_deg=x[6:].copy(), theta2_deg=x[3:6].copy(), theta1_deg=x[:3].copy(), free=problem.free,
        J=chosen.J, P=chosen.P, F=chosen.F, eigenvalues=chosen.eigenvalues,
        J_lqr=lqr_bound(problem.at_theta21(t21)), success=True, status=chosen.status,
        sigma_min_output=chosen.sigma_min_output, sigma_min_input=chosen.sigma_min_input,
        min_singular_value=problem.bound, weights=problem.weights, n_starts=walker.n_solves + n_polish,
        n_distinct=len(found), iterations=walker.iterations, solve_time_s=walker.solve_time, n_equal_optima=n_eq,
    )


def design_free(problem: DesignProblem, options: DesignOptions, extra: np.ndarray | None = None,
                progress: bool | None = None) -> DesignResult:
    """All six angles of gyros 2 and 3 free, with the conditioning constraints (IPOPT)."""
    th1, th2 = problem.theta1, problem.theta2
    grid, note = grid_starts(problem.with_free("theta3", conditioning=False), options.n_starts, options.grid_step_deg,
                             phase1=False)
    starts = [np.concatenate([th1, th2, g[6:]]) for g in grid]
    rng = np.random.default_rng(0)  # seeded perturbations of gyro 2 widen the search, reproducibly
    starts += [np.concatenate([th1, th2 + rng.uniform(-30.0, 30.0, 3), g[6:]]) for g in grid]
    if extra is not None:
        starts.insert(0, np.concatenate([th1, th2, extra]))
    found: list[Candidate] = []
    statuses: list[str] = []
    iterations = 0
    with progress_bar(len(starts), "six-angle design", progress) as bar:
        for s in starts:
            r, status, it = solve_ipopt(problem, s)
            iterations += it
            statuses.append(status)
            merge(found, r)
            bar.update(1)
    if not found:
        why = "; ".join(dict.fromkeys(statuses)) if statuses else ("no stable orientation found: " + note)
        return failed_result(problem, why, float("nan"), len(starts), iterations)
    chosen, n_eq = choose(found)
    x = chosen.angles
    return DesignResult(
        theta21_deg=float(x[3]), theta3_deg=x[6:].copy(), theta2_deg=x[3:6].copy(), theta1_deg=x[:3].copy(),
        free=problem.free, J=chosen.J, P=chosen.P, F=chosen.F, eigenvalues=chosen.eigenvalues, J_lqr=float("nan"),
        success=True, status=chosen.status, sigma_min_output=chosen.sigma_min_output,
        sigma_min_input=chosen.sigma_min_input, min_singular_value=problem.bound, weights=problem.weights,
        n_starts=len(starts), n_distinct=len(found), iterations=iterations, n_equal_optima=n_eq,
    )
