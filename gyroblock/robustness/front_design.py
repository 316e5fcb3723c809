"""Gyro 3 oriented for the estimator's front: least p95 total error at a settling target, (2) kept fast.

The J-optimal orientation (criterion (8)) is optimal for the paper's algorithm (2); the onboard
estimator that models the block (:class:`~gyroblock.estimation.estimators.RegulatedKalman`, beta
and Q measured) is limited instead by the block's static floor (the misalignment and parameter
spread it does not know) and by its own noise at the tuning that settles in time. Both are
functions of the orientation, and :func:`front_design` chooses gyro 3's angles theta^3 for them.

What is minimized (the p95 total error, first order)
----------------------------------------------------
At the step's steady state the estimate's error is ``e = b + n``: the static error ``b`` of the
run's unknown misalignment and spread, ``Cov b = V_s = N_in^{-1} D N_in^{-T}`` with ``D_ii =
s_mis^2 (|w|^2 - (n^i_2 . w)^2) + s_par^2 (n^i_2 . w)^2``
(:func:`gyroblock.estimation.static_error.static_error_covariance`, with ``(n_1 . w)^2 + (n_3 .
w)^2 = |w|^2 - (n_2 . w)^2`` for a gyro's orthonormal axes), and the steady filter's noise ``n``,
independent of ``b``, ``Cov n = Sigma_w``: the w block of ``Sigma = A Sigma A^T + K R K^T``,
``A = (I - K H) Phi`` (the filter's error dynamics under its measurement noise alone, the true
rate being constant), K the steady gain of the predicted covariance P of the discrete Riccati
equation ``P = Phi P Phi^T + Q_d - Phi P H^T (H P H^T + R)^{-1} H P Phi^T``
(:mod:`gyroblock.estimation.regulated_kalman`: the linearized block at rest, Phi from CasADi,
``Q_d = q int_0^h e^{F s} G G^T e^{F^T s} ds`` integrated here by RK4 on ``Q' = F Q + Q F^T + q G
G^T``). The p95 of the worst axis' ``|e_j| / |w_j|`` is replaced by its independent-axes value
``z``, the root of::

    sum_j log erf(z / (sqrt(2) s_j)) = log 0.95,    s_j = sqrt((V_s + Sigma_w)_jj) / |w_j|   (in %)

smooth in the angles, exact for a diagonal covariance and, by Sidak's inequality (``P(all |e_j| <=
z) >= prod_j P(|e_j| <= z)`` for a centred Gaussian), an upper bound of the correlated one (on
the J-optimal block at 40 deg 3.3 % above the Monte Carlo floor, whose axes are correlated; on the
designed block equal to it within the floor's 1 % sampling error). P, Sigma (scaled by the square
roots of their diagonals at the start) and z are NLP variables, their equations equality
constraints, so IPOPT gets exact derivatives through the Riccati equation.

The conditioning bound (every faster tuning still works)
--------------------------------------------------------
On blocks whose F = -M^{-1} N_in has a slow mode (max Re lambda ~ -0.01) the filter's settling
time stalls at 11-15 ms over three decades of q (measured at 40 deg, 10 runs: as q grows the filter
leans on the measured gimbal motion, i.e. on inverting (2), whose error dynamics are F), and the
paper's algorithm is slow; with max Re lambda <= -0.3 the settling falls monotonically to 3 ms. So every eigenvalue of F must satisfy ``Re lambda <=
-alpha`` (``stability_margin``, tau units): the Routh-Hurwitz conditions of ``F + alpha I``,
``c2 >= 0, c0 >= 0, c2 c1 - c0 >= 0`` for ``det(s I - F - alpha I) = s^3 + c2 s^2 + c1 s + c0``,
polynomial in F's entries (necessary and sufficient for a cubic); and ``sigma_min(M) >= s_out``
(``min_sv_output``; the coefficients of the characteristic polynomial of ``M M^T - s_out^2 I``,
:func:`gyroblock.matrix_equations.psd_invariants_sym`), without which the bound is met by a nearly
singular M (a real eigenvalue of F runs off to -infinity). Where the J-optimal block itself does
not meet a bound (on the 10 deg grid of theta^2_1: at 10 and 20 deg and from 70 to 290 deg), the
bound is relaxed to :data:`RELAXED_FRACTION` of the J-optimal block's own value, which makes it a
feasible start: the design is then not much slower nor worse conditioned than the J-optimal
block, and its status says so. The result's mounting margin
(:func:`gyroblock.mounting.mounting_margin`) says whether the block can be mounted.

The tuning at the target (the front, not one q)
-----------------------------------------------
The settling time is not a smooth function of the angles, so q is found by a fixed point: q_0 the
tuning of the J-optimal block that meets the target (:func:`~gyroblock.robustness.estimator_tuning.tune`
on a :class:`~gyroblock.robustness.estimator_tuning.RunSet`), theta_k the NLP's optimum at
q_{k-1}, q_k the tuning of theta_k's block for the target on the same runs (seed), until q moves
by less than :data:`Q_TOLERANCE_DECADES` or ``iterations`` are done. Each optimum is verified
independently (scipy's stabilizing discrete ARE, the eigenvalues of F); the result carries the
search record and says when the optimizer failed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache, lru_cache
from typing import Any

import casadi as ca
import numpy as np

from ..block import Block
from ..direct_design import design
from ..error_budget import ErrorBudget, as_budget
from ..errors import InvalidParameterError, UncontrollableError
from ..estimation import Onboard, RegulatedKalman
from ..estimation.models import kalman_substeps
from ..estimation.noise import dlyap
from ..estimation.regulated_kalman import regulated_model, regulated_noise, regulated_steady_state
from ..estimation.static_error import static_error_covariance, static_error_floor_pct
from ..matrix_equations import psd_invariants_sym
from ..model import linearized_F_function, param_vector
from ..mounting import mounting_margin, verdict_words
from ..orientation import BlockOrientation, dcm
from ..paper_data import STEP_RAD_S
from ..solver_options import ipopt_options, solve, succeeded
from ..symmetry import canonical_gyro
from ..validation import finite_scalar, integer, positive_scalar
from .engine import step_experiment
from .estimator_tuning import RunSet, tune

__all__ = [
    "Q_TOLERANCE_DECADES",
    "RELAXED_FRACTION",
    "FrontDesign",
    "FrontDesignOptions",
    "front_design",
    "front_objective",
    "front_solver",
    "p95_surrogate_pct",
    "rate_noise_covariance",
]

#: the fixed point on q stops when q moves by less than this, in decades (5 %: the tuning's own tolerance)
Q_TOLERANCE_DECADES = 0.02
#: a bound the J-optimal block does not meet is relaxed to this fraction of its own value (strictly
#: inside: IPOPT started on the boundary of the Routh-Hurwitz set does not converge, measured at 40 deg)
RELAXED_FRACTION = 0.95
#: the quantile of the worst axis
QUANTILE = 0.95
#: IPOPT options of the front NLP (exact Hessian through the Riccati and Lyapunov constraints)
FRONT_IPOPT = ipopt_options(tol=1e-10, max_iter=200, acceptable_tol=1e-7, acceptable_iter=5, constr_viol_tol=1e-10)
#: the NLP's optimum is accepted when its z agrees with the independent evaluation to this (relative)
VERIFY_RTOL = 1e-5
_IU = [(i, j) for i in range(9) for j in range(i, 9)]


@dataclass(frozen=True)
class FrontDesignOptions:
    """How :func:`front_design` designs (module docstring).

    Attributes
    ----------
    settling_s : float or None
        The settling target T, s (None: the gyros' own settling time on the runs).
    stability_margin : float
        alpha: every eigenvalue of F has ``Re <= -alpha`` (tau = (H/A) t units; 0.3: the front stays
        monotone down to 3 ms at 40 deg, measured).
    min_sv_output : float
        sigma_min(M) >= this (the output axes: without it the abscissa bound is met by a nearly singular
        M, whose eigenvalue runs off to -infinity, and the block cannot be mounted).
    runs, seed : int
        The Monte Carlo runs the tuning is found on (the same runs for every block).
    iterations : int
        At most this many NLP solves of the fixed point on q (>= 1).
    grid_step_deg : float
        Step of the start grid over theta^3, degrees.
    n_starts : int
        Starts of the first solve: the J-optimal theta^3 (when it meets the bounds) and the grid's best by
        the static surrogate; the next solves start from the last optimum.
    """

    settling_s: float | None = None
    stability_margin: float = 0.3
    min_sv_output: float = 0.1
    runs: int = 50
    seed: int = 0
    iterations: int = 3
    grid_step_deg: float = 30.0
    n_starts: int = 3

    def __post_init__(self) -> None:
        if self.settling_s is not None:
            object.__setattr__(self, "settling_s", positive_scalar(self.settling_s, "settling_s"))
        object.__setattr__(self, "stability_margin", positive_scalar(self.stability_margin, "stability_margin"))
        sv = positive_scalar(self.min_sv_output, "min_sv_output")
        if sv >= 1.0:
            raise InvalidParameterError(f"min_sv_output must be in (0, 1) (the smallest singular value of unit rows "
                                        f"is at most 1), got {sv!r}")
        object.__setattr__(self, "min_sv_output", sv)
        object.__setattr__(self, "runs", integer(self.runs, "runs", minimum=1))
        object.__setattr__(self, "seed", integer(self.seed, "seed", minimum=0))
        object.__setattr__(self, "iterations", integer(self.iterations, "iterations", minimum=1, maximum=20))
        step = positive_scalar(self.grid_step_deg, "grid_step_deg")
        if step > 90.0:
            raise InvalidParameterError(f"grid_step_deg must be in (0, 90] deg, got {step!r}")
        object.__setattr__(self, "grid_step_deg", step)
        object.__setattr__(self, "n_starts", integer(self.n_starts, "n_starts", minimum=1, maximum=100))


@dataclass(frozen=True)
class FrontDesign:
    """The orientation designed for the estimator's front (:func:`front_design`).

    Attributes
    ----------
    block : Block or None
        The designed block (None when no design was possible: ``status`` says why).
    theta21_deg : float
    theta3_deg : tuple of 3 float
        Gyro 3's angles, degrees (NaN without a design).
    q : float
        The tuning of the regulated Kalman filter that meets the target on the block (rad^2/s^3).
    p95_surrogate_pct : float
        The minimized independent-axes p95 of the total error at q (first order), %.
    floor_pct : float
        The block's static floor (:func:`~gyroblock.estimation.static_error.static_error_floor_pct`), %.
    noise_rms_rad_s : float
        ``sqrt(trace Sigma_w / 3)`` of the steady filter at q.
    spectral_abscissa : float
        max Re of F's eigenvalues (tau units; <= -stability_margin).
    sigma_min_output, sigma_min_input : float
    mounting_margin_deg : float
    mountable : bool
    mounting_verdict : str
    settling_time_s, total_error_p95_pct : float
        What the filter at q measured on the tuning's runs (its RunSet row).
    target_s : float
        The settling target the tuning met (or missed: ``met``).
    met : bool
    success : bool
        A verified NLP optimum was found.
    status : str
        What happened, in words (IPOPT's status, a rejection, the fixed point's end, relaxed bounds).
    stability_margin, min_sv_output : float
        The bounds imposed: the options', or the J-optimal block's own where it does not meet them
        (so that it is a feasible start: the design is never slower or worse conditioned than it).
    record : tuple of dict
        Per NLP solve: ``q``, ``theta3_deg``, ``p95_surrogate_pct``, ``status``, and the new ``q``.
    options : FrontDesignOptions
    """

    block: Block | None
    theta21_deg: float
    theta3_deg: tuple[float, float, float]
    q: float
    p95_surrogate_pct: float
    floor_pct: float
    noise_rms_rad_s: float
    spectral_abscissa: float
    sigma_min_output: float
    sigma_min_input: float
    mounting_margin_deg: float
    mountable: bool
    mounting_verdict: str
    settling_time_s: float
    total_error_p95_pct: float
    target_s: float
    met: bool
    success: bool
    status: str
    stability_margin: float = math.nan
    min_sv_output: float = math.nan
    record: tuple[dict[str, Any], ...] = field(default=())
    options: FrontDesignOptions = field(default_factory=FrontDesignOptions)


# --------------------------------------------------------------------------------------------
# the numbers, numpy (the independent check of the NLP)


def p95_surrogate_pct(cov: Any, w: Any, quantile: float = QUANTILE) -> float:
    """The independent-axes ``quantile`` of ``max_j |e_j| / |w_j| * 100`` for ``e ~ N(0, cov)``, %.

    The root z of ``sum_j log erf(z / (sqrt(2) s_j)) = log(quantile)``, ``s_j = sqrt(cov_jj) / |w_j| * 100``
    (module docstring: an upper bound of the correlated quantile, by Sidak's inequality).
    """
    import scipy.optimize as so  # lazy: scipy.optimize costs ~0.3 s at import
    import scipy.special as sp  # lazy: with it

    s = np.sqrt(np.maximum(np.diag(np.asarray(cov, float)), 0.0)) / np.abs(np.asarray(w, float)) * 100.0
    if not np.all(np.isfinite(s)) or s.max() <= 0:
        raise InvalidParameterError(f"cov must be a finite covariance with a positive diagonal, got {s!r}")
    s = s[s > 0]
    f = lambda z: float(np.sum(np.log(sp.erf(z / (math.sqrt(2.0) * s))))) - math.log(quantile)
    return float(so.brentq(f, 1e-12 * s.max(), 20.0 * s.max(), xtol=1e-14, rtol=1e-13))


def rate_noise_covariance(onboard: Onboard, q: float) -> tuple[np.ndarray, Any]:
    """``(Sigma_w, steady)``: the w block (3, 3) of the steady filter's noise under its measurement noise
    alone, ``Sigma = A Sigma A^T + K R K^T`` (module docstring), and the steady filter (scipy's DARE)."""
    ks = regulated_steady_state(onboard, q)
    S = dlyap(ks.closed_loop, ks.K @ ks.R @ ks.K.T)
    return S[-3:, -3:], ks


def front_objective(orientation: BlockOrientation, budget: ErrorBudget, q: float, params: Any = None,
                    w: Any = None) -> dict[str, float]:
    """The design's numbers at one orientation, numpy (independent of the NLP).

    Returns ``p95_surrogate_pct`` (of ``V_s + Sigma_w``), ``static_surrogate_pct`` (of ``V_s``),
    ``noise_rms_rad_s``, ``spectral_abscissa`` (of F) and ``sigma_min_output`` (of M).
    """
    b = as_budget(budget)
    ww = np.full(3, STEP_RAD_S) if w is None else np.asarray(w, float)
    Vs = static_error_covariance(orientation, b, ww)
    Sw, _ = rate_noise_covariance(Onboard.of(orientation, params, b), q)
    F = -np.linalg.solve(orientation.output_axes, orientation.input_axes)
    return {"p95_surrogate_pct": p95_surrogate_pct(Vs + Sw, ww), "static_surrogate_pct": p95_surrogate_pct(Vs, ww),
            "noise_rms_rad_s": float(math.sqrt(max(np.trace(Sw), 0.0) / 3.0)),
            "spectral_abscissa": float(np.max(np.linalg.eigvals(F).real)),
            "sigma_min_output": float(np.linalg.svd(orientation.output_axes, compute_uv=False)[-1])}


# --------------------------------------------------------------------------------------------
# the NLP, CasADi


def _symmetric(v: Any, s: Any) -> Any:
    """The 9x9 symmetric matrix of the 45 scaled upper entries ``v`` (``X_ij = v_k s_i s_j``)."""
    X = ca.SX.zeros(9, 9)
    for k, (i, j) in enumerate(_IU):
        X[i, j] = v[k] * s[i] * s[j]
        X[j, i] = v[k] * s[i] * s[j]
    return X


def _routh_hurwitz(F: Any, alpha: Any) -> Any:
    """``(c2, c0, c2 c1 - c0)`` of ``det(s I - G) = s^3 + c2 s^2 + c1 s + c0``, G = F + alpha I: all >= 0
    iff every eigenvalue of F has ``Re <= -alpha``."""
    G = F + alpha * ca.SX.eye(3)
    c2 = -(G[0, 0] + G[1, 1] + G[2, 2])
    c1 = (G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0] + G[0, 0] * G[2, 2] - G[0, 2] * G[2, 0]
          + G[1, 1] * G[2, 2] - G[1, 2] * G[2, 1])
    c0 = -ca.det(G)
    return ca.vertcat(c2, c0, c2 * c1 - c0)


def _qd_rk4(F: Any, G: Any, q: Any, h: float, n_sub: int) -> Any:
    """``Q_d`` by RK4 on ``Q' = F Q + Q F^T + q G G^T`` from 0 over h (n_sub steps)."""
    W = q * ca.mtimes(G, G.T)
    rhs = lambda Q: ca.mtimes(F, Q) + ca.mtimes(Q, F.T) + W
    Q, dt = ca.SX.zeros(F.shape[0], F.shape[0]), h / n_sub
    for _ in range(n_sub):
        k1 = rhs(Q)
        k2 = rhs(Q + dt / 2 * k1)
        k3 = rhs(Q + dt / 2 * k2)
        k4 = rhs(Q + dt * k3)
        Q = Q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return 0.5 * (Q + Q.T)


@cache
def front_solver(orders: tuple[int, int, int], n_sub: int, h: float) -> ca.Function:
    """The IPOPT solver of the front NLP (module docstring), built once per regulator orders and sampling.

    x = (theta^3 (rad, 3), P (45 scaled), Sigma (45 scaled), z (%)); p = (gyros 1-2's angles (6, rad),
    the gyro parameter vector, q, s_beta^2, s_Q^2, s_mis, s_par, w (3), alpha, s_out, scales of P (9) and Sigma (9)).
    """
    if orders != (0, 0, 0):
        raise InvalidParameterError(f"front_design needs the paper's gyros (Q = kappa beta, regulator orders "
                                    f"(0, 0, 0)), got orders {orders}")
    model = regulated_model(orders, n_sub)
    npar = model.size1_in(2)
    th3, Pv, Sv, z = ca.SX.sym("theta3", 3), ca.SX.sym("P", 45), ca.SX.sym("Sigma", 45), ca.SX.sym("z")
    th12, par = ca.SX.sym("theta12", 6), ca.SX.sym("par", npar)
    q, r2, sq2, smis, spar = (ca.SX.sym(n) for n in ("q", "r2", "sq2", "smis", "spar"))
    w, alpha, s_out = ca.SX.sym("w", 3), ca.SX.sym("alpha"), ca.SX.sym("s_out")
    sP, sS = ca.SX.sym("sP", 9), ca.SX.sym("sS", 9)
    theta = ca.vertcat(th12, th3)
    _, Phi, Fc, G, H = model(ca.SX.zeros(9), theta, par, h)
    Qd = _qd_rk4(Fc, G, q, h, n_sub)
    R = ca.diag(ca.vertcat(r2, r2, r2, sq2, sq2, sq2))
    P, S = _symmetric(Pv, sP), _symmetric(Sv, sS)
    Sy = ca.mtimes([H, P, H.T]) + R
    K = ca.solve(Sy, ca.mtimes(H, P)).T
    res_P = ca.mtimes([Phi, P, Phi.T]) + Qd - ca.mtimes([Phi, K, H, P, Phi.T]) - P
    A = ca.mtimes(ca.SX.eye(9) - ca.mtimes(K, H), Phi)
    res_S = ca.mtimes([A, S, A.T]) + ca.mtimes([K, R, K.T]) - S
    F, M, Nin = linearized_F_function()(theta)
    n2w = ca.mtimes(Nin, w)
    D = smis**2 * (ca.sumsqr(w) - n2w**2) + spar**2 * n2w**2
    Ni = ca.inv(Nin)
    Vs = ca.mtimes([Ni, ca.diag(D), Ni.T])
    sj = ca.sqrt(ca.diag(Vs) + ca.diag(S[6:9, 6:9])) / ca.fabs(w) * 100.0
    g_z = ca.sum1(ca.log(ca.erf(z / (math.sqrt(2.0) * sj)))) - math.log(QUANTILE)
    g = ca.vertcat(*[res_P[i, j] / (sP[i] * sP[j]) for i, j in _IU], *[res_S[i, j] / (sS[i] * sS[j]) for i, j in _IU],
                   g_z, _routh_hurwitz(F, alpha), *psd_invariants_sym(ca.mtimes(M, M.T) - s_out**2 * ca.SX.eye(3)))
    p = ca.vertcat(th12, par, q, r2, sq2, smis, spar, w, alpha, s_out, sP, sS)
    return ca.nlpsol(f"gyroblock_front_{n_sub}", "ipopt", {"x": ca.vertcat(th3, Pv, Sv, z), "p": p, "f": z, "g": g},
                     dict(FRONT_IPOPT))


# --------------------------------------------------------------------------------------------
# the search


@dataclass(frozen=True)
class _Setting:
    """What every solve of one design shares: the placement, the budget, the computer, the NLP's numbers."""

    theta21_deg: float
    budget: ErrorBudget
    onboard: Onboard
    alpha: float
    s_out: float
    w: np.ndarray

    def orientation(self, theta3_deg: Any) -> BlockOrientation:
        return BlockOrientation((0.0, 0.0, 0.0), (self.theta21_deg, 0.0, 90.0), tuple(float(v) for v in theta3_deg))


def _grid_starts(s: _Setting, step: float, n: int) -> list[np.ndarray]:
    """The grid's ``n`` points of least static surrogate (``sqrt(sum_j s_j^2)`` of V_s) with F's
    abscissa <= -alpha and sigma_min(M) >= s_out (numpy, vectorized)."""
    g1, g2 = np.arange(0.0, 360.0, step), np.arange(-90.0 + step / 2, 90.0, step)
    th3 = np.array(np.meshgrid(g1, g2, g1, indexing="ij")).reshape(3, -1).T
    ang = np.hstack([np.broadcast_to([0.0, 0.0, 0.0, s.theta21_deg, 0.0, 90.0], (len(th3), 6)), th3])
    N = dcm(ang.reshape(-1, 3, 3))
    M, Nin = N[:, :, 0, :], N[:, :, 1, :]
    ok = (np.abs(np.linalg.det(M)) > 1e-6) & (np.abs(np.linalg.det(Nin)) > 1e-6)
    M, Nin, th3 = M[ok], Nin[ok], th3[ok]
    ab = np.max(np.linalg.eigvals(-np.linalg.solve(M, Nin)).real, axis=1)
    sm = s.budget.misalignment_arcmin * math.pi / 10800.0
    n2w = Nin @ s.w
    D = sm**2 * (s.w @ s.w - n2w**2) + s.budget.param_spread**2 * n2w**2
    Ni = np.linalg.inv(Nin)
    var = np.einsum("kij,kj,kij->ki", Ni, D, Ni)
    proxy = np.sqrt(np.sum(var / s.w**2, axis=1))
    sv = np.linalg.svd(M, compute_uv=False)[:, -1]
    keep = np.flatnonzero((ab <= -s.alpha) & (sv >= s.s_out))
    return [th3[k] for k in keep[np.argsort(proxy[keep])][:n]]


def _start_point(s: _Setting, theta3_deg: np.ndarray, q: float) -> tuple[np.ndarray, np.ndarray]:
    """(x0, p) of the NLP at a start: P and Sigma of scipy's DARE and the Lyapunov equation there."""
    o = s.orientation(theta3_deg)
    ks = regulated_steady_state(s.onboard.with_orientation(o), q)
    S = dlyap(ks.closed_loop, ks.K @ ks.R @ ks.K.T)
    sP, sS = np.sqrt(np.maximum(np.diag(ks.P_pred), 1e-300)), np.sqrt(np.maximum(np.diag(S), 1e-300))
    Pt = [ks.P_pred[i, j] / (sP[i] * sP[j]) for i, j in _IU]
    St = [S[i, j] / (sS[i] * sS[j]) for i, j in _IU]
    z0 = p95_surrogate_pct(static_error_covariance(o, s.budget, s.w) + S[-3:, -3:], s.w)
    par, _ = param_vector(s.onboard.params)
    r2, sq2 = regulated_noise(s.onboard)
    b = s.budget
    p = np.concatenate([np.radians([0.0, 0.0, 0.0, s.theta21_deg, 0.0, 90.0]), par,
                        [q, r2, sq2, b.misalignment_arcmin * math.pi / 10800.0, b.param_spread], s.w, [s.alpha, s.s_out],
                        sP, sS])
    return np.concatenate([np.radians(theta3_deg), Pt, St, [z0]]), p


def _solve_at(s: _Setting, q: float, starts: list[np.ndarray], solver: ca.Function
              ) -> tuple[np.ndarray | None, float, list[str]]:
    """The best verified optimum over ``starts`` at tuning q: (theta^3 deg or None, its z, the statuses)."""
    best, best_z, statuses, seen = None, math.inf, [], []
    for th in starts:
        if any(np.allclose(th, t, atol=1e-6) for t in seen):
            continue
        seen.append(th)
        try:
            x0, p = _start_point(s, th, q)
            sol, status, _ = solve(solver, x0=x0, p=p, lbg=np.zeros(97), ubg=np.r_[np.zeros(91), np.full(6, np.inf)])
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:  # a start without a steady filter
            statuses.append(f"start {np.round(th, 3).tolist()}: {type(exc).__name__}: {str(exc).splitlines()[0][:100]}")
            continue
        if not succeeded(status):
            statuses.append(status)
            continue
        a = np.degrees(sol["x"].ravel()[:3])
        try:
            ex = front_objective(s.orientation(a), s.budget, q, s.onboard.params, s.w)
        except (ValueError, np.linalg.LinAlgError) as exc:
            statuses.append(f"{status}; rejected: {exc}")
            continue
        z = float(sol["x"].ravel()[-1])
        if (abs(ex["p95_surrogate_pct"] - z) > VERIFY_RTOL * z or ex["spectral_abscissa"] > -s.alpha + 1e-6
                or ex["sigma_min_output"] < s.s_out - 1e-6):
            statuses.append(f"{status}; rejected: the independent evaluation gives z = {ex['p95_surrogate_pct']:.6g} % "
                            f"(NLP {z:.6g} %), abscissa {ex['spectral_abscissa']:.4g}, sigma_min(M) "
                            f"{ex['sigma_min_output']:.4g}")
            continue
        statuses.append(status)
        if ex["p95_surrogate_pct"] < best_z:
            best, best_z = a, ex["p95_surrogate_pct"]
    return best, best_z, statuses


def _tuned(s: _Setting, theta3_deg: Any, options: FrontDesignOptions, target: float | None) -> tuple[Any, RunSet]:
    """The regulated filter's tuning for the target on the block's runs (:func:`tune`), and the runs."""
    blk = Block.paper(s.theta21_deg, tuple(float(v) for v in theta3_deg), params=s.onboard.params)
    rs = RunSet(step_experiment(blk, None, s.budget, seed=options.seed), options.runs)
    T = rs.gyro_settling_time_s if target is None else target
    return tune(RegulatedKalman, rs, settling_s=T), rs


def _failed(t21: float, why: str, options: FrontDesignOptions, record: tuple = ()) -> FrontDesign:
    nan = math.nan
    return FrontDesign(None, t21, (nan, nan, nan), nan, nan, nan, nan, nan, nan, nan, nan, False, "", nan, nan,
                       nan if options.settling_s is None else options.settling_s, False, False, why, nan, nan, record,
                       options)


def _result(s: _Setting, th3: np.ndarray, tr: Any, target: float, record: list, status: str,
            options: FrontDesignOptions) -> FrontDesign:
    """The verified design at its tuning: its numbers, mounting margin and verdict."""
    th = tuple(float(v) for v in canonical_gyro(np.asarray(th3, float)))
    o = s.orientation(th)
    ex = front_objective(o, s.budget, tr.tuning, s.onboard.params, s.w)
    m = mounting_margin(o)
    return FrontDesign(Block.paper(s.theta21_deg, th, params=s.onboard.params), s.theta21_deg, th, float(tr.tuning),
                       ex["p95_surrogate_pct"], static_error_floor_pct(o, s.budget, s.w), ex["noise_rms_rad_s"],
                       ex["spectral_abscissa"], float(np.linalg.svd(o.output_axes, compute_uv=False)[-1]),
                       float(np.linalg.svd(o.input_axes, compute_uv=False)[-1]), float(m.margin_deg), bool(m.mountable),
                       verdict_words(m), float(tr.row["settling_time_s"]), float(tr.row["total_error_p95_pct"]),
                       float(target), bool(tr.met), True, status, s.alpha, s.s_out, tuple(record), options)


def front_design(theta21_deg: Any, budget: ErrorBudget | None = None, options: FrontDesignOptions | None = None
                 ) -> FrontDesign:
    """Gyro 3's angles of least p95 total error at the settling target, F's eigenvalues kept at Re <= -alpha.

    Parameters
    ----------
    theta21_deg : float
        theta^2_1 of the paper's placement, degrees (gyro 1 the reference, gyro 2 at (theta^2_1, 0, 90)).
    budget : ErrorBudget, optional
        Default :meth:`ErrorBudget.reference` (a sampled computer with noise: the filter needs both).
    options : FrontDesignOptions, optional

    Returns
    -------
    FrontDesign
        ``success`` False (and ``status`` why) when no start gave a verified optimum, the placement
        has no J-optimal design, or no orientation of the start grid meets the stability margin.
    """
    t21 = finite_scalar(theta21_deg, "theta21_deg")
    b = ErrorBudget.reference() if budget is None else as_budget(budget)
    if not b.sampled:
        raise InvalidParameterError("budget.rate_hz is None: the front design is for a sampled onboard computer; "
                                    "expected a budget with rate_hz > 0 (e.g. ErrorBudget.reference())")
    opts = FrontDesignOptions() if options is None else options
    if not isinstance(opts, FrontDesignOptions):
        raise InvalidParameterError(f"options must be a FrontDesignOptions(...), got {type(opts).__name__}")
    return _front_design(t21, b, opts)


@lru_cache(maxsize=32)
def _front_design(t21: float, b: ErrorBudget, opts: FrontDesignOptions) -> FrontDesign:
    try:
        d = design(t21)
    except UncontrollableError as exc:
        return _failed(t21, f"no J-optimal design at theta^2_1 = {t21:g} deg to start from: {exc}", opts)
    if not d.success:
        return _failed(t21, f"no J-optimal design at theta^2_1 = {t21:g} deg to start from: {d.status}", opts)
    params = d.block.params
    onboard = Onboard.of(d.block.orientation, params, b)
    h = onboard.sample_period("the front design")
    _, orders = param_vector(onboard.params)
    n_sub = kalman_substeps(h, max(g.c / g.A for g in onboard.params))
    jo = BlockOrientation((0.0, 0.0, 0.0), (t21, 0.0, 90.0), tuple(float(v) for v in d.theta3_deg))
    # the bounds, relaxed to the J-optimal block's own where it does not meet them: it is then a feasible start
    ab_j = float(np.max(np.linalg.eigvals(-np.linalg.solve(jo.output_axes, jo.input_axes)).real))
    sv_j = float(np.linalg.svd(jo.output_axes, compute_uv=False)[-1])
    alpha = min(opts.stability_margin, RELAXED_FRACTION * -ab_j)
    s_out = min(opts.min_sv_output, RELAXED_FRACTION * sv_j)
    relaxed = ("" if (alpha, s_out) == (opts.stability_margin, opts.min_sv_output) else
               f"; the bounds relaxed to the J-optimal block's (Re <= -{alpha:.4g}, sigma_min(M) >= {s_out:.4g})")
    s = _Setting(t21, b, onboard, alpha, s_out, np.full(3, STEP_RAD_S))
    if alpha <= 0 or s_out <= 0:
        return _failed(t21, f"the J-optimal block has max Re lambda(F) = {ab_j:.4g}, sigma_min(M) = {sv_j:.4g}: no "
                            "stable start", opts)
    # the first solve from the J-optimal angles and the grid; the next ones warm, from the last optimum
    first = [np.asarray(d.theta3_deg, float)] + _grid_starts(s, opts.grid_step_deg, opts.n_starts)
    solver = front_solver(orders, n_sub, h)
    tr, rs = _tuned(s, d.theta3_deg, opts, opts.settling_s)
    target = rs.gyro_settling_time_s if opts.settling_s is None else opts.settling_s
    q, th, record, status = tr.tuning, None, [], ""
    for k in range(opts.iterations):
        starts = [th] if th is not None else first[: opts.n_starts]
        best, z, statuses = _solve_at(s, q, starts, solver)
        if best is None:
            if th is None:
                return _failed(t21, "no verified NLP optimum: " + "; ".join(dict.fromkeys(statuses)), opts, tuple(record))
            status = f"solve {k + 1} found no verified optimum ({'; '.join(dict.fromkeys(statuses))}): the last kept"
            break
        th = best
        tr_k, _ = _tuned(s, th, opts, target)
        moved = abs(math.log10(tr_k.tuning / q))
        record.append({"q": q, "theta3_deg": [float(v) for v in th], "p95_surrogate_pct": z,
                       "status": "; ".join(dict.fromkeys(statuses)), "q_next": tr_k.tuning,
                       "settling_time_s": float(tr_k.row["settling_time_s"]), "met": bool(tr_k.met)})
        q, tr = tr_k.tuning, tr_k
        if moved < Q_TOLERANCE_DECADES:
            status = f"the fixed point on q converged after {k + 1} solves (q moved {moved:.2g} decades)"
            break
        status = f"stopped after {k + 1} solves with q still moving ({moved:.2g} decades in the last)"
    return _result(s, th, tr, target, record, status + relaxed, opts)
