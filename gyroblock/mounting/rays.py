"""Bisection along rays: the first unstable norm of a mounting error along fixed 9-directions.

Step 1 of the margin (:mod:`gyroblock.mounting`): along a unit 9-direction ``d`` the mounting
error ``eps d`` is stable up to the first norm where the Routh-Hurwitz test
(:func:`gyroblock.mounting.geometry.hurwitz_of_stack`) fails. :class:`Rays` brackets it on a
scan grid, around a guess when there is one, and shrinks the bracket by multisection, for many
rays (each of its own block) at once.
"""

from __future__ import annotations

import math

import numpy as np

from .geometry import hurwitz_of_stack, pencil_stack, skew

__all__ = ["BISECTION_RTOL", "MAX_MARGIN_RAD", "SCAN_FACTOR", "SCAN_MIN_RAD", "Rays"]

#: relative width of the final bracket of a bisection: the boundary along a direction is known
#: to this (a margin is printed to 3 digits and compared with a tolerance)
BISECTION_RTOL = 1e-6
#: smallest norm tried, rad: a block unstable already there has margin 0 (1e-14 rad is the
#: rounding of the DCM entries, 1e-16, times the 1e2 a nearly singular M or N_in amplifies it)
SCAN_MIN_RAD = 1e-14
#: largest norm tried, rad (180 deg): no instability up to there gives margin_deg = inf
MAX_MARGIN_RAD = math.pi
#: ratio of consecutive norms of the bracketing scan
SCAN_FACTOR = 2.0

#: points of each multisection round, at most (the bracket shrinks 33-fold a round)
_MULTISECTION = 32
_SCAN = np.append(SCAN_MIN_RAD * SCAN_FACTOR ** np.arange(
    math.ceil(math.log(MAX_MARGIN_RAD / SCAN_MIN_RAD) / math.log(SCAN_FACTOR))), MAX_MARGIN_RAD)
#: the scan grid around a guess, in units of the guess: ratio 2 far from it, 1.25 near it
_LOCAL = np.concatenate([2.0 ** np.arange(-12, -1), 1.25 ** np.arange(-4, 5), 2.0 ** np.arange(2, 6)])


