"""The onboard estimators of the angular velocity: one concept, five families, one registry.

An estimator is a small frozen dataclass (its tuning and options) of a family derived from
:class:`Estimator`, and owns everything the package needs of it, on the onboard computer
:class:`~gyroblock.estimation.computer.Onboard` (the nominal block and gyros, the sampling rate
— the one sample period, ``h = 1 / rate_hz`` — and the sensor noise):

``estimate(data, onboard) -> x (n, 3)``
    The estimate at the sample times from the measured beta and Q
    (:class:`~gyroblock.estimation.computer.Measurements`).
``casadi_model(theta, p, h, beta0, w0, c)``, ``model_function()``, ``linear_model(onboard, beta0, w0)``
    Its onboard model linearized at a steady point (beta0, w0), as the discrete linear system
    ``z_{k+1} = Phi z_k + Gamma e_{k+1}``, noise of the estimate ``C z_k``, driven by the sensor
    noises e (:mod:`gyroblock.estimation.models`): CasADi (a function of the orientation, for the
    design NLP) and numeric.
``noise_covariance(onboard, beta0, w0)``, ``noise_rms_rad_s(onboard)``, ``noise_variance_function()``
    Its stationary noise: ``C S C^T`` with ``S = Phi S Phi^T + Gamma W Gamma^T``
    (:mod:`gyroblock.estimation.noise`), numeric and as the design NLP's CasADi expression.
``bandwidth_hz(onboard)``
    The slowest decay rate of its error dynamics at rest, over 2 pi: the gyros' own for the
    classic readings (they follow the gyros' transient), ``-ln(rho(Phi)) / (2 pi h)`` of the
    discrete estimator otherwise (``-max Re(eig)`` of (4) in s^-1 for the continuous
    compensated algorithm).
``tuning``, ``label``
    The tuning (NaN for the untuned families) and a short label (``compensated+filter 20 Hz``).

The families (each class states its equations):

=====================  ====================================================  ========================
name                   estimate                                              tuning
=====================  ====================================================  ========================
``classic``            ``x = N_in^{-1} (-Q / H)``                            none
``classic-static``     the steady form of (1) solved with the measured beta  none
``compensated``        the paper's algorithm (2), a discrete scheme          none
``compensated+filter`` (2) then ``order`` first-order low-pass sections      ``cutoff_hz``
``kalman``             the extended Kalman filter of (1), w a random walk    ``q``, rad^2/s^3
=====================  ====================================================  ========================

The registry (:data:`ESTIMATORS`, name -> class, in the order of the comparison tables) is the
one place an estimator's name is spelled; everything else reads it (:func:`make_estimator`,
:func:`as_estimator`, :func:`as_estimators`; :data:`DEFAULT_TUNINGS` are the sweeps of
:func:`gyroblock.compare_estimators`, slow to fast).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, replace
from functools import cache
from types import MappingProxyType
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ..errors import InvalidParameterError
from ..model import check_output_axes, gyro_dynamics_function, linearized_F_t, param_vector, theta_rad, zero_order_vector
from ..params import GyroParams
from ..validation import choice, integer, positive_scalar
from .computer import Measurements, Onboard
from .discrete import sampled_onboard
from .filters import check_cutoff, lowpass
from .kalman import ekf_run
from .models import (
    METHOD_THETA,
    LinearModel,
    append_filter,
    classic_model,
    classic_static_model,
    compensated_model,
    filter_coefficient,
    kalman_noise_model,
    kalman_substeps,
)
from .noise import (
    KalmanSteadyState,
    kalman_dare_residual,
    kalman_design_noise,
    kalman_steady_state,
    lyapunov_variance_function,
    rms_of,
    stationary_covariance,
)
from .readings import classic_reading, static_reading

__all__ = [
    "DEFAULT_TUNINGS",
    "ESTIMATORS",
    "ESTIMATOR_NAMES",
    "TUNING_NAMES",
    "Classic",
    "ClassicStatic",
    "Compensated",
    "CompensatedFilter",
    "Estimator",
    "Kalman",
    "as_estimator",
    "as_estimators",
    "gyro_bandwidth_hz",
    "make_estimator",
]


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


def _slug(e: Estimator) -> str:
    """A CasADi-safe name of an estimator's structure (family and options)."""
    return re.sub(r"[^0-9A-Za-z]+", "_", "_".join([e.name, *(str(getattr(e, f.name)) for f in fields(e))]))


