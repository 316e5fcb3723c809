"""The n = 3..6 comparison: floors, noise, J and failure tolerance of designed blocks against sqrt(3/n).

:func:`floor_comparison` designs, for each n, the static optimum (the tight frame: the floor that
no orientation beats, with an inverse problem (2) that is never asymptotically stable,
:mod:`.nlp`) and the working blocks of the criteria "floor" (under one common cap on J, so that
blocks of every n are compared at the same transient cost), "transient" and "one-failure", and
tabulates the first-order static floor (p95 of the worst axis at the reference rate, seeded
draws) with its ratio to the three-gyro block's, beside the sqrt(3/n) law.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import pandas as pd

from ..block import Block
from ..error_budget import ErrorBudget, as_budget
from ..validation import options_of
from .design import RedundantDesignOptions, design_redundant, floor_factor, static_optimum
from .fault_simulation import REFERENCE_RATE
from .floor import noise_covariance_n, static_error_floor_pct_n
from .geometry import block_from_axes

__all__ = ["COMPARISON_COLUMNS", "floor_comparison"]

#: the columns of :func:`floor_comparison`
COMPARISON_COLUMNS = ("n", "design", "floor_pct", "floor_ratio_to_3", "sqrt_3_over_n", "noise_rms_rad_s",
                      "floor_factor", "J", "failure_factor", "gram_min", "gram_max")


def _row(n: int, name: str, block: Block, budget: ErrorBudget, J: float, fail: float) -> dict[str, Any]:
    w = np.asarray(REFERENCE_RATE)
    gram = np.linalg.eigvalsh(block.input_axes.T @ block.input_axes)
    return {"n": n, "design": name, "floor_pct": static_error_floor_pct_n(block, budget, w),
            "noise_rms_rad_s": float(math.sqrt(np.trace(noise_covariance_n(block, budget)) / 3.0)),
            "floor_factor": floor_factor(block), "J": J, "failure_factor": fail, "gram_min": float(gram[0]),
            "gram_max": float(gram[-1]), "sqrt_3_over_n": math.sqrt(3.0 / n)}


def floor_comparison(ns: Sequence[int] = (3, 4, 5, 6), budget: ErrorBudget | None = None, J_cap: float = 100.0,
                     options: RedundantDesignOptions | None = None) -> pd.DataFrame:
    """The comparison table of the module docstring.

    Parameters
    ----------
    ns : sequence of int
        Numbers of gyros (3 first: the ratios are to its "floor" design).
    budget : ErrorBudget, optional
        Default :meth:`ErrorBudget.reference`.
    J_cap : float
        The common cap on J of the "floor" designs.
    options : RedundantDesignOptions, optional
        The starts, seed and axis separation (its J_cap is replaced by ``J_cap``).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COMPARISON_COLUMNS`; ``floor_ratio_to_3`` is each row's floor over the
        three-gyro "floor" design's.
    """
    bud = as_budget(budget)
    base = options_of(options, RedundantDesignOptions)
    rows = []
    for n in ns:
        free = Block.free(n)
        H, _, _ = static_optimum(free, "floor", base)
        rows.append(_row(n, "static optimum (tight frame)", block_from_axes(H), bud, math.nan, math.nan))
        for criterion in ("floor", "transient") + (("one-failure",) if n >= 4 else ()):
            opts = replace(base, J_cap=J_cap if criterion == "floor" else None)
            d = design_redundant(free, criterion, opts)
            if d.success:
                rows.append(_row(n, criterion, d.block, bud, d.J, d.failure_factor))
    df = pd.DataFrame(rows)
    ref = df[(df["n"] == ns[0]) & (df["design"] == "floor")]["floor_pct"]
    df["floor_ratio_to_3"] = df["floor_pct"] / (float(ref.iloc[0]) if len(ref) else math.nan)
    return df[list(COMPARISON_COLUMNS)]
