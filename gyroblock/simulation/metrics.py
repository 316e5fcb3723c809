"""Step-response metrics, one definition for the exact and the sampled simulations.

Definitions
-----------
For a step profile (constant w_j for t > 0), per body axis j:

* peak deviation ``p_j = max_t (x_j(t) - w_j) / w_j * 100`` (%), the largest excursion past the
  final value in the direction of the step (:func:`peak_deviation_pct`); it is negative when
  x_j approaches w_j from one side only (then it tends to 0 from below as t grows);
* overshoot ``OS_j = max(0, p_j)`` (%) (:func:`clip_overshoot`): a response that never passes its
  final value has no overshoot. This is the definition of :mod:`gyroblock.step_response` too
  (its linearized overshoot over step directions is clipped the same way). NaN where w_j = 0;
* settling time: the last exit of x_j from the band ``|x_j - w_j| <= b |w_j|`` (b = 5 % and 2 %);
  NaN when x_j is outside the band at t_end (not settled within the simulated span);
* gyro settling time: likewise for the classic reading x*_i, with the band ``b |x*_i,ss|`` around
  its own steady state (computed by Newton's method on (1) with the final w, not the value at
  t_end); NaN for a gyro whose input axis is nearly perpendicular to w
  (``|n^i_2 . w| < 0.01 max_j |w_j|``), whose relative band would be meaningless;
* settling ratio: ``max_i gyro settling / max_j settling of x`` (5 % and 2 % bands; the max over
  the gyros with a defined settling time);
* static error of x: ``(x_j(t_end) - w_j) / w_j * 100`` (%), signed;
* static error of the classic reading: ``(x*_i,ss - n^i_2 . w) / (n^i_2 . w) * 100`` (%), signed,
  per gyro, at the gyro's exact steady state x*_i,ss.

Where the peaks and the band exits are found
--------------------------------------------
The exact simulation locates them as events of the trajectory, independent of the output grid
and of t_end once the response has settled (:func:`hermite_peak`, :func:`hermite_last_exit`):

1. The block's modes: the eigenvalues lambda_m of the linearization of gyros (1) + algorithm (2)
   at the final equilibrium. Mode m is alive for ``t < MODE_LIFE / |Re lambda_m|`` (e^-20 of its
   amplitude left) and needs a spacing ``h_m <= 1 / (POINTS_PER_RADIAN |lambda_m|)``
   (:func:`metric_segments`).
2. Where the output grid is coarser than that, the response is integrated again on a grid that
   has it (a few uniform segments, one per set of living modes); after the last mode has died
   the output grid is used.
3. On that grid, with the exact derivatives x' (from (2)) and Q' at every point, x_j is the
   piecewise cubic Hermite interpolant: peaks are the roots of its derivative, band exits the
   roots of ``|x_j - w_j| = b |w_j|``. Its error is at most ``h^4 max|x''''| / 384``, i.e.
   below ``(1/16)^4 / 384 = 4e-8`` of each mode's amplitude.

For other profiles the reference scale of axis j is ``max_t |w_j(t)|`` (and ``max_t |n^i_2.w|``
for the gyros) instead of ``|w_j|``; the overshoot and the gyro settling times are NaN (no steady
state), the settling times of x are last exits located by linear interpolation on the output
grid (:func:`last_exit_time`), and the static errors are taken at t_end relative to those scales.

The sampled onboard computer (:mod:`gyroblock.robustness`) has only its samples: it uses
:func:`overshoot_pct` and :func:`settling_times` on its sample grid (linear interpolation
between samples), with the same definitions.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

__all__ = [
    "BAND_2PCT",
    "BAND_5PCT",
    "BLOWUP_FACTOR",
    "GYRO_MIN_INPUT_FRACTION",
    "JUDGE_TIME_CONSTANTS",
    "MAX_METRIC_POINTS",
    "MODE_LIFE",
    "POINTS_PER_RADIAN",
    "clip_overshoot",
    "hermite_last_exit",
    "hermite_peak",
    "last_exit_time",
    "max_defined",
    "max_or_nan",
    "mean_or_nan",
    "metric_segments",
    "overshoot_pct",
    "peak_deviation_pct",
    "resolves",
    "safe_div",
    "settling_ratio",
    "settling_times",
]

#: Bands of the settling times (fractions of the final value).
BAND_5PCT = 0.05
BAND_2PCT = 0.02

#: A gyro whose |n^i_2 . w| is below this fraction of max_j |w_j| gets no settling time (relative band ~ 0).
GYRO_MIN_INPUT_FRACTION = 1e-2

#: An estimate x whose magnitude exceeds this factor times the scale of w (and x0) has blown up:
#: the exact simulation stops integrating, the sampled one declares divergence.
BLOWUP_FACTOR = 1e6

#: A mode is alive for MODE_LIFE / |Re lambda| (e^-20 = 2e-9 of its amplitude left afterwards).
MODE_LIFE = 20.0
#: Points per radian of a mode's phase (or per time constant of a real mode) on the metrics grid.
POINTS_PER_RADIAN = 16.0
#: Most points of the metrics grid (beyond, the spacing is widened and the status says so).
MAX_METRIC_POINTS = 2**15
#: A span shorter than this many time constants of the slowest mode of x cannot show convergence.
JUDGE_TIME_CONSTANTS = 5.0


def last_exit_time(t: np.ndarray, err: np.ndarray, band: float) -> float:
    """Time of the last exit of ``err`` (>= 0) from ``[0, band]`` on a grid: the settling time.

    The crossing is located by linear interpolation between the points; 0 if ``err`` is never
    outside the band; NaN if it is outside at the last point, or ``band`` is not > 0 or not
    finite. (Sampled data and non-step profiles; step responses of the exact simulation use
    :func:`hermite_last_exit`.)
    """
    if not np.isfinite(band) or band <= 0 or not np.all(np.isfinite(err)):
        return float("nan")
    out = err > band
    if out[-1]:
        return float("nan")
    if not out.any():
        return 0.0
    k = int(np.nonzero(out)[0][-1])
    e0, e1 = err[k], err[k + 1]
    frac = (e0 - band) / (e0 - e1) if e0 != e1 else 0.0
    return float(t[k] + frac * (t[k + 1] - t[k]))


def safe_div(a: Any, b: Any) -> np.ndarray:
    """a / b elementwise, NaN where b = 0."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    out = np.full(np.broadcast(a, b).shape, np.nan)
    ok = b != 0
    np.divide(a, b, out=out, where=ok)
    return out


