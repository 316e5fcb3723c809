"""The onboard computer of a block of n gyros, and what each estimator computes on it.

:class:`OnboardN` is the n-gyro counterpart of :class:`gyroblock.estimation.Onboard`: the nominal
block the computer believes in (n gyros, their mounting and parameters), its sampling rate
(``h = 1 / rate_hz``), the sensor noise of each gyro's samples, and how it combines the n equations
(2) into three (:class:`~gyroblock.redundancy.model.InverseOptions`). It runs the estimator objects of
:mod:`gyroblock.estimation.estimators` (the same classes, tunings and registry; no name is spelled
here) on the n gyros' :class:`~gyroblock.estimation.Measurements` (beta, Q: (k, n)):

classic (:class:`~gyroblock.estimation.Classic`)
    ``x = G (-Q / A)``, G = (L Hs)^{-1} L of :func:`gyroblock.redundancy.floor.estimate_gain`: the
    weighted least-squares rate of the n steady readings ``H_i n^i_2 . x = -Q_i`` (n = 3:
    ``N_in^{-1} (-Q / H)``).
compensated (:class:`~gyroblock.estimation.Compensated`) and its filter (:class:`~gyroblock.estimation.CompensatedFilter`)
    The sampled (2) of n gyros (:mod:`gyroblock.redundancy.compensated_n`), then the low-pass
    sections of :func:`gyroblock.estimation.filters.lowpass`.
kalman-regulated (:class:`~gyroblock.estimation.RegulatedKalman`)
    The filter of :mod:`gyroblock.estimation.regulated_kalman` built on the n gyros' equations (1)
    (:func:`gyroblock.redundancy.gyros.gyro_dynamics_n_function`): state (z, w) with nz = 2n + sum l_i,
    the 2n measurements (beta_m, Q_m), R = diag(s_beta^2 I_n, s_Q^2 I_n); its gain extended or steady.
    With more than three gyros a real block's readings are inconsistent (misalignment, scale errors) and
    the filter's own static combination of them is not the least-squares one (its error grows with q:
    0.13 % at q = 3e-10, 0.64 % at 1e-7 on a four-gyro floor design whose least-squares floor is 0.106 %);
    ``static="least-squares"`` (:func:`~gyroblock.estimation.regulated_kalman.least_squares_correction`)
    makes it the least-squares one at every q (0.10 %) with the filter's transient.

Each family's noise model is a :class:`~gyroblock.estimation.models.LinearModel` driven by e = (n (n),
m (n)), whose stationary covariance ``C S C^T`` (``S = Phi S Phi^T + Gamma W Gamma^T``, W =
diag(s_beta^2 I_n, s_Q^2 I_n)) is :meth:`OnboardN.noise_covariance`; :meth:`OnboardN.bandwidth_hz` is
``-ln rho(Phi) / (2 pi h)`` (the gyros' own slowest decay for the classic reading). For n = 3 every
one of them is the three-gyro estimator's (to rounding).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from types import MappingProxyType
from typing import Any

import casadi as ca
import numpy as np

from ..block import Block, UnsupportedBlockError
from ..error_budget import ErrorBudget, SensorNoise, as_budget, as_noise, check_rate
from ..errors import InvalidParameterError
from ..estimation import Classic, Compensated, CompensatedFilter, Estimator, Measurements, RegulatedKalman
from ..estimation.base import spectral_bandwidth
from ..estimation.filters import lowpass
from ..estimation.models import LinearModel, append_filter, filter_coefficient, kalman_substeps
from ..estimation.noise import dlyap, rms_of
from ..estimation.regulated_kalman import (
    RegulatedSteadyState,
    corrected_noise_model,
    filter_run,
    least_squares_correction,
    operating_state,
    regulated_noise,
    steady_filter_of,
)
from ..params import GyroParams
from .compensated_n import compensated_n_model_function, compensated_n_run
from .floor import estimate_gain
from .gyros import gyro_dynamics_n_function, gyro_param_vector_n
from .model import InverseOptions, as_inverse_options, block_theta, n_gyro_param_vector, require_designed

__all__ = ["FAMILIES_N", "FamilyN", "MountingN", "OnboardN", "classic_gain_n", "correction_n", "family_n", "gyro_bandwidth_n_hz",
           "steady_filter_n"]


@dataclass(frozen=True, eq=False)
class MountingN:
    """The mounting of n gyros in the arrays of :class:`~gyroblock.orientation.BlockOrientation`: ``angles_deg``
    (n, 3) deg (Euler angles (12)), ``dcms`` (n, 3, 3), ``output_axes`` and ``input_axes`` (n, 3) (rows)."""

    angles_deg: np.ndarray
    dcms: np.ndarray
    output_axes: np.ndarray
    input_axes: np.ndarray


@dataclass(frozen=True)
class OnboardN:
    """The onboard computer of a block of n gyros (module docstring).

    Attributes
    ----------
    block : Block
        The nominal block: n gyros, every angle given.
    rate_hz : float
        Sampling and computing rate, Hz (the n-gyro estimators run on a sampled computer).
    noise : SensorNoise
        The noise of each sample of each gyro's beta and Q.
    inverse : InverseOptions
        How (2) and the static readings combine the n gyros (default: the least-squares rate, W = I).

    Equal (and of one hash) when its block is the same object with the same rate, noise and options: the
    steady filters of a run's computer are computed once per process (:func:`steady_filter_n`).
    """

    block: Block
    rate_hz: float
    noise: SensorNoise = field(default_factory=SensorNoise)
    inverse: InverseOptions = field(default_factory=InverseOptions)

    def __post_init__(self) -> None:
        object.__setattr__(self, "block", require_designed(self.block, "the n-gyro onboard computer"))
        rate = check_rate(self.rate_hz, name="budget.rate_hz")
        if rate is None:
            raise InvalidParameterError("budget.rate_hz is None: the onboard computer of a block of n gyros is a "
                                        "sampled one; expected a budget with rate_hz > 0 (e.g. ErrorBudget.reference())")
        object.__setattr__(self, "rate_hz", rate)
        nz = as_noise(self.noise)
        object.__setattr__(self, "noise", SensorNoise() if nz is None else nz)
        object.__setattr__(self, "inverse", as_inverse_options(self.inverse))
        self.inverse.weights(self.block.n)  # one weight per gyro, or a named error now

    @classmethod
    def of(cls, block: Block, budget: ErrorBudget | None = None, inverse: InverseOptions | None = None) -> OnboardN:
        """The computer of ``budget`` (its rate and noise; default the reference budget) on ``block``."""
        b = ErrorBudget.reference() if budget is None else as_budget(budget)
        return cls(block, b.rate_hz, b.noise, InverseOptions() if inverse is None else inverse)

    @property
    def n(self) -> int:
        """The number of gyros."""
        return self.block.n

    @property
    def h(self) -> float:
        """The sample period 1 / rate_hz, s."""
        return 1.0 / self.rate_hz

    @property
    def params(self) -> tuple[GyroParams, ...]:
        """The nominal gyros."""
        return self.block.params

    @property
    def orientation(self) -> MountingN:
        """The nominal mounting, as a :class:`~gyroblock.orientation.BlockOrientation` gives it for three gyros."""
        b = self.block
        return MountingN(b.euler_deg, b.dcms, b.output_axes, b.input_axes)

    def sample_period(self, what: str) -> float:
        """h, s (the n-gyro computer is always sampled; ``what`` as :meth:`gyroblock.estimation.Onboard.sample_period`)."""
        return self.h

    @property
    def theta(self) -> np.ndarray:
        """(3n,) rad: the nominal gyros' Euler angles."""
        return block_theta(self.block)

    def family(self, estimator: Estimator) -> FamilyN:
        """What ``estimator``'s family computes on n gyros (:func:`family_n`)."""
        return family_n(estimator, self.n)

    def estimate(self, estimator: Estimator, data: Measurements) -> np.ndarray:
        """``estimator``'s estimate x (k, 3), rad/s, from the n gyros' samples ``data`` (beta, Q: (k, n))."""
        if data.beta.shape[1:] != (self.n,) or data.Q.shape[1:] != (self.n,):
            raise InvalidParameterError(f"data must hold the samples of the block's {self.n} gyros (beta and Q of "
                                        f"shape (k, {self.n})), got {data.beta.shape} and {data.Q.shape}")
        return self.family(estimator).estimate(estimator, data, self)

    def linear_model(self, estimator: Estimator, beta0: Any = None, w0: Any = None) -> LinearModel:
        """``estimator``'s noise model at (beta0 (n,), w0 (3,)) (default rest), e = (n (n), m (n))."""
        b0 = np.zeros(self.n) if beta0 is None else np.asarray(beta0, float)
        ww = np.zeros(3) if w0 is None else np.asarray(w0, float)
        return self.family(estimator).linear_model(estimator, self, b0, ww)

    def noise_covariance(self, estimator: Estimator, beta0: Any = None, w0: Any = None) -> np.ndarray:
        """Stationary covariance (3, 3) of the estimate's noise, (rad/s)^2: ``C S C^T`` (module docstring)."""
        m = self.linear_model(estimator, beta0, w0)
        W = np.diag([self.noise.beta_total**2] * self.n + [self.noise.Q_total**2] * self.n)
        S = dlyap(m.Phi, m.Gamma @ W @ m.Gamma.T)
        V = m.C @ S @ m.C.T
        return 0.5 * (V + V.T)

    def noise_rms_rad_s(self, estimator: Estimator, beta0: Any = None, w0: Any = None) -> float:
        """``sqrt(trace(C S C^T) / 3)``, rad/s."""
        return rms_of(self.noise_covariance(estimator, beta0, w0))

    def bandwidth_hz(self, estimator: Estimator) -> float:
        """The slowest decay rate of the error dynamics at rest, over 2 pi, Hz (module docstring)."""
        return self.family(estimator).bandwidth(estimator, self)