@cache
def _model_function(structure: Estimator) -> ca.Function:
    theta, p, h = ca.SX.sym("theta", 9), ca.SX.sym("p", len(zero_order_vector(None))), ca.SX.sym("h")
    beta0, w0, c = ca.SX.sym("beta0", 3), ca.SX.sym("w0", 3), ca.SX.sym("c")
    m = structure.casadi_model(theta, p, h, beta0, w0, c)
    return ca.Function(f"linear_{_slug(structure)}", [theta, p, h, beta0, w0, c], [m.Phi, m.Gamma, m.C],
                       ["theta", "p", "h", "beta0", "w0", "c"], ["Phi", "Gamma", "C"])


@cache
def _noise_variance_function(structure: Estimator) -> ca.Function:
    return lyapunov_variance_function(structure.model_function(), _slug(structure))


@dataclass(frozen=True)
class Estimator:
    """An onboard estimator (module docstring): the base of the five families.

    Class attributes of a family: ``name`` (its key in :data:`ESTIMATORS`), ``tuning_field``
    (the field its tuning sets, or None), ``tuning_name`` (the tuning's column name in the
    comparison tables), ``default_tunings``, ``sampled_only`` (it exists on a sampled computer
    only), ``discrete`` (its noise model is that of a sampled computer: it needs the rate) and
    ``integrates_inverse_problem`` (it solves (2) for x', so it needs M invertible).
    """

    name: ClassVar[str] = ""
    tuning_field: ClassVar[str | None] = None
    tuning_name: ClassVar[str | None] = None
    default_tunings: ClassVar[tuple[float, ...]] = ()
    sampled_only: ClassVar[bool] = False
    discrete: ClassVar[bool] = False
    integrates_inverse_problem: ClassVar[bool] = False

    @classmethod
    def tuned(cls, tuning: Any = None, **options: Any) -> Estimator:
        """An estimator of this family with ``tuning`` (None: the default; NaN or None for an untuned family)."""
        if cls.tuning_field is None:
            if tuning is not None and not (isinstance(tuning, float) and math.isnan(tuning)):
                raise InvalidParameterError(f"estimator {cls.name!r} has no tuning, got tuning={tuning!r}; expected None")
            return cls(**options)
        return cls(**options) if tuning is None else cls(**{cls.tuning_field: tuning}, **options)

    @property
    def tuning(self) -> float:
        """The tuning's value (NaN for an untuned family)."""
        return float("nan") if self.tuning_field is None else float(getattr(self, self.tuning_field))

    @property
    def tuning_label(self) -> str:
        """The tuning in words (empty for an untuned family)."""
        return ""

    @property
    def label(self) -> str:
        """The family and its tuning: ``compensated+filter 20 Hz``, ``kalman q=1e-06``."""
        t = self.tuning_label
        return f"{self.name} {t}" if t else self.name

    def estimate(self, data: Measurements, onboard: Onboard) -> np.ndarray:
        """The estimate x (n, 3), rad/s, at the rows of ``data``."""
        raise NotImplementedError

    def bandwidth_hz(self, onboard: Onboard) -> float:
        """The slowest decay rate of the error dynamics at rest, over 2 pi, Hz (module docstring)."""
        raise NotImplementedError

    # --- its onboard model, linearized

    @property
    def structure(self) -> Estimator:
        """What its CasADi model depends on: itself without a tuning that enters as a number (``c``)."""
        return self

    def model_constant(self, h: float) -> float:
        """The number ``c`` its CasADi model takes besides the block (the filter's coefficient; else 0)."""
        return 0.0

    def casadi_model(self, theta: Any, p: Any, h: Any, beta0: Any, w0: Any, c: Any) -> LinearModel:
        """(Phi, Gamma, C) as CasADi expressions of the angles theta (rad), the zero-order onboard vector
        p, h, the operating point and ``c``."""
        raise InvalidParameterError(f"estimator {self.name!r} has no linear model of fixed gain")

    def model_function(self) -> ca.Function:
        """CasADi ``(theta, p, h, beta0, w0, c) -> (Phi, Gamma, C)`` of :meth:`casadi_model` (cached)."""
        return _model_function(self.structure)

    def model_period(self, onboard: Onboard) -> float:
        """The h of its noise model: the computer's (a memoryless reading's holds at any rate: 1 when continuous)."""
        if self.discrete:
            return onboard.sample_period(f"the noise of estimator {self.name!r}")
        return onboard.h or 1.0

    def linear_model(self, onboard: Onboard, beta0: Any = None, w0: Any = None) -> LinearModel:
        """The numeric (Phi, Gamma, C) at (beta0, w0) (default rest) on ``onboard``."""
        if self.integrates_inverse_problem:
            check_output_axes(onboard.orientation)
        h = self.model_period(onboard)
        b0 = np.zeros(3) if beta0 is None else np.asarray(beta0, float)
        ww = np.zeros(3) if w0 is None else np.asarray(w0, float)
        out = self.model_function()(theta_rad(onboard.orientation), zero_order_vector(onboard.params), h, b0, ww,
                                    self.model_constant(h))
        return LinearModel(*(np.asarray(v.full()) for v in out))

    # --- its noise

    def noise_covariance(self, onboard: Onboard, beta0: Any = None, w0: Any = None) -> np.ndarray:
        """Stationary covariance (3, 3) of the estimate's noise at (beta0, w0), (rad/s)^2: ``C S C^T``."""
        return stationary_covariance(self.linear_model(onboard, beta0, w0), onboard.noise)

    def noise_rms_rad_s(self, onboard: Onboard, beta0: Any = None, w0: Any = None) -> float:
        """RMS over the axes of :meth:`noise_covariance`: ``sqrt(trace(C S C^T) / 3)``, rad/s."""
        return rms_of(self.noise_covariance(onboard, beta0, w0))

    def noise_variance_function(self) -> ca.Function:
        """The design NLP's ``(theta, e) -> v``, the mean noise variance per axis at rest, CasADi MX
        (:func:`gyroblock.estimation.noise.lyapunov_variance_function`; e: :meth:`design_parameters`)."""
        return _noise_variance_function(self.structure)

    def design_parameters(self, onboard: Onboard) -> np.ndarray:
        """e of :meth:`noise_variance_function` on ``onboard``: ``(p, h, c, s_beta^2, s_Q^2)``."""
        h = self.model_period(onboard)
        nz = onboard.noise
        return np.concatenate([zero_order_vector(onboard.params), [h, self.model_constant(h), nz.beta_total**2,
                                                                    nz.Q_total**2]])


