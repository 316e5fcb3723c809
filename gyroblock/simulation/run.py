"""The block integrated from t = 0+ onto the output grid: its start, the integration and its record.

The gyros (1) and the onboard algorithm (2) start at t = 0+ from :func:`gyro_start` (the jump of
beta' that a step of w gives; module docstring of :mod:`gyroblock.simulation.simulator`) and
x(0+) = x0; :func:`integrate` runs CVODES over the span (chunk by chunk up to a blow-up where
one call would fail) and evaluates the signals on the output grid, into a :class:`Run`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..orientation import BlockOrientation
from ..params import GyroParams
from .integrators import beta_index, integrate_until_failure, signals, trajectory
from .metrics import BLOWUP_FACTOR
from .profiles import Profile

__all__ = ["Run", "gyro_start", "integrate"]


def gyro_start(o: BlockOrientation, prof: Profile, orders: tuple[int, int, int]) -> np.ndarray:
    """The gyros' state at t = 0+: beta = 0, beta_i'(0+) = -n^i_1 . delta_w, regulator states 0."""
    z0 = np.zeros(sum(2 + ell for ell in orders))
    for i, k in enumerate(beta_index(orders)):
        z0[k + 1] = -o.output_axes[i] @ prof.jump
    return z0


@dataclass(frozen=True, eq=False)
class Run:
    """What the integration produced: the trajectories on the output grid and how it went."""

    t: np.ndarray
    x: np.ndarray
    w: np.ndarray
    dw: np.ndarray
    beta: np.ndarray
    dbeta: np.ndarray
    ddbeta: np.ndarray
    Q: np.ndarray
    x_classic: np.ndarray
    omega_input: np.ndarray
    finite: bool
    failed_at: str | None
    dx: np.ndarray  # dx/dt on the output grid (exact, from (2))
    dx_classic: np.ndarray  # d(x*)/dt = -Q'/H
    X0: np.ndarray  # the state at t = 0+
    integration_s: float = float("nan")  # wall time of the CVODES calls


def integrate(o: BlockOrientation, gyros_ob: Sequence[GyroParams], prof: Profile, orders: tuple[int, int, int],
              P: np.ndarray, T: float, n: int, rtol: float, atol: float, steps: int, x0: np.ndarray,
              scale: float, chunked: bool = False) -> tuple[Run, np.ndarray]:
    """Integrate from t = 0+ and evaluate the signals on the output grid (NaN after a failure).

    ``atol`` is CVODES's abstol (already scaled), ``scale`` the size of the states
    (:func:`~gyroblock.simulation.integrators.state_scale`); x has blown up beyond
    ``BLOWUP_FACTOR`` times max(|w|, |x0|) (times ``scale`` when both vanish: no absolute
    floor). ``chunked``: integrate chunk by chunk from the start, stopping at
    a blow-up (an unstable onboard model: one CVODES call over the span would spend its step
    budget near the blow-up). Returns the run and the states X (n_states, n).
    """
    z0 = gyro_start(o, prof, orders)  # and x(0+) = x0
    nz = z0.size
    ib = beta_index(orders)
    X0 = np.concatenate([z0, x0])
    structure = prof.structure
    failed_at = None
    tic = time.perf_counter()
    try:
        if chunked:
            raise RuntimeError("unstable onboard model: integrate chunk by chunk")
        X = trajectory(orders, structure, n, rtol, atol, steps, X0, P)
    except RuntimeError:
        wscale = float(np.max(np.abs(prof.evaluate(np.linspace(0.0, T, 201))[0])))
        bound = BLOWUP_FACTOR * (max(wscale, float(np.max(np.abs(x0)))) or scale)  # relative, no absolute floor
        X, failed_at = integrate_until_failure(orders, structure, n, rtol, atol, steps, X0, P, T, bound)
        if not np.all(np.isfinite(X[:nz])):
            try:  # the gyros' own motion over the whole span, so that their signals stay available
                X[:nz] = trajectory(orders, structure, n, rtol, atol, steps, z0, P, "gyro_dae")
            except RuntimeError:
                pass
    integration_s = time.perf_counter() - tic
    s_grid = np.linspace(0.0, 1.0, n)
    good = np.all(np.isfinite(X[:nz]), axis=0)
    Xs = np.where(np.isfinite(X), X, 0.0)
    w, dw, Q, ddb, dx, dQ = (v.T for v in signals(orders, structure, n, Xs, s_grid, P))
    # w, dw are known everywhere; the gyro signals only where the state is
    Q[~good] = np.nan
    ddb[~good] = np.nan
    dQ[~good] = np.nan
    dx[~np.all(np.isfinite(X), axis=0)] = np.nan
    H_ob = np.array([g.H for g in gyros_ob])
    run = Run(t=T * s_grid, x=X[nz:, :].T, w=w, dw=dw, beta=X[ib, :].T, dbeta=X[[k + 1 for k in ib], :].T, ddbeta=ddb,
              Q=Q, x_classic=-Q / H_ob[None, :], omega_input=w @ o.input_axes.T, finite=bool(np.all(np.isfinite(X))),
              failed_at=failed_at, dx=dx, dx_classic=-dQ / H_ob[None, :], X0=X0, integration_s=integration_s)
    return run, X