def max_defined(v: Any) -> float:
    """Max over the finite entries (NaN if none): the slowest gyro with a defined settling time."""
    v = np.asarray(v, float)
    return float(np.nanmax(v)) if np.any(np.isfinite(v)) else float("nan")


def max_or_nan(v: Any) -> float:
    """Max when every entry is finite, else NaN (an axis not settled makes the block not settled)."""
    v = np.asarray(v, float)
    return float(np.max(v)) if v.size and np.all(np.isfinite(v)) else float("nan")


def mean_or_nan(v: Any) -> float:
    """Mean when every entry is finite, else NaN."""
    v = np.asarray(v, float)
    return float(np.mean(v)) if np.all(np.isfinite(v)) else float("nan")


def clip_overshoot(peak_pct: Any) -> np.ndarray:
    """Overshoot from the peak deviation: ``max(0, p)`` (%), NaN kept: the one definition of overshoot."""
    p = np.asarray(peak_pct, float)
    return np.where(np.isnan(p), np.nan, np.maximum(p, 0.0))


def peak_deviation_pct(x: np.ndarray, w_final: np.ndarray) -> np.ndarray:
    """``max_t (x_j(t) - w_j) / w_j * 100`` per axis on the given samples (%), NaN where w_j = 0.

    Parameters
    ----------
    x : (n, 3) ndarray
        The estimate on a time grid, rad/s.
    w_final : (3,) ndarray
        The step's final value, rad/s.
    """
    return np.array([float(np.max(safe_div(x[:, j] - w_final[j], w_final[j]))) * 100.0 if w_final[j] != 0
                     else np.nan for j in range(3)])


def overshoot_pct(x: np.ndarray, w_final: np.ndarray) -> np.ndarray:
    """Overshoot ``OS_j = max(0, peak deviation)`` per axis on the given samples (%), NaN where w_j = 0.

    Parameters
    ----------
    x : (n, 3) ndarray
        The estimate on a time grid (the sampled onboard computer's samples), rad/s.
    w_final : (3,) ndarray
        The step's final value, rad/s.
    """
    return clip_overshoot(peak_deviation_pct(x, w_final))


def settling_times(t: np.ndarray, err: np.ndarray, scale: np.ndarray, band: float) -> np.ndarray:
    """Per column j, :func:`last_exit_time` of ``err[:, j]`` from the band ``band * |scale_j|``."""
    return np.array([last_exit_time(t, err[:, j], band * abs(float(scale[j]))) for j in range(err.shape[1])])


def settling_ratio(gyro_times: Any, x_times: Any) -> float:
    """``max_i gyro settling / max_j settling of x`` (NaN when either is undefined)."""
    a = max_defined(gyro_times)
    b = max_or_nan(x_times)
    return a / b if np.isfinite(a) and np.isfinite(b) and b > 0 else float("nan")


