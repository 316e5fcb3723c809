"""The base of the onboard estimators: the :class:`Estimator` interface and what every family shares.

The concept, the families and the registry are described in :mod:`gyroblock.estimation.estimators`
(which re-exports everything here); this module holds the base class (``estimate``,
``casadi_model``, ``linear_model``, ``noise_covariance``, ``bandwidth_hz``, ``tuning``), the
gyros' own bandwidth and the cached CasADi functions of a family's linear model and noise.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, fields
from functools import cache
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ..errors import InvalidParameterError
from ..model import check_output_axes, gyro_dynamics_function, param_vector, theta_rad, zero_order_vector
from ..params import GyroParams
from .computer import Measurements, Onboard
from .models import LinearModel
from .noise import lyapunov_variance_function, rms_of, stationary_covariance

__all__ = ["Estimator", "gyro_bandwidth_hz", "spectral_bandwidth"]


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


def spectral_bandwidth(Phi: np.ndarray, h: float) -> float:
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
    comparison tables), ``default_tunings``, ``tuning_bounds`` (the range a continuous tuning
    searches, slow to fast; NaN when untuned), ``sampled_only`` (it exists on a sampled computer
    only), ``discrete`` (its noise model is that of a sampled computer: it needs the rate) and
    ``integrates_inverse_problem`` (it solves (2) for x', so it needs M invertible).
    """

    name: ClassVar[str] = ""
    tuning_field: ClassVar[str | None] = None
    tuning_name: ClassVar[str | None] = None
    default_tunings: ClassVar[tuple[float, ...]] = ()
    tuning_bounds: ClassVar[tuple[float, float]] = (math.nan, math.nan)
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