@dataclass(frozen=True)
class FamilyN:
    """What an estimator family computes on an n-gyro computer: its estimate, noise model and bandwidth."""

    estimate: Callable[[Any, Measurements, OnboardN], np.ndarray]
    linear_model: Callable[[Any, OnboardN, np.ndarray, np.ndarray], LinearModel]
    bandwidth: Callable[[Any, OnboardN], float]


# --------------------------------------------------------------------------------------------
# the classic reading: least squares over the n gyros


def gyro_bandwidth_n_hz(block: Block) -> float:
    """The slowest decay rate of the n gyros' linearized (1) at rest, over 2 pi (Hz)."""
    p, orders = gyro_param_vector_n(block)
    f = gyro_dynamics_n_function(orders)
    z = ca.SX.sym("z", f.size1_in(2))
    J = ca.Function("J", [z], [ca.jacobian(f(block_theta(block), p, z, np.zeros(3), np.zeros(3))[0], z)])
    ev = np.linalg.eigvals(np.asarray(J(np.zeros(z.numel())).full()))
    return float(-np.max(ev.real) / (2.0 * math.pi))


def classic_gain_n(ob: OnboardN) -> np.ndarray:
    """(3, n): x = this times Q (``-G diag(1 / A)``)."""
    A = np.array([g.A for g in ob.block.params])
    return -estimate_gain(ob.block, ob.inverse) / A[None, :]


