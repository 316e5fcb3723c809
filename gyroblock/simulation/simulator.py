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
Every simulation ends with an :attr:`Simulation.outcome` (:data:`OUTCOMES`) and a status that says
what is true, with the numbers: ``converged`` (x reached w; status ``"ok"``), ``not_settled``
(converging, outside the 5 % band at t_end), ``too_short`` (t_end shorter than a few time constants
of the slowest mode and x not yet near w: nothing to judge), ``other_equilibrium`` ((2) is
quadratic in x through its B term; x went to another of its equilibria, which the status names),
``unstable_equilibrium`` (x = w is unstable at the gyros' steady state although F at beta = 0 is
stable: the modes of the full model decide), ``diverged`` (F unstable, integration failed, or x
grew with no equilibrium in reach).

The metrics (:class:`Simulation`) are defined in :mod:`gyroblock.simulation.metrics`; for a step
they are events of the trajectory, independent of the output grid.
"""

from __future__ import annotations

import contextlib
import html
import math
import re
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..casadi_io import is_out_of_memory
from ..errors import InvalidParameterError, OutOfMemoryError, ResourceLimitError, allocation_cause
from ..model import check_output_axes, linearized_F_t, param_vector, theta_rad, zero_order_vector
from ..orientation import PAPER_GYRO1_DEG, PAPER_PRINTED_GYRO1_DEG, BlockOrientation
from ..paper_data import STEP_RAD_S
from ..params import GyroParams, as_gyro_triple
from ..validation import choice, finite_array, format_bytes, integer, memory_budget, positive_scalar, tolerance
from .integrators import (
    BYTES_PER_OUTPUT_POINT,
    beta_index,
    gyro_steady_state,
    integrate_until_failure,
    onboard_equilibrium,
    rates_jacobian,
    signals,
    simulation_memory_bytes,
    state_scale,
    t0_index,
    trajectory,
)
from .metrics import (
    BAND_2PCT,
    BAND_5PCT,
    BLOWUP_FACTOR,
    GYRO_MIN_INPUT_FRACTION,
    JUDGE_TIME_CONSTANTS,
    clip_overshoot,
    hermite_last_exit,
    hermite_peak,
    mean_or_nan,
    metric_segments,
    resolves,
    safe_div,
    settling_ratio,
    settling_times,
)
from .profiles import Profile, as_profile

__all__ = ["ATOL_RANGE", "DEFAULT_N_POINTS", "MAX_POINTS", "METRIC_KEYS", "OTHER_EQUILIBRIUM_FRACTION", "OUTCOMES",
           "RTOL_RANGE",
           "GyroResponse", "Simulation", "check_orientation", "describe_orientation", "readonly", "simulate",
           "simulate_gyros", "steady_state_modes"]

#: Allowed ranges of the integrator tolerances.
RTOL_RANGE = (1e-14, 1e-2)
ATOL_RANGE = (1e-16, 1e-2)

#: Default and largest number of output points of the time grid.
DEFAULT_N_POINTS = 4001
MAX_POINTS = 2_000_001

#: x(t_end) is at "another equilibrium" when the equilibrium of (2) nearest it is farther than
#: this fraction of |w| from the intended one (and x(t_end) is nearer to it)
OTHER_EQUILIBRIUM_FRACTION = 1e-3


_PER_AXIS_METRICS = ("peak_deviation_pct", "settling_time_s", "settling_time_2pct_s", "gyro_settling_time_s",
                     "gyro_settling_time_2pct_s", "static_error_pct", "classic_error_pct")

#: The keys of :meth:`Simulation.metrics`, in its order (the metric columns of a Monte Carlo row).
METRIC_KEYS = (*(f"sigma_{j}_pct" for j in (1, 2, 3)), "sigma_mean_pct",
               *(f"{name}_{j}" for name in _PER_AXIS_METRICS for j in (1, 2, 3)), "settling_ratio",
               "settling_ratio_2pct", "slowest_decay_rate_1_s", "stable", "diverged", "outcome", "status")

#: Outcomes of a simulation (:attr:`Simulation.outcome`), each with its own status text.
OUTCOMES = ("converged", "not_settled", "too_short", "other_equilibrium", "unstable_equilibrium", "diverged")


def describe_orientation(o: BlockOrientation) -> str:
    """A one-line description of a block: theta^2_1 and theta^3 for the paper's placement, with its convention.

    E.g. ``"theta21 = 40 deg, theta3 = (283.512, 23.905, 190.127) deg, physical convention"``; a
    placement other than the paper's lists the three gyros' angles.
    """
    g1 = tuple(float(v) for v in o.theta1_deg)
    g2 = tuple(float(v) for v in o.theta2_deg)
    th3 = ", ".join(f"{v:.3f}" for v in o.theta3_deg)
    conv = {PAPER_GYRO1_DEG: "physical convention", PAPER_PRINTED_GYRO1_DEG: "paper-printed convention"}.get(g1)
    if conv is not None and g2[1:] == (0.0, 90.0):
        return f"theta21 = {g2[0]:g} deg, theta3 = ({th3}) deg, {conv}"
    fmt = ", ".join
    return (f"gyro 1 at ({fmt(f'{v:g}' for v in g1)}) deg, gyro 2 at ({fmt(f'{v:g}' for v in g2)}) deg, "
            f"gyro 3 at ({th3}) deg")


@dataclass(frozen=True, eq=False)
class Simulation:
    """Result of :func:`simulate`: trajectories on the time grid and the metrics.

    Arrays have one row per output time (n,) and one column per body axis j (x, omega) or per
    gyro i (beta, Q, x_classic); they are read-only. The metrics are defined in
    :mod:`gyroblock.simulation.metrics`; for a step they are located as events of the trajectory
    (not read off the output grid), so they do not depend on ``n_points`` nor, once x has
    settled, on ``t_end``.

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
    peak_deviation_pct : (3,) %
        ``max_t (x_j - w_j)/w_j * 100``, signed (negative when x_j never passes w_j).
    peak_time_s : (3,) s
        Where the peak deviation is reached.
    overshoot_pct, overshoot_mean_pct : (3,), float
        Overshoot ``OS_j = max(0, peak deviation)`` and its mean, %.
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
    outcome : str
        One of :data:`OUTCOMES`: ``"converged"`` (x reached w: within the 5 % band at t_end),
        ``"not_settled"`` (converging, still outside the 5 % band at t_end), ``"too_short"``
        (t_end shorter than :data:`~gyroblock.simulation.metrics.JUDGE_TIME_CONSTANTS` time
        constants of the slowest mode and x not yet in the band: nothing to judge),
        ``"other_equilibrium"`` (x converged to an equilibrium of (2) other than w, see
        ``equilibrium``), ``"unstable_equilibrium"`` (x = w is an unstable equilibrium of the full
        model at the gyros' steady state, see ``modes``, although F is stable: x leaves it),
        ``"diverged"`` (F unstable, integration failed, non-finite values, or |x - w| grew with
        no equilibrium in reach). Metrics of x exist for the first two only.
    diverged : bool
        ``outcome == "diverged"``.
    equilibrium : (3,) rad/s
        The equilibrium of (2) that x approaches at t_end (Newton from x(t_end), step profiles);
        NaN where none was found.
    modes : (m,) complex, 1/s
        Eigenvalues of the linearization of gyros (1) + algorithm (2) at the steady state
        (beta = beta_ss, x = w) of a step; unlike ``eigenvalues`` (F at beta = 0, without the B
        term) they include the gimbal angles and the B term at x = w. Empty for other profiles.
    status : str
        ``"ok"``, or what happened, with the numbers (one text per outcome).
    metric_points : int
        Points of the grid on which the step metrics were located (the output grid, or a finer
        one where the output grid does not resolve the block's modes).
    wall_time_s : float
        Wall-clock time of the integration over the output grid (not the metrics' events).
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
    peak_deviation_pct: np.ndarray
    peak_time_s: np.ndarray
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
    outcome: str
    equilibrium: np.ndarray
    modes: np.ndarray
    status: str
    metric_points: int = 0
    wall_time_s: float = field(default=float("nan"))

    @property
    def diverged(self) -> bool:
        return self.outcome == "diverged"

    @property
    def t_end(self) -> float:
        return float(self.t[-1])

    @property
    def error(self) -> np.ndarray:
        """x - w, (n, 3) rad/s."""
        return self.x - self.omega

    def metrics(self) -> dict[str, Any]:
        """The metrics as a flat dict (one row of a table).

        Keys ``sigma_j_pct`` / ``sigma_mean_pct`` are the overshoots OS_j and their mean (the
        paper's sigma); the other keys are named like the attributes.
        """
        out: dict[str, Any] = {}
        for j in range(3):
            out[f"sigma_{j + 1}_pct"] = self.overshoot_pct[j]
        out["sigma_mean_pct"] = self.overshoot_mean_pct
        for name in _PER_AXIS_METRICS:
            v = getattr(self, name)
            for j in range(3):
                out[f"{name}_{j + 1}"] = v[j]
        out["settling_ratio"] = self.settling_ratio
        out["settling_ratio_2pct"] = self.settling_ratio_2pct
        out["slowest_decay_rate_1_s"] = float(-np.max(self.eigenvalues.real))
        out["stable"] = self.stable
        out["diverged"] = self.diverged
        out["outcome"] = self.outcome
        out["status"] = self.status
        return out

    def summary(self) -> str:
        """A few lines: the block, the input, the outcome and the main metrics."""
        p = self.profile
        what = (f"step of w = ({', '.join(f'{v:g}' for v in p.step_rad_s)}) rad/s" if p.is_step else "w(t) profile")
        lines = [
            f"Simulation: {describe_orientation(self.orientation)}",
            f"  {what}, t_end = {self.t_end:g} s, {self.t.size} output points, rtol {self.rtol:g}, atol {self.atol:g}",
            f"  outcome: {self.outcome}; status: {self.status}",
        ]
        if np.any(np.isfinite(self.overshoot_pct)):
            lines.append("  overshoot OS_j (%): " + ", ".join(f"{v:.3g}" for v in self.overshoot_pct)
                         + f" (mean {self.overshoot_mean_pct:.3g})")
        if np.any(np.isfinite(self.settling_time_s)):
            lines.append("  settling x_j 5 % (ms): " + ", ".join(f"{v * 1e3:.3g}" for v in self.settling_time_s)
                         + f"; gyros / x: {self.settling_ratio:.3g}")
        if np.any(np.isfinite(self.classic_error_pct)):
            lines.append("  classic reading error (%): " + ", ".join(f"{v:.3g}" for v in self.classic_error_pct))
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<{self.summary()}>"

    def _repr_html_(self) -> str:
        esc = html.escape
        rows = self.summary().splitlines()
        body = "".join(f"<li>{esc(r.strip())}</li>" for r in rows[1:])
        return f"<div><b>{esc(rows[0])}</b><ul>{body}</ul></div>"


def readonly(a: Any) -> np.ndarray:
    """A read-only copy of ``a`` as an ndarray (the arrays of result objects)."""
    arr = np.array(a, copy=True)
    arr.flags.writeable = False
    return arr

# --------------------------------------------------------------------------------------------
# validation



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
        n = round(t_end / d) + 1
    else:
        n = integer(DEFAULT_N_POINTS if n_points is None else n_points, "n_points", minimum=3)
    if n < 3 or n > MAX_POINTS:
        raise InvalidParameterError(
            f"the number of output points must be in [3, {MAX_POINTS}], got {n} (dt={dt!r}, n_points={n_points!r})")
    return n


def _run_arguments(omega: Any, t_end: Any, dt: Any, n_points: Any, rtol: Any, atol: Any, max_num_steps: Any
                   ) -> tuple[Profile, float, float, float, int, int]:
    """The checked ``(profile, t_end, rtol, atol, max_num_steps, n_points)`` of a simulation."""
    prof = as_profile(omega)
    T = positive_scalar(t_end, "t_end")
    rtol = tolerance(rtol, "rtol", RTOL_RANGE)
    atol = tolerance(atol, "atol", ATOL_RANGE)
    steps = integer(max_num_steps, "max_num_steps", minimum=10)
    n = _time_points(T, dt, n_points)
    if prof.samples_t_s is not None and prof.samples_t_s[-1] < T * (1 - 1e-12):
        raise InvalidParameterError(
            f"the samples of omega must cover [0, t_end]: last sample at {prof.samples_t_s[-1]!r} s < t_end={T!r} s"
        )
    return prof, T, rtol, atol, steps, n


def _check_memory(n: int, n_states: int, func: str) -> None:
    """Refuse, before any work, a run whose output grid needs more memory than the limit (:func:`memory_budget`)."""
    memory_budget(simulation_memory_bytes(n, n_states),
                  f"{func} over n_points={n} output points ({BYTES_PER_OUTPUT_POINT:g} B a point)",
                  "expected fewer output points: lower n_points (or raise dt)")


@contextlib.contextmanager
def _memory_backstop(n: int, n_states: int, func: str) -> Iterator[None]:
    """Raise an allocation that fails during a run all the same (the estimate is an estimate) as a named error.

    CasADi's ``std::bad_alloc`` (a ``RuntimeError``) and numpy's ``MemoryError``, whether raw or
    already translated by :func:`~gyroblock.simulation.integrators.trajectory`, become one
    :class:`~gyroblock.errors.OutOfMemoryError` saying how much the output grid needs and
    which argument to lower (a refusal by the estimate, :class:`~gyroblock.errors.ResourceLimitError`,
    passes as it is).
    """
    try:
        yield
    except ResourceLimitError:
        raise
    except (MemoryError, RuntimeError) as exc:
        if not is_out_of_memory(exc):
            raise
        root = allocation_cause(exc)
        cause = "std::bad_alloc" if "bad_alloc" in str(root) else type(root).__name__
        raise OutOfMemoryError(
            f"{func} ran out of memory ({cause}) over n_points={n} output points: their trajectories, signals "
            f"and metrics need about {format_bytes(simulation_memory_bytes(n, n_states))} (estimate, "
            f"{BYTES_PER_OUTPUT_POINT:g} B a point), more than this process could allocate; expected fewer "
            "output points: lower n_points (or raise dt)") from root


def _gyro_start(o: BlockOrientation, prof: Profile, orders: tuple[int, int, int]) -> np.ndarray:
    """The gyros' state at t = 0+: beta = 0, beta_i'(0+) = -n^i_1 . delta_w, regulator states 0."""
    z0 = np.zeros(sum(2 + ell for ell in orders))
    for i, k in enumerate(beta_index(orders)):
        z0[k + 1] = -o.output_axes[i] @ prof.jump
    return z0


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
    dx: np.ndarray  # dx/dt on the output grid (exact, from (2))
    dx_classic: np.ndarray  # d(x*)/dt = -Q'/H
    X0: np.ndarray  # the state at t = 0+
    integration_s: float = float("nan")  # wall time of the CVODES calls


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
    gyros = as_gyro_triple(params)
    o_ob = o if onboard_orientation is None else check_orientation(onboard_orientation, "onboard_orientation")
    gyros_ob = gyros if onboard_params is None else as_gyro_triple(onboard_params)
    check_output_axes(o_ob, "onboard_orientation" if onboard_orientation is not None else "orientation")
    prof, T, rtol, atol, steps, n = _run_arguments(omega, t_end, dt, n_points, rtol, atol, max_num_steps)
    xx0 = np.zeros(3) if x0 is None else finite_array(x0, "x0", shape=(3,))

    p, orders = param_vector(gyros)
    nx = sum(2 + ell for ell in orders) + 3
    _check_memory(n, nx, "simulate")
    with _memory_backstop(n, nx, "simulate"):
        return _simulate(o, gyros, o_ob, gyros_ob, prof, T, n, rtol, atol, steps, xx0, p, orders)


def _simulate(o: BlockOrientation, gyros: tuple[GyroParams, GyroParams, GyroParams], o_ob: BlockOrientation,
              gyros_ob: tuple[GyroParams, GyroParams, GyroParams], prof: Profile, T: float, n: int, rtol: float,
              atol: float, steps: int, xx0: np.ndarray, p: np.ndarray, orders: tuple[int, int, int]) -> Simulation:
    """:func:`simulate` on checked arguments (``p, orders``: :func:`~gyroblock.model.param_vector` of the true gyros)."""
    P = np.concatenate([theta_rad(o), p, theta_rad(o_ob), zero_order_vector(gyros_ob), [0.0, T], prof.coefficients()])
    ev = np.linalg.eigvals(linearized_F_t(o_ob, gyros_ob))
    stable = bool(np.all(ev.real < 0))
    scale = state_scale(prof, T, xx0)
    abstol = atol * scale  # CVODES's: relative to the size of the signal (integrators' module docstring)
    run, X = _integrate(o, gyros_ob, prof, orders, P, T, n, rtol, abstol, steps, xx0, scale, chunked=not stable)
    wall = run.integration_s
    rate = max(g.H / g.A for g in gyros)
    steady = _steady(run, X, prof, orders, P, gyros_ob, p.size, rate, scale)
    outcome, status, x_eq = _verdict(run, stable, xx0, prof, steady, ev, T, scale)
    solver = _Solver(orders, prof.structure, P, rtol, abstol, steps, np.array([g.H for g in gyros_ob]))
    xm, n_metric, limited = _x_metrics(run, X, prof, outcome, steady, solver)
    if limited:
        status += f" (metrics grid limited to {n_metric} points: the modes are not fully resolved)"
    if outcome == "converged" and not np.all(np.isfinite(xm["ts2"])):
        status = "ok (some x_j not settled within the 2 % band at t_end)"
    if xm.get("grid_failed"):
        status += " (the metrics grid could not be integrated: metrics on the output grid)"
    xc_ss = -steady.Q / np.array([g.H for g in gyros_ob]) if steady is not None else np.full(3, np.nan)
    gm = _gyro_metrics(run, prof, xc_ss, xm.get("grid"), gyros_ob)
    return Simulation(
        t=readonly(run.t), x=readonly(run.x), omega=readonly(run.w), domega=readonly(run.dw), beta=readonly(run.beta),
        dbeta=readonly(run.dbeta), ddbeta=readonly(run.ddbeta), Q=readonly(run.Q), x_classic=readonly(run.x_classic),
        omega_input=readonly(run.omega_input), x_classic_steady=readonly(xc_ss), orientation=o, params=gyros,
        onboard_orientation=o_ob, onboard_params=gyros_ob, profile=prof, x0=readonly(xx0), rtol=rtol, atol=atol,
        peak_deviation_pct=readonly(xm["peak"]), peak_time_s=readonly(xm["t_peak"]),
        overshoot_pct=readonly(clip_overshoot(xm["peak"])), overshoot_mean_pct=mean_or_nan(clip_overshoot(xm["peak"])),
        settling_time_s=readonly(xm["ts5"]), settling_time_2pct_s=readonly(xm["ts2"]),
        gyro_settling_time_s=readonly(gm["ts5"]), gyro_settling_time_2pct_s=readonly(gm["ts2"]),
        settling_ratio=settling_ratio(gm["ts5"], xm["ts5"]), settling_ratio_2pct=settling_ratio(gm["ts2"], xm["ts2"]),
        static_error_pct=readonly(xm["static"]), classic_error_pct=readonly(gm["classic"]), eigenvalues=readonly(ev),
        stable=stable, outcome=outcome, equilibrium=readonly(x_eq),
        modes=readonly(steady.modes if steady is not None else np.zeros(0, complex)), status=status,
        metric_points=int(n_metric),
        wall_time_s=float(wall),
    )


@dataclass(frozen=True, eq=False)
class GyroResponse:
    """Result of :func:`simulate_gyros`: the three gyros (1) alone, what the onboard computer measures.

    Arrays have one row per output time (n,) and one column per gyro i (beta, Q, x_classic) or
    body axis j (omega); they are read-only. The classic-reading metrics are those of
    :class:`Simulation` (same definitions, on a grid that resolves the gyros' modes).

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

    The gyros do not depend on the onboard algorithm, so this is :func:`simulate` without (2):
    the same integrator of (1) (CVODES, the same tolerances), the same start at t = 0+ and the
    same classic-reading metrics, for estimators that work on samples of beta and Q
    (:mod:`gyroblock.estimation`) and have no use for a continuous x (which, for an orientation
    whose F is not Hurwitz, would only diverge alongside).

    Parameters
    ----------
    orientation, params, omega, t_end, dt, n_points, rtol, atol, max_num_steps :
        As in :func:`simulate`.
    onboard_params : GyroParams or sequence of 3, optional
        The scale factors H_i of the classic readings ``-Q_i / H_i`` (default the true ones).

    Returns
    -------
    GyroResponse

    Raises
    ------
    InvalidParameterError, ShapeError
        As :func:`simulate`. A failed integration is no error: its signals are NaN and
        :attr:`GyroResponse.status` says what failed.
    ResourceLimitError
        As :func:`simulate`: the output grid needs more memory than there is.
    """
    tic = time.perf_counter()
    o = check_orientation(orientation, "orientation")
    gyros = as_gyro_triple(params)
    gyros_ob = gyros if onboard_params is None else as_gyro_triple(onboard_params)
    prof, T, rtol, atol, steps, n = _run_arguments(omega, t_end, dt, n_points, rtol, atol, max_num_steps)
    p, orders = param_vector(gyros)
    nx = sum(2 + ell for ell in orders) + 3
    _check_memory(n, nx, "simulate_gyros")
    with _memory_backstop(n, nx, "simulate_gyros"):
        return _simulate_gyros(o, gyros, gyros_ob, prof, T, n, rtol, atol, steps, p, orders, tic)


def _simulate_gyros(o: BlockOrientation, gyros: tuple[GyroParams, GyroParams, GyroParams],
                    gyros_ob: tuple[GyroParams, GyroParams, GyroParams], prof: Profile, T: float, n: int, rtol: float,
                    atol: float, steps: int, p: np.ndarray, orders: tuple[int, int, int], tic: float) -> GyroResponse:
    """:func:`simulate_gyros` on checked arguments (``tic``: when the call started)."""
    scale = state_scale(prof, T)
    abstol = atol * scale  # CVODES's: relative to the size of the signal (integrators' module docstring)
    # the parameter vector of the block's integrator; its onboard part is not read by the gyros' DAE
    P = np.concatenate([theta_rad(o), p, theta_rad(o), zero_order_vector(gyros_ob), [0.0, T], prof.coefficients()])
    z0 = _gyro_start(o, prof, orders)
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
                    grid = _on_metric_grid(grid, _Solver(orders, prof.structure, P, rtol, abstol, steps, H), z0, segs,
                                           "gyro_dae")
                except RuntimeError:
                    status += " (the metrics grid could not be integrated: metrics on the output grid)"
    gm = _classic_metrics(w, oi, xc, prof, xc_ss, grid)
    return GyroResponse(
        t=readonly(t), omega=readonly(w), beta=readonly(Z[ib, :].T), dbeta=readonly(Z[[k + 1 for k in ib], :].T),
        Q=readonly(Q), x_classic=readonly(xc), omega_input=readonly(oi), x_classic_steady=readonly(xc_ss),
        gyro_settling_time_s=readonly(gm["ts5"]), gyro_settling_time_2pct_s=readonly(gm["ts2"]),
        classic_error_pct=readonly(gm["classic"]), modes=readonly(modes), orientation=o, params=gyros, profile=prof,
        rtol=rtol, atol=atol, status=status, metric_points=int(grid["t"].size),
        wall_time_s=time.perf_counter() - tic,
    )


def _integrate(o: BlockOrientation, gyros_ob: Sequence[GyroParams], prof: Profile, orders: tuple[int, int, int],
               P: np.ndarray, T: float, n: int, rtol: float, atol: float, steps: int, x0: np.ndarray,
               scale: float, chunked: bool = False) -> tuple[_Run, np.ndarray]:
    """Integrate from t = 0+ and evaluate the signals on the output grid (NaN after a failure).

    ``atol`` is CVODES's abstol (already scaled), ``scale`` the size of the states
    (:func:`~gyroblock.simulation.integrators.state_scale`); x has blown up beyond
    ``BLOWUP_FACTOR`` times max(|w|, |x0|) (times ``scale`` when both vanish: no absolute
    floor). ``chunked``: integrate chunk by chunk from the start, stopping at
    a blow-up (an unstable onboard model: one CVODES call over the span would spend its step
    budget near the blow-up).
    """
    z0 = _gyro_start(o, prof, orders)  # and x(0+) = x0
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
    run = _Run(t=T * s_grid, x=X[nz:, :].T, w=w, dw=dw, beta=X[ib, :].T, dbeta=X[[k + 1 for k in ib], :].T, ddbeta=ddb,
               Q=Q, x_classic=-Q / H_ob[None, :], omega_input=w @ o.input_axes.T, finite=bool(np.all(np.isfinite(X))),
               failed_at=failed_at, dx=dx, dx_classic=-dQ / H_ob[None, :], X0=X0, integration_s=integration_s)
    return run, X


@dataclass(frozen=True)
class _Solver:
    """What re-integrating a piece of the response needs (the metrics grid)."""

    orders: tuple[int, int, int]
    structure: Any
    P: np.ndarray
    rtol: float
    atol: float  # CVODES's abstol (scaled with the signal)
    steps: int
    H: np.ndarray  # H_i of the onboard model (x* = -Q / H)


@dataclass(frozen=True, eq=False)
class _SteadyState:
    """The gyros' steady state for the final w, and the intended equilibrium of (2)."""

    z: np.ndarray
    Q: np.ndarray
    beta: np.ndarray
    x_target: np.ndarray | None  # the equilibrium of (2) reached from w (= w for an exact onboard model)
    x_end: np.ndarray | None  # the equilibrium of (2) nearest x(t_end)
    modes: np.ndarray  # eigenvalues of the linearization of (1) + (2) at (z, x_target), 1/s


def _steady(run: _Run, X: np.ndarray, prof: Profile, orders: tuple[int, int, int], P: np.ndarray,
            gyros_ob: Sequence[GyroParams], n_gyro_params: int, rate: float, scale: float) -> _SteadyState | None:
    """For a step: the gyros' steady state (Newton on (1)) and the equilibria of (2) near w and near x(t_end).

    ``rate``: the true gyros' largest H/A (1/s), ``scale``: the size of the states; the Newton
    tests are relative to both (:func:`~gyroblock.simulation.integrators.gyro_steady_state`).
    """
    nz = X.shape[0] - 3
    if not prof.is_step or not np.all(np.isfinite(X[:nz, -1])):
        return None
    wf = run.w[-1]
    ss = gyro_steady_state(orders, P, X[:nz, -1], wf, rate)
    if ss is None:
        return None
    zs, Qs = ss
    beta = zs[beta_index(orders)]
    rate_ob = gyros_ob[0].H / gyros_ob[0].A
    # the gyros do not depend on x: their steady state exists even when (2) failed; its equilibria need x
    x_ok = run.finite and run.failed_at is None
    x_target = onboard_equilibrium(P, n_gyro_params, beta, Qs, wf, rate_ob, scale) if x_ok else None
    x_end = onboard_equilibrium(P, n_gyro_params, beta, Qs, run.x[-1], rate_ob, scale) if x_ok else None
    Xe = np.concatenate([zs, x_target if x_target is not None else wf])
    modes = np.linalg.eigvals(rates_jacobian(orders, prof.structure, Xe, P)) if x_ok else np.zeros(0, complex)
    return _SteadyState(z=zs, Q=Qs, beta=beta, x_target=x_target, x_end=x_end, modes=modes)


def steady_state_modes(orientation: BlockOrientation, params: GyroParams | Sequence[GyroParams] | None = None,
                       amplitude: Any = STEP_RAD_S, which: str = "x") -> np.ndarray:
    """Modes of gyros (1) + algorithm (2) at the steady state of a step of w (1/s).

    The eigenvalues of their linearization at beta = beta_ss, x = w (exact onboard model): unlike
    those of F (beta = 0, no B term) they include the gimbal angles and the B term, and decide
    whether x = w is stable. The gyros do not depend on x, so the linearization is block
    triangular: ``which="x"`` gives the 3 modes of x (the eigenvalues of d(x')/dx), ``"all"``
    those of the gyros too. Empty when the gyros' steady state is not found.

    Parameters
    ----------
    orientation : BlockOrientation
    params : GyroParams or sequence of 3, optional
    amplitude : float or (3,)
        The step of w, rad/s (default the paper's 0.10472 rad/s on each axis).
    which : {"x", "all"}
    """
    choice(which, "which", ("x", "all"))
    o = check_orientation(orientation, "orientation")
    gyros = as_gyro_triple(params)
    prof = as_profile(amplitude) if not isinstance(amplitude, Profile) else amplitude
    if not prof.is_step:
        raise InvalidParameterError("amplitude must be a step (scalar or (3,) rad/s)")
    p, orders = param_vector(gyros)
    P = np.concatenate([theta_rad(o), p, theta_rad(o), zero_order_vector(gyros), [0.0, 1.0], prof.coefficients()])
    wf = np.asarray(prof.step_rad_s, float)
    nz = sum(2 + ell for ell in orders)
    ss = gyro_steady_state(orders, P, np.zeros(nz), wf, max(g.H / g.A for g in gyros))
    if ss is None:
        return np.zeros(0, complex)
    J = rates_jacobian(orders, prof.structure, np.concatenate([ss[0], wf]), P)
    return np.linalg.eigvals(J[nz:, nz:] if which == "x" else J)


def _instability_note(steady: _SteadyState) -> str:
    if not steady.modes.size or float(np.max(steady.modes.real)) <= 0:
        return ""
    lam = steady.modes[int(np.argmax(steady.modes.real))]
    return (f"; x = w itself is unstable at the gyros' steady state (eigenvalue {lam.real:+.4g} 1/s of the "
            "linearization of (1) + (2) at beta = beta_ss, x = w)")


def _fmt3(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{float(a):.6g}" for a in v) + ")"


def _verdict(run: _Run, stable: bool, x0: np.ndarray, prof: Profile, steady: _SteadyState | None, ev: np.ndarray,
             T: float, scale: float) -> tuple[str, str, np.ndarray]:
    """(outcome, status, equilibrium) of a run (see :data:`OUTCOMES`).

    Every threshold is relative: to max |w| (``scale``, the size of the states, when w = 0).
    """
    nan3 = np.full(3, np.nan)
    if run.failed_at is not None:
        return "diverged", f"diverged: {run.failed_at}", nan3
    if not run.finite:
        return "diverged", "diverged: non-finite values", nan3
    if not stable:
        return "diverged", ("diverged: the onboard inverse problem is unstable (eigenvalue of its linearization with "
                            f"Re >= 0: max Re = {float(np.max(ev.real)):.4g} 1/s)"), nan3
    w_end = run.w[-1]
    wscale = float(np.max(np.abs(run.w))) or scale
    if steady is not None and steady.x_end is not None and steady.x_target is not None:
        gap = float(np.max(np.abs(steady.x_end - steady.x_target)))
        near_end = float(np.max(np.abs(run.x[-1] - steady.x_end)))
        near_target = float(np.max(np.abs(run.x[-1] - steady.x_target)))
        if gap > OTHER_EQUILIBRIUM_FRACTION * wscale and near_end < near_target:
            intended = (f"w = {_fmt3(w_end)} rad/s" if np.allclose(steady.x_target, w_end, rtol=1e-9, atol=0) else
                        f"the intended {_fmt3(steady.x_target)} rad/s (w = {_fmt3(w_end)} rad/s)")
            return "other_equilibrium", (
                f"other equilibrium: x converged to {_fmt3(steady.x_end)} rad/s, an equilibrium of (2) other than "
                f"{intended} ((2) is quadratic in x through its B term; |x(t_end) - that equilibrium| = {near_end:.2g} "
                f"rad/s){_instability_note(steady)}; no metrics of x"), readonly(steady.x_end)
    if steady is not None and steady.modes.size and float(np.max(steady.modes.real)) > 0:
        lam = steady.modes[int(np.argmax(steady.modes.real))]
        return "unstable_equilibrium", (
            f"unstable equilibrium: x = w is unstable in the full model at the gyros' steady state (eigenvalue "
            f"{lam.real:+.4g} 1/s of the linearization of (1) + (2) at beta = beta_ss, x = w, while F at beta = 0 is "
            f"stable, max Re {float(np.max(ev.real)):.4g} 1/s): x leaves w (at t_end |x - w| = "
            f"{float(np.max(np.abs(run.x[-1] - w_end))):.3g} rad/s), towards another equilibrium of (2); no metrics of x"), \
            nan3
    rate = -float(np.max(ev.real))
    rel_end = float(np.max(np.abs(run.x[-1] - w_end))) / wscale
    judge = JUDGE_TIME_CONSTANTS / rate
    x_eq = readonly(steady.x_end) if steady is not None and steady.x_end is not None else nan3
    if T < judge and rel_end > BAND_5PCT:
        return "too_short", (
            f"too short: t_end = {T:.3g} s is less than {JUDGE_TIME_CONSTANTS:g} time constants of the slowest mode of x "
            f"({JUDGE_TIME_CONSTANTS:g} / {rate:.4g} 1/s = {judge:.3g} s) and x is still {100 * rel_end:.3g} % of w "
            "away from w: convergence cannot be judged, no metrics of x"), x_eq
    err = np.abs(run.x - run.w)
    ref = max(float(np.max(np.abs(run.x[0] - run.w[0]))), wscale, float(np.max(np.abs(x0))))
    if float(np.max(err[-1])) > ref:
        return "diverged", ("diverged: |x - w| at t_end exceeds its initial value and the size of w, with no "
                            "equilibrium of (2) found in reach of x(t_end)"), x_eq
    if prof.is_step and rel_end > BAND_5PCT:
        far = [j + 1 for j in range(3) if abs(run.x[-1, j] - w_end[j]) > BAND_5PCT * abs(w_end[j])]
        slow = ""
        if steady is not None and steady.modes.size:
            lam = float(np.max(steady.modes.real))
            slow = (f"; the slowest mode of the block at its steady state decays at {-lam:.4g} 1/s "
                    f"({-lam * T:.3g} time constants in the span)")
        return "not_settled", (
            f"not settled: x_{', x_'.join(map(str, far))} outside the 5 % band at t_end = {T:.3g} s ({T * rate:.3g} time "
            f"constants of the slowest mode of F{slow}): no settling time"), x_eq
    return "converged", "ok", x_eq


def _metric_trajectory(run: _Run, X: np.ndarray, steady: _SteadyState | None, solver: _Solver
                       ) -> tuple[dict[str, np.ndarray], bool, bool]:
    """t, x, x', x*, x*' on a grid that resolves the block's modes (see :mod:`gyroblock.simulation.metrics`).

    The modes are the eigenvalues of the linearization of (1) + (2) at the final equilibrium.
    Where the output grid already resolves them it is used as it is; elsewhere the response is
    integrated again, segment by segment, on finer uniform grids; after the last mode has died
    the output grid is used. Returns the grid's signals, whether its spacing was widened
    (:func:`metric_segments`) and whether CVODES failed on it (then: the output grid, as
    :func:`simulate_gyros` does).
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
        return _on_metric_grid(out, solver, run.X0, segs, "dae"), limited, False
    except RuntimeError:  # CVODES failed (running out of memory is a ResourceLimitError, not caught here)
        return out, limited, True


def _on_metric_grid(out: dict[str, np.ndarray], solver: _Solver, X0: np.ndarray,
                    segs: Sequence[tuple[float, float, float]], which: str) -> dict[str, np.ndarray]:
    """The signals ``out`` (on the output grid, keyed as :func:`_segment_trajectories`' pieces) on
    the metric segments, integrated again from X0, then on the output grid after the last segment."""
    parts: dict[str, list[np.ndarray]] = {k: [] for k in out}
    for k, piece in enumerate(_segment_trajectories(solver, X0, segs, which)):
        sl = slice(1, None) if k else slice(None)  # a segment's first point is the previous one's last
        for key in out:
            parts[key].append(piece[key][sl])
    after = out["t"] > segs[-1][1] * (1 + 1e-12)
    for key in out:
        parts[key].append(out[key][after])
    return {k: np.concatenate(v) for k, v in parts.items()}


def _segment_trajectories(solver: _Solver, X0: np.ndarray, segs: Sequence[tuple[float, float, float]], which: str):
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


def _x_metrics(run: _Run, X: np.ndarray, prof: Profile, outcome: str, steady: _SteadyState | None,
               solver: _Solver) -> tuple[dict[str, Any], int, bool]:
    """Peak deviation, settling times (5 %, 2 %) and static error of x (NaN unless x converges or approaches w)."""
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


def _gyro_metrics(run: _Run, prof: Profile, xc_ss: np.ndarray, grid: dict[str, np.ndarray] | None,
                  gyros_ob: Sequence[GyroParams]) -> dict[str, np.ndarray]:
    """Settling times of the classic readings around their steady state, and their static error."""
    g = grid if grid is not None else {"t": run.t, "xc": run.x_classic, "dxc": run.dx_classic}
    return _classic_metrics(run.w, run.omega_input, run.x_classic, prof, xc_ss, g)


def _classic_metrics(w: np.ndarray, oi: np.ndarray, x_classic: np.ndarray, prof: Profile, xc_ss: np.ndarray,
                     g: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """:func:`_gyro_metrics` on arrays: w and n^i_2 . w and x* on the output grid, ``g`` a grid resolving the modes."""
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