@dataclass(frozen=True)
class Classic(Estimator):
    """The classic reading: each gyro's feedback moment at its static scale, resolved with the nominal axes.

    ``x = N_in^{-1} (-Q / H)`` (:func:`~gyroblock.estimation.readings.classic_reading`; N_in and H
    nominal). Linear in Q: its model is exact, ``z = m_k``, ``C = -N_in^{-1} diag(1/H)``.
    """

    name: ClassVar[str] = "classic"

    def estimate(self, data: Measurements, onboard: Onboard) -> np.ndarray:
        return classic_reading(onboard.orientation, onboard.params, data.Q)

    def casadi_model(self, theta: Any, p: Any, h: Any, beta0: Any, w0: Any, c: Any) -> LinearModel:
        return classic_model(theta, p)

    def bandwidth_hz(self, onboard: Onboard) -> float:
        return gyro_bandwidth_hz(onboard.params)


@dataclass(frozen=True)
class ClassicStatic(Estimator):
    """The classic reading corrected by the steady form of (1) with the measured beta.

    x solves ``H_i d^i_2(beta_i) . x + B_i (d^i_2 . x)(d^i_3 . x) = -Q_i`` (beta' = beta'' = w' = 0;
    :func:`~gyroblock.estimation.readings.static_reading`, Newton from the classic reading);
    linearized, ``dx = -g_x^{-1} (g_beta n + m)``.
    """

    name: ClassVar[str] = "classic-static"

    def estimate(self, data: Measurements, onboard: Onboard) -> np.ndarray:
        return static_reading(onboard.orientation, onboard.params, data.beta, data.Q)[0]

    def casadi_model(self, theta: Any, p: Any, h: Any, beta0: Any, w0: Any, c: Any) -> LinearModel:
        return classic_static_model(theta, p, beta0, w0)

    def bandwidth_hz(self, onboard: Onboard) -> float:
        return gyro_bandwidth_hz(onboard.params)


