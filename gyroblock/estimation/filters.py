"""The low-pass filter after the compensated estimate: cascaded first-order sections.

Each section is the backward-Euler discretization of ``tau y' = u - y``::

    y_k = a y_{k-1} + (1 - a) u_k,        a = tau / (tau + h),   tau = 1 / (2 pi cutoff_hz)

``order`` equal sections make a critically damped low-pass of DC gain 1 (no static error added)
whose -3 dB frequency is ``cutoff_hz sqrt(2^(1/order) - 1)`` (0.64 cutoff_hz for two); its
5 % step settling time is about ``4.74 tau`` for two sections. A cutoff at infinity gives a = 0,
the identity (the unfiltered estimate, exactly). The same coefficient as the filter's linear
model (:func:`gyroblock.estimation.models.filter_coefficient`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.linalg.lapack import dtbtrs

from ..errors import InvalidParameterError
from .models import filter_coefficient
from ..validation import integer

__all__ = ["check_cutoff", "lowpass"]


def check_cutoff(value: Any, name: str = "cutoff_hz") -> float:
    """A cutoff frequency in Hz: > 0, inf allowed (no filter)."""
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{name} must be a number > 0 (Hz; inf = no filter), got {value!r}") from exc
    if not v > 0 or np.isnan(v):
        raise InvalidParameterError(f"{name} must be > 0 (Hz; inf = no filter), got {value!r}")
    return v


def lowpass(u: np.ndarray, h: float, cutoff_hz: float, order: int = 2, y0: Any = None) -> np.ndarray:
    """``order`` sections of the module docstring applied to the columns of ``u`` (n, m).

    Parameters
    ----------
    u : (n, m) ndarray
        Samples at period h.
    h : float
        s.
    cutoff_hz : float
        > 0; inf returns a copy of ``u``.
    order : int
        Number of sections (1..8).
    y0 : (m,) array_like, optional
        The state of every section before the first sample (default: ``u[0]``, the filter
        started on the first estimate, so that it adds no transient of its own).
    """
    a = filter_coefficient(check_cutoff(cutoff_hz), h)
    k = integer(order, "order", minimum=1, maximum=8)
    y = np.array(u, float, copy=True)
    if a == 0.0:
        return y
    init = y[0].copy() if y0 is None else np.asarray(y0, float)
    b = 1.0 - a
    if y.ndim == 1:
        return lowpass(y[:, None], h, cutoff_hz, order, None if y0 is None else np.atleast_1d(y0))[:, 0]
    # each section is the lower-bidiagonal system y_k - a y_{k-1} = b u_k (+ a y_{-1} at k = 0),
    # solved by LAPACK's banded triangular solve: forward substitution, the recurrence itself
    # (bit for bit), without importing scipy.signal (2 s: it pulls in scipy.stats)
    n = y.shape[0]
    band = np.empty((2, n))
    band[0] = 1.0  # unit diagonal (diag="U": not read)
    band[1, :-1] = -a
    band[1, -1] = 0.0
    start = a * np.broadcast_to(init, y.shape[1:])  # the section's state before u_0: a y_{-1}
    for _ in range(k):  # every section starts from the same state y_{-1} = init
        rhs = b * y
        rhs[0] += start
        y, info = dtbtrs(band, rhs, uplo="L", diag="U")
        if info != 0:  # pragma: no cover - a unit-diagonal triangular system is never singular
            raise InvalidParameterError(f"lowpass: LAPACK dtbtrs failed (info {info})")
    return y
