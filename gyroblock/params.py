"""Gyro parameters and criterion weights, as frozen validated dataclasses.

Units follow the paper's Section 3, where everything is normalized to the angular momentum H:
H = 1, A = B = 1e-3 s, c = 0.144, kappa = 10 (so that h = H/A = 1000 1/s and tau = h t).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, replace
from typing import Any
from collections.abc import Sequence

import numpy as np

from .validation import finite_array, finite_scalar, positive_scalar
from .errors import InvalidParameterError, ShapeError

__all__ = ["A3_MIN", "GyroParams", "PAPER_GYRO", "RATE_LIMIT", "WEIGHT_MAX", "Weights", "as_gyro_triple", "as_weights",
           "criterion_weights"]

#: Largest rate of a gyro's model, 1/s: each of H/A, |B|/A, c/A and kappa/A. Equation (1) divided
#: by A has these rates as coefficients; the simulation multiplies them by each other (the
#: Jacobian of the block, the gyro's characteristic polynomial s^2 + (c/A) s + kappa/A and its
#: discriminant, the norms LAPACK forms when it finds eigenvalues) and by the states. Below
#: sqrt(float max) = 1.3e154 such products stay finite; 1e150 keeps four orders of magnitude for
#: the order-one factors. (The paper's gyro: H/A = 1000 1/s; real gyros lie between 1e2 and 1e5.)
RATE_LIMIT = 1.0e150


def _coeffs(value: Any, name: str) -> tuple[float, ...]:
    arr = finite_array(value, name)
    if arr.ndim != 1 or arr.size == 0:
        raise ShapeError(f"{name} must be a non-empty 1-D sequence of coefficients, got shape {arr.shape}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class GyroParams:
    """Parameters of one rate gyro, equation (1) and its feedback regulator.

    The regulator under (1) is ``sum_{v=0..l} a_v Q^(v) = kappa sum_{n=0..m} b_n beta^(n)``, i.e.
    the transfer function ``Q(s) = kappa * (b_0 + ... + b_m s^m) / (a_0 + ... + a_l s^l) beta(s)``.
    It must be at most improper by one (``m <= l + 1``): the part of degree ``m - l`` uses beta
    and beta', which are states of the gimbal; the strictly proper rest is realized in state space.

    Attributes
    ----------
    H : float
        Angular momentum of the rotor (> 0). Paper: 1 (normalized).
    A : float
        A_i = I_i + E_i, moment of inertia about the output axis (> 0). Paper: 1e-3 s.
    B : float
        B_i = F_i - D_i - I_i (any sign). Paper: 1e-3 s.
    c : float
        Damping coefficient about the output axis (>= 0). Paper: 0.144.
    kappa : float
        Feedback gain (> 0). Paper: 10.
    reg_den : tuple of float
        a_0, ..., a_l (a_l != 0). Paper: (1,).
    reg_num : tuple of float
        b_0, ..., b_m. Paper: (1,), so that Q = kappa beta.

    Raises
    ------
    InvalidParameterError
        A value out of its domain above, a subnormal H, A, B, c or kappa (|v| < 2.2e-308, zero
        allowed for B and c), or a rate H/A, |B|/A, c/A or kappa/A of (1) above
        :data:`RATE_LIMIT` (1e150 1/s); the message names the parameter and the bound.
    """

    H: float = 1.0
    A: float = 1.0e-3
    B: float = 1.0e-3
    c: float = 0.144
    kappa: float = 10.0
    reg_den: tuple[float, ...] = (1.0,)
    reg_num: tuple[float, ...] = (1.0,)

    def __post_init__(self) -> None:
        object.__setattr__(self, "H", positive_scalar(self.H, "H"))
        object.__setattr__(self, "A", positive_scalar(self.A, "A"))
        object.__setattr__(self, "B", finite_scalar(self.B, "B"))
        object.__setattr__(self, "c", positive_scalar(self.c, "c", allow_zero=True))
        object.__setattr__(self, "kappa", positive_scalar(self.kappa, "kappa"))
        self._check_scales()
        den = _coeffs(self.reg_den, "reg_den")
        num = _coeffs(self.reg_num, "reg_num")
        # trailing zeros do not raise the order
        while len(den) > 1 and den[-1] == 0.0:
            den = den[:-1]
        while len(num) > 1 and num[-1] == 0.0:
            num = num[:-1]
        if den[-1] == 0.0:
            raise InvalidParameterError("reg_den must have a non-zero coefficient, got all zeros")
        if len(num) - 1 > len(den):
            raise InvalidParameterError(
                f"reg_num has degree {len(num) - 1} but reg_den degree {len(den) - 1}: expected "
                "deg(reg_num) <= deg(reg_den) + 1 (the regulator may use beta and beta' only)"
            )
        object.__setattr__(self, "reg_den", den)
        object.__setattr__(self, "reg_num", num)

    def _check_scales(self) -> None:
        """Refuse subnormal values, and rates H/A, |B|/A, c/A, kappa/A above :data:`RATE_LIMIT`.

        A subnormal float (below 2.2e-308) has lost significant bits and is no physical value in
        any unit of the paper's (H = 1); a rate above :data:`RATE_LIMIT` makes the model's
        products overflow (A = 1e-320 gave H/A = inf and a ``LinAlgError``; H or B = 1e300 a
        failed CVODES run). The message names the parameter and the bound it must meet.
        """
        tiny = sys.float_info.min
        for name in ("H", "A", "B", "c", "kappa"):
            v = getattr(self, name)
            if v != 0.0 and abs(v) < tiny:
                zero = "0 or " if name in ("B", "c") else ""
                raise InvalidParameterError(
                    f"{name} must be {zero}of magnitude >= {tiny:g} (a normal float), got {v!r}: a subnormal value "
                    "has lost its precision and is no physical value (the paper's units: H = 1, A = 1e-3 s)")
        name = max(("H", "B", "c", "kappa"), key=lambda n: abs(getattr(self, n)))
        v = abs(getattr(self, name))
        if v / self.A > RATE_LIMIT:  # inf when it overflows: refused too
            raise InvalidParameterError(
                f"{name}={getattr(self, name)!r} and A={self.A!r} make the rate |{name}|/A = {v / self.A:.3g} 1/s of (1) "
                f"exceed {RATE_LIMIT:g} 1/s, beyond which the model's products overflow: expected A >= |{name}| / "
                f"{RATE_LIMIT:g} = {v / RATE_LIMIT:.3g} or |{name}| <= {RATE_LIMIT:g} * A = {RATE_LIMIT * self.A:.3g}")

    @property
    def h(self) -> float:
        """h = H / A (1/s), the time scale of tau = h t in (5)."""
        return self.H / self.A

    @property
    def regulator_order(self) -> int:
        """Number of internal states of the regulator realization (= l = deg reg_den)."""
        return len(self.reg_den) - 1

    def replace(self, **changes: Any) -> GyroParams:
        """A copy with some parameters changed (validated again)."""
        return replace(self, **changes)


#: The paper's Section 3 gyro (identical for the three gyros).
PAPER_GYRO = GyroParams()


@dataclass(frozen=True)
class Weights:
    """Weights a_j of criterion (8): ``J = int (sum y_j^2 + sum a_j y'_j^2) dtau``.

    All a_j >= 0; a_3 > 0 is needed for the LQR problem of the paper route (R = a_3).
    """

    a: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        arr = finite_array(self.a, "weights", shape=(3,))
        if np.any(arr < 0):
            raise InvalidParameterError(f"weights must all be >= 0, got {tuple(arr)}")
        object.__setattr__(self, "a", tuple(float(v) for v in arr))

    @property
    def diag(self) -> np.ndarray:
        return np.diag(self.a)


def as_weights(weights: Any) -> Weights:
    """Accept a :class:`Weights` or a length-3 sequence."""
    if isinstance(weights, Weights):
        return weights
    return Weights(tuple(np.asarray(finite_array(weights, "weights", shape=(3,))).tolist()))


#: the largest weight a_j of criterion (8) a design accepts: J ~ a_j (...) + (...), so beyond it
#: the unit weight of y in (8) falls below the precision of J (1e-10 .. 1e-8 relative) and the
#: optimum is a high-gain block (n^3_13 ~ sqrt(a_3 / a_j) -> 0) whose NLP is out of reach
#: (measured over the 10 deg grid: every design in the realizable band found up to 1e8)
WEIGHT_MAX = 1e8
#: the smallest a_3 a design accepts: a_3 -> 0 makes gyro 3's "control" free, and J decreases
#: towards the singular limit n^3_13 = 0 (at a_3 = 0 there is no optimum with M invertible; at
#: 1e-12 sigma_min(M) of the optimum is 5e-7; below about 1e-14 the Riccati equation (9) fails)
A3_MIN = 1e-12


def criterion_weights(weights: Any) -> Weights:
    """The weights of a design or of the paper's route, within the range where criterion (8) is well posed.

    Raises
    ------
    InvalidParameterError
        Not three finite numbers >= 0, an a_j above :data:`WEIGHT_MAX`, or a_3 below :data:`A3_MIN`.
    """
    w = as_weights(weights)
    a = w.a
    if max(a) > WEIGHT_MAX or a[2] < A3_MIN:
        raise InvalidParameterError(
            f"weights must be a_1, a_2 in [0, {WEIGHT_MAX:g}] and a_3 in [{A3_MIN:g}, {WEIGHT_MAX:g}] (criterion (8)), "
            f"got ({', '.join(f'{v:g}' for v in a)}): above {WEIGHT_MAX:g} the unit weight of y in (8) is lost below "
            "the precision of J, and a_3 -> 0 (free control) drives the optimum to a singular output-axis matrix"
        )
    return w


def as_gyro_triple(params: GyroParams | Sequence[GyroParams] | None) -> tuple[GyroParams, GyroParams, GyroParams]:
    """One :class:`GyroParams` for three identical gyros, or a sequence of three."""
    if params is None:
        return (PAPER_GYRO,) * 3
    if isinstance(params, GyroParams):
        return (params,) * 3
    try:
        seq = tuple(params)
    except TypeError as exc:
        raise InvalidParameterError(f"params must be a GyroParams or a sequence of three, got {params!r}") from exc
    if len(seq) != 3 or not all(isinstance(p, GyroParams) for p in seq):
        raise ShapeError(f"params must be a GyroParams or a sequence of three GyroParams, got {params!r}")
    return seq  # type: ignore[return-value]
