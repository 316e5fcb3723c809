"""Step-response metrics, one definition for the exact and the sampled simulations.

Definitions
-----------
For a step profile (constant w_j for t > 0), per body axis j:

* overshoot ``sigma_j = max_t (x_j(t) - w_j) / w_j * 100`` (%), i.e. ``(max x_j - w_j)/w_j * 100``
  for a step up and the mirror image for a step down (it is slightly negative, not clipped, when
  x_j approaches w_j from one side only); NaN where w_j = 0;
* settling time: the last exit of x_j from the band ``|x_j - w_j| <= b |w_j|`` (b = 5 % and 2 %),
  the crossing located by linear interpolation between output points; NaN when x_j is outside
  the band at t_end (not settled within the simulated span);
* gyro settling time: likewise for the classic reading x*_i, with the band ``b |x*_i,ss|`` around
  its own steady state x*_i,ss (computed by Newton's method on (1) with the final w, not the
  value at t_end); NaN for a gyro whose input axis is nearly perpendicular to w
  (``|n^i_2 . w| < 0.01 max_j |w_j|``), whose relative band would be meaningless;
* settling ratio: ``max_i gyro settling / max_j settling of x`` (5 % and 2 % bands; the max over
  the gyros with a defined settling time);
* static error of x: ``(x_j(t_end) - w_j) / w_j * 100`` (%), signed;
* static error of the classic reading: ``(x*_i,ss - n^i_2 . w) / (n^i_2 . w) * 100`` (%), signed,
  per gyro, at the gyro's exact steady state x*_i,ss (the gyro's own transient decays only as
  exp(-c t / 2A), about 7e-4 of it is still there at 0.1 s for the paper's gyro).

For other profiles the reference scale of axis j is ``max_t |w_j(t)|`` (and ``max_t |n^i_2.w|``
for the gyros) instead of ``|w_j|``, the overshoot and the gyro settling times are NaN (no steady
state), and the static errors of x and of the classic readings are taken at t_end relative to
those scales.

An onboard model whose linearized inverse problem is not Hurwitz, an integration that fails, or
an error |x - w| that grows, mark the simulation ``diverged``: it is still returned (the
trajectory up to the failure, NaN after it), and every metric of x is NaN.

The exact simulation (:func:`gyroblock.simulate`) evaluates them on its output grid, the sampled
onboard computer (:mod:`gyroblock.robustness`) on its sample grid; both call the functions here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "BAND_2PCT",
    "BAND_5PCT",
    "BLOWUP_FACTOR",
    "GYRO_MIN_INPUT_FRACTION",
    "last_exit_time",
    "max_defined",
    "max_or_nan",
    "mean_or_nan",
    "overshoot_pct",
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


def last_exit_time(t: np.ndarray, err: np.ndarray, band: float) -> float:
    """Time of the last exit of ``err`` (>= 0) from ``[0, band]``: the settling time.

    The crossing is located by linear interpolation between the output points; 0 if ``err`` is
    never outside the band; NaN if it is outside at the last point, or ``band`` is not > 0 or
    not finite.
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


def overshoot_pct(x: np.ndarray, w_final: np.ndarray) -> np.ndarray:
    """sigma_j = max_t (x_j(t) - w_j) / w_j * 100 per axis (%), NaN where w_j = 0.

    Parameters
    ----------
    x : (n, 3) ndarray
        The estimate on a time grid, rad/s.
    w_final : (3,) ndarray
        The step's final value, rad/s.
    """
    return np.array([float(np.max(safe_div(x[:, j] - w_final[j], w_final[j]))) * 100.0 if w_final[j] != 0
                     else np.nan for j in range(3)])


def settling_times(t: np.ndarray, err: np.ndarray, scale: np.ndarray, band: float) -> np.ndarray:
    """Per column j, :func:`last_exit_time` of ``err[:, j]`` from the band ``band * |scale_j|``."""
    return np.array([last_exit_time(t, err[:, j], band * abs(float(scale[j]))) for j in range(err.shape[1])])


def settling_ratio(gyro_times: Any, x_times: Any) -> float:
    """``max_i gyro settling / max_j settling of x`` (NaN when either is undefined)."""
    a = max_defined(gyro_times)
    b = max_or_nan(x_times)
    return a / b if np.isfinite(a) and np.isfinite(b) and b > 0 else float("nan")
