"""The gyros (1) alone, driven by w(t): what a sampled onboard computer measures.

The gyros do not depend on the onboard algorithm, so :func:`simulate_gyros` is
:func:`~gyroblock.simulation.simulator.simulate` without (2): the same integrator of (1)
(CVODES, the same tolerances), the same start at t = 0+ (:func:`~gyroblock.simulation.run.gyro_start`)
and the same classic-reading metrics (:mod:`~gyroblock.simulation.measurement`), into a
:class:`GyroResponse`, for the estimators of :mod:`gyroblock.estimation`.
"""

from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model import param_vector, theta_rad, zero_order_vector
from ..orientation import BlockOrientation
from ..paper_data import STEP_RAD_S
from ..params import GyroParams, as_gyro_triple
from .arguments import block_params, check_memory, check_orientation, memory_backstop, run_arguments
from .integrators import beta_index, gyro_steady_state, pack_parameters, rates_jacobian, signals, state_scale, trajectory
from .measurement import Solver, classic_metrics, on_metric_grid
from .metrics import metric_segments, resolves
from .profiles import Profile
from .result import readonly
from .run import gyro_start

__all__ = ["GyroResponse", "simulate_gyros"]


@dataclass(frozen=True, eq=False)
class GyroResponse:
    """Result of :func:`simulate_gyros`: the three gyros (1) alone, what the onboard computer measures.

    Arrays have one row per output time (n,) and one column per gyro i (beta, Q, x_classic) or
    body axis j (omega); they are read-only. The classic-reading metrics are those of
    :class:`~gyroblock.simulation.result.Simulation` (same definitions, on a grid that resolves the gyros' modes).

    Attributes
    ----------
    t : (n,) s
    omega : (n, 3) rad/s
        The angular velocity w(t).
    beta, dbeta : (n, 3) rad, rad/s
        Gimbal angles and their rates.
    Q : (n, 3) N m
        Feedback moments.
    x_classic : (n, 3) rad/s
        Classic readings ``-Q_i / H_i`` (H_i of the onboard model).
    omega_input : (n, 3) rad/s
        The rates about the true input axes, ``n^i_2 . w``.
    x_classic_steady : (3,) rad/s
        The classic readings at the gyros' steady state for the final w (a step; NaN otherwise).
    gyro_settling_time_s, gyro_settling_time_2pct_s : (3,) s
        Last exits of the classic readings from the 5 % / 2 % band around their steady values.
    classic_error_pct : (3,) %
        Static error of the classic readings against ``n^i_2 . w`` (at the steady state for a step).
    modes : (2 n_gyro_states,) complex, 1/s
        Eigenvalues of the gyros' linearization at their steady state (empty if not found).
    status : str
        ``"ok"``, or what failed.
    """

    t: np.ndarray
    omega: np.ndarray
    beta: np.ndarray
    dbeta: np.ndarray
    Q: np.ndarray
    x_classic: np.ndarray
    omega_input: np.ndarray
    x_classic_steady: np.ndarray
    gyro_settling_time_s: np.ndarray
    gyro_settling_time_2pct_s: np.ndarray
    classic_error_pct: np.ndarray
    modes: np.ndarray
    orientation: BlockOrientation
    params: tuple[GyroParams, GyroParams, GyroParams]
    profile: Profile
    rtol: float
    atol: float
    status: str
    metric_points: int
    wall_time_s: float


def simulate_gyros(
    orientation: BlockOrientation,
    params: GyroParams | Sequence[GyroParams] | None = None,
    omega: Any = STEP_RAD_S,
    t_end: float = 0.1,
    *,
    dt: float | None = None,
    n_points: int | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    onboard_params: GyroParams | Sequence[GyroParams] | None = None,
    max_num_steps: int = 20000,
) -> GyroResponse:
    """Simulate the gyros (1) alone, driven by w(t): the signals a sampled onboard computer reads.

    The gyros do not depend on the onboard algorithm, so this is
    :func:`~gyroblock.simulation.simulator.simulate` without (2): the same integrator of (1)
    (CVODES, the same tolerances), the same start at t = 0+ and the same classic-reading
    metrics, for estimators that work on samples of beta and Q
    (:mod:`gyroblock.estimation`) and have no use for a continuous x (which, for an orientation
    whose F is not Hurwitz, would only diverge alongside).

    Parameters
    ----------
    orientation, params, omega, t_end, dt, n_points, rtol, atol, max_num_steps :
        As in :func:`~gyroblock.simulation.simulator.simulate`.
    onboard_params : GyroParams or sequence of 3, optional
        The scale factors H_i of the classic readings ``-Q_i / H_i`` (default the true ones).

    Returns
    -------
    GyroResponse

    Raises
    ------
    InvalidParameterError, ShapeError
        As :func:`~gyroblock.simulation.simulator.simulate`. A failed integration is no error:
        its signals are NaN and :attr:`GyroResponse.status` says what failed.
    ResourceLimitError
        As :func:`~gyroblock.simulation.simulator.simulate`: the output grid needs more memory
        than there is.
    """
    tic = time.perf_counter()
    o = check_orientation(orientation, "orientation")
    gyros = as_gyro_triple(block_params(orientation, params))
    gyros_ob = gyros if onboard_params is None else as_gyro_triple(onboard_params)
    prof, T, rtol, atol, steps, n = run_arguments(omega, t_end, dt, n_points, rtol, atol, max_num_steps)
    p, orders = param_vector(gyros)
    nx = sum(2 + ell for ell in orders) + 3
    check_memory(n, nx, "simulate_gyros")
    with memory_backstop(n, nx, "simulate_gyros"):
        return _simulate_gyros(o, gyros, gyros_ob, prof, T, n, rtol, atol, steps, p, orders, tic)


