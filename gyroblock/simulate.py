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

Metrics (all in :class:`Simulation`)
------------------------------------
For a step profile (constant w_j for t > 0), per body axis j:

* overshoot ``sigma_j = max_t (x_j(t) - w_j) / w_j * 100`` (%), i.e. ``(max x_j - w_j)/w_j * 100``
  for a step up and the mirror image for a step down (it is slightly negative, not clipped, when
  x_j approaches w_j from one side only); NaN where w_j = 0;
* settling time: the last exit of x_j from the band ``|x_j - w_j| <= b |w_j|`` (b = 5 % and 2 %),
  the crossing located by linear interpolation between output points; NaN when x_j is outside
  the band at t_end (not settled within the simulated span);
* gyro settling time: likewise for the classic reading x*_i, with the band ``b |x*_i,ss|`` around
  its own steady state x*_i,ss (computed by Newton's method on (1) with the final w, not the
  value at t_end); NaN for a gyro whose input axis is nearly perpendicular to w
  (``|n^i_2 . w| < 0.01 max_j |w_j|``), whose relative band would be meaningless;
* settling ratio: ``max_i gyro settling / max_j settling of x`` (5 % and 2 % bands; the max over
  the gyros with a defined settling time);
* static error of x: ``(x_j(t_end) - w_j) / w_j * 100`` (%), signed;
* static error of the classic reading: ``(x*_i,ss - n^i_2 . w) / (n^i_2 . w) * 100`` (%), signed,
  per gyro, at the gyro's exact steady state x*_i,ss (the gyro's own transient decays only as
  exp(-c t / 2A), about 7e-4 of it is still there at 0.1 s for the paper's gyro).

For other profiles the reference scale of axis j is ``max_t |w_j(t)|`` (and ``max_t |n^i_2.w|``
for the gyros) instead of ``|w_j|``, the overshoot and the gyro settling times are NaN (no steady
state), and the static errors of x and of the classic readings are taken at t_end relative to
those scales.

An onboard model whose linearized inverse problem is not Hurwitz, an integration that fails, or
an error |x - w| that grows, mark the simulation ``diverged``: it is still returned (the
trajectory up to the failure, NaN after it), and every metric of x is NaN.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cache, lru_cache
from typing import Any

import casadi as ca
import numpy as np

from ._compile import compile_function
from ._validate import finite_array, finite_scalar, positive_scalar
from .errors import InvalidParameterError, ShapeError
from .model import (
    check_output_axes,
    gyro_dynamics_function,
    inverse_problem_function,
    linearized_F_t,
    param_vector,
    theta_rad,
)
from .orientation import BlockOrientation
from .params import GyroParams, as_gyro_triple

__all__ = [
    "PAPER_STEP_RAD_S",
    "DesignPoint",
    "Profile",
    "Simulation",
    "Sine",
    "as_profile",
    "auto_t_end",
    "claims_table",
    "default_design",
    "overshoot_sweep",
    "paper_route_design",
    "ramp_profile",
    "sampled_profile",
    "simulate",
    "simulate_step",
    "sine_profile",
    "step_profile",
]

#: The paper's step of the angular velocity on each axis (Sec. 3), rad/s (6 deg/s).
PAPER_STEP_RAD_S = 0.10472

#: Bands of the settling times (fractions of the final value).
BAND_5PCT = 0.05
BAND_2PCT = 0.02

#: Allowed ranges of the integrator tolerances.
RTOL_RANGE = (1e-14, 1e-2)
ATOL_RANGE = (1e-16, 1e-2)

#: A gyro whose |n^i_2 . w| is below this fraction of max_j |w_j| gets no settling time (relative band ~ 0).
GYRO_MIN_INPUT_FRACTION = 1e-2

#: Output intervals per chunk of the fallback integration after a failure.
FALLBACK_CHUNK = 64

#: The fallback integration stops when max|x| exceeds this factor times the scale of w and x0.
BLOWUP_FACTOR = 1e6

#: Default number of output points of the time grid.
DEFAULT_N_POINTS = 4001


# --------------------------------------------------------------------------------------------
# angular-velocity profiles


