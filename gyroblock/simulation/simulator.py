"""Simulation of the gyro block and of the onboard algorithm (the paper's Section 3).

The three gyros' nonlinear gimbal dynamics (1), with their feedback regulators, are driven by an
angular-velocity profile w(t); the onboard algorithm, the inverse problem (2), is integrated
alongside from x(0) = x0 (default 0) and fed with the gyros' signals beta, beta', beta'', Q.
Both are one CasADi integrator (CVODES) built once per structure (regulator orders, shape of the
profile, number of output points, tolerances) and reused: orientation, parameters, profile
coefficients and the time span are the integrator's parameters ``p``, so one integrator serves
every point of a sweep.

Conventions
-----------
* Time in seconds, angular velocities in rad/s, angles in radians inside, degrees in the API
  (orientations).
* Before t = 0 the block is at rest: w = 0, beta = beta' = 0, Q = 0, regulator states 0.
* A jump of w at t = 0 (a step, a sinusoid with non-zero phase, a first sample != 0) is an
  impulse ``delta_w delta(t)`` in w'. Integrating (1) across t = 0 gives the exact jump
  ``beta_i'(0+) = -n^i_1 . delta_w`` (row 1 of D^i = K(beta_i) N^i is n^i_1 for every beta_i);
  beta, Q and the regulator states are continuous. The integration starts at t = 0+ from that
  state, so no smoothing of the step is involved.
* The onboard algorithm receives beta'' for t > 0 (the gyro model's ``ddbeta`` output, exact
  signals), not the Dirac part at t = 0, which no sensor delivers: fed with it, (2) would make x
  jump to w(0+) at once. So x(0+) = x0 and the error y = x - w obeys the perturbed motion (3)
  from y(0+) = x0 - w(0+).
* The classic reading of gyro i is its feedback moment rescaled by the scale factor,
  ``x*_i = -Q_i / H_i`` (H_i of the onboard model), the estimate of the rate about its input
  axis, ``n^i_2 . w``.

Outcomes
--------
Every simulation ends with an outcome (:attr:`~gyroblock.simulation.result.Simulation.outcome`, one of
:data:`~gyroblock.simulation.verdict.OUTCOMES`, judged by :mod:`~gyroblock.simulation.verdict`)
and a status that says what is true, with the numbers: ``converged`` (x reached w; status
``"ok"``), ``not_settled`` (converging, outside the 5 % band at t_end), ``too_short`` (t_end
shorter than a few time constants of the slowest mode and x not yet near w: nothing to judge),
``other_equilibrium`` ((2) is quadratic in x through its B term; x went to another of its
equilibria, which the status names), ``unstable_equilibrium`` (x = w is unstable at the gyros'
steady state although F at beta = 0 is stable: the modes of the full model decide), ``diverged``
(F unstable, integration failed, or x grew with no equilibrium in reach).

The metrics (:class:`~gyroblock.simulation.result.Measures`) are defined in
:mod:`gyroblock.simulation.metrics` and measured in :mod:`gyroblock.simulation.measurement`; for a
step they are events of the trajectory, independent of the output grid. The gyros alone, without
(2), are :func:`gyroblock.simulation.gyros.simulate_gyros`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..model import check_output_axes, linearized_F_t, param_vector, theta_rad, zero_order_vector
from ..orientation import BlockOrientation
from ..paper_data import STEP_RAD_S
from ..params import GyroParams, as_gyro_triple
from ..validation import finite_array
from .arguments import block_params, check_memory, check_orientation, memory_backstop, run_arguments
from .integrators import pack_parameters, state_scale
from .measurement import Solver, gyro_metrics, x_metrics
from .metrics import clip_overshoot, mean_or_nan, settling_ratio
from .profiles import Profile
from .result import Measures, Setup, Signals, Simulation, Verdict, readonly
from .run import integrate
from .steady_state import steady_state
from .verdict import verdict

__all__ = ["simulate"]


def simulate(
    orientation: BlockOrientation,
    params: GyroParams | Sequence[GyroParams] | None = None,
    omega: Any = STEP_RAD_S,
    t_end: float = 0.1,
    *,
    dt: float | None = None,
    n_points: int | None = None,
    x0: Any = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    onboard_orientation: BlockOrientation | None = None,
    onboard_params: GyroParams | Sequence[GyroParams] | None = None,
    max_num_steps: int = 20000,
) -> Simulation:
    """Simulate the gyros (1) driven by w(t) and the onboard algorithm (2) (paper, Sec. 3).

    Parameters
    ----------
    orientation : BlockOrientation
        The true mounting of the three gyros.
    params : GyroParams or sequence of 3, optional
        The true gyros (default: the paper's, H = 1, A = B = 1e-3 s, c = 0.144, kappa = 10).
    omega : Profile, float, (3,) array_like or (t, w) pair
        The angular velocity w(t), rad/s: a :class:`Profile`, a step amplitude (scalar = on each
        axis; default the paper's 0.10472 rad/s), or samples ``(t (n,), w (n, 3))``.
    t_end : float
        Simulated span, s (> 0).
    dt, n_points : optional
        Output step (s) or number of output points of the uniform grid on [0, t_end]
        (default 4001 points). The integrator's own steps are adaptive.
    x0 : (3,) array_like, optional
        x(0) of the onboard algorithm, rad/s (default 0).
    rtol, atol : float
        CVODES relative tolerance, rtol in [1e-14, 1e-2], and absolute tolerance per rad/s of
        the signal, atol in [1e-16, 1e-2]: CVODES's abstol is ``atol * s``, s the size of the
        states (:func:`~gyroblock.simulation.integrators.state_scale`: the amplitude of w over
        the span, or of x0 if larger, to a power of two), so that the accuracy, and every
        metric of the linear regime, does not depend on the amplitude of w (a step of 1e-12
        rad/s has the paper's overshoot).
    onboard_orientation, onboard_params : optional
        What the onboard computer believes the block to be (default: the true ones). Equation (2)
        is written with these; the signals come from the true gyros.
    max_num_steps : int
        CVODES limit of steps per output interval.

    Returns
    -------
    Simulation

    Raises
    ------
    InvalidParameterError, ShapeError
        Non-finite or mis-shaped profile, t_end <= 0, tolerances out of range, samples not
        strictly increasing or not covering [0, t_end].
    SingularOrientationError
        The onboard output-axis matrix is singular: (2) cannot be solved for x'.
    ResourceLimitError
        The output grid needs more memory than the limit (estimate, before any work).
    OutOfMemoryError
        An allocation failed during the run all the same; it says how much and to lower n_points.
    """
    o = check_orientation(orientation, "orientation")
    gyros = as_gyro_triple(block_params(orientation, params))
    o_ob = o if onboard_orientation is None else check_orientation(onboard_orientation, "onboard_orientation")
    gyros_ob = gyros if onboard_params is None else as_gyro_triple(onboard_params)
    check_output_axes(o_ob, "onboard_orientation" if onboard_orientation is not None else "orientation")
    prof, T, rtol, atol, steps, n = run_arguments(omega, t_end, dt, n_points, rtol, atol, max_num_steps)
    xx0 = np.zeros(3) if x0 is None else finite_array(x0, "x0", shape=(3,))

    p, orders = param_vector(gyros)
    nx = sum(2 + ell for ell in orders) + 3
    check_memory(n, nx, "simulate")
    with memory_backstop(n, nx, "simulate"):
        return _simulate(o, gyros, o_ob, gyros_ob, prof, T, n, rtol, atol, steps, xx0, p, orders)


def _simulate(o: BlockOrientation, gyros: tuple[GyroParams, GyroParams, GyroParams], o_ob: BlockOrientation,
              gyros_ob: tuple[GyroParams, GyroParams, GyroParams], prof: Profile, T: float, n: int, rtol: float,
              atol: float, steps: int, xx0: np.ndarray, p: np.ndarray, orders: tuple[int, int, int]) -> Simulation:
    """:func:`simulate` on checked arguments (``p, orders``: :func:`~gyroblock.model.param_vector` of the true gyros)."""
    P = pack_parameters(orders, prof.structure, theta_rad(o), p, theta_rad(o_ob), zero_order_vector(gyros_ob), 0.0, T,
                        prof.coefficients())
    ev = np.linalg.eigvals(linearized_F_t(o_ob, gyros_ob))
    stable = bool(np.all(ev.real < 0))
    scale = state_scale(prof, T, xx0)
    abstol = atol * scale  # CVODES's: relative to the size of the signal (integrators' module docstring)
    run, X = integrate(o, gyros_ob, prof, orders, P, T, n, rtol, abstol, steps, xx0, scale, chunked=not stable)
    wall = run.integration_s
    rate = max(g.H / g.A for g in gyros)
    steady = steady_state(run, X, prof, orders, P, gyros_ob, p.size, rate, scale)
    outcome, status, x_eq = verdict(run, stable, xx0, prof, steady, ev, T, scale)
    solver = Solver(orders, prof.structure, P, rtol, abstol, steps, np.array([g.H for g in gyros_ob]))
    xm, n_metric, limited = x_metrics(run, X, prof, outcome, steady, solver)
    if limited:
        status += f" (metrics grid limited to {n_metric} points: the modes are not fully resolved)"
    if outcome == "converged" and not np.all(np.isfinite(xm["ts2"])):
        status = "ok (some x_j not settled within the 2 % band at t_end)"
    if xm.get("grid_failed"):
        status += " (the metrics grid could not be integrated: metrics on the output grid)"
    xc_ss = -steady.Q / np.array([g.H for g in gyros_ob]) if steady is not None else np.full(3, np.nan)
    gm = gyro_metrics(run, prof, xc_ss, xm.get("grid"))
    return Simulation(
        setup=Setup(orientation=o, params=gyros, onboard_orientation=o_ob, onboard_params=gyros_ob, profile=prof,
                    x0=readonly(xx0), rtol=rtol, atol=atol),
        signals=Signals(
            t=readonly(run.t), x=readonly(run.x), omega=readonly(run.w), domega=readonly(run.dw),
            beta=readonly(run.beta), dbeta=readonly(run.dbeta), ddbeta=readonly(run.ddbeta), Q=readonly(run.Q),
            x_classic=readonly(run.x_classic), omega_input=readonly(run.omega_input),
            x_classic_steady=readonly(xc_ss)),
        measures=Measures(
            peak_deviation_pct=readonly(xm["peak"]), peak_time_s=readonly(xm["t_peak"]),
            overshoot_pct=readonly(clip_overshoot(xm["peak"])),
            overshoot_mean_pct=mean_or_nan(clip_overshoot(xm["peak"])),
            settling_time_s=readonly(xm["ts5"]), settling_time_2pct_s=readonly(xm["ts2"]),
            gyro_settling_time_s=readonly(gm["ts5"]), gyro_settling_time_2pct_s=readonly(gm["ts2"]),
            settling_ratio=settling_ratio(gm["ts5"], xm["ts5"]),
            settling_ratio_2pct=settling_ratio(gm["ts2"], xm["ts2"]),
            static_error_pct=readonly(xm["static"]), classic_error_pct=readonly(gm["classic"]),
            metric_points=int(n_metric)),
        verdict=Verdict(
            outcome=outcome, status=status, eigenvalues=readonly(ev), stable=stable, equilibrium=readonly(x_eq),
            modes=readonly(steady.modes if steady is not None else np.zeros(0, complex))),
        wall_time_s=float(wall),
    )

