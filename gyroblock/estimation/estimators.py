"""The onboard estimators of the angular velocity behind one interface.

Every family is a small frozen dataclass with the same methods (:class:`Estimator`):

``estimate(data, onboard, budget) -> x (n, 3)``
    The estimate at the sample times from the measured beta and Q (:class:`Measurements`), with
    what the onboard computer believes the block to be (:class:`Onboard`); the budget gives the
    sampling rate and the sensor noise a filter is designed for.
``noise_covariance(onboard, budget, beta0=None, w0=None) -> (3, 3)``
    The stationary noise of the linearized estimator at the budget's rate
    (:func:`gyroblock.estimation.noise.noise_covariance`, a discrete Lyapunov equation).
``bandwidth_hz(onboard, budget) -> float``
    The slowest decay rate of its error dynamics at rest, over 2 pi: the gyros' own for the
    classic readings (they follow the gyros' transient), the slowest pole of the discrete
    estimator otherwise (``-ln(spectral radius) / (2 pi h)``; ``-max Re(eig)`` of (4) in s^-1
    for the continuous compensated algorithm).

The families (``name``, tuning):

=====================  =====================================================================  ===============
``classic``            ``N_in^{-1} (-Q / H)`` (:func:`~gyroblock.estimation.readings.classic_reading`)   none
``classic-static``     the steady form of (1) solved with the measured beta                   none
                       (:func:`~gyroblock.estimation.readings.static_reading`)
``compensated``        the paper's algorithm (2), discrete (:mod:`~gyroblock.estimation.discrete`)  none
                       or, with continuous signals, the exact simulation's x
``compensated+filter`` (2) then ``order`` first-order low-pass sections                       cutoff_hz
                       (:mod:`~gyroblock.estimation.filters`)
``kalman``             the extended Kalman filter of (1) (:mod:`~gyroblock.estimation.kalman`)  q, rad^2/s^3
=====================  =====================================================================  ===============

:func:`make_estimator` builds one from its name and tuning; :data:`DEFAULT_TUNINGS` are the
sweeps of :func:`gyroblock.compare_estimators` (slow to fast).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import casadi as ca
import numpy as np

from ..error_budget import ErrorBudget
from ..errors import InvalidParameterError
from .models import METHOD_THETA
from ..model import gyro_dynamics_function, linearized_F_t, param_vector
from .noise import estimator_noise_model, kalman_steady_state, noise_covariance
from ..orientation import BlockOrientation
from ..params import GyroParams, as_gyro_triple
from ..validation import choice, integer, positive_scalar
from .discrete import sampled_onboard
from .filters import check_cutoff, lowpass
from .kalman import ekf_run
from .readings import classic_reading, static_reading

__all__ = [
    "DEFAULT_TUNINGS",
    "ESTIMATOR_NAMES",
    "TUNING_NAMES",
    "Classic",
    "ClassicStatic",
    "Compensated",
    "CompensatedFilter",
    "Estimator",
    "Kalman",
    "Measurements",
    "Onboard",
    "as_estimators",
    "gyro_bandwidth_hz",
    "make_estimator",
]

#: the estimator families, in the order of the comparison tables
ESTIMATOR_NAMES = ("classic", "classic-static", "compensated", "compensated+filter", "kalman")
#: what the tuning of each family is (None: no tuning)
TUNING_NAMES = {"classic": None, "classic-static": None, "compensated": None, "compensated+filter": "cutoff_hz",
                "kalman": "q_rad2_s3"}
#: the default sweeps of the tuned families, slow to fast: cutoffs (Hz) and q (rad^2/s^3)
DEFAULT_TUNINGS = {
    "compensated+filter": (5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0),
    "kalman": (1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2, 1.0),
}


@dataclass(frozen=True)
class Onboard:
    """What the onboard computer believes the block to be: the nominal mounting and gyros."""

    orientation: BlockOrientation
    params: tuple[GyroParams, GyroParams, GyroParams]

    @classmethod
    def of(cls, orientation: BlockOrientation, params: Any = None) -> Onboard:
        return cls(orientation, as_gyro_triple(params))


@dataclass(frozen=True, eq=False)
class Measurements:
    """What an estimator reads, at the sample times ``t`` (one row per sample).

    Attributes
    ----------
    t : (n,) ndarray
        s, uniform from 0.
    beta, Q : (n, 3) ndarray
        Measured gimbal angles (rad) and feedback moments (H rad/s).
    sampled : bool
        True: the samples of a sampled computer (beta' and beta'' by differences); False:
        continuous exact signals on an output grid (``dbeta``, ``x_exact`` given).
    dbeta0 : (3,) ndarray or None
        beta' before the first sample (the differentiator's history; None: at rest).
    x_exact : (n, 3) ndarray or None
        The continuous algorithm (2) integrated with the gyros (continuous data only).
    """

    t: np.ndarray
    beta: np.ndarray
    Q: np.ndarray
    sampled: bool = True
    dbeta0: np.ndarray | None = None
    x_exact: np.ndarray | None = None

    @property
    def h(self) -> float:
        """Sample period, s."""
        return float(self.t[1] - self.t[0])


@runtime_checkable
class Estimator(Protocol):
    """The interface of every estimator family (module docstring)."""

    name: str

    @property
    def tuning(self) -> float: ...

    def estimate(self, data: Measurements, onboard: Onboard, budget: ErrorBudget) -> np.ndarray: ...

    def noise_covariance(self, onboard: Onboard, budget: ErrorBudget, beta0: Any = None, w0: Any = None
                         ) -> np.ndarray: ...

    def bandwidth_hz(self, onboard: Onboard, budget: ErrorBudget) -> float: ...


def gyro_bandwidth_hz(params: tuple[GyroParams, GyroParams, GyroParams]) -> float:
    """The slowest decay rate of the gyros' own linearized dynamics (1) at rest, over 2 pi (Hz).

    Eigenvalues of d(dz)/dz of :func:`gyroblock.model.gyro_dynamics_function` at z = 0, w = 0
    (gimbal and regulator states); the classic readings follow this transient.
    """
    p, orders = param_vector(params)
    f = gyro_dynamics_function(orders)
    nz = f.size1_in(2)
    z = ca.SX.sym("z", nz)
    J = ca.Function("J", [z], [ca.jacobian(f(np.zeros(9), p, z, np.zeros(3), np.zeros(3))[0], z)])
    ev = np.linalg.eigvals(np.asarray(J(np.zeros(nz)).full()))
    return float(-np.max(ev.real) / (2.0 * math.pi))


def _spectral_bandwidth(Phi: np.ndarray, h: float) -> float:
    rho = float(np.max(np.abs(np.linalg.eigvals(Phi))))
    if rho >= 1.0:
        return float("nan")
    if rho == 0.0:
        return float("inf")
    return -math.log(rho) / (2.0 * math.pi * h)


def _need_rate(name: str, budget: ErrorBudget) -> float:
    if budget.rate_hz is None:
        raise InvalidParameterError(
            f"estimator {name!r} is a sampled-data filter: it needs budget.rate_hz > 0, got a continuous budget "
            "(rate_hz=None); expected e.g. ErrorBudget.reference()"
        )
    return 1.0 / budget.rate_hz


@dataclass(frozen=True)
class Classic:
    """The classic reading ``x = N_in^{-1} (-Q / H)`` (nominal input axes and H)."""

    name: str = "classic"

    @property
    def tuning(self) -> float:
        return float("nan")

    def estimate(self, data: Measurements, onboard: Onboard, budget: ErrorBudget) -> np.ndarray:
        return classic_reading(onboard.orientation, onboard.params, data.Q)

    def noise_covariance(self, onboard: Onboard, budget: ErrorBudget, beta0: Any = None, w0: Any = None) -> np.ndarray:
        return noise_covariance(onboard.orientation, budget, "classic", params=onboard.params)

    def bandwidth_hz(self, onboard: Onboard, budget: ErrorBudget) -> float:
        return gyro_bandwidth_hz(onboard.params)


@dataclass(frozen=True)
class ClassicStatic:
    """The classic reading corrected by the steady form of (1) with the measured beta."""

    name: str = "classic-static"

    @property
    def tuning(self) -> float:
        return float("nan")

    def estimate(self, data: Measurements, onboard: Onboard, budget: ErrorBudget) -> np.ndarray:
        return static_reading(onboard.orientation, onboard.params, data.beta, data.Q)[0]

    def noise_covariance(self, onboard: Onboard, budget: ErrorBudget, beta0: Any = None, w0: Any = None) -> np.ndarray:
        return noise_covariance(onboard.orientation, budget, "classic-static", params=onboard.params, beta0=beta0,
                                w0=w0)

    def bandwidth_hz(self, onboard: Onboard, budget: ErrorBudget) -> float:
        return gyro_bandwidth_hz(onboard.params)


@dataclass(frozen=True)
class Compensated:
    """The paper's algorithm (2): discrete scheme ``method`` on sampled data, exact x on continuous data."""

    method: str = "backward_euler"
    name: str = "compensated"

    def __post_init__(self) -> None:
        choice(self.method, "method", tuple(METHOD_THETA))

    @property
    def tuning(self) -> float:
        return float("nan")

    def raw(self, data: Measurements, onboard: Onboard, budget: ErrorBudget) -> np.ndarray:
        """The unfiltered estimate of (2)."""
        if not data.sampled:
            if data.x_exact is None:
                raise InvalidParameterError("continuous measurements need x_exact (the simulated continuous (2))")
            return np.array(data.x_exact, float, copy=True)
        x, _ = sampled_onboard(onboard.orientation, onboard.params, 1.0 / data.h, data.beta, data.Q,
                               method=self.method, dbeta0=data.dbeta0)
        return x

    def estimate(self, data: Measurements, onboard: Onboard, budget: ErrorBudget) -> np.ndarray:
        return self.raw(data, onboard, budget)

    def noise_covariance(self, onboard: Onboard, budget: ErrorBudget, beta0: Any = None, w0: Any = None) -> np.ndarray:
        return noise_covariance(onboard.orientation, budget, "compensated", params=onboard.params, method=self.method,
                                beta0=beta0, w0=w0)

    def bandwidth_hz(self, onboard: Onboard, budget: ErrorBudget) -> float:
        if budget.rate_hz is None:
            ev = np.linalg.eigvals(linearized_F_t(onboard.orientation, onboard.params))
            return float(-np.max(ev.real) / (2.0 * math.pi))
        m = estimator_noise_model(onboard.orientation, budget, "compensated", params=onboard.params, method=self.method)
        return _spectral_bandwidth(m.Phi, budget.h)