def _classic_estimate(e: Classic, data: Measurements, ob: OnboardN) -> np.ndarray:
    return np.asarray(data.Q, float) @ classic_gain_n(ob).T


def _classic_model(e: Classic, ob: OnboardN, beta0: np.ndarray, w0: np.ndarray) -> LinearModel:
    n = ob.n
    return LinearModel(np.zeros((n, n)), np.hstack([np.zeros((n, n)), np.eye(n)]), classic_gain_n(ob))


# --------------------------------------------------------------------------------------------
# the compensated algorithm (2) and its filter


def _compensated_estimate(e: Compensated, data: Measurements, ob: OnboardN) -> np.ndarray:
    x, _ = compensated_n_run(ob.theta, n_gyro_param_vector(ob.block), ob.inverse.weights(ob.n), ob.h, data.beta,
                             data.Q, method=e.method, combination=ob.inverse.combination, dbeta0=data.dbeta0)
    return x


def _compensated_model(e: Compensated, ob: OnboardN, beta0: np.ndarray, w0: np.ndarray) -> LinearModel:
    f = compensated_n_model_function(ob.n, e.method, ob.inverse.combination)
    out = f(ob.theta, n_gyro_param_vector(ob.block), ob.inverse.weights(ob.n), ob.h, beta0, w0)
    return LinearModel(*(np.asarray(v.full()) for v in out))