@dataclass(frozen=True)
class Compensated(Estimator):
    """The paper's algorithm (2) integrated on board.

    Sampled: the theta-scheme ``method`` (th = 1 backward Euler, 1/2 trapezoidal, 0 forward Euler)
    ``x_{k+1} = x_k + h [(1 - th) f_k + th f_{k+1}]`` of ``A_i d^i_1 . x' = -H_i d^i_2 . x -
    B_i (d^i_2 . x)(d^i_3 . x) - A_i beta_i'' - c_i beta_i' - Q_i``, fed with beta' and beta'' by
    backward differences of the sampled beta (:mod:`~gyroblock.estimation.discrete`); continuous:
    the exact x of the simulation.
    """

    method: str = "backward_euler"
    name: ClassVar[str] = "compensated"
    discrete: ClassVar[bool] = True
    integrates_inverse_problem: ClassVar[bool] = True

    def __post_init__(self) -> None:
        choice(self.method, "method", tuple(METHOD_THETA))

    def estimate(self, data: Measurements, onboard: Onboard) -> np.ndarray:
        if onboard.h is None:
            if data.x_exact is None:
                raise InvalidParameterError("continuous measurements need x_exact (the simulated continuous (2))")
            return np.array(data.x_exact, float, copy=True)
        x, _ = sampled_onboard(onboard.orientation, onboard.params, onboard.rate_hz, data.beta, data.Q,
                               method=self.method, dbeta0=data.dbeta0)
        return x

    def casadi_model(self, theta: Any, p: Any, h: Any, beta0: Any, w0: Any, c: Any) -> LinearModel:
        return compensated_model(theta, p, h, beta0, w0, self.method)

    def bandwidth_hz(self, onboard: Onboard) -> float:
        if onboard.h is None:
            ev = np.linalg.eigvals(linearized_F_t(onboard.orientation, onboard.params))
            return float(-np.max(ev.real) / (2.0 * math.pi))
        return _spectral_bandwidth(self.linear_model(onboard).Phi, onboard.h)