@dataclass(frozen=True)
class CompensatedFilter:
    """(2) followed by ``order`` first-order low-pass sections of corner ``cutoff_hz`` (inf: none)."""

    cutoff_hz: float = 50.0
    order: int = 2
    method: str = "backward_euler"
    name: str = "compensated+filter"

    def __post_init__(self) -> None:
        object.__setattr__(self, "cutoff_hz", check_cutoff(self.cutoff_hz, "cutoff_hz"))
        object.__setattr__(self, "order", integer(self.order, "order", minimum=1, maximum=8))
        choice(self.method, "method", tuple(METHOD_THETA))

    @property
    def tuning(self) -> float:
        return self.cutoff_hz

    def estimate(self, data: Measurements, onboard: Onboard, budget: ErrorBudget) -> np.ndarray:
        x = Compensated(self.method).raw(data, onboard, budget)
        return lowpass(x, data.h, self.cutoff_hz, self.order)

    def noise_covariance(self, onboard: Onboard, budget: ErrorBudget, beta0: Any = None, w0: Any = None) -> np.ndarray:
        return noise_covariance(onboard.orientation, budget, "compensated+filter", self.cutoff_hz,
                                params=onboard.params, method=self.method, order=self.order, beta0=beta0, w0=w0)

    def bandwidth_hz(self, onboard: Onboard, budget: ErrorBudget) -> float:
        comp = Compensated(self.method).bandwidth_hz(onboard, budget)
        return float(min(comp, self.cutoff_hz))


