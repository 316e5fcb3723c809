"""Orientations designed for noise: the "transient+noise" criterion and the Kalman filter's covariance.

The design NLPs here ask the estimator object (:mod:`gyroblock.estimation.estimators`) for what
they need of it: its noise as a CasADi expression of the orientation, the numbers that expression
takes on the onboard computer, and its exact noise (numpy) to verify an optimum.

Transient + noise (:func:`design_transient_noise`)
-------------------------------------------------
The direct NLP of :mod:`gyroblock.direct_design.nlp` with the noise the onboard estimate carries
added to J::

    f = J + noise_weight * E,     E = (v_noise + v_static) / sigma_in^2

* ``v_noise``: the mean per-axis stationary variance of the estimate's noise, exact for the
  linearized estimator at the budget's sampling rate (a discrete Lyapunov equation with the
  sensor noises as inputs, the estimator's
  :meth:`~gyroblock.estimation.estimators.Estimator.noise_variance_function`, at rest);
* ``v_static`` (``include_static=True`` only): the mean per-axis first-order static error the
  budget's misalignment and parameter spread leave for a rate of the paper's step magnitude in a
  random direction (:func:`gyroblock.estimation.static_error.isotropic_static_variance`,
  ``~ ||N_in^{-1}||_F^2``);
* ``sigma_in``: the sensors' rate-equivalent noise (:func:`gyroblock.error_budget.rate_equivalent_noise`),
  so that E is the squared noise amplification (with ``include_static``, of the total error) and
  ``noise_weight`` is in J units (tau) per unit of squared amplification.

The estimator is one that integrates (2) (:data:`NOISE_ESTIMATORS`: the paper's algorithm, with
or without its low-pass filter). The transient cost J (and its stability barrier, conditioning
bounds) is the transient-only NLP's, unchanged; the result's J is J alone, ``noise_rms_rad_s``
the exact noise RMS of the optimum (numpy, the estimator's
:meth:`~gyroblock.estimation.estimators.Estimator.noise_rms_rad_s`), so the Pareto front J against
noise is read off the results over ``noise_weight``. The NLP is a CasADi MX graph (the Lyapunov
solve is a linear solve of dimension (size of the estimator's state)^2).

The Kalman filter's covariance (:func:`design_kalman`)
-----------------------------------------------------
With the Kalman filter (:class:`~gyroblock.estimation.estimators.Kalman`) the orientation enters
through the filter's model only: its stability does not depend on F (the filter never integrates
(2)), nor on M being invertible. The NLP minimizes the filter's own steady rate error variance,
``trace of the w block of P_filt / 3`` (plus ``v_static`` with ``include_static``), over the
orientation, with the steady predicted covariance P (scaled) as variables constrained by the
discrete Riccati equation (the filter's
:meth:`~gyroblock.estimation.estimators.Kalman.riccati_function`); the optimum is verified by
scipy's ``solve_discrete_are`` at the found orientation.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import cache
from typing import Any

import casadi as ca
import numpy as np

from ..error_budget import ErrorBudget, as_budget, rate_equivalent_noise
from ..errors import InvalidParameterError
from ..estimation import ESTIMATORS, Estimator, Kalman, Onboard, as_estimator
from ..estimation.static_error import isotropic_static_coefficient, isotropic_static_variance
from ..model import linearized_F_function
from ..orientation import BlockOrientation, dcm
from ..paper_data import STEP_RAD_S
from ..params import as_gyro_triple
from ..solver_options import ipopt_options, solve, succeeded
from ..validation import positive_scalar
from .nlp import FREE_IDX, nlp_parts
from .problem import DesignOptions, DesignProblem
from .result import DesignResult, canonical_gyro, failed_result
from .solve import lqr_bound, verify
from .starts import best_stable, grid_candidates, grid_starts, stable_start_grid

__all__ = ["NOISE_ESTIMATORS", "KalmanDesign", "design_kalman", "design_transient_noise", "kalman_objective",
           "noise_solver", "transient_noise_objective"]

#: the estimators whose noise the transient+noise criterion can add: those that integrate (2)
NOISE_ESTIMATORS = tuple(n for n, c in ESTIMATORS.items() if c.integrates_inverse_problem)
#: IPOPT options of the noise-aware NLP (exact Hessian through the Lyapunov solve: measured 4-15
#: iterations a start against 19-61 with the quasi-Newton approximation, and 2-5 times faster)
NOISE_IPOPT = ipopt_options(tol=1e-9, max_iter=300, acceptable_tol=1e-7, acceptable_iter=5)
#: magnitude of the reference rate of the static term: the paper's step on every axis, rad/s
REFERENCE_RATE_NORM = STEP_RAD_S * math.sqrt(3.0)


def _theta_of(x: Any, theta_p: Any, free: str) -> Any:
    th = [theta_p[i] for i in range(9)]
    for k, i in enumerate(FREE_IDX[free]):
        th[i] = x[k]
    return ca.vertcat(*th)


def _orientation(angles_deg: Any) -> BlockOrientation:
    return BlockOrientation(*(tuple(r) for r in np.asarray(angles_deg, float).reshape(3, 3)))


@cache
def noise_solver(free: str, conditioning: bool, structure: Estimator) -> ca.Function:
    """IPOPT solver of the transient+noise NLP (module docstring), built once per structure.

    Parameters ``p`` = the transient NLP's (:func:`gyroblock.direct_design.nlp.nlp_parts`) followed
    by ``[noise_weight, e, sigma_in^2, c_static]``, e the estimator's design parameters
    (:meth:`~gyroblock.estimation.estimators.Estimator.design_parameters`) and
    ``c_static = (|w|^2/3)(2 s_mis^2 + s_par^2) / 3`` (0: no static term).
    """
    parts = nlp_parts(free, conditioning)
    tr = ca.Function("transient", [parts["x"], parts["p"]], [parts["f"], parts["g"]])
    nx, npar = parts["x"].numel(), parts["p"].numel()
    var = structure.noise_variance_function()
    ne = var.size1_in(1)
    x = ca.MX.sym("x", nx)
    p = ca.MX.sym("p", npar)
    e = ca.MX.sym("e", 1 + ne + 2)
    wgt, s2in, cst = e[0], e[1 + ne], e[2 + ne]
    f_tr, g = tr(x, p)
    theta = _theta_of(x, p[:9], free)
    v = var(theta, e[1 : 1 + ne])
    Nin = linearized_F_function()(theta)[2]
    Ni = ca.inv(Nin)
    v_st = cst * ca.sum1(ca.sum2(Ni * Ni))
    f = f_tr + wgt * (v + v_st) / s2in
    name = f"gyroblock_noise_{free.replace('+', '_')}_{int(conditioning)}_{var.name()}"
    return ca.nlpsol(name, "ipopt", {"x": x, "p": ca.vertcat(p, e), "f": f, "g": g}, dict(NOISE_IPOPT))


def _noise_setting(budget: Any, estimator: Any, params: Any) -> tuple[ErrorBudget, Estimator, Onboard, float]:
    """(budget, estimator, the computer at the block's gyros, sigma_in^2), checked."""
    b = as_budget(budget)
    est = as_estimator(estimator)
    if not est.integrates_inverse_problem:
        raise InvalidParameterError(f"estimator must be one of {NOISE_ESTIMATORS} (those that integrate (2)), got "
                                    f"{est.label!r}")
    if b.rate_hz is None:
        raise InvalidParameterError(
            "budget.rate_hz is None: the noise of the sampled estimate needs a sampling rate; expected a budget "
            "with rate_hz > 0 (e.g. ErrorBudget.reference())"
        )
    gy = as_gyro_triple(params)
    s_in = rate_equivalent_noise(b.noise, gy)
    if s_in <= 0:
        raise InvalidParameterError("budget.noise is zero: the transient+noise criterion needs sensor noise "
                                    "(its noise term is relative to the sensors' rate-equivalent noise)")
    return b, est, Onboard(BlockOrientation(), gy, b.rate_hz, b.noise), s_in**2  # its mounting: per evaluated block


def _static_rms(o: BlockOrientation, b: ErrorBudget, include_static: bool) -> float:
    if not include_static:
        return 0.0
    return math.sqrt(isotropic_static_variance(o.input_axes, b.misalignment_arcmin * math.pi / 10800.0,
                                               b.param_spread, REFERENCE_RATE_NORM))


def transient_noise_objective(problem: DesignProblem, angles_deg: Any, noise_weight: float, budget: ErrorBudget,
                              estimator: Any = None, *, include_static: bool = False, params: Any = None
                              ) -> dict[str, float]:
    """The criterion's parts at the nine angles ``angles_deg`` (numpy, independent of the NLP).

    Returns ``J``, ``noise_rms_rad_s`` (exact: the estimator's
    :meth:`~gyroblock.estimation.estimators.Estimator.noise_rms_rad_s`), ``static_rms_rad_s``
    (isotropic first order), ``sigma_in_rad_s`` and ``f``.
    """
    return _objective(problem, angles_deg, noise_weight, as_budget(budget), as_estimator(estimator), include_static,
                      as_gyro_triple(params))


def _objective(problem: DesignProblem, angles_deg: Any, noise_weight: float, b: ErrorBudget, est: Estimator,
               include_static: bool, gy: tuple) -> dict[str, float]:
    o = _orientation(angles_deg)
    ok, why, info = verify(problem, np.asarray(angles_deg, float).reshape(9))
    s_in = rate_equivalent_noise(b.noise, gy)
    nr = est.noise_rms_rad_s(Onboard.of(o, gy, b))
    st = _static_rms(o, b, include_static)
    J = float(info.get("J", float("nan")))
    return {"J": J, "noise_rms_rad_s": nr, "static_rms_rad_s": st, "sigma_in_rad_s": s_in,
            "f": J + noise_weight * (nr**2 + st**2) / s_in**2, "verified": ok, "why": why}


def _grid(problem: DesignProblem, options: DesignOptions) -> tuple[np.ndarray, np.ndarray, list[np.ndarray], str]:
    """The start grid's angles and J, and the transient design's starts (its best stable points, else
    phase 1: :func:`gyroblock.direct_design.starts.grid_starts`)."""
    prob = problem.with_free("theta3", conditioning=False)
    ang, J = grid_candidates(prob, stable_start_grid(options.grid_step_deg))
    starts = best_stable(ang, J, options.n_starts)
    note = ""
    if not starts:
        starts, note = grid_starts(prob, options.n_starts, options.grid_step_deg)
    return ang, J, starts, note


def _starts(problem: DesignProblem, options: DesignOptions, weight: float, v_ref: float, fro_ref: float,
            s2in: float, c_static: float, extra: Any, grid: tuple) -> list[np.ndarray]:
    """The transient design's grid starts and the stable grid points best by a proxy of f.

    The proxy scales ``||M^{-1}||_F^2`` (what the beta' part of the noise goes with) to the exact
    noise variance ``v_ref`` at the best transient start, plus the exact static term.
    """
    ang, J, base, _ = grid
    starts = list(base)
    ok = np.isfinite(J)
    if weight > 0 and ok.any() and fro_ref > 0:
        N = dcm(ang[ok].reshape(-1, 3, 3))  # (n, 3, 3, 3)
        M = N[:, :, 0, :]
        Nin = N[:, :, 1, :]
        fro_m = np.sum(np.linalg.inv(M) ** 2, axis=(1, 2))
        fro_n = np.sum(np.linalg.inv(Nin) ** 2, axis=(1, 2))
        proxy = J[ok] + weight * (v_ref * fro_m / fro_ref + c_static * fro_n) / s2in
        best = np.argsort(proxy)[: options.n_starts]
        starts += [ang[ok][k] for k in best]
    if extra is not None:
        for e in extra:
            starts.insert(0, np.asarray(e, float).reshape(9))
    full = []
    idx = list(problem.free_index)
    for s in starts:
        st = problem.given()
        st[:6] = np.concatenate([problem.theta1, problem.theta2])
        st[idx] = np.asarray(s, float)[idx]
        full.append(st)
    return full


def _solve_noise_starts(problem: DesignProblem, starts: list[np.ndarray], S: ca.Function, extra: np.ndarray,
                        evaluate: Any) -> tuple[Any, list[str], int, int]:
    """Solve from every distinct start; the best verified optimum ``(parts, x, status)`` by f, the
    statuses, the iterations and the number of starts solved."""
    idx = list(problem.free_index)
    lbg = np.zeros(6) if problem.conditioning else np.zeros(0)
    if problem.conditioning:
        lbg[:3] = 0.0 if problem.min_sv_output > 0 else -np.inf
        lbg[3:] = 0.0 if problem.min_sv_input > 0 else -np.inf
    best = None
    statuses, iters, seen = [], 0, []
    for st in starts:
        if any(np.allclose(st[idx], s[idx]) for s in seen):
            continue
        seen.append(st)
        try:
            sol, status, it = solve(S, x0=np.radians(st[idx]), p=np.concatenate([problem.nlp_parameters(st), extra]),
                                    lbg=lbg, ubg=np.inf)
        except RuntimeError as exc:  # CasADi raises on evaluation errors it cannot recover from
            statuses.append(f"casadi error: {str(exc).splitlines()[0][:120]}")
            continue
        iters += it
        if not succeeded(status):
            statuses.append(status)
            continue
        x = st.copy()
        x[idx] = np.degrees(sol["x"].ravel())
        parts = evaluate(x)
        if not parts["verified"]:
            statuses.append(f"{status}; rejected: {parts['why']}")
            continue
        statuses.append(status)
        if best is None or parts["f"] < best[0]["f"]:
            best = (parts, x, status)
    return best, statuses, iters, len(seen)


def _noise_result(problem: DesignProblem, best: tuple, iters: int, n_seen: int, dt: float, J_lqr: float
                  ) -> DesignResult:
    parts, x, status = best
    _, _, info = verify(problem, x)
    th2 = x[3:6].copy()
    th2 = canonical_gyro(th2) if problem.free == "gyro2+gyro3" else np.array([th2[0] % 360.0, th2[1], th2[2]])
    return DesignResult(
        theta21_deg=float(th2[0]), theta3_deg=canonical_gyro(x[6:]), theta2_deg=th2, theta1_deg=x[:3].copy(),
        free=problem.free, J=parts["J"], P=info["P"], F=info["F"], eigenvalues=info["eigenvalues"], J_lqr=J_lqr,
        success=True, status=status, sigma_min_output=info["sigma_min_output"],
        sigma_min_input=info["sigma_min_input"], min_singular_value=problem.bound, weights=problem.weights,
        n_starts=n_seen, n_distinct=0, iterations=iters, solve_time_s=dt,
        noise_rms_rad_s=float(parts["noise_rms_rad_s"]),
    )


def design_transient_noise(problem: DesignProblem, options: DesignOptions, noise_weight: float, budget: ErrorBudget,
                           estimator: Any = None, *, include_static: bool = False, params: Any = None,
                           extra_starts: Any = None) -> DesignResult:
    """Minimize ``J + noise_weight * E`` over the free angles of ``problem`` (module docstring).

    Parameters
    ----------
    problem : DesignProblem
        The transient design problem (free set, weights, W, conditioning bounds).
    options : DesignOptions
        ``n_starts`` and ``grid_step_deg`` of the start grid.
    noise_weight : float
        >= 0 (0: the transient-only optimum, from the same starts).
    budget : ErrorBudget
        Sampling rate and sensor noise (a sampled budget with noise); its misalignment and
        parameter spread enter with ``include_static``.
    estimator : Estimator or str, optional
        Whose noise is added: one of :data:`NOISE_ESTIMATORS` (an object, with its tuning, scheme
        and filter order, or a name); default the paper's algorithm (2), ``Compensated()``.
    include_static : bool
        Add the budget's first-order static error (isotropic) to the noise.
    params : GyroParams or 3, optional
        The onboard gyros (default the paper's).
    extra_starts : sequence of (9,) arrays, optional
        More starts (degrees).

    Returns
    -------
    DesignResult
        J = the transient criterion alone at the optimum; ``noise_rms_rad_s`` the exact noise RMS
        of the estimator; ``status`` IPOPT's, or why no solve was possible.
    """
    wgt = positive_scalar(noise_weight, "noise_weight", allow_zero=True)
    b, est, onboard, s2in = _noise_setting(budget, estimator, params)
    # v_static = c_static ||N_in^{-1}||_F^2 (isotropic_static_variance)
    c_static = isotropic_static_coefficient(b, REFERENCE_RATE_NORM) if include_static else 0.0
    t0 = time.perf_counter()
    grid = _grid(problem, options)
    base, note = grid[2], grid[3]
    if not base:
        return failed_result(problem, "no stable orientation found" + (f" ({note})" if note else ""), float("nan"))
    # exact noise at the best transient start, to scale the start proxy
    o_ref = _orientation(base[0])
    v_ref = est.noise_rms_rad_s(onboard.with_orientation(o_ref)) ** 2
    fro_ref = float(np.sum(np.linalg.inv(o_ref.output_axes) ** 2))
    starts = _starts(problem, options, wgt, v_ref, fro_ref, s2in, c_static, extra_starts, grid)
    S = noise_solver(problem.free, problem.conditioning, est.structure)
    extra = np.concatenate([[wgt], est.design_parameters(onboard), [s2in, c_static]])

    def evaluate(x: np.ndarray) -> dict[str, float]:
        return _objective(problem, x, wgt, b, est, include_static, onboard.params)

    best, statuses, iters, n_seen = _solve_noise_starts(problem, starts, S, extra, evaluate)
    dt = time.perf_counter() - t0
    J_lqr = lqr_bound(problem) if problem.free == "theta3" else float("nan")
    if best is None:
        why = "; ".join(dict.fromkeys(statuses)) if statuses else "no start"
        return failed_result(problem, why, J_lqr, n_seen)
    return _noise_result(problem, best, iters, n_seen, dt, J_lqr)


# --------------------------------------------------------------------------------------------
# the Kalman filter's covariance


@dataclass(frozen=True)
class KalmanDesign:
    """Result of :func:`design_kalman`.

    Attributes
    ----------
    orientation : BlockOrientation
    rate_rms_rad_s : float
        sqrt(trace of the w block of the steady filtered covariance / 3), by scipy's DARE at the
        optimum (independent of the NLP).
    static_rms_rad_s : float
        The isotropic first-order static error RMS (:func:`gyroblock.estimation.static_error.isotropic_static_variance`).
    objective_rms_rad_s : float
        sqrt of the minimized variance (rate + static when ``include_static``).
    start_rms_rad_s : float
        The same objective at the best start (so the NLP's gain is visible).
    sigma_min_output, sigma_min_input : float
    q : float
    status : str
    success : bool
    solve_time_s : float
    """

    orientation: BlockOrientation
    rate_rms_rad_s: float
    static_rms_rad_s: float
    objective_rms_rad_s: float
    start_rms_rad_s: float
    sigma_min_output: float
    sigma_min_input: float
    q: float
    status: str
    success: bool
    solve_time_s: float


def _as_kalman(estimator: Any) -> Kalman:
    est = as_estimator(estimator)
    if not isinstance(est, Kalman):
        raise InvalidParameterError(f"estimator must be a Kalman filter (gyroblock.estimation.Kalman), got {est.label!r}")
    return est


def kalman_objective(orientation: BlockOrientation, budget: ErrorBudget, estimator: Any, include_static: bool = False,
                     params: Any = None) -> tuple[float, float]:
    """(rate RMS of the steady filter, isotropic static RMS), rad/s, numpy (scipy's DARE).

    ``estimator`` a :class:`~gyroblock.estimation.estimators.Kalman` filter (its q).
    """
    return _kalman_objective(orientation, as_budget(budget), _as_kalman(estimator), include_static,
                             as_gyro_triple(params))


def _kalman_objective(o: BlockOrientation, b: ErrorBudget, est: Kalman, include_static: bool, gy: tuple
                      ) -> tuple[float, float]:
    return est.rate_rms_rad_s(Onboard.of(o, gy, b)), _static_rms(o, b, include_static)


@cache
def _kalman_solver(free: str, n_sub: int) -> ca.Function:
    idx = FREE_IDX[free]
    ric = Kalman.riccati_function(n_sub)
    x = ca.SX.sym("x", len(idx))
    Pt = ca.SX.sym("Pt", 45)
    theta_p = ca.SX.sym("theta_p", 9)
    e = ca.SX.sym("e", ric.size1_in(2))
    c_st, vref = ca.SX.sym("c_st"), ca.SX.sym("vref")
    s = ca.SX.sym("s", 9)
    theta = _theta_of(x, theta_p, free)
    iu = [(i, j) for i in range(9) for j in range(i, 9)]
    P = ca.SX.zeros(9, 9)
    for k, (i, j) in enumerate(iu):
        P[i, j] = Pt[k] * s[i] * s[j]
        P[j, i] = Pt[k] * s[i] * s[j]
    Res, v = ric(theta, P, e)
    g = ca.vertcat(*[Res[i, j] / (s[i] * s[j]) for (i, j) in iu])
    Nin = linearized_F_function()(theta)[2]
    Ni = ca.inv(Nin)
    v = v + c_st * ca.sum1(ca.sum2(Ni * Ni))
    p = ca.vertcat(theta_p, e, c_st, vref, s)
    nlp = {"x": ca.vertcat(x, Pt), "p": p, "f": v / vref, "g": g}
    return ca.nlpsol(f"gyroblock_kalman_{free.replace('+', '_')}_{n_sub}", "ipopt", nlp,
                     ipopt_options(tol=1e-10, max_iter=200, acceptable_tol=1e-8, acceptable_iter=5))


def _kalman_candidates(problem: DesignProblem, options: DesignOptions, extra_starts: Any) -> list[np.ndarray]:
    """The start grid's points best by ``||N_in^{-1}||_F`` (nine angles each), after ``extra_starts``."""
    grid = stable_start_grid(options.grid_step_deg)
    base = np.concatenate([problem.theta1, problem.theta2])
    ang = np.hstack([np.broadcast_to(base, (grid.shape[0], 6)), grid])
    Nin = dcm(ang.reshape(-1, 3, 3))[:, :, 1, :]
    sv = np.linalg.svd(Nin, compute_uv=False)[:, -1]
    good = sv > 1e-3
    fro = np.full(len(ang), np.inf)
    fro[good] = np.sum(np.linalg.inv(Nin[good]) ** 2, axis=(1, 2))
    cands = [ang[k] for k in np.argsort(fro)[: max(2 * options.n_starts, 4)]]
    if extra_starts is not None:
        cands = [np.asarray(e, float).reshape(9) for e in extra_starts] + cands
    return cands


def _reported(problem: DesignProblem, o: BlockOrientation) -> BlockOrientation:
    """Gyros 2 and 3 in the canonical form of gb.design (a spin turn changes neither F nor the filter)."""
    g2 = canonical_gyro(o.theta2_deg) if problem.free == "gyro2+gyro3" else o.theta2_deg
    return BlockOrientation(o.theta1_deg, tuple(g2), tuple(canonical_gyro(o.theta3_deg)))


def _kalman_design(problem: DesignProblem, o: BlockOrientation, objective: tuple[float, float], v: float,
                   start_v: float, est: Kalman, status: str, success: bool, dt: float) -> KalmanDesign:
    return KalmanDesign(_reported(problem, o), objective[0], objective[1], math.sqrt(v), math.sqrt(start_v),
                        float(np.linalg.svd(o.output_axes, compute_uv=False)[-1]),
                        float(np.linalg.svd(o.input_axes, compute_uv=False)[-1]), est.q, status, success, dt)


def design_kalman(problem: DesignProblem, options: DesignOptions, budget: ErrorBudget, estimator: Any, *,
                  include_static: bool = False, params: Any = None, extra_starts: Any = None) -> KalmanDesign:
    """Minimize the steady Kalman filter's rate error variance over the free angles (module docstring).

    Parameters
    ----------
    problem : DesignProblem
        Free set and the fixed gyros (its weights, W and the transient's stability play no part;
        its conditioning bounds are not imposed either: the filter does not invert M).
    options : DesignOptions
        ``n_starts`` (the best points of the start grid by ``||N_in^{-1}||_F``, each evaluated
        exactly before the NLP) and ``grid_step_deg``.
    budget : ErrorBudget
        Rate and sensor noise of the filter's model (misalignment and spread with ``include_static``).
    estimator : Kalman
        The filter (its tuning q, rad^2/s^3).
    extra_starts : sequence of (9,) arrays, optional
        More starts (degrees), e.g. the transient design's optimum.

    Returns
    -------
    KalmanDesign
    """
    b = as_budget(budget)
    est = _as_kalman(estimator)
    onboard = Onboard.of(BlockOrientation(), params, b)
    n_sub = est.substeps(onboard)
    c_st = isotropic_static_coefficient(b, REFERENCE_RATE_NORM) if include_static else 0.0
    t0 = time.perf_counter()

    def objective(a: Any) -> tuple[float, float]:
        return _kalman_objective(_orientation(a), b, est, include_static, onboard.params)

    scored = sorted(((lambda r: r[0] ** 2 + r[1] ** 2)(objective(c)), k, c)
                    for k, c in enumerate(_kalman_candidates(problem, options, extra_starts)))
    start_v = scored[0][0]
    S = _kalman_solver(problem.free, n_sub)
    idx = list(problem.free_index)
    e = est.design_parameters(onboard)
    best, statuses = None, []
    for v0, _, c in scored[: options.n_starts]:
        ks = est.steady_state(onboard.with_orientation(_orientation(c)))
        s = np.sqrt(np.maximum(np.diag(ks.P_pred), 1e-300))
        Pt0 = [ks.P_pred[i, j] / (s[i] * s[j]) for i in range(9) for j in range(i, 9)]
        p = np.concatenate([np.radians(c), e, [c_st, v0], s])
        try:
            sol, status, _ = solve(S, x0=np.concatenate([np.radians(c[idx]), Pt0]), p=p, lbg=0.0, ubg=0.0)
        except RuntimeError as exc:  # CasADi raises on evaluation errors it cannot recover from
            statuses.append(f"casadi error: {str(exc).splitlines()[0][:120]}")
            continue
        if not succeeded(status):
            statuses.append(status)
            continue
        a = c.copy()
        a[idx] = np.degrees(sol["x"].ravel()[: len(idx)])
        r, st = objective(a)  # scipy's DARE: the stabilizing solution
        v_nlp = sol["f"].item() * v0
        if abs(r**2 + st**2 - v_nlp) > 1e-6 * v_nlp:
            statuses.append(f"{status}; rejected: the NLP's Riccati solution is not scipy's stabilizing one")
            continue
        statuses.append(status)
        if best is None or r**2 + st**2 < best[0]:
            best = (r**2 + st**2, a, (r, st), status)
    dt = time.perf_counter() - t0
    if best is None:
        return _kalman_design(problem, _orientation(scored[0][2]), objective(scored[0][2]), start_v, start_v, est,
                              "no verified NLP solution (best start returned): " + "; ".join(dict.fromkeys(statuses)),
                              False, dt)
    v, a, obj, status = best
    if v > start_v:  # the NLP did not improve on the best start, itself an exactly evaluated orientation
        a, obj = scored[0][2], objective(scored[0][2])
        v = obj[0] ** 2 + obj[1] ** 2
        status = f"{status} (best start kept: the NLP did not improve on it)"
    return _kalman_design(problem, _orientation(a), obj, v, start_v, est, status, True, dt)