@dataclass(frozen=True)
class CompensatedFilter(Estimator):
    """(2) followed by ``order`` first-order low-pass sections of corner ``cutoff_hz`` (inf: none).

    Each section ``y_k = a y_{k-1} + (1 - a) u_k``, ``a = tau / (tau + h)``, ``tau = 1 / (2 pi
    cutoff_hz)`` (backward Euler of ``tau y' = u - y``; :mod:`~gyroblock.estimation.filters`),
    started on the first estimate. On the continuous computer h is the output grid's step.
    """

    cutoff_hz: float = 50.0
    order: int = 2
    method: str = "backward_euler"
    name: ClassVar[str] = "compensated+filter"
    tuning_field: ClassVar[str | None] = "cutoff_hz"
    tuning_name: ClassVar[str | None] = "cutoff_hz"
    default_tunings: ClassVar[tuple[float, ...]] = (5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0)
    discrete: ClassVar[bool] = True
    integrates_inverse_problem: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "cutoff_hz", check_cutoff(self.cutoff_hz, "cutoff_hz"))
        object.__setattr__(self, "order", integer(self.order, "order", minimum=1, maximum=8))
        choice(self.method, "method", tuple(METHOD_THETA))

    @property
    def tuning_label(self) -> str:
        return f"{self.cutoff_hz:g} Hz"

    @property
    def unfiltered(self) -> Compensated:
        """The compensated estimator it filters."""
        return Compensated(self.method)

    def estimate(self, data: Measurements, onboard: Onboard) -> np.ndarray:
        x = self.unfiltered.estimate(data, onboard)
        return lowpass(x, data.grid_step if onboard.h is None else onboard.h, self.cutoff_hz, self.order)

    @property
    def structure(self) -> Estimator:
        return replace(self, cutoff_hz=math.inf)

    def model_constant(self, h: float) -> float:
        return filter_coefficient(self.cutoff_hz, h)

    def casadi_model(self, theta: Any, p: Any, h: Any, beta0: Any, w0: Any, c: Any) -> LinearModel:
        return append_filter(self.unfiltered.casadi_model(theta, p, h, beta0, w0, c), c, self.order)

    def bandwidth_hz(self, onboard: Onboard) -> float:
        return float(min(self.unfiltered.bandwidth_hz(onboard), self.cutoff_hz))


