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