@dataclass(frozen=True)
class Kalman:
    """The extended Kalman filter of (1) with w a random walk of spectral density ``q`` (rad^2/s^3)."""

    q: float = 1e-6
    name: str = "kalman"

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", positive_scalar(self.q, "q"))

    @property
    def tuning(self) -> float:
        return self.q

    def estimate(self, data: Measurements, onboard: Onboard, budget: ErrorBudget) -> np.ndarray:
        _need_rate(self.name, budget)
        if not data.sampled:
            raise InvalidParameterError("the Kalman filter needs sampled measurements (Measurements.sampled=True)")
        b = budget if abs(budget.h - data.h) <= 1e-9 * data.h else budget.replace(rate_hz=1.0 / data.h)
        w, _ = ekf_run(onboard.orientation, onboard.params, b, self.q, data.beta, data.Q, data.dbeta0)
        return w

    def noise_covariance(self, onboard: Onboard, budget: ErrorBudget, beta0: Any = None, w0: Any = None) -> np.ndarray:
        _need_rate(self.name, budget)
        return noise_covariance(onboard.orientation, budget, "kalman", self.q, params=onboard.params, beta0=beta0,
                                w0=w0)

    def bandwidth_hz(self, onboard: Onboard, budget: ErrorBudget) -> float:
        h = _need_rate(self.name, budget)
        ks = kalman_steady_state(onboard.orientation, budget, self.q, onboard.params)
        return _spectral_bandwidth(ks.closed_loop, h)