@dataclass(frozen=True)
class Kalman(Estimator):
    """The extended Kalman filter of the gyros (1) with w a random walk of spectral density ``q`` (rad^2/s^3).

    State ``xi = (beta, beta', w)``; ``beta'' = (-c beta' - Q - H d_2 . w - B (d_2 . w)(d_3 . w)) / A
    - n_1 . w'`` with the measured Q held over each sample, ``w' = white noise of density q``;
    measurement ``beta_m = beta + n``, R = s_beta^2 I (:mod:`~gyroblock.estimation.kalman`). Its
    noise model is the steady filter: ``dxi_{k+1} = (I - K H)(Phi dxi_k + Gamma_Q m_k) + K
    n_{k+1}`` with K from the discrete Riccati equation (:func:`~gyroblock.estimation.noise.kalman_steady_state`).
    """

    q: float = 1e-6
    name: ClassVar[str] = "kalman"
    tuning_field: ClassVar[str | None] = "q"
    tuning_name: ClassVar[str | None] = "q_rad2_s3"
    default_tunings: ClassVar[tuple[float, ...]] = (1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2, 1.0)
    sampled_only: ClassVar[bool] = True
    discrete: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", positive_scalar(self.q, "q"))

    @property
    def tuning_label(self) -> str:
        return f"q={self.q:.0e}"

    def estimate(self, data: Measurements, onboard: Onboard) -> np.ndarray:
        onboard.sample_period(f"estimator {self.name!r} (a sampled-data filter)")
        w, _ = ekf_run(onboard, self.q, data.beta, data.Q, data.dbeta0)
        return w

    def steady_state(self, onboard: Onboard, beta0: Any = None, w0: Any = None) -> KalmanSteadyState:
        """The steady filter at (beta0, w0) (default rest): scipy's discrete ARE."""
        return kalman_steady_state(onboard, self.q, beta0, w0)

    def rate_rms_rad_s(self, onboard: Onboard) -> float:
        """The steady filter's own RMS rate error per axis at rest (its filtered covariance), rad/s."""
        return self.steady_state(onboard).rate_rms_rad_s

    def linear_model(self, onboard: Onboard, beta0: Any = None, w0: Any = None) -> LinearModel:
        ks = self.steady_state(onboard, beta0, w0)
        return kalman_noise_model(ks.Phi, ks.Gamma_Q, ks.K)

    def bandwidth_hz(self, onboard: Onboard) -> float:
        h = onboard.sample_period(f"estimator {self.name!r} (a sampled-data filter)")
        return _spectral_bandwidth(self.steady_state(onboard).closed_loop, h)

    def noise_variance_function(self) -> ca.Function:
        raise InvalidParameterError("the Kalman filter's gain depends on the orientation through its Riccati "
                                    "equation: its design takes riccati_function (design_kalman)")

    def substeps(self, onboard: Onboard) -> int:
        """RK4 substeps a sample of the filter's model on ``onboard``."""
        h = onboard.sample_period(f"estimator {self.name!r} (a sampled-data filter)")
        return kalman_substeps(h, max(g.c / g.A for g in onboard.params))

    def design_parameters(self, onboard: Onboard) -> np.ndarray:
        """e of :meth:`riccati_function` on ``onboard``: ``(p, h, q, r2, s_Q^2)`` (r2: R's scale)."""
        h = onboard.sample_period(f"estimator {self.name!r} (a sampled-data filter)")
        r2, sq2 = kalman_design_noise(onboard.noise)
        return np.concatenate([zero_order_vector(onboard.params), [h, self.q, r2, sq2]])

    @staticmethod
    @cache
    def riccati_function(n_sub: int) -> ca.Function:
        """CasADi ``(theta (9), P (9x9), e) -> (residual (9x9), v)`` of the steady filter at rest.

        ``residual = Phi P Phi^T + Qd - Phi P H^T (H P H^T + R)^{-1} H P Phi^T - P``
        (:func:`~gyroblock.estimation.noise.kalman_dare_residual`; zero at the steady predicted
        covariance) and ``v = trace of the w block of P_filt / 3``, ``P_filt = P - P H^T (H P H^T +
        R)^{-1} H P``: the filter's rate error variance per axis. e: :meth:`design_parameters`
        (its q an input, so one function serves every tuning).
        """
        nob = len(zero_order_vector(None))
        theta, P, e = ca.SX.sym("theta", 9), ca.SX.sym("P", 9, 9), ca.SX.sym("e", nob + 4)
        p, h, q, r2, sq2 = e[:nob], e[nob], e[nob + 1], e[nob + 2], e[nob + 3]
        res = kalman_dare_residual(theta, p, h, q, r2, sq2, P, n_sub)
        Hm = ca.horzcat(ca.DM.eye(3), ca.DM.zeros(3, 6))
        S = ca.mtimes([Hm, P, Hm.T]) + r2 * ca.DM.eye(3)
        PH = ca.mtimes(P, Hm.T)
        Pf = P - ca.mtimes(PH, ca.solve(S, PH.T))
        v = ca.trace(Pf[6:9, 6:9]) / 3.0
        return ca.Function(f"kalman_riccati_{n_sub}", [theta, P, e], [res, v], ["theta", "P", "e"], ["residual", "v"])


# --------------------------------------------------------------------------------------------
# the registry: the one place the names are spelled

#: the estimator families by name, in the order of the comparison tables
ESTIMATORS: Mapping[str, type[Estimator]] = MappingProxyType(
    {c.name: c for c in (Classic, ClassicStatic, Compensated, CompensatedFilter, Kalman)})
#: their names
ESTIMATOR_NAMES = tuple(ESTIMATORS)
#: what the tuning of each family is (None: no tuning)
TUNING_NAMES = MappingProxyType({n: c.tuning_name for n, c in ESTIMATORS.items()})
#: the default sweeps of the tuned families, slow to fast: cutoffs (Hz) and q (rad^2/s^3)
DEFAULT_TUNINGS = MappingProxyType({n: c.default_tunings for n, c in ESTIMATORS.items() if c.tuning_field})


