"""The onboard estimators of the angular velocity: one concept, six families, one registry.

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
``kalman``             the extended Kalman filter of (1), w a random walk,   ``q``, rad^2/s^3
                       the measured Q a (noisy) input
``kalman-regulated``   the Kalman filter of (1) with its regulator: beta     ``q``, rad^2/s^3
                       and Q both measurements (the block as it is); its
                       static combination the filter's or the least-squares
                       one (``static``)
=====================  ====================================================  ========================

The base class and what the families share are in :mod:`gyroblock.estimation.base`.

The registry (:data:`ESTIMATORS`, name -> class, in the order of the comparison tables) is the
one place an estimator's name is spelled; everything else reads it (:func:`make_estimator`,
:func:`as_estimator`, :func:`as_estimators`; :data:`DEFAULT_TUNINGS` are the sweeps of
:func:`gyroblock.compare_estimators`, slow to fast).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import cache
from types import MappingProxyType
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ..errors import InvalidParameterError
from ..model import linearized_F_t, zero_order_vector
from ..validation import choice, integer, positive_scalar
from .base import Estimator, gyro_bandwidth_hz, spectral_bandwidth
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
from .noise import KalmanSteadyState, kalman_dare_residual, kalman_design_noise, kalman_steady_state
from .readings import classic_reading, static_reading
from .regulated_kalman import (
    RegulatedSteadyState,
    classic_gain,
    corrected_noise_model,
    least_squares_correction,
    regulated_run,
    regulated_steady_state,
)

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
    "RegulatedKalman",
    "as_estimator",
    "as_estimators",
    "gyro_bandwidth_hz",
    "make_estimator",
]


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
        return spectral_bandwidth(self.linear_model(onboard).Phi, onboard.h)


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
    tuning_bounds: ClassVar[tuple[float, float]] = (1.0, math.inf)  # above: the computer's Nyquist frequency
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
    tuning_bounds: ClassVar[tuple[float, float]] = (1e-12, 1e2)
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
        return spectral_bandwidth(self.steady_state(onboard).closed_loop, h)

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


@dataclass(frozen=True)
class RegulatedKalman(Estimator):
    """The Kalman filter of the block as it is: the regulator in the state model, beta and Q measured.

    State ``X = (z, w)``: the gyros' states of (1) (beta, beta' and the regulators' own states) and w,
    a random walk of spectral density ``q`` (rad^2/s^3); the nominal regulator makes Q a function of
    the state, ``Q = kappa (q0 beta + q1 beta' + r . xi)`` (the paper's gyro: ``Q = kappa beta``), so
    ``y = (beta_m, Q_m) = H X + (n, m)``, ``R = diag(s_beta^2 I, s_Q^2 I)``
    (:mod:`~gyroblock.estimation.regulated_kalman`). ``gain``: "extended" (the EKF of the nonlinear
    block) or "steady" (the steady gain of the linearized block at rest, nonlinear propagation).
    ``static``: "filter" (the estimate is the filter's w) or "least-squares" (``w + C nu``, nu the
    innovation: the filter's static combination of the readings replaced by the least-squares rate of
    the static readings, :func:`~gyroblock.estimation.regulated_kalman.least_squares_correction`; what
    a block of more than three gyros needs to reach its floor).
    Its noise model is the steady filter: ``dX_{k+1} = (I - K H) Phi dX_k + K e_{k+1}``, e = (n, m)
    (:func:`~gyroblock.estimation.regulated_kalman.corrected_noise_model`).
    """

    q: float = 1e-7
    gain: str = "extended"
    static: str = "filter"
    name: ClassVar[str] = "kalman-regulated"
    tuning_field: ClassVar[str | None] = "q"
    tuning_name: ClassVar[str | None] = "q_rad2_s3"
    default_tunings: ClassVar[tuple[float, ...]] = (1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-2)
    tuning_bounds: ClassVar[tuple[float, float]] = (1e-12, 1e2)
    sampled_only: ClassVar[bool] = True
    discrete: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", positive_scalar(self.q, "q"))
        choice(self.gain, "gain", ("extended", "steady"))
        choice(self.static, "static", ("filter", "least-squares"))

    @property
    def tuning_label(self) -> str:
        # as the Kalman filter's (q=1e-06), with the digits a continuous tuning has (q=3.45e-07)
        mantissa, exponent = f"{self.q:.2e}".split("e")
        return f"q={mantissa.rstrip('0').rstrip('.')}e{exponent}"

    @property
    def label(self) -> str:
        """The family and its tuning, and ``least-squares`` when its static combination is corrected."""
        base = super().label
        return base if self.static == "filter" else f"{base} least-squares"

    @property
    def least_squares(self) -> bool:
        """Its static combination is the least-squares one (``static="least-squares"``)."""
        return self.static == "least-squares"

    def estimate(self, data: Measurements, onboard: Onboard) -> np.ndarray:
        return regulated_run(onboard, self.q, data.beta, data.Q, extended=self.gain == "extended",
                             dbeta0=data.dbeta0, least_squares=self.least_squares)

    def steady_state(self, onboard: Onboard, beta0: Any = None, w0: Any = None) -> RegulatedSteadyState:
        """The steady filter at (beta0, w0) (default rest): scipy's discrete ARE."""
        return regulated_steady_state(onboard, self.q, beta0, w0)

    def linear_model(self, onboard: Onboard, beta0: Any = None, w0: Any = None) -> LinearModel:
        ks = self.steady_state(onboard, beta0, w0)
        C = least_squares_correction(self.steady_state(onboard), classic_gain(onboard)) if self.least_squares else None
        return LinearModel(*corrected_noise_model(ks, C))

    def bandwidth_hz(self, onboard: Onboard) -> float:
        h = onboard.sample_period(f"estimator {self.name!r} (a sampled-data filter)")
        return spectral_bandwidth(self.steady_state(onboard).closed_loop, h)

    def noise_variance_function(self) -> ca.Function:
        raise InvalidParameterError(f"estimator {self.name!r}: its gain depends on the orientation through its "
                                    "Riccati equation; it has no Lyapunov design function")


# --------------------------------------------------------------------------------------------
# the registry: the one place the names are spelled

#: the estimator families by name, in the order of the comparison tables
ESTIMATORS: Mapping[str, type[Estimator]] = MappingProxyType(
    {c.name: c for c in (Classic, ClassicStatic, Compensated, CompensatedFilter, Kalman, RegulatedKalman)})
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
