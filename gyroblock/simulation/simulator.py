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

The metrics (:class:`Simulation`) are defined in :mod:`gyroblock.simulation.metrics`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InvalidParameterError
from ..model import check_output_axes, linearized_F_t, param_vector, theta_rad, zero_order_vector
from ..orientation import BlockOrientation
from ..paper_data import STEP_RAD_S
from ..params import GyroParams, as_gyro_triple
from ..validation import finite_array, finite_scalar, integer, positive_scalar
from .integrators import beta_index, cvodes_integrator, gyro_steady_reading, integrate_until_failure, signals_map
from .metrics import (
    BAND_2PCT,
    BAND_5PCT,
    BLOWUP_FACTOR,
    GYRO_MIN_INPUT_FRACTION,
    mean_or_nan,
    overshoot_pct,
    safe_div,
    settling_ratio,
    settling_times,
)
from .profiles import Profile, as_profile

__all__ = ["ATOL_RANGE", "DEFAULT_N_POINTS", "MAX_POINTS", "RTOL_RANGE", "Simulation", "check_orientation", "readonly",
           "simulate"]

#: Allowed ranges of the integrator tolerances.
RTOL_RANGE = (1e-14, 1e-2)
ATOL_RANGE = (1e-16, 1e-2)

#: Default and largest number of output points of the time grid.
DEFAULT_N_POINTS = 4001
MAX_POINTS = 2_000_001


@dataclass(frozen=True, eq=False)
class Simulation:
    """Result of :func:`simulate`: trajectories on the time grid and the metrics.

    Arrays have one row per output time (n,) and one column per body axis j (x, omega) or per
    gyro i (beta, Q, x_classic); they are read-only. The metrics are defined in
    :mod:`gyroblock.simulation.metrics`.

    Attributes
    ----------
    t : (n,) s
    x : (n, 3) rad/s
        Onboard estimate, solution of the inverse problem (2).
    omega, domega : (n, 3) rad/s, rad/s^2
        The true angular velocity w(t) and w'(t) (w' without the impulse at t = 0).
    beta, dbeta, ddbeta : (n, 3) rad, rad/s, rad/s^2
        Gimbal angles of the gyros and their derivatives (exact signals from (1)).
    Q : (n, 3)
        Feedback moments (units of H times rad/s).
    x_classic : (n, 3) rad/s
        Classic readings ``-Q_i / H_i``.
    omega_input : (n, 3) rad/s
        True rates about the gyros' input axes, ``n^i_2 . w``.
    x_classic_steady : (3,) rad/s
        Classic readings at the gyros' exact steady state (step profiles; NaN otherwise).
    overshoot_pct, overshoot_mean_pct : (3,), float
        sigma_j and their mean, %.
    settling_time_s, settling_time_2pct_s : (3,) s
        Of x_j, 5 % and 2 % bands.
    gyro_settling_time_s, gyro_settling_time_2pct_s : (3,) s
        Of the classic readings x*_i, 5 % and 2 % bands around their steady state.
    settling_ratio, settling_ratio_2pct : float
        ``max gyro settling / max settling of x``.
    static_error_pct, classic_error_pct : (3,) %
        Signed; of x at t_end, of the classic readings at their steady state (module docstring).
    eigenvalues : (3,) complex, 1/s
        Of the onboard model's linearized inverse problem (4) (``linearized_F_t``).
    stable : bool
        All eigenvalues in the open left half-plane.
    diverged : bool
        Not stable, integration failed, non-finite values, or |x - w| at t_end larger than at 0+.
    status : str
        ``"ok"``, or why metrics are missing.
    wall_time_s : float
        Wall-clock time of the integration call(s).
    """

    t: np.ndarray
    x: np.ndarray
    omega: np.ndarray
    domega: np.ndarray
    beta: np.ndarray
    dbeta: np.ndarray
    ddbeta: np.ndarray
    Q: np.ndarray
    x_classic: np.ndarray
    omega_input: np.ndarray
    x_classic_steady: np.ndarray
    orientation: BlockOrientation
    params: tuple[GyroParams, GyroParams, GyroParams]
    onboard_orientation: BlockOrientation
    onboard_params: tuple[GyroParams, GyroParams, GyroParams]
    profile: Profile
    x0: np.ndarray
    rtol: float
    atol: float
    overshoot_pct: np.ndarray
    overshoot_mean_pct: float
    settling_time_s: np.ndarray
    settling_time_2pct_s: np.ndarray
    gyro_settling_time_s: np.ndarray
    gyro_settling_time_2pct_s: np.ndarray
    settling_ratio: float
    settling_ratio_2pct: float
    static_error_pct: np.ndarray
    classic_error_pct: np.ndarray
    eigenvalues: np.ndarray
    stable: bool
    diverged: bool
    status: str
    wall_time_s: float = field(default=float("nan"))

    @property
    def t_end(self) -> float:
        return float(self.t[-1])

    @property
    def error(self) -> np.ndarray:
        """x - w, (n, 3) rad/s."""
        return self.x - self.omega

    def metrics(self) -> dict[str, Any]:
        """The metrics as a flat dict (one row of a table)."""
        out: dict[str, Any] = {}
        for j in range(3):
            out[f"sigma_{j + 1}_pct"] = self.overshoot_pct[j]
        out["sigma_mean_pct"] = self.overshoot_mean_pct
        for name in ("settling_time_s", "settling_time_2pct_s", "gyro_settling_time_s", "gyro_settling_time_2pct_s",
                     "static_error_pct", "classic_error_pct"):
            v = getattr(self, name)
            for j in range(3):
                out[f"{name}_{j + 1}"] = v[j]
        out["settling_ratio"] = self.settling_ratio
        out["settling_ratio_2pct"] = self.settling_ratio_2pct
        out["slowest_decay_rate_1_s"] = float(-np.max(self.eigenvalues.real))
        out["stable"] = self.stable
        out["diverged"] = self.diverged
        out["status"] = self.status
        return out