def make_estimator(name: str, tuning: Any = None, **options: Any) -> Estimator:
    """An estimator of family ``name`` (:data:`ESTIMATOR_NAMES`) with its tuning.

    Parameters
    ----------
    name : str
    tuning : float, optional
        ``cutoff_hz`` of the filter (default 50 Hz), ``q`` of the Kalman filter (default 1e-6);
        must be None (or NaN) for the untuned families.
    **options
        ``method`` of the compensated families, ``order`` of the filter.

    Raises
    ------
    InvalidParameterError
        An unknown name, a tuning for an untuned family, or a bad tuning.
    """
    return ESTIMATORS[choice(name, "estimator", ESTIMATOR_NAMES)].tuned(tuning, **options)


def as_estimator(estimator: Any = None, tuning: Any = None) -> Estimator:
    """One estimator: an :class:`Estimator` as given, a registered name with ``tuning``, or None (the
    paper's algorithm (2), :class:`Compensated`)."""
    if isinstance(estimator, Estimator):
        if tuning is not None:
            raise InvalidParameterError(f"an Estimator object carries its tuning: got tuning={tuning!r} with {estimator!r}")
        return estimator
    if estimator is None:
        return Compensated.tuned(tuning)
    if isinstance(estimator, str):
        return make_estimator(estimator, tuning)
    raise InvalidParameterError(f"estimator must be a name in {ESTIMATOR_NAMES} or an Estimator object, got {estimator!r}")


def _tuning_map(tunings: Any) -> dict[str, tuple[Any, ...]]:
    if tunings is not None and not isinstance(tunings, Mapping):
        raise InvalidParameterError(f"tunings must be None or a mapping estimator name -> tunings, got {tunings!r}")
    tmap: dict[str, tuple[Any, ...]] = dict(DEFAULT_TUNINGS)
    for k, v in (tunings or {}).items():
        choice(k, "tunings key", tuple(DEFAULT_TUNINGS))
        vals = [v] if np.ndim(v) == 0 else list(v)
        if not vals:
            raise InvalidParameterError(f"tunings[{k!r}] must hold at least one tuning, got {v!r}")
        for t in vals:  # validated even when the family is not compared
            make_estimator(k, t)
        tmap[k] = tuple(vals)
    return tmap


def as_estimators(estimators: Any, tunings: Any, sampled: bool) -> list[Estimator]:
    """The list of estimators of :func:`gyroblock.compare_estimators`.

    ``estimators``: None (every family; the sampled-only ones for a sampled computer only), or a
    sequence of names and :class:`Estimator` instances. ``tunings``: None (the tuned families swept
    over :data:`DEFAULT_TUNINGS`), or a mapping name -> sequence of tunings (families not in it keep
    their defaults).
    """
    tmap = _tuning_map(tunings)
    if estimators is None:
        names: Sequence[Any] = [n for n, c in ESTIMATORS.items() if sampled or not c.sampled_only]
    elif isinstance(estimators, (str, bytes)) or not isinstance(estimators, Sequence):
        raise InvalidParameterError(f"estimators must be None or a sequence of estimator names or objects, got {estimators!r}")
    else:
        names = list(estimators)
        if not names:
            raise InvalidParameterError("estimators must not be empty (None = every family)")
    out: list[Estimator] = []
    for e in names:
        if isinstance(e, str):
            cls = ESTIMATORS[choice(e, "estimator", ESTIMATOR_NAMES)]
            out += [cls.tuned(t) for t in tmap[e]] if cls.tuning_field else [cls()]
        elif isinstance(e, Estimator):
            out.append(e)
        else:
            raise InvalidParameterError(f"estimators must hold names in {ESTIMATOR_NAMES} or Estimator objects, got {e!r}")
    return out