def _vec3(value: Any, name: str) -> tuple[float, float, float]:
    arr = finite_array(value, name)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise ShapeError(f"{name} must be a scalar or have shape (3,), got shape {arr.shape}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


@dataclass(frozen=True)
class Sine:
    """One sinusoidal term ``amplitude * sin(2 pi frequency_hz t + phase_rad)`` of w(t), rad/s.

    Attributes
    ----------
    amplitude : tuple of 3 float
        rad/s per body axis.
    frequency_hz : float
        Hz (> 0).
    phase_rad : tuple of 3 float
        rad per body axis.
    """

    amplitude: tuple[float, float, float]
    frequency_hz: float
    phase_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", _vec3(self.amplitude, "amplitude"))
        object.__setattr__(self, "frequency_hz", positive_scalar(self.frequency_hz, "frequency_hz"))
        object.__setattr__(self, "phase_rad", _vec3(self.phase_rad, "phase_rad"))


@dataclass(frozen=True)
class Profile:
    """Angular velocity of the object in the body frame, w(t) for t >= 0 (rad/s); w = 0 for t < 0.

    ``w(t) = step + ramp t + sum_k A_k sin(2 pi f_k t + phi_k) + w_s(t)``, where ``w_s`` is the
    piecewise-linear interpolant of user samples (if any). Its derivative w' is exact for every
    term; for the samples it is the slope of the current segment (piecewise constant: the
    samples define a piecewise-linear w, and w' is its derivative, not a finite difference of
    noisy data). The jump ``w(0+) - w(0-) = w(0+)`` enters as the impulse described in the module
    docstring. Build it with :func:`step_profile`, :func:`ramp_profile`, :func:`sine_profile`,
    :func:`sampled_profile` and ``+``.

    Attributes
    ----------
    step_rad_s : tuple of 3 float
    ramp_rad_s2 : tuple of 3 float
    sines : tuple of Sine
    samples_t_s : tuple of float, or None
        Sample times, strictly increasing, starting at 0 s.
    samples_w_rad_s : tuple of (3-tuples), or None
        w at the sample times.
    """

    step_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ramp_rad_s2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sines: tuple[Sine, ...] = ()
    samples_t_s: tuple[float, ...] | None = None
    samples_w_rad_s: tuple[tuple[float, float, float], ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "step_rad_s", _vec3(self.step_rad_s, "step_rad_s"))
        object.__setattr__(self, "ramp_rad_s2", _vec3(self.ramp_rad_s2, "ramp_rad_s2"))
        sines = tuple(self.sines)
        if not all(isinstance(s, Sine) for s in sines):
            raise InvalidParameterError("sines must be a sequence of Sine, got " + repr(self.sines))
        object.__setattr__(self, "sines", sines)
        if (self.samples_t_s is None) != (self.samples_w_rad_s is None):
            raise InvalidParameterError("give both samples_t_s and samples_w_rad_s, or neither")
        if self.samples_t_s is not None:
            t, w = _check_samples(self.samples_t_s, self.samples_w_rad_s)
            object.__setattr__(self, "samples_t_s", tuple(float(v) for v in t))
            object.__setattr__(self, "samples_w_rad_s", tuple(tuple(float(v) for v in r) for r in w))

    def __add__(self, other: Profile) -> Profile:
        if not isinstance(other, Profile):
            return NotImplemented
        if self.samples_t_s is not None and other.samples_t_s is not None:
            raise InvalidParameterError("cannot add two sampled profiles; resample them on one grid first")
        s = self if self.samples_t_s is not None else other
        return Profile(
            tuple(np.add(self.step_rad_s, other.step_rad_s)),
            tuple(np.add(self.ramp_rad_s2, other.ramp_rad_s2)),
            self.sines + other.sines,
            s.samples_t_s,
            s.samples_w_rad_s,
        )

    @property
    def is_step(self) -> bool:
        """True when w is constant for t > 0 (a pure step, possibly zero)."""
        return not any(self.ramp_rad_s2) and not self.sines and self.samples_t_s is None

    @property
    def structure(self) -> tuple[int, tuple[float, ...] | None]:
        """Key of the symbolic structure: number of sine terms and the sample grid."""
        return len(self.sines), self.samples_t_s

    def coefficients(self) -> np.ndarray:
        """Parameter vector of the profile (the ``p`` part fed to the integrator)."""
        parts = [np.asarray(self.step_rad_s), np.asarray(self.ramp_rad_s2)]
        for s in self.sines:
            parts += [np.asarray(s.amplitude), [2.0 * np.pi * s.frequency_hz], np.asarray(s.phase_rad)]
        if self.samples_w_rad_s is not None:
            parts.append(np.asarray(self.samples_w_rad_s, dtype=float).reshape(-1))
        return np.concatenate(parts)

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray]:
        """w(t) and w'(t) for t >= 0 (numpy), shapes (n, 3); w' excludes the impulse at t = 0."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        w = np.asarray(self.step_rad_s)[None, :] + np.outer(tt, self.ramp_rad_s2)
        dw = np.broadcast_to(np.asarray(self.ramp_rad_s2), w.shape).copy()
        for s in self.sines:
            om = 2.0 * np.pi * s.frequency_hz
            arg = om * tt[:, None] + np.asarray(s.phase_rad)[None, :]
            w = w + np.asarray(s.amplitude) * np.sin(arg)
            dw = dw + np.asarray(s.amplitude) * om * np.cos(arg)
        if self.samples_t_s is not None:
            ts = np.asarray(self.samples_t_s)
            ws = np.asarray(self.samples_w_rad_s)
            w = w + np.column_stack([np.interp(tt, ts, ws[:, j]) for j in range(3)])
            k = np.clip(np.searchsorted(ts, tt, side="right") - 1, 0, len(ts) - 2)
            dw = dw + (ws[k + 1] - ws[k]) / (ts[k + 1] - ts[k])[:, None]
        return w, dw

    @property
    def jump(self) -> np.ndarray:
        """w(0+) - w(0-) = w(0+), rad/s (3,)."""
        return self.evaluate(0.0)[0][0]


def _check_samples(t: Any, w: Any) -> tuple[np.ndarray, np.ndarray]:
    ts = finite_array(t, "samples t")
    ws = finite_array(w, "samples w")
    if ts.ndim != 1 or ts.size < 2:
        raise ShapeError(f"samples t must be a 1-D array of at least 2 times, got shape {ts.shape}")
    if ws.shape != (ts.size, 3):
        raise ShapeError(f"samples w must have shape ({ts.size}, 3) (one row per sample time), got shape {ws.shape}")
    if np.any(np.diff(ts) <= 0):
        k = int(np.argmax(np.diff(ts) <= 0))
        raise InvalidParameterError(
            f"samples t must be strictly increasing, got t[{k}]={ts[k]!r} >= t[{k + 1}]={ts[k + 1]!r}"
        )
    if ts[0] != 0.0:
        raise InvalidParameterError(f"samples t must start at 0 s (the block is at rest before t = 0), got t[0]={ts[0]!r}")
    return ts, ws


def step_profile(amplitude: Any = PAPER_STEP_RAD_S) -> Profile:
    """A step of w from 0 to ``amplitude`` at t = 0 (rad/s, scalar = same on the three axes).

    The paper's: 0.10472 rad/s on each axis (Sec. 3).
    """
    return Profile(step_rad_s=_vec3(amplitude, "amplitude"))


def ramp_profile(slope: Any) -> Profile:
    """``w = slope * t`` for t >= 0 (rad/s^2; scalar = same on the three axes)."""
    return Profile(ramp_rad_s2=_vec3(slope, "slope"))


def sine_profile(amplitude: Any, frequency_hz: float, phase_rad: Any = 0.0) -> Profile:
    """``w = amplitude sin(2 pi frequency_hz t + phase_rad)`` for t >= 0 (rad/s, Hz, rad)."""
    return Profile(sines=(Sine(amplitude, frequency_hz, phase_rad),))


def sampled_profile(t: Any, w: Any) -> Profile:
    """w given at sample times (s, starting at 0, strictly increasing), shape (n, 3) rad/s.

    Interpolated piecewise linearly; w' is the slope of the current segment. The samples must
    cover the simulated span (``t[-1] >= t_end``).
    """
    ts, ws = _check_samples(t, w)
    return Profile(samples_t_s=tuple(ts.tolist()), samples_w_rad_s=tuple(map(tuple, ws.tolist())))


def as_profile(omega: Any) -> Profile:
    """Accept a :class:`Profile`, a step amplitude (scalar or (3,)), or a ``(t, w)`` pair of samples."""
    if isinstance(omega, Profile):
        return omega
    if isinstance(omega, tuple) and len(omega) == 2 and np.ndim(omega[0]) == 1 and np.ndim(omega[1]) == 2:
        return sampled_profile(*omega)
    try:
        arr = np.asarray(omega, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(
            f"omega must be a Profile, a step amplitude (scalar or (3,) rad/s) or a (t, w) pair of samples, got {omega!r}"
        ) from exc
    if arr.ndim == 0 or arr.shape == (3,):
        return step_profile(finite_array(arr, "omega"))
    raise ShapeError(f"omega as an array must be a scalar or have shape (3,), got shape {arr.shape}")


def _profile_expr(t: ca.SX, pw: ca.SX, structure: tuple[int, tuple[float, ...] | None]) -> tuple[ca.SX, ca.SX]:
    n_sines, ts = structure
    w = pw[0:3] + pw[3:6] * t
    dw = pw[3:6]
    k = 6
    for _ in range(n_sines):
        amp, om, ph = pw[k : k + 3], pw[k + 3], pw[k + 4 : k + 7]
        arg = om * t + ph
        w = w + amp * ca.sin(arg)
        dw = dw + amp * om * ca.cos(arg)
        k += 7
    if ts is not None:
        ws, dws = _samples_function(ts)(t, pw[k : k + 3 * len(ts)])
        w = w + ws
        dw = dw + dws
    return w, dw


@lru_cache(maxsize=16)
def _samples_function(ts: tuple[float, ...]) -> ca.Function:
    """(t, V) -> (w, w'): piecewise-linear interpolant of the samples V (row-major (n, 3)) and its slope."""
    interp = ca.interpolant("w_samples", "linear", [list(ts)], 3)
    tt = ca.SX.sym("t")
    V = ca.SX.sym("V", 3 * len(ts))
    ws = interp(tt, V)
    return ca.Function("w_samples_d", [tt, V], [ws, ca.jacobian(ws, tt)], ["t", "V"], ["w", "dw"])


def _profile_len(structure: tuple[int, tuple[float, ...] | None]) -> int:
    n_sines, ts = structure
    return 6 + 7 * n_sines + (3 * len(ts) if ts is not None else 0)


# --------------------------------------------------------------------------------------------
# the symbolic simulation model and its integrators (cached per structure)


def _onboard_vector(params: Sequence[GyroParams]) -> np.ndarray:
    """Zero-order parameter vector of the onboard model: (2) uses only H, A, B, c."""
    return np.concatenate([[g.H, g.A, g.B, g.c, g.kappa, 0.0, 0.0] for g in params])


@cache
def _dae(orders: tuple[int, int, int], structure: tuple[int, tuple[float, ...] | None]) -> dict[str, Any]:
    """Gyros (1) + onboard algorithm (2) in normalized time s in [0, 1], t = t0 + T s.

    Parameters ``P = [theta (9), p (gyros), theta_ob (9), p_ob (onboard, zero order), t0, T, pw]``.
    """
    gyro = gyro_dynamics_function(orders)
    inv = inverse_problem_function((0, 0, 0))
    nz = sum(2 + ell for ell in orders)
    npar = gyro.size1_in(1)
    nob = inv.size1_in(1)
    npw = _profile_len(structure)
    s = ca.SX.sym("s")
    z = ca.SX.sym("z", nz)
    x = ca.SX.sym("x", 3)
    theta = ca.SX.sym("theta", 9)
    p = ca.SX.sym("p", npar)
    theta_ob = ca.SX.sym("theta_ob", 9)
    p_ob = ca.SX.sym("p_ob", nob)
    t0 = ca.SX.sym("t0")
    T = ca.SX.sym("T")
    pw = ca.SX.sym("pw", npw)
    t = t0 + T * s
    w, dw = _profile_expr(t, pw, structure)
    dz, Q, ddbeta = gyro(theta, p, z, w, dw)
    ib = _beta_index(orders)
    beta = ca.vertcat(*[z[i] for i in ib])
    dbeta = ca.vertcat(*[z[i + 1] for i in ib])
    dx = inv(theta_ob, p_ob, x, beta, dbeta, ddbeta, Q)
    P = ca.vertcat(theta, p, theta_ob, p_ob, t0, T, pw)
    X = ca.vertcat(z, x)
    sig = ca.Function("signals", [X, s, P], [w, dw, Q, ddbeta], ["X", "s", "P"], ["w", "dw", "Q", "ddbeta"])
    return {"dae": {"x": X, "t": s, "p": P, "ode": T * ca.vertcat(dz, dx)}, "signals": sig, "nz": nz,
            "npar": npar, "nob": nob, "npw": npw, "gyro_dae": {"x": z, "t": s, "p": P, "ode": T * dz}}


def _beta_index(orders: tuple[int, int, int]) -> list[int]:
    idx, k = [], 0
    for ell in orders:
        idx.append(k)
        k += 2 + ell
    return idx


def _opts(rtol: float, atol: float, max_num_steps: int) -> dict[str, Any]:
    return {"reltol": rtol, "abstol": atol, "max_num_steps": max_num_steps, "print_stats": False,
            "show_eval_warnings": False, "disable_internal_warnings": True}


@lru_cache(maxsize=64)
def _cvodes(orders: tuple[int, int, int], structure: Any, n_points: int, rtol: float, atol: float,
            max_num_steps: int, which: str = "dae") -> ca.Function:
    """CVODES over n_points outputs on the normalized grid [0, 1] (t_end is a parameter).

    ``which="dae"``: gyros (1) and onboard algorithm (2) together; ``"gyro_dae"``: the gyros alone
    (they do not depend on the onboard algorithm: used when (2) blew up).
    """
    d = _dae(orders, structure)
    grid = np.linspace(0.0, 1.0, n_points)
    return ca.integrator(f"gyroblock_{which}_{n_points}", "cvodes", d[which], 0.0, grid,
                         _opts(rtol, atol, max_num_steps))


@lru_cache(maxsize=64)
def _signals_map(orders: tuple[int, int, int], structure: Any, n_points: int) -> ca.Function:
    """w, w', Q and beta'' on the whole output grid.

    The parameters P are one column for all points (not repeated per point), and the map is
    compiled C when possible: 2.8 ms instead of 9.6 ms for 4001 points (measured).
    """
    f = _dae(orders, structure)["signals"].map(f"signals_map{n_points}", "serial", n_points, [2], [])
    return compile_function(f) or f


@cache
def _steady_state_solver(orders: tuple[int, int, int]) -> ca.Function:
    """Newton solver of dz = 0 in (1) for a constant w: the gyros' steady state."""
    gyro = gyro_dynamics_function(orders)
    nz = sum(2 + ell for ell in orders)
    z = ca.SX.sym("z", nz)
    theta = ca.SX.sym("theta", 9)
    p = ca.SX.sym("p", gyro.size1_in(1))
    w = ca.SX.sym("w", 3)
    dz = gyro(theta, p, z, w, ca.SX.zeros(3))[0]
    g = ca.Function("g", [z, ca.vertcat(theta, p, w)], [dz])
    rf = ca.rootfinder("gyro_steady_state", "newton", g, {"abstol": 1e-14, "max_iter": 50, "error_on_fail": False})
    zq = ca.SX.sym("z0", nz)
    par = ca.SX.sym("par", 9 + gyro.size1_in(1) + 3)
    zs = rf(zq, par)
    Qs = gyro(par[0:9], par[9 : 9 + gyro.size1_in(1)], zs, par[-3:], ca.SX.zeros(3))[1]
    return ca.Function("gyro_ss", [zq, par], [zs, Qs])


# --------------------------------------------------------------------------------------------
# result


@dataclass(frozen=True, eq=False)
class Simulation:
    """Result of :func:`simulate`: trajectories on the time grid and the metrics.

    Arrays have one row per output time (n,) and one column per body axis j (x, omega) or per
    gyro i (beta, Q, x_classic); they are read-only. See the module docstring for the definitions
    of the metrics.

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


def _readonly(a: Any) -> np.ndarray:
    arr = np.array(a, copy=True)
    arr.flags.writeable = False
    return arr


# --------------------------------------------------------------------------------------------
# metrics


def last_exit_time(t: np.ndarray, err: np.ndarray, band: float) -> float:
    """Time of the last exit of ``err`` (>= 0) from ``[0, band]``: the settling time.

    The crossing is located by linear interpolation between the output points; 0 if ``err`` is
    never outside the band; NaN if it is outside at the last point, or ``band`` is not > 0 or
    not finite.
    """
    if not np.isfinite(band) or band <= 0 or not np.all(np.isfinite(err)):
        return float("nan")
    out = err > band
    if out[-1]:
        return float("nan")
    if not out.any():
        return 0.0
    k = int(np.nonzero(out)[0][-1])
    e0, e1 = err[k], err[k + 1]
    frac = (e0 - band) / (e0 - e1) if e0 != e1 else 0.0
    return float(t[k] + frac * (t[k + 1] - t[k]))


def _safe_div(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    out = np.full(np.broadcast(a, b).shape, np.nan)
    ok = b != 0
    np.divide(a, b, out=out, where=ok)
    return out


def _ratio(a: float, b: float) -> float:
    return a / b if np.isfinite(a) and np.isfinite(b) and b > 0 else float("nan")


def _gyro_max(v: np.ndarray) -> float:
    """Max over the gyros with a defined settling time (NaN if none)."""
    v = np.asarray(v, float)
    return float(np.nanmax(v)) if np.any(np.isfinite(v)) else float("nan")


def _nanmax_or_nan(v: np.ndarray) -> float:
    v = np.asarray(v, float)
    return float(np.max(v)) if np.all(np.isfinite(v)) else float("nan")


# --------------------------------------------------------------------------------------------
# validation


def _check_tolerance(value: Any, name: str, rng: tuple[float, float]) -> float:
    v = finite_scalar(value, name)
    if not (rng[0] <= v <= rng[1]):
        raise InvalidParameterError(f"{name} must be in [{rng[0]:g}, {rng[1]:g}], got {v!r}")
    return v


def _check_orientation(o: Any, name: str) -> BlockOrientation:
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
        n = DEFAULT_N_POINTS if n_points is None else n_points
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
            raise InvalidParameterError(f"n_points must be an integer >= 3, got {n_points!r}")
    n = int(n)
    if n < 3 or n > 2_000_001:
        raise InvalidParameterError(f"the number of output points must be in [3, 2000001], got {n} (dt={dt!r}, n_points={n_points!r})")
    return n


# --------------------------------------------------------------------------------------------
# simulate


def simulate(
    orientation: BlockOrientation,
    params: GyroParams | Sequence[GyroParams] | None = None,
    omega: Any = PAPER_STEP_RAD_S,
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
    o = _check_orientation(orientation, "orientation")
    gyros = as_gyro_triple(params)
    o_ob = o if onboard_orientation is None else _check_orientation(onboard_orientation, "onboard_orientation")
    gyros_ob = gyros if onboard_params is None else as_gyro_triple(onboard_params)
    check_output_axes(o_ob, "onboard_orientation" if onboard_orientation is not None else "orientation")
    prof = as_profile(omega)
    T = positive_scalar(t_end, "t_end")
    rtol = _check_tolerance(rtol, "rtol", RTOL_RANGE)
    atol = _check_tolerance(atol, "atol", ATOL_RANGE)
    if isinstance(max_num_steps, bool) or not isinstance(max_num_steps, (int, np.integer)) or max_num_steps < 10:
        raise InvalidParameterError(f"max_num_steps must be an integer >= 10, got {max_num_steps!r}")
    n = _time_points(T, dt, n_points)
    if prof.samples_t_s is not None and prof.samples_t_s[-1] < T * (1 - 1e-12):
        raise InvalidParameterError(
            f"the samples of omega must cover [0, t_end]: last sample at {prof.samples_t_s[-1]!r} s < t_end={T!r} s"
        )
    xx0 = np.zeros(3) if x0 is None else finite_array(x0, "x0", shape=(3,))

    p, orders = param_vector(gyros)
    p_ob = _onboard_vector(gyros_ob)
    pw = prof.coefficients()
    P = np.concatenate([theta_rad(o), p, theta_rad(o_ob), p_ob, [0.0, T], pw])

    # initial state at t = 0+: beta = 0, beta'(0+) = -n^i_1 . delta_w, regulator states 0, x = x0
    nz = sum(2 + ell for ell in orders)
    z0 = np.zeros(nz)
    jump = prof.jump
    M = o.output_axes
    for i, k in enumerate(_beta_index(orders)):
        z0[k + 1] = -M[i] @ jump
    X0 = np.concatenate([z0, xx0])

    structure = prof.structure
    tic = time.perf_counter()
    failed_at = None
    try:
        X = _cvodes(orders, structure, n, rtol, atol, int(max_num_steps))(x0=X0, p=P)["xf"].full()
    except RuntimeError:
        wscale = float(np.max(np.abs(prof.evaluate(np.linspace(0.0, T, 201))[0])))
        bound = BLOWUP_FACTOR * max(wscale, float(np.max(np.abs(xx0))), 1e-12)
        X, failed_at = _integrate_until_failure(orders, structure, n, rtol, atol, int(max_num_steps), X0, P, T, bound)
        if not np.all(np.isfinite(X[:nz])):
            try:  # the gyros' own motion over the whole span, so that their signals stay available
                X[:nz] = _cvodes(orders, structure, n, rtol, atol, int(max_num_steps), "gyro_dae")(x0=z0, p=P)["xf"].full()
            except RuntimeError:
                pass
    wall = time.perf_counter() - tic
    s_grid = np.linspace(0.0, 1.0, n)
    t = T * s_grid

    good = np.all(np.isfinite(X[:nz]), axis=0)
    Xs = np.where(np.isfinite(X), X, 0.0)
    sig = _signals_map(orders, structure, n)(Xs, s_grid[None, :], P)
    w, dw, Q, ddb = (np.asarray(v.full()).T for v in sig)
    # w, dw are known everywhere; the gyro signals only where the state is
    Q[~good] = np.nan
    ddb[~good] = np.nan
    ib = _beta_index(orders)
    beta = X[ib, :].T
    dbeta = X[[k + 1 for k in ib], :].T
    x = X[nz:, :].T
    H_ob = np.array([g.H for g in gyros_ob])
    x_classic = -Q / H_ob[None, :]
    omega_input = w @ o.input_axes.T

    F_t = linearized_F_t(o_ob, gyros_ob)
    ev = np.linalg.eigvals(F_t)
    stable = bool(np.all(ev.real < 0))

    return _finish(
        t=t, x=x, w=w, dw=dw, beta=beta, dbeta=dbeta, ddb=ddb, Q=Q, x_classic=x_classic,
        omega_input=omega_input, o=o, gyros=gyros, o_ob=o_ob, gyros_ob=gyros_ob, prof=prof, x0=xx0,
        rtol=rtol, atol=atol, ev=ev, stable=stable, failed_at=failed_at, wall=wall, X=X, orders=orders, P=P,
    )


def _integrate_until_failure(orders, structure, n, rtol, atol, max_num_steps, X0, P, T, bound):
    """Chunk by chunk, keeping the trajectory up to a failure or a blow-up (NaN after it).

    Chunks of :data:`FALLBACK_CHUNK` output intervals; a failed chunk is redone interval by
    interval to locate the failure. Integration stops once max|x| exceeds ``bound``.
    """
    X = np.full((X0.size, n), np.nan)
    X[:, 0] = X0
    dt = T / (n - 1)
    Pk = P.copy()
    k_t0 = P.size - _profile_len(structure) - 2  # t0 and T follow theta, p, theta_ob, p_ob
    nz = X0.size - 3
    k, xk = 0, X0
    while k < n - 1:
        m = min(FALLBACK_CHUNK, n - 1 - k)
        Pk[k_t0], Pk[k_t0 + 1] = k * dt, m * dt
        try:
            Xc = _cvodes(orders, structure, m + 1, rtol, atol, max_num_steps)(x0=xk, p=Pk)["xf"].full()  # m intervals
        except RuntimeError:
            Xc = None
        if Xc is not None and np.all(np.isfinite(Xc)) and np.max(np.abs(Xc[nz:])) <= bound:
            X[:, k + 1 : k + m + 1] = Xc[:, 1:]
            k, xk = k + m, Xc[:, -1]
            continue
        one = _cvodes(orders, structure, 2, rtol, atol, max_num_steps)
        for kk in range(k, k + m):
            Pk[k_t0], Pk[k_t0 + 1] = kk * dt, dt
            try:
                x1 = one(x0=xk, p=Pk)["xf"].full()[:, -1]
            except RuntimeError:
                return X, f"integration failed at t = {kk * dt:.6g} s"
            if not np.all(np.isfinite(x1)):
                return X, f"non-finite state at t = {(kk + 1) * dt:.6g} s"
            X[:, kk + 1] = x1
            xk = x1
            if np.max(np.abs(x1[nz:])) > bound:
                return X, f"|x| exceeded {bound:.3g} rad/s at t = {(kk + 1) * dt:.6g} s (integration stopped)"
        k += m
    return X, None


def _finish(*, t, x, w, dw, beta, dbeta, ddb, Q, x_classic, omega_input, o, gyros, o_ob, gyros_ob, prof, x0,
            rtol, atol, ev, stable, failed_at, wall, X, orders, P) -> Simulation:
    nan3 = np.full(3, np.nan)
    finite = bool(np.all(np.isfinite(X)))
    err = np.abs(x - w)
    if prof.is_step:
        scale_x = w[-1]
        scale_g = omega_input[-1]
    else:
        scale_x = np.max(np.abs(w), axis=0)
        scale_g = np.max(np.abs(omega_input), axis=0)
    # the error grew: larger at t_end than both its initial value and the size of w and x0
    ref = max(float(np.max(np.abs(x[0] - w[0]))), float(np.max(np.abs(w))), float(np.max(np.abs(x0))))
    grew = finite and float(np.max(err[-1])) > ref
    diverged = (not stable) or failed_at is not None or not finite or grew
    if failed_at is not None:
        status = f"diverged: {failed_at}"
    elif not finite:
        status = "diverged: non-finite values"
    elif not stable:
        status = "diverged: the onboard inverse problem is unstable (eigenvalue with Re >= 0)"
    elif grew:
        status = ("diverged: |x - w| at t_end exceeds its initial value and the size of w (x did not converge "
                  "to w: (2) is quadratic in x through the B term and can have other equilibria)")
    else:
        status = "ok"

    # metrics of x
    if diverged:
        sigma = nan3.copy()
        ts5 = nan3.copy()
        ts2 = nan3.copy()
        static = nan3.copy()
    else:
        absscale = np.abs(scale_x)
        ts5 = np.array([last_exit_time(t, err[:, j], BAND_5PCT * absscale[j]) for j in range(3)])
        ts2 = np.array([last_exit_time(t, err[:, j], BAND_2PCT * absscale[j]) for j in range(3)])
        static = _safe_div(x[-1] - w[-1], scale_x) * 100.0
        if prof.is_step:
            sigma = np.array([np.max(_safe_div(x[:, j] - w[-1, j], w[-1, j])) * 100.0 if w[-1, j] != 0 else np.nan
                              for j in range(3)])
        else:
            sigma = nan3.copy()
    if status == "ok" and not np.all(np.isfinite(ts2)):
        status = "ok (some x_j not settled within the 2 % band at t_end)"

    # metrics of the gyros (independent of the onboard algorithm)
    gfinite = bool(np.all(np.isfinite(x_classic)))
    xc_ss = nan3.copy()
    gts5 = nan3.copy()
    gts2 = nan3.copy()
    if prof.is_step and gfinite:
        xc_ss = _gyro_steady_reading(orders, o, P, X, w[-1], gyros_ob)
        if np.all(np.isfinite(xc_ss)):
            gerr = np.abs(x_classic - xc_ss[None, :])
            # a gyro whose input axis is (nearly) perpendicular to w has no meaningful relative band
            defined = np.abs(omega_input[-1]) >= GYRO_MIN_INPUT_FRACTION * np.max(np.abs(w[-1]))
            gts5 = np.array([last_exit_time(t, gerr[:, i], BAND_5PCT * abs(xc_ss[i])) if defined[i] else np.nan
                             for i in range(3)])
            gts2 = np.array([last_exit_time(t, gerr[:, i], BAND_2PCT * abs(xc_ss[i])) if defined[i] else np.nan
                             for i in range(3)])
    if prof.is_step:
        # the static error of a gyro is that of its steady state (exact, not the value at t_end, where the
        # gyro's own slow transient may still be visible)
        classic = _safe_div(xc_ss - omega_input[-1], scale_g) * 100.0
    else:
        classic = _safe_div(x_classic[-1] - omega_input[-1], scale_g) * 100.0 if gfinite else nan3.copy()

    ratio5 = _ratio(_gyro_max(gts5), _nanmax_or_nan(ts5))
    ratio2 = _ratio(_gyro_max(gts2), _nanmax_or_nan(ts2))
    sig_mean = float(np.mean(sigma)) if np.all(np.isfinite(sigma)) else float("nan")

    return Simulation(
        t=_readonly(t), x=_readonly(x), omega=_readonly(w), domega=_readonly(dw), beta=_readonly(beta),
        dbeta=_readonly(dbeta), ddbeta=_readonly(ddb), Q=_readonly(Q), x_classic=_readonly(x_classic),
        omega_input=_readonly(omega_input), x_classic_steady=_readonly(xc_ss), orientation=o, params=gyros,
        onboard_orientation=o_ob, onboard_params=gyros_ob, profile=prof, x0=_readonly(x0), rtol=rtol, atol=atol,
        overshoot_pct=_readonly(sigma), overshoot_mean_pct=sig_mean, settling_time_s=_readonly(ts5),
        settling_time_2pct_s=_readonly(ts2), gyro_settling_time_s=_readonly(gts5),
        gyro_settling_time_2pct_s=_readonly(gts2), settling_ratio=float(ratio5), settling_ratio_2pct=float(ratio2),
        static_error_pct=_readonly(static), classic_error_pct=_readonly(classic), eigenvalues=_readonly(ev),
        stable=stable, diverged=bool(diverged), status=status, wall_time_s=float(wall),
    )


def _gyro_steady_reading(orders, o, P, X, w_final, gyros_ob) -> np.ndarray:
    """Classic readings -Q_i/H_i at the steady state of (1) for the constant final w."""
    nz = sum(2 + ell for ell in orders)
    npar = gyro_dynamics_function(orders).size1_in(1)
    par = np.concatenate([P[:9], P[9 : 9 + npar], w_final])
    zs, Qs = _steady_state_solver(orders)(X[:nz, -1], par)
    zs = zs.full().ravel()
    Qs = Qs.full().ravel()
    # accept only a converged root near the simulated end state (the physical equilibrium)
    dz = gyro_dynamics_function(orders)(P[:9], P[9 : 9 + npar], zs, w_final, np.zeros(3))[0].full().ravel()
    if not np.all(np.isfinite(zs)) or np.max(np.abs(dz)) > 1e-8 * max(1.0, np.max(np.abs(w_final)) / gyros_ob[0].A):
        return np.full(3, np.nan)
    H = np.array([g.H for g in gyros_ob])
    return -Qs / H


# --------------------------------------------------------------------------------------------
# the paper's step and the sweep of Fig. 2


@dataclass(frozen=True, eq=False)
class DesignPoint:
    """Minimal design record used by :func:`overshoot_sweep` when :mod:`gyroblock.design` is absent.

    Attributes
    ----------
    theta21_deg : float
    theta3_deg : (3,) ndarray
        Gyro 3's angles, degrees (NaN when there is no design).
    success : bool
    J : float
        trace(P) of the design (notes, item 8); NaN without design.
    source : str
    """

    theta21_deg: float
    theta3_deg: np.ndarray
    success: bool
    J: float
    source: str = "paper_route"


def paper_route_design(theta21_deg: float, branch: int = 0) -> DesignPoint:
    """J-optimal gyro 3 from the closed form (10)-(12), physical convention, where it exists.

    Where an admissible closed-form branch exists it realizes the LQR closed loop exactly, so it
    is the J optimum (notes, item 6); J = trace(A_LQR). Elsewhere ``success=False``.
    """
    from .errors import UncontrollableError
    from .paper_route import paper_route

    t = finite_scalar(theta21_deg, "theta21_deg")
    try:
        r = paper_route(t, "physical")
    except UncontrollableError:
        return DesignPoint(t, np.full(3, np.nan), False, float("nan"))
    br = r.admissible_branches
    if len(br) <= branch:
        return DesignPoint(t, np.full(3, np.nan), False, float("nan"))
    return DesignPoint(t, np.asarray(br[branch].theta3_deg, float), True, float(r.J_lqr))


def default_design() -> Callable[..., Any]:
    """``gyroblock.design.design`` when importable, else :func:`paper_route_design`."""
    try:
        from .design import design as d  # type: ignore[attr-defined]

        return d
    except ImportError:
        return paper_route_design


def _call_design(design: Callable[..., Any], theta21_deg: float) -> tuple[Any, str]:
    try:
        return design(theta21_deg=theta21_deg), ""
    except TypeError:
        raise
    except Exception as exc:  # noqa: BLE001 - a design that cannot be made at this theta21 is a row without design
        return None, f"{type(exc).__name__}: {exc}"


def _design_orientation(d: Any, theta21_deg: float) -> BlockOrientation:
    o = getattr(d, "orientation", None)
    if isinstance(o, BlockOrientation):
        return o
    return BlockOrientation.paper(theta21_deg, np.asarray(d.theta3_deg, float))


def auto_t_end(orientation: BlockOrientation, params: Any = None, minimum: float = 0.1, time_constants: float = 12.0) -> float:
    """A span long enough for x to settle: ``max(minimum, time_constants / slowest decay rate)`` s.

    The slowest decay rate is ``-max Re(eig F_t)`` of the linearized inverse problem (1/s);
    ``minimum`` covers the gyros' own transient (about 0.06 s for the paper's gyro). Returns
    ``minimum`` for an unstable orientation.
    """
    ev = np.linalg.eigvals(linearized_F_t(orientation, params))
    rate = -float(np.max(ev.real))
    if rate <= 0:
        return float(minimum)
    return float(max(minimum, time_constants / rate))


def simulate_step(
    theta21_deg: float = 40.0,
    theta3_deg: Any = None,
    *,
    amplitude: Any = PAPER_STEP_RAD_S,
    params: GyroParams | Sequence[GyroParams] | None = None,
    gyro1_deg: Any = (0.0, 0.0, 0.0),
    t_end: float = 0.1,
    design: Callable[..., Any] | None = None,
    **kwargs: Any,
) -> Simulation:
    """The paper's experiment: a step of w (0.10472 rad/s on each axis) on the placement of Fig. 1.

    Parameters
    ----------
    theta21_deg : float
        theta^2_1, degrees.
    theta3_deg : (3,) array_like, optional
        Gyro 3's angles, degrees; default the J-optimal design at ``theta21_deg`` (``design``).
    amplitude : float or (3,)
        Step of w, rad/s.
    params : GyroParams, optional
        Default: the paper's gyro.
    gyro1_deg : (3,)
        Gyro 1's angles (default N^1 = I, the physical convention).
    t_end : float
        s (default 0.1 s: x and the gyros settled).
    design : callable, optional
        ``theta21_deg -> object with .theta3_deg, .success`` (see :func:`overshoot_sweep`).
    **kwargs
        Passed to :func:`simulate` (dt, n_points, rtol, atol, x0, onboard_*).
    """
    t21 = finite_scalar(theta21_deg, "theta21_deg")
    if theta3_deg is None:
        d, why = _call_design(design or default_design(), t21)
        if d is None or not getattr(d, "success", False):
            raise InvalidParameterError(
                f"theta21_deg={t21!r}: no design of gyro 3 exists here ({why or 'design.success is False'}); "
                "expected a theta21_deg with a design, or give theta3_deg"
            )
        theta3_deg = d.theta3_deg
    o = BlockOrientation.paper(t21, finite_array(theta3_deg, "theta3_deg", shape=(3,)), gyro1_deg)
    return simulate(o, params, step_profile(amplitude), t_end, **kwargs)


def overshoot_sweep(
    theta21_deg: Any,
    *,
    design: Callable[..., Any] | None = None,
    params: GyroParams | Sequence[GyroParams] | None = None,
    amplitude: Any = PAPER_STEP_RAD_S,
    t_end: float | str = "auto",
    n_points: int = DEFAULT_N_POINTS,
    rtol: float = 1e-8,
    atol: float = 1e-11,
    progress: bool = False,
) -> Any:
    """Fig. 2: overshoots sigma_j and their mean against theta^2_1, gyro 3 J-optimal at each point.

    Parameters
    ----------
    theta21_deg : array_like
        theta^2_1 values, degrees.
    design : callable, optional
        ``design(theta21_deg=...)`` returning an object with ``.theta3_deg`` (degrees) and
        ``.success`` (and optionally ``.J``, ``.orientation``). Default: ``gyroblock.design.design``
        when importable, else :func:`paper_route_design` (the closed form, exact J optimum where it
        exists). Points where it raises or ``success`` is False get NaN metrics.
    params, amplitude :
        As in :func:`simulate_step`.
    t_end : float or "auto"
        s; ``"auto"`` uses :func:`auto_t_end` per point (x settles slowly near theta^2_1 = 0).
    n_points, rtol, atol :
        As in :func:`simulate` (tolerances looser than a single run's default; the overshoot is
        insensitive to them).
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    pandas.DataFrame
        One row per theta^2_1: ``theta21_deg, success, J, theta3_1_deg..theta3_3_deg`` and the
        metrics of :meth:`Simulation.metrics`, plus ``t_end_s`` and ``wall_time_s``.
        ``df.attrs["wall_time_s"]`` is the total time.
    """
    import pandas as pd

    grid = finite_array(theta21_deg, "theta21_deg")
    grid = np.atleast_1d(grid)
    if grid.ndim != 1 or grid.size == 0:
        raise ShapeError(f"theta21_deg must be a non-empty 1-D array, got shape {grid.shape}")
    if not (isinstance(t_end, str) and t_end == "auto"):
        positive_scalar(t_end, "t_end")
    dfn = design or default_design()
    it: Any = grid
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(grid, desc="overshoot sweep")
    rows = []
    tic = time.perf_counter()
    for t21 in it:
        t21 = float(t21)
        d, why = _call_design(dfn, t21)
        row: dict[str, Any] = {"theta21_deg": t21}
        ok = d is not None and bool(getattr(d, "success", False))
        th3 = np.asarray(getattr(d, "theta3_deg", np.full(3, np.nan)), float) if d is not None else np.full(3, np.nan)
        row["success"] = ok
        row["J"] = float(getattr(d, "J", np.nan)) if d is not None else np.nan
        for k in range(3):
            row[f"theta3_{k + 1}_deg"] = th3[k] if th3.shape == (3,) else np.nan
        if ok:
            o = _design_orientation(d, t21)
            T = auto_t_end(o, params) if isinstance(t_end, str) else float(t_end)
            s = simulate(o, params, step_profile(amplitude), T, n_points=n_points, rtol=rtol, atol=atol)
            row.update(s.metrics())
            row["t_end_s"] = T
            row["wall_time_s"] = s.wall_time_s
        else:
            row["status"] = "no design" + (f" ({why})" if why else "")
        rows.append(row)
    df = pd.DataFrame(rows)
    df.attrs["wall_time_s"] = time.perf_counter() - tic
    return df


# --------------------------------------------------------------------------------------------
# the paper's claims beside the project's numbers


def claims_table(sim: Simulation, gyro: int = 0) -> Any:
    """The paper's Sec. 3 claims beside what ``sim`` (a step response) gives, with the reasons.

    Parameters
    ----------
    sim : Simulation
        A step response (e.g. :func:`simulate_step`).
    gyro : int
        Index (0-based) of the gyro whose classic reading is compared (the paper shows one gyro).

    Returns
    -------
    pandas.DataFrame
        Columns ``claim, paper, project, reason``.
    """
    import pandas as pd

    from . import paper_data as pdat

    if not sim.profile.is_step:
        raise InvalidParameterError("claims_table needs a step response (sim.profile.is_step), got another profile")
    if gyro not in (0, 1, 2):
        raise InvalidParameterError(f"gyro must be 0, 1 or 2, got {gyro!r}")
    t = sim.t
    w = sim.omega[-1]
    rel = np.abs(sim.x - sim.omega) / np.abs(w)[None, :]
    k = int(np.searchsorted(t, pdat.SETTLED_AFTER_S))
    err_at_claim = float(np.max(rel[min(k, t.size - 1)])) * 100.0 if k < t.size else float("nan")
    rate = float(-np.max(sim.eigenvalues.real))
    g = sim.params[gyro]
    # first-order decomposition of the classic error of gyro i at steady state:
    # kappa beta = -H d2.w - B (d2.w)(d3.w), d2 = cos b n2 + sin b n3 -> (-Q/H - n2.w)/(n2.w) ~ b (n3.w)/(n2.w) + ...
    n2 = sim.orientation.input_axes[gyro]
    n3 = sim.orientation.spin_axes[gyro]
    beta_ss = float(sim.beta[-1, gyro])
    tilt_pct = (np.cos(beta_ss) - 1.0 + np.sin(beta_ss) * (n3 @ w) / (n2 @ w)) * 100.0
    rows = [
        ("x settles about 4 times faster than the gyros", f"{pdat.SPEEDUP_CLAIM:g}x",
         f"{sim.settling_ratio:.2f}x (5 % band), {sim.settling_ratio_2pct:.2f}x (2 % band)",
         "ratio of the slowest gyro's settling time to the slowest x_j's. x decays at the slowest eigenvalue "
         f"of F times H/A ({rate:.0f} 1/s) while the gyro's own transient decays at c/(2A) = "
         f"{g.c / (2 * g.A):.0f} 1/s; the paper does not say which band or which orientation it used (its printed "
         "orientations are not usable as printed, notes item 4), and this design is the physical-convention J optimum."),
        ("x practically exact after 1.31e-2 s", f"{pdat.SETTLED_AFTER_S:g} s",
         f"max_j |x_j - w_j|/w_j at 1.31e-2 s = {err_at_claim:.3g} %; 2 % settling {np.nanmax(sim.settling_time_2pct_s):.4g} s",
         "'practically exact' is not quantified in the paper; the error at 1.31e-2 s follows from the same decay rate."),
        ("static error of x ~ 1e-7 %", f"{pdat.STATIC_ERROR_PCT_CLAIM:g} %",
         f"max |static error| = {np.nanmax(np.abs(sim.static_error_pct)):.2g} % (rtol {sim.rtol:g}, atol {sim.atol:g})",
         "with exact signals x = w solves (2), so the static error is the integration error only (the paper's "
         "'only computational'): bounded by the tolerances, and at round-off for rtol <= 1e-8 because the error "
         "dynamics (3) are contracting, so errors made during the transient decay. The paper's number reflects its "
         "integrator, not the method."),
        (f"classic reading error 3.3 % (gyro {gyro + 1})", f"{pdat.CLASSIC_ERROR_PCT_CLAIM:g} %",
         f"{sim.classic_error_pct[gyro]:.3g} % (gyros: " + ", ".join(f"{v:.3g}" for v in sim.classic_error_pct) + " %)",
         f"steady gimbal angle beta = {np.degrees(beta_ss):.3f} deg tilts the input axis towards the spin axis: "
         f"predicted {tilt_pct:.3g} % from cos(beta) - 1 + sin(beta) (n3.w)/(n2.w); the B term adds "
         f"~{(g.B / g.H) * (n3 @ w) * 100:.2g} %. The size depends on kappa (beta ~ H w / kappa), on w and on the gyro's "
         "spin-axis component of w, which the paper does not state."),
    ]
    return pd.DataFrame(rows, columns=["claim", "paper", "project", "reason"])
