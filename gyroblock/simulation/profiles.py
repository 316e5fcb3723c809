"""Angular-velocity profiles w(t) of the object, in the body frame (rad/s), for t >= 0.

Before t = 0 the block is at rest (w = 0). A profile is a step, a ramp, sums of sinusoids and
piecewise-linear samples, added with ``+``; its coefficients are parameters of the symbolic
simulation model (:func:`profile_expression`), so one integrator serves every profile of the same
structure. A jump of w at t = 0 enters the gyros as the impulse ``delta_w delta(t)`` in w'
(see :mod:`gyroblock.simulation.simulator`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from ..errors import InvalidParameterError, ShapeError
from ..paper_data import STEP_RAD_S
from ..validation import finite_array, positive_scalar, vector3

__all__ = [
    "Profile",
    "Sine",
    "as_profile",
    "check_samples",
    "profile_expression",
    "profile_length",
    "ramp_profile",
    "sampled_profile",
    "samples_function",
    "sine_profile",
    "step_profile",
]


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
        object.__setattr__(self, "amplitude", vector3(self.amplitude, "amplitude"))
        object.__setattr__(self, "frequency_hz", positive_scalar(self.frequency_hz, "frequency_hz"))
        object.__setattr__(self, "phase_rad", vector3(self.phase_rad, "phase_rad"))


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
        object.__setattr__(self, "step_rad_s", vector3(self.step_rad_s, "step_rad_s"))
        object.__setattr__(self, "ramp_rad_s2", vector3(self.ramp_rad_s2, "ramp_rad_s2"))
        sines = tuple(self.sines)
        if not all(isinstance(s, Sine) for s in sines):
            raise InvalidParameterError("sines must be a sequence of Sine, got " + repr(self.sines))
        object.__setattr__(self, "sines", sines)
        if (self.samples_t_s is None) != (self.samples_w_rad_s is None):
            raise InvalidParameterError("give both samples_t_s and samples_w_rad_s, or neither")
        if self.samples_t_s is not None:
            t, w = check_samples(self.samples_t_s, self.samples_w_rad_s)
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

    def rate_bound(self, t_end: float) -> float:
        """An upper bound of ``max_{0 <= t <= t_end} |w_j(t)|`` over the three axes, rad/s.

        ``max_j (|step_j| + |ramp_j| t_end + sum_k |A_kj| + max_i |w_s,ij|)`` (triangle
        inequality: exact for a step, within a factor of the number of terms otherwise, never
        fooled by a grid that misses a sinusoid's peaks). The size of the signal, by which the
        simulation scales its absolute tolerances.
        """
        b = np.abs(self.step_rad_s) + np.abs(self.ramp_rad_s2) * float(t_end)
        for s in self.sines:
            b = b + np.abs(s.amplitude)
        if self.samples_w_rad_s is not None:
            b = b + np.max(np.abs(np.asarray(self.samples_w_rad_s, dtype=float)), axis=0)
        return float(np.max(b))

    @property
    def jump(self) -> np.ndarray:
        """w(0+) - w(0-) = w(0+), rad/s (3,)."""
        return self.evaluate(0.0)[0][0]


def check_samples(t: Any, w: Any) -> tuple[np.ndarray, np.ndarray]:
    """Validated sample times (strictly increasing, from 0 s) and (n, 3) rates of a sampled profile."""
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


def step_profile(amplitude: Any = STEP_RAD_S) -> Profile:
    """A step of w from 0 to ``amplitude`` at t = 0 (rad/s, scalar = same on the three axes).

    The paper's: 0.10472 rad/s on each axis (Sec. 3).
    """
    return Profile(step_rad_s=vector3(amplitude, "amplitude"))


def ramp_profile(slope: Any) -> Profile:
    """``w = slope * t`` for t >= 0 (rad/s^2; scalar = same on the three axes)."""
    return Profile(ramp_rad_s2=vector3(slope, "slope"))


def sine_profile(amplitude: Any, frequency_hz: float, phase_rad: Any = 0.0) -> Profile:
    """``w = amplitude sin(2 pi frequency_hz t + phase_rad)`` for t >= 0 (rad/s, Hz, rad)."""
    return Profile(sines=(Sine(amplitude, frequency_hz, phase_rad),))


def sampled_profile(t: Any, w: Any) -> Profile:
    """w given at sample times (s, starting at 0, strictly increasing), shape (n, 3) rad/s.

    Interpolated piecewise linearly; w' is the slope of the current segment. The samples must
    cover the simulated span (``t[-1] >= t_end``).
    """
    ts, ws = check_samples(t, w)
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


def profile_expression(t: ca.SX, pw: ca.SX, structure: tuple[int, tuple[float, ...] | None]) -> tuple[ca.SX, ca.SX]:
    """w(t) and w'(t) as CasADi expressions of t and the coefficients ``pw`` (:meth:`Profile.coefficients`)."""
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
        ws, dws = samples_function(ts)(t, pw[k : k + 3 * len(ts)])
        w = w + ws
        dw = dw + dws
    return w, dw


@lru_cache(maxsize=16)
def samples_function(ts: tuple[float, ...]) -> ca.Function:
    """(t, V) -> (w, w'): piecewise-linear interpolant of the samples V (row-major (n, 3)) and its slope."""
    interp = ca.interpolant("w_samples", "linear", [list(ts)], 3)
    tt = ca.SX.sym("t")
    V = ca.SX.sym("V", 3 * len(ts))
    ws = interp(tt, V)
    return ca.Function("w_samples_d", [tt, V], [ws, ca.jacobian(ws, tt)], ["t", "V"], ["w", "dw"])


def profile_length(structure: tuple[int, tuple[float, ...] | None]) -> int:
    """Length of :meth:`Profile.coefficients` for a :attr:`Profile.structure`."""
    n_sines, ts = structure
    return 6 + 7 * n_sines + (3 * len(ts) if ts is not None else 0)
