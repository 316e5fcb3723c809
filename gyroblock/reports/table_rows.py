"""The columns of one row of an export table: its simulation, N^3 and eigenvalues, and the column types.

Shared by the orientation table (:mod:`gyroblock.reports.tables`) and the named designs
(:mod:`gyroblock.reports.named_designs`):

* :class:`SimulationSettings` and :func:`simulate_row` — the paper's step response of one
  orientation as the simulation columns (:data:`~gyroblock.reports.schema.SIM_COLUMNS`);
  :func:`unsimulated_row` — the same columns of a row not simulated (NaN, the status saying why);
* :func:`n3_columns`, :func:`eigenvalue_columns` — gyro 3's DCM entries and the sorted
  eigenvalues of F (None and NaN for a failed design);
* :func:`fix_dtypes` — each column of a built table as the schema types it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..block import Block
from ..errors import GyroblockError, InvalidParameterError
from ..orientation import dcm
from ..experiments import direction_columns
from ..simulation import auto_t_end, simulate, step_profile
from ..validation import positive_scalar
from .schema import BOOL_COLUMNS, COMPLEX_COLUMNS, INT_COLUMNS, SIM_COLUMNS, STR_COLUMNS

__all__ = ["SimulationSettings", "eigenvalue_columns", "fix_dtypes", "n3_columns", "simulate_row", "unsimulated_row"]


@dataclass(frozen=True)
class SimulationSettings:
    """How each row is simulated (the paper's step on the three axes).

    Attributes
    ----------
    t_end : float or "auto"
        Span, s; "auto": :func:`gyroblock.simulation.auto_t_end` (12 time constants of the slowest mode of
        F or of the block at its steady state, at least 0.1 s).
    n_points : int
        Output points.
    rtol, atol : float
        CVODES tolerances (those of :func:`gyroblock.simulation.overshoot_sweep`).
    amplitude : float
        Step of w on each axis, rad/s.
    max_auto_t_end : float
        Longest "auto" span, s. A nearly singular block (the ill-conditioned rows near 180 deg)
        has modes of seconds to minutes that are also stiff; its full span costs seconds of
        integration per row. Capped, such a row reports what happened within the cap (e.g.
        "not settled") and its status says that the span was capped and what auto would have been.
    """

    t_end: float | str = "auto"
    n_points: int = 4001
    rtol: float = 1e-8
    atol: float = 1e-11
    amplitude: float = 0.10472
    max_auto_t_end: float = 2.0

    def __post_init__(self) -> None:
        if not (isinstance(self.t_end, str) and self.t_end == "auto"):
            object.__setattr__(self, "t_end", positive_scalar(self.t_end, "t_end"))
        object.__setattr__(self, "max_auto_t_end", positive_scalar(self.max_auto_t_end, "max_auto_t_end"))
        if isinstance(self.n_points, bool) or not isinstance(self.n_points, (int, np.integer)) or self.n_points < 3:
            raise InvalidParameterError(f"n_points must be an integer >= 3, got {self.n_points!r}")
        object.__setattr__(self, "amplitude", positive_scalar(self.amplitude, "amplitude"))

    def as_dict(self) -> dict[str, Any]:
        return {"t_end": self.t_end, "n_points": int(self.n_points), "rtol": float(self.rtol),
                "atol": float(self.atol), "amplitude_rad_s": float(self.amplitude),
                "max_auto_t_end_s": float(self.max_auto_t_end)}


def unsimulated_row(status: str) -> dict[str, Any]:
    """The simulation columns of a row not simulated: NaN metrics, ``status`` saying why."""
    row: dict[str, Any] = {c: math.nan for c in SIM_COLUMNS}
    row["sim_diverged"] = False
    row["sim_outcome"] = "not simulated"
    row["sim_status"] = status
    return row


def _maxf(v: Any) -> float:
    a = np.asarray(v, float)
    return float(np.max(a)) if a.size and np.all(np.isfinite(a)) else math.nan


def simulate_row(orientation: Any, settings: SimulationSettings = SimulationSettings()) -> dict[str, Any]:
    """The simulation columns (:data:`SIM_COLUMNS`) of one orientation: the paper's step response.

    ``orientation`` a :class:`~gyroblock.orientation.BlockOrientation` (the paper's gyros) or a
    :class:`gyroblock.Block` of three gyros (its orientation and its gyros).

    Uses :func:`gyroblock.simulation.simulate` (the paper's step along (1, 1, 1)) and
    :func:`gyroblock.simulation.direction_columns` (linearized overshoot over the 26 step
    directions); a simulation without metrics gives its outcome and status and NaN metrics.
    """
    params = orientation.params if isinstance(orientation, Block) else None
    orientation = orientation.orientation if isinstance(orientation, Block) else orientation
    capped = ""
    if settings.t_end == "auto":
        T = auto_t_end(orientation, params, amplitude=settings.amplitude)
        if T > settings.max_auto_t_end:
            capped = f" (span capped at {settings.max_auto_t_end:g} s; auto: {T:.3g} s)"
            T = settings.max_auto_t_end
    else:
        T = float(settings.t_end)
    try:
        s = simulate(orientation, params, step_profile(settings.amplitude), T, n_points=int(settings.n_points),
                     rtol=settings.rtol, atol=settings.atol)
    except GyroblockError as exc:
        return unsimulated_row(f"not simulated: {type(exc).__name__}: {exc}") | {"sim_t_end_s": T}
    ce = np.abs(np.asarray(s.classic_error_pct, float))
    return direction_columns(orientation) | {
        "overshoot_1_pct": float(s.overshoot_pct[0]), "overshoot_2_pct": float(s.overshoot_pct[1]),
        "overshoot_3_pct": float(s.overshoot_pct[2]), "overshoot_mean_pct": float(s.overshoot_mean_pct),
        "settling_time_s": _maxf(s.settling_time_s), "settling_time_2pct_s": _maxf(s.settling_time_2pct_s),
        "gyro_settling_time_s": float(np.nanmax(s.gyro_settling_time_s)) if np.any(np.isfinite(s.gyro_settling_time_s)) else math.nan,
        "settling_ratio": float(s.settling_ratio),
        "static_error_max_pct": _maxf(np.abs(s.static_error_pct)),
        "classic_error_max_pct": float(np.nanmax(ce)) if np.any(np.isfinite(ce)) else math.nan,
        "sim_t_end_s": float(T), "sim_outcome": s.outcome, "sim_diverged": bool(s.diverged),
        "sim_status": str(s.status) + capped,
    }


def n3_columns(theta3_deg: Any) -> dict[str, float]:
    """The entries ``n3_ij`` of gyro 3's DCM at ``theta3_deg`` (NaN when an angle is NaN)."""
    th = np.asarray(theta3_deg, float)
    N = dcm(th) if np.all(np.isfinite(th)) else np.full((3, 3), np.nan)
    return {f"n3_{i + 1}{j + 1}": float(N[i, j]) for i in range(3) for j in range(3)}


def eigenvalue_columns(ev: Any, ok: bool) -> dict[str, Any]:
    """``eigenvalues`` (sorted by real, then imaginary part) and ``max_real_eig``; None and NaN unless ``ok``."""
    if ev is None:
        return {"eigenvalues": None, "max_real_eig": math.nan}
    e = np.asarray(ev, complex)
    if not ok or not np.all(np.isfinite(e)):
        return {"eigenvalues": None, "max_real_eig": math.nan}
    e = e[np.lexsort((e.imag, e.real))]
    return {"eigenvalues": tuple(complex(z) for z in e), "max_real_eig": float(np.max(e.real))}



def fix_dtypes(df: pd.DataFrame) -> None:
    """Each column of ``df`` (in place) as the schema types it: object, bool, int64 (without NaN), float."""
    for c in df.columns:
        if c in COMPLEX_COLUMNS:
            df[c] = df[c].astype(object)
        elif c in BOOL_COLUMNS:
            df[c] = df[c].astype(bool)
        elif c in INT_COLUMNS and not df[c].isna().any():
            df[c] = df[c].astype("int64")
        elif c in STR_COLUMNS:
            df[c] = df[c].astype(object)
        else:
            df[c] = df[c].astype(float)