def readonly(a: Any) -> np.ndarray:
    """A read-only copy of ``a`` as an ndarray (the arrays of result objects)."""
    arr = np.array(a, copy=True)
    arr.flags.writeable = False
    return arr

# --------------------------------------------------------------------------------------------
# validation


def _check_tolerance(value: Any, name: str, rng: tuple[float, float]) -> float:
    v = finite_scalar(value, name)
    if not (rng[0] <= v <= rng[1]):
        raise InvalidParameterError(f"{name} must be in [{rng[0]:g}, {rng[1]:g}], got {v!r}")
    return v


def check_orientation(o: Any, name: str) -> BlockOrientation:
    """``o``, checked to be a :class:`~gyroblock.orientation.BlockOrientation`."""
    if not isinstance(o, BlockOrientation):
        raise InvalidParameterError(f"{name} must be a BlockOrientation, got {type(o).__name__}")
    return o


def _time_points(t_end: float, dt: Any, n_points: Any) -> int:
    if dt is not None and n_points is not None:
        raise InvalidParameterError("give dt or n_points, not both")
    if dt is not None:
        d = positive_scalar(dt, "dt")
        if d > t_end:
            raise InvalidParameterError(f"dt must be <= t_end={t_end!r}, got {d!r}")
        n = int(round(t_end / d)) + 1
    else:
        n = integer(DEFAULT_N_POINTS if n_points is None else n_points, "n_points", minimum=3)
    if n < 3 or n > MAX_POINTS:
        raise InvalidParameterError(
            f"the number of output points must be in [3, {MAX_POINTS}], got {n} (dt={dt!r}, n_points={n_points!r})")
    return n


# --------------------------------------------------------------------------------------------
# simulate


