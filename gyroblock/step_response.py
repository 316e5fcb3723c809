"""Step responses of the linearized inverse problem, over a fixed set of step directions.

The paper's experiment is one step of w, along (1, 1, 1). How much the onboard estimate x
overshoots depends on the step's direction, so a design is also judged over the fixed set
:data:`STEP_DIRECTIONS`: the 26 directions of the cube's faces (6), edges (12) and corners (8),
normalized. Every non-zero component of such a direction has the same magnitude, so the
per-axis overshoot ``(x_j - w_j) / w_j`` is well conditioned on every axis the step moves, and
the paper's (1, 1, 1) step is one of them (:data:`PAPER_DIRECTION_INDEX`).

For a step w = a d at t = 0 and x(0) = 0 the error y = x - w of the linearized inverse problem
obeys ``y' = F y`` in tau = (H/A) t with y(0) = -a d (equation (4) linearized), so

    (x_j(tau) - w_j) / w_j = -(exp(F tau) d)_j / d_j,

independent of the amplitude a and of the time scale H/A. :func:`linear_overshoot_pct` evaluates
the overshoot ``sigma_j(d) = max_tau`` of that (in %, clipped at 0: a response that never passes
its final value has no overshoot) and its mean over the axes the step moves, ``sigma(d)``; for
d = (1, 1, 1)/sqrt(3) that is the paper's mean overshoot of Fig. 2, to first order in the gimbal
angles and the B term (the nonlinear simulation of :mod:`gyroblock.simulation` gives the exact
value for one direction).
"""

from __future__ import annotations

import itertools

import numpy as np
import scipy.linalg as sla

from .errors import InvalidParameterError
from .validation import finite_array

__all__ = ["PAPER_DIRECTION_INDEX", "STEP_DIRECTIONS", "direction_overshoot_summary", "linear_overshoot_pct"]


def _cube_directions() -> np.ndarray:
    dirs = [np.array(v, float) for v in itertools.product((-1, 0, 1), repeat=3) if any(v)]
    dirs.sort(key=lambda v: (int(np.count_nonzero(v)), tuple(-v)))
    out = np.array([v / np.linalg.norm(v) for v in dirs])
    out.setflags(write=False)
    return out


#: (26, 3): unit step directions, faces first, then edges, then corners (fixed order)
STEP_DIRECTIONS = _cube_directions()
#: index of the paper's direction (1, 1, 1)/sqrt(3) in :data:`STEP_DIRECTIONS`
PAPER_DIRECTION_INDEX = int(np.argmin(np.linalg.norm(STEP_DIRECTIONS - 1.0 / np.sqrt(3.0), axis=1)))

#: points per slowest time constant of the tau grid on which the peaks are searched
_PER_TIME_CONSTANT = 200
#: span of the tau grid in slowest time constants (exp(-12) ~ 6e-6: nothing overshoots later)
_SPAN_TIME_CONSTANTS = 12.0


def linear_overshoot_pct(F: np.ndarray, directions: np.ndarray = STEP_DIRECTIONS) -> np.ndarray:
    """Mean overshoot sigma(d) (%) of the linearized estimate for a step along each direction.

    Parameters
    ----------
    F : (3, 3) ndarray
        The linearized inverse problem y' = F y (tau units); must be Hurwitz.
    directions : (n, 3) ndarray
        Step directions (default :data:`STEP_DIRECTIONS`).

    Returns
    -------
    (n,) ndarray
        For each direction, the mean over the axes j with d_j != 0 of
        ``max(0, max_tau -(exp(F tau) d)_j / d_j) * 100``.

    Raises
    ------
    InvalidParameterError
        F not finite, not 3x3, or not Hurwitz (an unstable estimate has no overshoot).

    Notes
    -----
    The peak is searched on a uniform tau grid of 200 points per slowest time constant over 12
    of them, then refined by a parabola through the grid maximum and its neighbours: the
    relative error of a peak is below 1e-5 for the eigenvalue spreads of real blocks (tested
    against a dense evaluation).
    """
    F = finite_array(F, "F", shape=(3, 3))
    D = finite_array(directions, "directions")
    if D.ndim != 2 or D.shape[1] != 3:
        raise InvalidParameterError(f"directions must have shape (n, 3), got {D.shape}")
    ev = np.linalg.eigvals(F)
    if np.max(ev.real) >= 0:
        raise InvalidParameterError(f"F must be Hurwitz (the estimate must converge), got max Re eig = {np.max(ev.real):.3g}")
    slow = -float(np.max(ev.real))
    dtau = 1.0 / (slow * _PER_TIME_CONSTANT)
    n = int(_SPAN_TIME_CONSTANTS * _PER_TIME_CONSTANT) + 1
    Y = _trajectories(F, D, dtau, n)
    on = np.abs(D.T) > 1e-12  # (3, m): the axes each direction steps
    with np.errstate(divide="ignore", invalid="ignore"):
        R = -Y / np.where(on, D.T, 1.0)[None, :, :]  # (n, 3, m): -(exp(F tau) d)_j / d_j
    k = np.argmax(R, axis=0)  # (3, m)
    take = np.take_along_axis
    peak = take(R, k[None], axis=0)[0]
    inner = (k > 0) & (k < n - 1)
    a = take(R, np.clip(k - 1, 0, n - 1)[None], axis=0)[0]
    c = take(R, np.clip(k + 1, 0, n - 1)[None], axis=0)[0]
    den = a - 2 * peak + c
    refine = inner & (den < 0)  # parabola through the maximum and its neighbours
    with np.errstate(divide="ignore", invalid="ignore"):
        peak = np.where(refine, peak - 0.125 * (c - a) ** 2 / np.where(refine, den, -1.0), peak)
    sig = np.maximum(0.0, peak) * 100.0
    return np.sum(np.where(on, sig, 0.0), axis=0) / np.sum(on, axis=0)


def _trajectories(F: np.ndarray, D: np.ndarray, dtau: float, n: int) -> np.ndarray:
    """Y[k] = exp(F k dtau) D^T, (n, 3, m): by the eigendecomposition when it is well conditioned
    (one vectorized evaluation), else by repeated multiplication with exp(F dtau)."""
    lam, V = np.linalg.eig(F)
    if np.linalg.cond(V) < 1e8:
        tau = dtau * np.arange(n)
        C = np.linalg.solve(V, D.T)  # (3, m) modal coordinates
        E = np.exp(np.outer(tau, lam))  # (n, 3)
        W = (V[None, :, :] * E[:, None, :]).reshape(3 * n, 3)  # V diag(E_k), stacked over k
        return (W @ C).real.reshape(n, 3, D.shape[0])
    step = sla.expm(F * dtau)
    Y = np.empty((n, 3, D.shape[0]))
    Y[0] = D.T
    for k in range(1, n):
        Y[k] = step @ Y[k - 1]
    return Y


def direction_overshoot_summary(F: np.ndarray) -> dict[str, float]:
    """Worst-case, RMS and paper-direction mean overshoot (%) over :data:`STEP_DIRECTIONS`.

    Returns
    -------
    dict
        ``worst_pct`` (max over the directions), ``rms_pct`` (root mean square over them),
        ``best_pct`` (min) and ``paper_pct`` (the (1, 1, 1) direction), all from
        :func:`linear_overshoot_pct`.
    """
    s = linear_overshoot_pct(F)
    return {"worst_pct": float(np.max(s)), "rms_pct": float(np.sqrt(np.mean(s**2))), "best_pct": float(np.min(s)),
            "paper_pct": float(s[PAPER_DIRECTION_INDEX])}
