"""Measuring a response: the metrics of x and of the classic readings, on a grid that resolves the modes.

The metrics are defined in :mod:`gyroblock.simulation.metrics`. For a step they are events of
the trajectory: where the output grid does not resolve the block's modes, the response is
integrated again, segment by segment, on finer uniform grids (:func:`on_metric_grid`), and the
peaks and band exits are located on the cubic Hermite interpolant of that grid
(:func:`x_metrics`, :func:`classic_metrics`). Shared by the block
(:mod:`~gyroblock.simulation.simulator`) and the gyros alone (:mod:`~gyroblock.simulation.gyros`).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .integrators import rates_jacobian, signals, t0_index, trajectory
from .metrics import (
    BAND_2PCT,
    BAND_5PCT,
    GYRO_MIN_INPUT_FRACTION,
    hermite_last_exit,
    hermite_peak,
    metric_segments,
    resolves,
    safe_div,
    settling_times,
)
from .profiles import Profile
from .run import Run
from .steady_state import SteadyState

__all__ = ["Solver", "classic_metrics", "gyro_metrics", "on_metric_grid", "x_metrics"]


@dataclass(frozen=True)
class Solver:
    """What re-integrating a piece of the response needs (the metrics grid)."""

    orders: tuple[int, int, int]
    structure: Any
    P: np.ndarray
    rtol: float
    atol: float  # CVODES's abstol (scaled with the signal)
    steps: int
    H: np.ndarray  # H_i of the onboard model (x* = -Q / H)


def _metric_trajectory(run: Run, X: np.ndarray, steady: SteadyState | None, solver: Solver
                      ) -> tuple[dict[str, np.ndarray], bool, bool]:
    """t, x, x', x*, x*' on a grid that resolves the block's modes (see :mod:`gyroblock.simulation.metrics`).

    The modes are the eigenvalues of the linearization of (1) + (2) at the final equilibrium.
    Where the output grid already resolves them it is used as it is; elsewhere the response is
    integrated again, segment by segment, on finer uniform grids; after the last mode has died
    the output grid is used. Returns the grid's signals, whether its spacing was widened
    (:func:`~gyroblock.simulation.metrics.metric_segments`) and whether CVODES failed on it (then: the output grid, as
    :func:`~gyroblock.simulation.gyros.simulate_gyros` does).
    """
    T = float(run.t[-1])
    if steady is not None:
        modes = steady.modes
    else:
        modes = np.linalg.eigvals(rates_jacobian(solver.orders, solver.structure, X[:, -1], solver.P))
    segs, limited = metric_segments(modes, T)
    out = {"t": run.t, "x": run.x, "dx": run.dx, "xc": run.x_classic, "dxc": run.dx_classic}
    if resolves(run.t, segs):
        return out, limited, False
    try:
        return on_metric_grid(out, solver, run.X0, segs, "dae"), limited, False
    except RuntimeError:  # CVODES failed (running out of memory is a ResourceLimitError, not caught here)
        return out, limited, True


def on_metric_grid(out: dict[str, np.ndarray], solver: Solver, X0: np.ndarray,
                   segs: Sequence[tuple[float, float, float]], which: str) -> dict[str, np.ndarray]:
    """The signals ``out`` (on the output grid, keyed as :func:`_segment_trajectories`' pieces) on
    the metric segments, integrated again from X0, then on the output grid after the last segment.

    ``which``: ``"dae"`` (the block) or ``"gyro_dae"`` (the gyros alone, keys ``t, xc, dxc``).
    """
    parts: dict[str, list[np.ndarray]] = {k: [] for k in out}
    for k, piece in enumerate(_segment_trajectories(solver, X0, segs, which)):
        sl = slice(1, None) if k else slice(None)  # a segment's first point is the previous one's last
        for key in out:
            parts[key].append(piece[key][sl])
    after = out["t"] > segs[-1][1] * (1 + 1e-12)
    for key in out:
        parts[key].append(out[key][after])
    return {k: np.concatenate(v) for k, v in parts.items()}


def _segment_trajectories(solver: Solver, X0: np.ndarray, segs: Sequence[tuple[float, float, float]], which: str
                          ) -> Iterator[dict[str, np.ndarray]]:
    """Integrate ``which`` ("dae" or "gyro_dae") again over the metric segments ``(a, b, h)`` from X0 at t = 0+.

    Yields per segment a dict of ``t``, ``xc`` (x*) and ``dxc`` (x*') on its uniform grid of step
    <= h (both ends included), and for ``"dae"`` also ``x`` and ``dx`` (x').
    """
    Xa = X0
    k_t0 = t0_index(solver.structure, solver.P.size)
    Hinv = 1.0 / solver.H
    Pk = solver.P.copy()
    for a, b, h in segs:
        n_int = _segment_size((b - a) / h)
        Pk[k_t0], Pk[k_t0 + 1] = a, b - a
        Xs = trajectory(solver.orders, solver.structure, n_int + 1, solver.rtol, solver.atol, solver.steps, Xa, Pk,
                        which)
        sgrid = np.linspace(0.0, 1.0, n_int + 1)
        Xfull = Xs if which == "dae" else np.vstack([Xs, np.zeros((3, n_int + 1))])  # signals need an x: unused
        _w, _dw, Q, _ddb, dx, dQ = (v.T for v in signals(solver.orders, solver.structure, n_int + 1, Xfull, sgrid, Pk))
        piece = {"t": a + (b - a) * sgrid, "xc": -Q * Hinv[None, :], "dxc": -dQ * Hinv[None, :]}
        if which == "dae":
            piece["x"], piece["dx"] = Xs[-3:, :].T, dx
        yield piece
        Xa = Xs[:, -1]


def _segment_size(n: float) -> int:
    """Intervals of a metrics segment: at least n, rounded up to 2^k (k >= 6) so that few integrators are built."""
    return int(2 ** max(6, math.ceil(math.log2(max(n, 1.0)))))


def x_metrics(run: Run, X: np.ndarray, prof: Profile, outcome: str, steady: SteadyState | None,
              solver: Solver) -> tuple[dict[str, Any], int, bool]:
    """Peak deviation, settling times (5 %, 2 %) and static error of x (NaN unless x converges or approaches w).

    Returns the metrics (keys ``peak, t_peak, ts5, ts2, static``, the metrics ``grid`` of a step
    and whether it ``grid_failed``), the number of points they were located on and whether the
    metrics grid was widened.
    """
    nan3 = np.full(3, np.nan)
    none = {"peak": nan3, "t_peak": nan3, "ts5": nan3, "ts2": nan3, "static": nan3, "grid": None}
    if outcome not in ("converged", "not_settled"):
        return none, 0, False
    w = run.w
    if not prof.is_step:
        scale = np.max(np.abs(w), axis=0)
        err = np.abs(run.x - w)
        return ({"peak": nan3, "t_peak": nan3, "ts5": settling_times(run.t, err, scale, BAND_5PCT),
                 "ts2": settling_times(run.t, err, scale, BAND_2PCT),
                 "static": safe_div(run.x[-1] - w[-1], scale) * 100.0, "grid": None}, run.t.size, False)
    g, limited, grid_failed = _metric_trajectory(run, X, steady, solver)
    wf = w[-1]
    peak, t_peak = nan3.copy(), nan3.copy()
    ts5, ts2 = nan3.copy(), nan3.copy()
    for j in range(3):
        if wf[j] == 0:
            continue
        r = (g["x"][:, j] - wf[j]) / wf[j]
        v, tp = hermite_peak(g["t"], r, g["dx"][:, j] / wf[j])
        peak[j], t_peak[j] = 100.0 * v, tp
        e, de = g["x"][:, j] - wf[j], g["dx"][:, j]
        ts5[j] = hermite_last_exit(g["t"], e, de, BAND_5PCT * abs(wf[j]))
        ts2[j] = hermite_last_exit(g["t"], e, de, BAND_2PCT * abs(wf[j]))
    return ({"peak": peak, "t_peak": t_peak, "ts5": ts5, "ts2": ts2,
             "static": safe_div(run.x[-1] - wf, wf) * 100.0, "grid": g, "grid_failed": grid_failed},
            int(g["t"].size), limited)


def gyro_metrics(run: Run, prof: Profile, xc_ss: np.ndarray, grid: dict[str, np.ndarray] | None
                 ) -> dict[str, np.ndarray]:
    """Settling times of the classic readings around their steady state, and their static error.

    ``grid``: the metrics grid of :func:`x_metrics` (None: the output grid).
    """
    g = grid if grid is not None else {"t": run.t, "xc": run.x_classic, "dxc": run.dx_classic}
    return classic_metrics(run.w, run.omega_input, run.x_classic, prof, xc_ss, g)


def classic_metrics(w: np.ndarray, oi: np.ndarray, x_classic: np.ndarray, prof: Profile, xc_ss: np.ndarray,
                    g: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """:func:`gyro_metrics` on arrays: w and n^i_2 . w and x* on the output grid, ``g`` a grid resolving the modes.

    Returns ``ts5``, ``ts2`` (the 5 % and 2 % settling times) and ``classic`` (the static error, %).
    """
    nan3 = np.full(3, np.nan)
    ts5, ts2 = nan3.copy(), nan3.copy()
    if prof.is_step and np.all(np.isfinite(xc_ss)) and np.all(np.isfinite(x_classic)):
        # a gyro whose input axis is (nearly) perpendicular to w has no meaningful relative band
        defined = np.abs(oi[-1]) >= GYRO_MIN_INPUT_FRACTION * np.max(np.abs(w[-1]))
        for i in range(3):
            if not defined[i]:
                continue
            e, de = g["xc"][:, i] - xc_ss[i], g["dxc"][:, i]
            ts5[i] = hermite_last_exit(g["t"], e, de, BAND_5PCT * abs(xc_ss[i]))
            ts2[i] = hermite_last_exit(g["t"], e, de, BAND_2PCT * abs(xc_ss[i]))
    if prof.is_step:
        # the static error of a gyro is that of its steady state (exact, not the value at t_end, where the
        # gyro's own slow transient may still be visible)
        classic = safe_div(xc_ss - oi[-1], oi[-1]) * 100.0
    elif np.all(np.isfinite(x_classic)):
        classic = safe_div(x_classic[-1] - oi[-1], np.max(np.abs(oi), axis=0)) * 100.0
    else:
        classic = nan3
    return {"ts5": ts5, "ts2": ts2, "classic": classic}
