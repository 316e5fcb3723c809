"""Small synthetic tables shared by the tests of the table writers, readers and commits.

The tables have documented columns (no computation): the formats, not the numbers, are under test.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

#: the date recorded in the metadata of the sample files (reproducible files)
DATE = "2026-01-02T03:04:05Z"


def sample_table() -> pd.DataFrame:
    """A small table with every column type: float, bool, int, text, complex list; NaN and None in places."""
    df = pd.DataFrame({
        "theta21_deg": [0.0, 10.0, 20.0],
        "branch": [0, 0, 1],
        "J": [math.nan, 12.5, 1.0 / 3.0],
        "eigenvalues": [None, (complex(-1, 2), complex(-1, -2), complex(-3, 0)), (complex(-0.5, 0),) * 3],
        "success": [False, True, True],
        "status": ["rank W < 3", "Solve_Succeeded", "Solve_Succeeded"],
    })
    df["eigenvalues"] = df["eigenvalues"].astype(object)
    df["status"] = df["status"].astype(object)
    return df


def listing(folder: Path) -> list[str]:
    """The names in ``folder``, sorted (temporaries, journals and lock files included)."""
    return sorted(p.name for p in folder.iterdir())


def estimator_sample_table() -> pd.DataFrame:
    """A small estimator comparison table (the columns of compare_estimators' tuning and a few numbers):
    an untuned family, a filter tuned in Hz and a Kalman filter tuned in rad^2/s^3."""
    return pd.DataFrame({
        "estimator": ["classic", "compensated+filter", "kalman"],
        "tuning": [math.nan, 50.0, 1e-6],
        "tuning_unit": ["", "Hz", "rad^2/s^3"],
        "tuning_name": ["", "cutoff_hz", "q_rad2_s3"],
        "label": ["classic", "compensated+filter 50 Hz", "kalman q=1e-06"],
        "total_error_p95_pct": [1.24, 0.316, 0.282],
        "noise_rms_rad_s": [2.09e-6, 7.11e-5, 3.41e-5],
        "settling_time_s": [0.0297, 0.0147, 0.0219],
        "runs": [3, 3, 3],
        "status": ["ok", "ok", "diverged in 1 of 3 runs"],
    })