def _filter_estimate(e: CompensatedFilter, data: Measurements, ob: OnboardN) -> np.ndarray:
    return lowpass(_compensated_estimate(e.unfiltered, data, ob), ob.h, e.cutoff_hz, e.order)


def _filter_model(e: CompensatedFilter, ob: OnboardN, beta0: np.ndarray, w0: np.ndarray) -> LinearModel:
    m = _compensated_model(e.unfiltered, ob, beta0, w0)
    f = append_filter(LinearModel(ca.DM(m.Phi), ca.DM(m.Gamma), ca.DM(m.C)),
                      filter_coefficient(e.cutoff_hz, ob.h), e.order)
    return LinearModel(*(np.asarray(ca.DM(v).full()) for v in (f.Phi, f.Gamma, f.C)))


# --------------------------------------------------------------------------------------------
# the Kalman filter of the regulated block


@lru_cache(maxsize=64)
def steady_filter_n(ob: OnboardN, q: float, beta0: tuple[float, ...] | None = None,
               w0: tuple[float, float, float] | None = None) -> RegulatedSteadyState:
    """The regulated filter's steady state on the n-gyro computer at (beta0, w0) (default rest), cached."""
    p, orders = gyro_param_vector_n(ob.block)
    n_sub = kalman_substeps(ob.h, max(g.c / g.A for g in ob.block.params))
    X0 = operating_state(p, orders, beta0, w0)
    return steady_filter_of(ob.theta, p, orders, ob.h, n_sub, regulated_noise(ob), q, X0, gyro_dynamics_n_function)


def correction_n(e: RegulatedKalman, ob: OnboardN) -> np.ndarray | None:
    """The filter's least-squares correction (the static combination of the classic reading of n gyros), or None."""
    return least_squares_correction(steady_filter_n(ob, e.q), classic_gain_n(ob)) if e.least_squares else None


def _regulated_estimate(e: RegulatedKalman, data: Measurements, ob: OnboardN) -> np.ndarray:
    p, orders = gyro_param_vector_n(ob.block)
    return filter_run(steady_filter_n(ob, e.q), ob.theta, p, orders, ob.h, data.beta, data.Q,
                      extended=e.gain == "extended", dbeta0=data.dbeta0, dynamics=gyro_dynamics_n_function,
                      correction=correction_n(e, ob))


def _regulated_model(e: RegulatedKalman, ob: OnboardN, beta0: np.ndarray, w0: np.ndarray) -> LinearModel:
    ks = steady_filter_n(ob, e.q, tuple(map(float, beta0)), tuple(map(float, w0)))
    return LinearModel(*corrected_noise_model(ks, correction_n(e, ob)))


def _discrete_bandwidth(e: Estimator, ob: OnboardN) -> float:
    return spectral_bandwidth(ob.linear_model(e).Phi, ob.h)


def family_n(estimator: Any, n: int) -> FamilyN:
    """What ``estimator``'s family computes on a computer of n gyros (:data:`FAMILIES_N`), or a named refusal.

    Raises
    ------
    UnsupportedBlockError
        A family the n-gyro computer does not run (or not an :class:`~gyroblock.estimation.Estimator`).
    """
    fam = FAMILIES_N.get(type(estimator))
    if fam is None:
        names = ", ".join(repr(c.name) for c in FAMILIES_N)
        what = estimator.label if isinstance(estimator, Estimator) else estimator
        raise UnsupportedBlockError(f"estimator {what!r} does not run on a block of {n} gyros; expected one of the "
                                    f"families {names}")
    return fam


#: the families an n-gyro computer runs, by their class (their names are the registry's)
FAMILIES_N: Mapping[type[Estimator], FamilyN] = MappingProxyType({
    Classic: FamilyN(_classic_estimate, _classic_model, lambda e, ob: gyro_bandwidth_n_hz(ob.block)),
    Compensated: FamilyN(_compensated_estimate, _compensated_model, _discrete_bandwidth),
    CompensatedFilter: FamilyN(_filter_estimate, _filter_model,
                               lambda e, ob: float(min(_discrete_bandwidth(e.unfiltered, ob), e.cutoff_hz))),
    RegulatedKalman: FamilyN(_regulated_estimate, _regulated_model, _discrete_bandwidth),
})