# --------------------------------------------------------------------------------------------
# events on the cubic Hermite interpolant


def _hermite_coefficients(t: np.ndarray, y: np.ndarray, dy: np.ndarray) -> tuple[np.ndarray, ...]:
    """Per interval k, p(s) = a s^3 + b s^2 + c s + d on s in [0, 1] (t = t_k + s h_k)."""
    h = np.diff(t)
    y0, y1 = y[:-1], y[1:]
    m0, m1 = dy[:-1] * h, dy[1:] * h
    return 2 * y0 + m0 - 2 * y1 + m1, -3 * y0 - 2 * m0 + 3 * y1 - m1, m0, y0, h


def _interior_extrema(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(n, 2) roots in (0, 1) of p'(s) = 3a s^2 + 2b s + c per interval; NaN where none."""
    out = np.full((a.size, 2), np.nan)
    A, B, C = 3 * a, 2 * b, c
    lin = np.abs(A) <= 1e-14 * (np.abs(B) + np.abs(C) + 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        s_lin = np.where(lin & (B != 0), -C / np.where(B != 0, B, 1.0), np.nan)
        disc = B * B - 4 * A * C
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        Ad = np.where(lin, 1.0, A)
        r1 = np.where(lin, s_lin, (-B + sq) / (2 * Ad))
        r2 = np.where(lin, np.nan, (-B - sq) / (2 * Ad))
    for k, r in enumerate((r1, r2)):
        out[:, k] = np.where((r > 0) & (r < 1), r, np.nan)
    return out


def _cubic_roots(a: float, b: float, c: float, d: float, band: float) -> np.ndarray:
    """The complex roots of ``a s^3 + b s^2 + c s + d = +band`` and ``= -band`` (what ``np.roots``
    gives for each: the eigenvalues of the companion matrices, here of both in one call; leading
    zero coefficients lower the degree as there)."""
    coef = np.array([a, b, c], float)
    nz = np.flatnonzero(coef != 0.0)
    if nz.size == 0:
        return np.zeros(0, complex)
    lead = coef[nz[0]:]  # the leading nonzero coefficient and those after it
    deg = lead.size
    comp = np.zeros((2, deg, deg))
    for k, rhs in enumerate((d - band, d + band)):
        comp[k, 0, :] = -np.append(lead[1:], rhs) / lead[0]
        comp[k, 1:, :-1] = np.eye(deg - 1)
    return np.linalg.eigvals(comp).ravel()


def hermite_peak(t: np.ndarray, y: np.ndarray, dy: np.ndarray) -> tuple[float, float]:
    """Global maximum of the piecewise cubic Hermite interpolant of (t, y, y'): (value, time).

    Parameters
    ----------
    t : (n,) ndarray
        Strictly increasing times, s.
    y, dy : (n,) ndarray
        Values and exact derivatives at ``t``.

    Returns
    -------
    (float, float)
        The largest value of the interpolant over [t_0, t_{n-1}] (at a grid point, or inside an
        interval where its derivative vanishes) and where it is taken; (NaN, NaN) if any input
        is not finite.
    """
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(dy))) or t.size < 2:
        return math.nan, math.nan
    a, b, c, d, h = _hermite_coefficients(t, y, dy)
    s = _interior_extrema(a, b, c)
    with np.errstate(invalid="ignore"):
        v = ((a[:, None] * s + b[:, None]) * s + c[:, None]) * s + d[:, None]
    best_k = int(np.argmax(y))
    best, t_best = float(y[best_k]), float(t[best_k])
    if np.any(np.isfinite(v)):
        k, m = np.unravel_index(int(np.nanargmax(v)), v.shape)
        if v[k, m] > best:
            best, t_best = float(v[k, m]), float(t[k] + s[k, m] * h[k])
    return best, t_best