class Rays:
    """Mounting errors ``eps d`` along unit 9-directions d, each of its own block: F Hurwitz as a function of eps.

    ``R(eps d_i) N^i = N^i - sin(eps |d_i|) [k_i]x N^i + (1 - cos(eps |d_i|)) [k_i]x^2 N^i``: the
    output and input rows are three fixed vectors per gyro and ray, combined per eps.

    Parameters
    ----------
    N : ndarray, shape (R, 3, 3, 3)
        The DCMs of each ray's block.
    dirs : ndarray, shape (R, 9)
        The unit directions.
    """

    def __init__(self, N: np.ndarray, dirs: np.ndarray):
        d = dirs.reshape(-1, 3, 3)
        self.rate = np.linalg.norm(d, axis=-1)                                  # (R, 3)
        K = skew(d / np.where(self.rate > 0, self.rate, 1.0)[..., None])        # (R, 3, 3, 3)
        KN = K @ N
        KKN = K @ KN
        # (R, 1, 4, 3, 3): the rows of (M, N_in, M + N_in, N_in - M), gyro by gyro
        self.base, self.A, self.B = (pencil_stack(X[:, :, 0, :], X[:, :, 1, :])[:, None] for X in (N, KN, KKN))
        self.n = len(d)

    def stable(self, eps: np.ndarray, rays: np.ndarray | None = None) -> np.ndarray:
        """(R', P) bools: F Hurwitz at ``eps[r, p] d_r`` (rad), rays ``rays`` (default all)."""
        sel = slice(None) if rays is None else rays
        th = (eps[..., None] * self.rate[sel][:, None, :])[..., None, :, None]  # (R', P, 1, 3, 1)
        c = np.sin(0.5 * th)
        c *= c
        c *= 2.0
        X = c * self.B[sel]                     # (R', P, 4, 3, 3), in place from here on
        X -= np.sin(th) * self.A[sel]
        X += self.base[sel]
        return hurwitz_of_stack(X)

    def boundary(self, rays: np.ndarray | None = None, guess: np.ndarray | None = None,
                 rtol: float = BISECTION_RTOL) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi), each (R',): a bracket of the first instability along each ray, rad.

        F is Hurwitz at ``lo d`` and not at ``hi d``, ``hi - lo <= rtol hi``. The bracket is found
        on a scan grid over ``guess x`` :data:`_LOCAL` when a guess is given (NaN: none), over
        the whole range from :data:`SCAN_MIN_RAD` to :data:`MAX_MARGIN_RAD` (ratio
        :data:`SCAN_FACTOR`) otherwise or when the first instability lies outside, then shrunk
        (:meth:`shrink`). ``lo = hi = 0`` when unstable at :data:`SCAN_MIN_RAD` already, ``lo =
        hi = inf`` when stable up to :data:`MAX_MARGIN_RAD`.
        """
        idx = np.arange(self.n) if rays is None else np.asarray(rays)
        n = len(idx)
        lo, hi = np.zeros(n), np.full(n, np.inf)
        full = np.ones(n, bool) if guess is None else ~(np.asarray(guess) > 0) | ~np.isfinite(guess)
        if not full.all():
            part = np.flatnonzero(~full)
            grid = np.clip(np.asarray(guess)[part, None] * _LOCAL, SCAN_MIN_RAD, MAX_MARGIN_RAD)
            bad = ~self.stable(grid, idx[part])
            first = np.where(bad.any(axis=1), bad.argmax(axis=1), -1)
            rows = np.arange(len(part))
            inside = first > 0
            lo[part[inside]] = grid[rows[inside], first[inside] - 1]
            hi[part[inside]] = grid[rows[inside], first[inside]]
            at_min = (first == 0) & (grid[:, 0] <= SCAN_MIN_RAD)
            hi[part[at_min]] = 0.0
            at_max = (first < 0) & (grid[:, -1] >= MAX_MARGIN_RAD)
            lo[part[at_max]] = np.inf
            full[part[~(inside | at_min | at_max)]] = True
        if full.any():
            part = np.flatnonzero(full)
            bad = ~self.stable(np.broadcast_to(_SCAN, (len(part), len(_SCAN))), idx[part])
            first = np.where(bad.any(axis=1), bad.argmax(axis=1), -1)
            inside = first > 0
            lo[part[inside]], hi[part[inside]] = _SCAN[first[inside] - 1], _SCAN[first[inside]]
            lo[part[first == 0]], hi[part[first == 0]] = 0.0, 0.0
            lo[part[first < 0]] = np.inf
        return self.shrink(idx, lo, hi, rtol)

    def shrink(self, rays: np.ndarray, lo: np.ndarray, hi: np.ndarray, rtol: float) -> tuple[np.ndarray, np.ndarray]:
        """Brackets ``[lo, hi]`` (stable at lo, not at hi) shrunk by multisection to ``hi - lo <= rtol hi``.

        Each round tries points evenly inside and keeps the first unstable one and its stable
        neighbour: 32 points for a few rays (few rounds), down to 4 for many (less memory).
        """
        lo, hi = lo.copy(), hi.copy()
        live = np.flatnonzero(np.isfinite(hi) & (hi > 0) & (hi - lo > rtol * hi))
        if not live.size:
            return lo, hi
        ids, a, b = np.asarray(rays)[live], lo[live], hi[live]
        steps = np.linspace(0.0, 1.0, int(np.clip(4096 // len(ids), 4, _MULTISECTION)) + 2)[1:-1]
        rows = np.arange(len(ids))
        while np.max((b - a) / b) > rtol:
            pts = a[:, None] + (b - a)[:, None] * steps
            bad = ~self.stable(pts, ids)
            k = np.where(bad.any(axis=1), bad.argmax(axis=1), len(steps))       # first unstable point
            b = np.where(k < len(steps), pts[rows, np.minimum(k, len(steps) - 1)], b)
            a = np.where(k > 0, pts[rows, np.maximum(k - 1, 0)], a)
        lo[live], hi[live] = a, b
        return lo, hi