@dataclass(frozen=True, eq=False)
class _Run:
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
        CVODES relative and absolute tolerances, rtol in [1e-14, 1e-2], atol in [1e-16, 1e-2].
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
    """
    o = check_orientation(orientation, "orientation")
    gyros = as_gyro_triple(params)
    o_ob = o if onboard_orientation is None else check_orientation(onboard_orientation, "onboard_orientation")
    gyros_ob = gyros if onboard_params is None else as_gyro_triple(onboard_params)
    check_output_axes(o_ob, "onboard_orientation" if onboard_orientation is not None else "orientation")
    prof = as_profile(omega)
    T = positive_scalar(t_end, "t_end")
    rtol = _check_tolerance(rtol, "rtol", RTOL_RANGE)
    atol = _check_tolerance(atol, "atol", ATOL_RANGE)
    steps = integer(max_num_steps, "max_num_steps", minimum=10)
    n = _time_points(T, dt, n_points)
    if prof.samples_t_s is not None and prof.samples_t_s[-1] < T * (1 - 1e-12):
        raise InvalidParameterError(
            f"the samples of omega must cover [0, t_end]: last sample at {prof.samples_t_s[-1]!r} s < t_end={T!r} s"
        )
    xx0 = np.zeros(3) if x0 is None else finite_array(x0, "x0", shape=(3,))

    p, orders = param_vector(gyros)
    P = np.concatenate([theta_rad(o), p, theta_rad(o_ob), zero_order_vector(gyros_ob), [0.0, T], prof.coefficients()])
    tic = time.perf_counter()
    run, X = _integrate(o, gyros_ob, prof, orders, P, T, n, rtol, atol, steps, xx0)
    wall = time.perf_counter() - tic

    ev = np.linalg.eigvals(linearized_F_t(o_ob, gyros_ob))
    stable = bool(np.all(ev.real < 0))
    diverged, status = _verdict(run, stable, xx0)
    xm = _x_metrics(run, prof, diverged)
    if status == "ok" and not np.all(np.isfinite(xm["ts2"])):
        status = "ok (some x_j not settled within the 2 % band at t_end)"
    xc_ss = gyro_steady_reading(orders, P, X, run.w[-1], gyros_ob) if prof.is_step and \
        np.all(np.isfinite(run.x_classic)) else np.full(3, np.nan)
    gm = _gyro_metrics(run, prof, xc_ss)
    return Simulation(
        t=readonly(run.t), x=readonly(run.x), omega=readonly(run.w), domega=readonly(run.dw), beta=readonly(run.beta),
        dbeta=readonly(run.dbeta), ddbeta=readonly(run.ddbeta), Q=readonly(run.Q), x_classic=readonly(run.x_classic),
        omega_input=readonly(run.omega_input), x_classic_steady=readonly(xc_ss), orientation=o, params=gyros,
        onboard_orientation=o_ob, onboard_params=gyros_ob, profile=prof, x0=readonly(xx0), rtol=rtol, atol=atol,
        overshoot_pct=readonly(xm["sigma"]), overshoot_mean_pct=mean_or_nan(xm["sigma"]),
        settling_time_s=readonly(xm["ts5"]), settling_time_2pct_s=readonly(xm["ts2"]),
        gyro_settling_time_s=readonly(gm["ts5"]), gyro_settling_time_2pct_s=readonly(gm["ts2"]),
        settling_ratio=settling_ratio(gm["ts5"], xm["ts5"]), settling_ratio_2pct=settling_ratio(gm["ts2"], xm["ts2"]),
        static_error_pct=readonly(xm["static"]), classic_error_pct=readonly(gm["classic"]), eigenvalues=readonly(ev),
        stable=stable, diverged=bool(diverged), status=status, wall_time_s=float(wall),
    )


def _integrate(o: BlockOrientation, gyros_ob: Sequence[GyroParams], prof: Profile, orders: tuple[int, int, int],
               P: np.ndarray, T: float, n: int, rtol: float, atol: float, steps: int, x0: np.ndarray
               ) -> tuple[_Run, np.ndarray]:
    """Integrate from t = 0+ and evaluate the signals on the output grid (NaN after a failure)."""
    # initial state at t = 0+: beta = 0, beta'(0+) = -n^i_1 . delta_w, regulator states 0, x = x0
    nz = sum(2 + ell for ell in orders)
    z0 = np.zeros(nz)
    M = o.output_axes
    ib = beta_index(orders)
    for i, k in enumerate(ib):
        z0[k + 1] = -M[i] @ prof.jump
    X0 = np.concatenate([z0, x0])
    structure = prof.structure
    failed_at = None
    try:
        X = cvodes_integrator(orders, structure, n, rtol, atol, steps)(x0=X0, p=P)["xf"].full()
    except RuntimeError:
        wscale = float(np.max(np.abs(prof.evaluate(np.linspace(0.0, T, 201))[0])))
        bound = BLOWUP_FACTOR * max(wscale, float(np.max(np.abs(x0))), 1e-12)
        X, failed_at = integrate_until_failure(orders, structure, n, rtol, atol, steps, X0, P, T, bound)
        if not np.all(np.isfinite(X[:nz])):
            try:  # the gyros' own motion over the whole span, so that their signals stay available
                X[:nz] = cvodes_integrator(orders, structure, n, rtol, atol, steps, "gyro_dae")(x0=z0, p=P)["xf"].full()
            except RuntimeError:
                pass
    s_grid = np.linspace(0.0, 1.0, n)
    good = np.all(np.isfinite(X[:nz]), axis=0)
    Xs = np.where(np.isfinite(X), X, 0.0)
    sig = signals_map(orders, structure, n)(Xs, s_grid[None, :], P)
    w, dw, Q, ddb = (np.asarray(v.full()).T for v in sig)
    # w, dw are known everywhere; the gyro signals only where the state is
    Q[~good] = np.nan
    ddb[~good] = np.nan
    H_ob = np.array([g.H for g in gyros_ob])
    run = _Run(t=T * s_grid, x=X[nz:, :].T, w=w, dw=dw, beta=X[ib, :].T, dbeta=X[[k + 1 for k in ib], :].T, ddbeta=ddb,
               Q=Q, x_classic=-Q / H_ob[None, :], omega_input=w @ o.input_axes.T, finite=bool(np.all(np.isfinite(X))),
               failed_at=failed_at)
    return run, X


def _verdict(run: _Run, stable: bool, x0: np.ndarray) -> tuple[bool, str]:
    """(diverged, status) of a run."""
    err = np.abs(run.x - run.w)
    # the error grew: larger at t_end than both its initial value and the size of w and x0
    ref = max(float(np.max(np.abs(run.x[0] - run.w[0]))), float(np.max(np.abs(run.w))), float(np.max(np.abs(x0))))
    grew = run.finite and float(np.max(err[-1])) > ref
    if run.failed_at is not None:
        return True, f"diverged: {run.failed_at}"
    if not run.finite:
        return True, "diverged: non-finite values"
    if not stable:
        return True, "diverged: the onboard inverse problem is unstable (eigenvalue with Re >= 0)"
    if grew:
        return True, ("diverged: |x - w| at t_end exceeds its initial value and the size of w (x did not converge "
                      "to w: (2) is quadratic in x through the B term and can have other equilibria)")
    return False, "ok"


def _x_metrics(run: _Run, prof: Profile, diverged: bool) -> dict[str, np.ndarray]:
    """Overshoot, settling times (5 %, 2 %) and static error of x (NaN when diverged)."""
    nan3 = np.full(3, np.nan)
    if diverged:
        return {"sigma": nan3, "ts5": nan3, "ts2": nan3, "static": nan3}
    w = run.w
    scale = w[-1] if prof.is_step else np.max(np.abs(w), axis=0)
    err = np.abs(run.x - w)
    return {
        "sigma": overshoot_pct(run.x, w[-1]) if prof.is_step else nan3,
        "ts5": settling_times(run.t, err, scale, BAND_5PCT),
        "ts2": settling_times(run.t, err, scale, BAND_2PCT),
        "static": safe_div(run.x[-1] - w[-1], scale) * 100.0,
    }


def _gyro_metrics(run: _Run, prof: Profile, xc_ss: np.ndarray) -> dict[str, np.ndarray]:
    """Settling times of the classic readings around their steady state, and their static error."""
    nan3 = np.full(3, np.nan)
    ts5, ts2 = nan3, nan3
    oi = run.omega_input
    if prof.is_step and np.all(np.isfinite(xc_ss)):
        gerr = np.abs(run.x_classic - xc_ss[None, :])
        # a gyro whose input axis is (nearly) perpendicular to w has no meaningful relative band
        defined = np.abs(oi[-1]) >= GYRO_MIN_INPUT_FRACTION * np.max(np.abs(run.w[-1]))
        ts5 = np.where(defined, settling_times(run.t, gerr, xc_ss, BAND_5PCT), np.nan)
        ts2 = np.where(defined, settling_times(run.t, gerr, xc_ss, BAND_2PCT), np.nan)
    if prof.is_step:
        # the static error of a gyro is that of its steady state (exact, not the value at t_end, where the
        # gyro's own slow transient may still be visible)
        classic = safe_div(xc_ss - oi[-1], oi[-1]) * 100.0
    elif np.all(np.isfinite(run.x_classic)):
        classic = safe_div(run.x_classic[-1] - oi[-1], np.max(np.abs(oi), axis=0)) * 100.0
    else:
        classic = nan3
    return {"ts5": ts5, "ts2": ts2, "classic": classic}