_FAMILIES = {"classic": Classic, "classic-static": ClassicStatic, "compensated": Compensated,
             "compensated+filter": CompensatedFilter, "kalman": Kalman}


def make_estimator(name: str, tuning: Any = None, **options: Any) -> Estimator:
    """An estimator of family ``name`` (:data:`ESTIMATOR_NAMES`) with its tuning.

    Parameters
    ----------
    name : str
    tuning : float, optional
        ``cutoff_hz`` of "compensated+filter" (default 50 Hz), ``q`` of "kalman" (default 1e-6);
        must be None (or NaN) for the untuned families.
    **options
        ``method`` of the compensated families, ``order`` of the filter.

    Raises
    ------
    InvalidParameterError
        An unknown name, a tuning for an untuned family, or a bad tuning.
    """
    choice(name, "estimator", ESTIMATOR_NAMES)
    cls = _FAMILIES[name]
    tn = TUNING_NAMES[name]
    if tn is None:
        if tuning is not None and not (isinstance(tuning, float) and math.isnan(tuning)):
            raise InvalidParameterError(f"estimator {name!r} has no tuning, got tuning={tuning!r}; expected None")
        return cls(**options)
    if tuning is None:
        return cls(**options)
    field = "cutoff_hz" if name == "compensated+filter" else "q"
    return cls(**{field: tuning}, **options)


def as_estimators(estimators: Any, tunings: Any, sampled: bool) -> list[Estimator]:
    """The list of estimators of :func:`gyroblock.compare_estimators`.

    ``estimators``: None (every family; "kalman" only for a sampled budget), or a sequence of
    names and :class:`Estimator` instances. ``tunings``: None (the tuned families swept over
    :data:`DEFAULT_TUNINGS`), or a mapping name -> sequence of tunings (families not in it keep
    their defaults).
    """
    if tunings is not None and not isinstance(tunings, Mapping):
        raise InvalidParameterError(f"tunings must be None or a mapping estimator name -> tunings, got {tunings!r}")
    tmap = dict(DEFAULT_TUNINGS)
    if tunings:
        for k, v in tunings.items():
            choice(k, "tunings key", tuple(n for n in ESTIMATOR_NAMES if TUNING_NAMES[n]))
            vals = [v] if np.ndim(v) == 0 else list(v)
            if not vals:
                raise InvalidParameterError(f"tunings[{k!r}] must hold at least one tuning, got {v!r}")
            for t in vals:  # validated even when the family is not compared
                make_estimator(k, t)
            tmap[k] = tuple(vals)
    if estimators is None:
        names: Sequence[Any] = [n for n in ESTIMATOR_NAMES if sampled or n != "kalman"]
    elif isinstance(estimators, (str, bytes)) or not isinstance(estimators, Sequence):
        raise InvalidParameterError(f"estimators must be None or a sequence of estimator names or objects, got {estimators!r}")
    else:
        names = list(estimators)
        if not names:
            raise InvalidParameterError("estimators must not be empty (None = every family)")
    out: list[Estimator] = []
    for e in names:
        if isinstance(e, str):
            choice(e, "estimator", ESTIMATOR_NAMES)
            if TUNING_NAMES[e] is None:
                out.append(make_estimator(e))
            else:
                out += [make_estimator(e, t) for t in tmap[e]]
        elif isinstance(e, Estimator):
            out.append(e)
        else:
            raise InvalidParameterError(f"estimators must hold names in {ESTIMATOR_NAMES} or Estimator objects, got {e!r}")
    return out