def hermite_last_exit(t: np.ndarray, e: np.ndarray, de: np.ndarray, band: float) -> float:
    """Last exit of |e| from [0, band] on the piecewise cubic Hermite interpolant of (t, e, e'): settling time.

    Parameters
    ----------
    t : (n,) ndarray
        Strictly increasing times, s.
    e, de : (n,) ndarray
        The signed error (e.g. x_j - w_j) and its exact derivative at ``t``.
    band : float
        Half-width of the band (> 0).

    Returns
    -------
    float
        The last time at which |e| = band after which |e| <= band up to t_{n-1}; ``t_0`` if |e|
        never exceeds the band; NaN if |e(t_{n-1})| > band, the band is not > 0, or an input is
        not finite.
    """
    if not np.isfinite(band) or band <= 0 or not (np.all(np.isfinite(e)) and np.all(np.isfinite(de))):
        return math.nan
    if abs(e[-1]) > band:
        return math.nan
    ae = np.abs(e)
    ends = np.maximum(ae[:-1], ae[1:])
    out = np.flatnonzero(ends > band)
    k_end = int(out[-1]) if out.size else -1  # the last interval with an end outside the band
    # |p(s)| <= max(|e0|, |e1|) + (4/27) h (|e0'| + |e1'|) (bounds of the Hermite basis): only the
    # later intervals that may leave the band between their ends need their interior extrema
    h = np.diff(t)
    tail = slice(k_end + 1, None)
    may = k_end + 1 + np.flatnonzero(
        (ends[tail] + (4.0 / 27.0) * h[tail] * (np.abs(de[:-1][tail]) + np.abs(de[1:][tail]))) > band)
    k = k_end
    if may.size:
        a, b, c, d, _h = _hermite_coefficients_at(t, e, de, may)
        s = _interior_extrema(a, b, c)
        with np.errstate(invalid="ignore"):
            v = np.abs(((a[:, None] * s + b[:, None]) * s + c[:, None]) * s + d[:, None])
        leave = may[np.any(v > band, axis=1)]
        if leave.size:
            k = int(leave[-1])
    if k < 0:
        return float(t[0])
    a, b, c, d, hk = (float(v[0]) for v in _hermite_coefficients_at(t, e, de, np.array([k])))
    roots = [float(z.real) for z in _cubic_roots(a, b, c, d, band)
             if abs(z.imag) <= 1e-9 and -1e-12 <= z.real <= 1 + 1e-12]
    if not roots:  # numerically degenerate (a touch of the band): the linear crossing of the grid
        return last_exit_time(t[k : k + 2], ae[k : k + 2], band)
    return float(t[k] + min(max(max(roots), 0.0), 1.0) * hk)


def _hermite_coefficients_at(t: np.ndarray, y: np.ndarray, dy: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, ...]:
    """:func:`_hermite_coefficients` of the intervals ``k`` only (the same arithmetic, element by element)."""
    h = t[k + 1] - t[k]
    y0, y1 = y[k], y[k + 1]
    m0, m1 = dy[k] * h, dy[k + 1] * h
    return 2 * y0 + m0 - 2 * y1 + m1, -3 * y0 - 2 * m0 + 3 * y1 - m1, m0, y0, h


# --------------------------------------------------------------------------------------------
# the metrics grid


def metric_segments(eigenvalues: Any, t_end: float) -> tuple[list[tuple[float, float, float]], bool]:
    """Segments ``(a, b, h)`` of [0, t_end] and the largest spacing h each needs to resolve the modes.

    Parameters
    ----------
    eigenvalues : array_like of complex
        The block's modes lambda_m (1/s): eigenvalues of its linearization.
    t_end : float
        The simulated span, s.

    Returns
    -------
    (list of (float, float, float), bool)
        Segments in time order up to ``min(t_end, max_m MODE_LIFE / |Re lambda_m|)``; on each the
        spacing ``min over the living modes of 1 / (POINTS_PER_RADIAN |lambda_m|)`` (s). The flag
        is True when the total would exceed :data:`MAX_METRIC_POINTS` points and every spacing
        was widened by the same factor.
    """
    lam = np.asarray(eigenvalues, complex).ravel()
    lam = lam[np.isfinite(lam) & (np.abs(lam) > 0)]
    T = float(t_end)
    if lam.size == 0 or not T > 0:
        return [], False
    life = np.where(lam.real < 0, MODE_LIFE / np.maximum(-lam.real, 1e-300), np.inf)
    hm = 1.0 / (POINTS_PER_RADIAN * np.abs(lam))
    end = min(T, float(np.max(life)))
    breaks = sorted({0.0, end, *[float(v) for v in life if v < end]})
    segs: list[tuple[float, float, float]] = []
    for a, b in itertools.pairwise(breaks):
        alive = life > a
        h = float(np.min(hm[alive]))
        if segs and segs[-1][2] == h:
            segs[-1] = (segs[-1][0], b, h)
        else:
            segs.append((a, b, h))
    total = sum((b - a) / h for a, b, h in segs)
    if total <= MAX_METRIC_POINTS:
        return segs, False
    f = total / MAX_METRIC_POINTS
    return [(a, b, h * f) for a, b, h in segs], True


def resolves(t: np.ndarray, segments: list[tuple[float, float, float]]) -> bool:
    """True when every interval of the grid ``t`` that meets a segment ``(a, b, h)`` is at most h long."""
    dt = np.diff(t)
    for a, b, h in segments:
        sel = (t[1:] > a) & (t[:-1] < b)
        if np.any(dt[sel] > h * (1 + 1e-9)):
            return False
    return True
