"""Benchmark: :func:`gyroblock.matrix_equations.solve_care` against scipy's ``solve_continuous_are``.

Both solve the paper's 3x3 Riccati equation (9) (reduced system (7) at theta^2_1 = 40 deg,
physical convention, weights 1 1 1; scalar R and a cross term) by the same algorithm; the in-house
one calls LAPACK directly, without scipy's input checks and wrappers. Timings are the median of
interleaved batches (so that a load change hits both alike); the results are checked equal.

Run ``python -m gyroblock.bench riccati``; the last line is ``riccati speedup: N.Nx``.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla

from ..conventions import base_orientation
from ..matrix_equations import solve_care
from ..model import reduced_system

THETA21_DEG = 40.0
BATCH = 50
REPEATS = 30


def main() -> float:
    rs = reduced_system(base_orientation(THETA21_DEG, "physical"), (1.0, 1.0, 1.0))
    b = np.asarray(rs.b, float).reshape(3, 1)
    s = np.asarray(rs.N, float).reshape(3, 1)
    calls = {
        "gyroblock solve_care": lambda: solve_care(rs.C, rs.b, rs.Q, rs.R, rs.N),
        "scipy solve_continuous_are": lambda: sla.solve_continuous_are(rs.C, b, rs.Q, np.atleast_2d(rs.R), s=s),
    }
    X = {k: f() for k, f in calls.items()}
    gap = float(np.max(np.abs(X["gyroblock solve_care"] - X["scipy solve_continuous_are"])))
    times: dict[str, list[float]] = {k: [] for k in calls}
    for _ in range(REPEATS):
        for k, f in calls.items():
            t0 = time.perf_counter()
            for _ in range(BATCH):
                f()
            times[k].append((time.perf_counter() - t0) / BATCH)
    med = {k: float(np.median(v)) for k, v in times.items()}
    for k, v in med.items():
        print(f"{k:28s} {v * 1e3:8.3f} ms per call (median of {REPEATS} batches of {BATCH})")
    print(f"max |X_gyroblock - X_scipy| = {gap:.2e} (max |X| = {np.max(np.abs(X['gyroblock solve_care'])):.3g})")
    ratio = med["scipy solve_continuous_are"] / med["gyroblock solve_care"]
    print(f"riccati speedup: {ratio:.1f}x")
    return ratio


if __name__ == "__main__":
    main()