def _simulate_gyros(o: BlockOrientation, gyros: tuple[GyroParams, GyroParams, GyroParams],
                    gyros_ob: tuple[GyroParams, GyroParams, GyroParams], prof: Profile, T: float, n: int, rtol: float,
                    atol: float, steps: int, p: np.ndarray, orders: tuple[int, int, int], tic: float) -> GyroResponse:
    """:func:`simulate_gyros` on checked arguments (``tic``: when the call started)."""
    scale = state_scale(prof, T)
    abstol = atol * scale  # CVODES's: relative to the size of the signal (integrators' module docstring)
    # the parameter vector of the block's integrator; its onboard part is not read by the gyros' DAE
    P = pack_parameters(orders, prof.structure, theta_rad(o), p, theta_rad(o), zero_order_vector(gyros_ob), 0.0, T,
                        prof.coefficients())
    z0 = gyro_start(o, prof, orders)
    nz = z0.size
    ib = beta_index(orders)
    failed = None
    try:
        Z = trajectory(orders, prof.structure, n, rtol, abstol, steps, z0, P, "gyro_dae")
    except RuntimeError as exc:  # CVODES gave up (e.g. too much work for max_num_steps): NaN signals
        Z = np.full((nz, n), np.nan)
        code = re.search(r'returned "(\w+)"', str(exc))
        failed = (f"the gyros' integration failed: CVODES returned {code.group(1) if code else 'an error'} "
                  f"(max_num_steps={steps} per output interval)")
    s_grid = np.linspace(0.0, 1.0, n)
    w, _dw, Q, _ddb, _dx, dQ = (v.T for v in signals(orders, prof.structure, n, np.vstack([Z, np.zeros((3, n))]),
                                                     s_grid, P))
    H = np.array([g.H for g in gyros_ob])
    t = T * s_grid
    xc, dxc = -Q / H[None, :], -dQ / H[None, :]
    oi = w @ o.input_axes.T
    nan3 = np.full(3, np.nan)
    xc_ss, modes, status = nan3, np.zeros(0, complex), failed or "ok"
    grid = {"t": t, "xc": xc, "dxc": dxc}
    if prof.is_step and failed is None:
        ss = gyro_steady_state(orders, P, Z[:, -1], w[-1], max(g.H / g.A for g in gyros))
        if ss is None:
            status = "the gyros' steady state was not found (Newton): no classic-reading metrics"
        else:
            xc_ss = -ss[1] / H
            # the gyros do not depend on x: their modes are the eigenvalues of the z-block of the
            # block's Jacobian (at any x)
            J = rates_jacobian(orders, prof.structure, np.concatenate([ss[0], w[-1]]), P)
            modes = np.linalg.eigvals(J[:nz, :nz])
            segs, limited = metric_segments(modes, T)
            if limited:
                status += " (metrics grid limited: the gyros' modes are not fully resolved)"
            if not resolves(t, segs):
                try:
                    grid = on_metric_grid(grid, Solver(orders, prof.structure, P, rtol, abstol, steps, H), z0, segs,
                                          "gyro_dae")
                except RuntimeError:
                    status += " (the metrics grid could not be integrated: metrics on the output grid)"
    gm = classic_metrics(w, oi, xc, prof, xc_ss, grid)
    return GyroResponse(
        t=readonly(t), omega=readonly(w), beta=readonly(Z[ib, :].T), dbeta=readonly(Z[[k + 1 for k in ib], :].T),
        Q=readonly(Q), x_classic=readonly(xc), omega_input=readonly(oi), x_classic_steady=readonly(xc_ss),
        gyro_settling_time_s=readonly(gm["ts5"]), gyro_settling_time_2pct_s=readonly(gm["ts2"]),
        classic_error_pct=readonly(gm["classic"]), modes=readonly(modes), orientation=o, params=gyros, profile=prof,
        rtol=rtol, atol=atol, status=status, metric_points=int(grid["t"].size),
        wall_time_s=time.perf_counter() - tic,
    )
