"""The paper's method over a grid of theta^2_1: where the LQR gain is exactly realizable.

:func:`band_scan` runs the route (:func:`gyroblock.paper_method.lqr_point`) over a grid;
:func:`realizable_intervals` reads off the bands where an admissible closed-form branch exists
(the paper's band 140..220 deg in the paper-printed convention); :func:`realizable_bands` does both
over the full circle.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np
import pandas as pd

from ..conventions import CONVENTIONS
from ..errors import InvalidParameterError, UncontrollableError
from ..validation import angle_array_deg, choice, finite_scalar
from .route import lqr_point

__all__ = ["band_scan", "realizable_bands", "realizable_intervals"]


def band_scan(theta21_deg: Iterable[float], convention: str = "physical", weights: Any = (1.0, 1.0, 1.0)):
    """:func:`paper_route` over a grid of theta^2_1, as a DataFrame (by :func:`lqr_point`).

    Angles where the reduced system is not controllable (multiples of 180 deg) are kept as rows
    with ``controllable = False`` and NaN / False results.

    Parameters
    ----------
    theta21_deg : iterable of float
        Grid of theta^2_1, degrees.
    convention : {"physical", "paper-printed"}
    weights : sequence of 3 float

    Returns
    -------
    pandas.DataFrame
        Columns ``theta21_deg``, ``controllable``, ``J_lqr`` (trace A), ``sylvester``,
        ``realizable``, ``n_admissible``, ``max_re_eig`` (LQR closed loop).
    """
    choice(convention, "convention", CONVENTIONS)
    grid = angle_array_deg(np.atleast_1d(theta21_deg), "theta21_deg")
    if grid.ndim != 1 or grid.size == 0:
        raise InvalidParameterError(f"theta21_deg must be a non-empty 1-D grid of angles, got shape {grid.shape}")
    rows = []
    for t in grid:
        try:
            r = lqr_point(float(t), convention, weights)
        except UncontrollableError:
            rows.append({"theta21_deg": float(t), "controllable": False, "J_lqr": math.nan, "sylvester": False,
                         "realizable": False, "n_admissible": 0, "max_re_eig": math.nan})
            continue
        rows.append({"theta21_deg": float(t), "controllable": True, "J_lqr": r.J_lqr, "sylvester": r.sylvester,
                     "realizable": r.realizable, "n_admissible": r.n_admissible, "max_re_eig": r.max_re_eig})
    return pd.DataFrame(rows)


def realizable_intervals(scan, period: float = 360.0) -> list[tuple[float, float]]:
    """Contiguous runs of ``realizable`` in a :func:`band_scan` table, as (first, last) angles.

    The grid is read in increasing angle. Non-controllable points (0 or 180 deg) inside a run do
    not break it and are never reported as an edge. When the grid covers the full circle, a run
    touching both ends is joined across 0 deg and returned with first > last, e.g. (313, 47).
    """
    df = scan.sort_values("theta21_deg").reset_index(drop=True)
    th = df["theta21_deg"].to_numpy(dtype=float)
    real = df["realizable"].to_numpy(dtype=bool)
    ctrl = df["controllable"].to_numpy(dtype=bool)
    ok = real | ~ctrl
    runs: list[list[int]] = []
    for i in np.flatnonzero(ok):
        if runs and runs[-1][1] == i - 1:
            runs[-1][1] = int(i)
        else:
            runs.append([int(i), int(i)])
    n = len(th)
    step = float(np.min(np.diff(th))) if n > 1 else period
    circle = n > 1 and th[-1] - th[0] + step >= period - 1e-9
    if circle and len(runs) > 1 and runs[0][0] == 0 and runs[-1][1] == n - 1:
        runs = [[runs[-1][0], runs[0][1] + n]] + runs[1:-1]
    out = []
    for a, b in runs:
        idx = [k % n for k in range(a, b + 1)]
        idx = [k for k in idx if real[k]]
        if idx:
            out.append((float(th[idx[0]]), float(th[idx[-1]])))
    return out


def realizable_bands(convention: str = "physical", step_deg: float = 1.0, weights: Any = (1.0, 1.0, 1.0)
                     ) -> list[tuple[float, float]]:
    """The realizable bands of theta^2_1 on the grid ``0, step_deg, ... < 360`` deg.

    :func:`realizable_intervals` of :func:`band_scan` over the full circle: each band as its
    (first, last) realizable grid angle, a band across 0 deg with first > last.
    """
    step = finite_scalar(step_deg, "step_deg")
    if not 0 < step <= 90:
        raise InvalidParameterError(f"step_deg must be in (0, 90] deg, got {step!r}")
    return realizable_intervals(band_scan(np.arange(0.0, 360.0, step), convention, weights))
