"""One sample of an onboard estimator as one CasADi Function: what the onboard computer runs.

Every estimator of :mod:`gyroblock.estimation` reads, at each sample k of its computer (period
``h = 1 / rate_hz``), the measured gimbal angles beta_k (rad) and feedback moments Q_k (units of
the model: H rad/s) and gives its estimate omega_k of the angular velocity (rad/s). Its *step*
is that map with the estimator's memory made explicit::

    (z_k-1, beta_k, Q_k) -> (z_k, omega_k)

a CasADi ``Function`` with inputs ``state``, ``beta``, ``Q`` and outputs ``state_next``,
``omega``, in which everything the computer knows is a number: the nominal block's Euler angles
and gyros (the zero-order onboard model), h, the filter's coefficient, the Kalman filter's
starting covariance. ``state[0]`` is 0 before the first sample and 1 after it (each estimator
starts on its first sample as its Python ``estimate`` does); the rest is the family's memory
(:class:`StatePart`). The step is built from the *same* CasADi expressions the Python estimator
evaluates, family by family (:data:`STEP_BUILDERS`):

=====================  =================================================================  ==========
family                 the step                                                           memory
=====================  =================================================================  ==========
``classic``            ``omega = C Q``, C = -N_in^{-1} diag(1/H) of the estimator's exact   none
                       linear model
``classic-static``     the classic reading, then the Newton iterations of                   none
                       :func:`~gyroblock.estimation.readings.static_reading_function`
``compensated``        backward differences ``beta'_k = (beta_k - beta_k-1) / h``,          15
                       ``beta''_k = (beta'_k - beta'_k-1) / h`` (at rest before the first
                       sample), then one step of
                       :func:`~gyroblock.estimation.discrete.step_function` from the
                       previous sample's signals to this one's (x_0 = 0)
``compensated+filter`` the compensated step, then ``order`` sections                        15 + 3 order
                       ``y_k = (1 - a) u_k + a y_k-1`` (each started on u_0)
``kalman``             one step of :func:`~gyroblock.estimation.kalman.ekf_step_function`   93
                       (xi_0 = (beta_0, 0, 0), P_0 the steady filter's covariance at rest)
=====================  =================================================================  ==========

A block of n != 3 gyros runs on the computer of :class:`gyroblock.redundancy.onboard_n.OnboardN`,
whose families have the steps of :data:`STEP_BUILDERS_N`: the same, with beta and Q of n gyros
(the least-squares classic reading; (2) of n gyros, :func:`gyroblock.redundancy.compensated_n.step_n_function`,
its memory 3 + 4n; its filter; the regulated Kalman filter of n gyros with its least-squares
correction ``w + C nu`` when asked for).

A family is added with one entry of :data:`STEP_BUILDERS` (its class -> a builder of its
:class:`StepModel`); the class must be listed itself (a subclass may estimate otherwise than its
parent: it is refused until it has its entry). :meth:`OnboardStep.run` evaluates the
step over samples in Python (CasADi ``mapaccum``): it equals the estimator's ``estimate`` on every
sample to rounding (:mod:`gyroblock.onboard.reference` checks it).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import casadi as ca
import numpy as np

from ..block import UnsupportedBlockError
from ..casadi_io import evaluate_in_chunks
from ..errors import InvalidParameterError
from ..estimation import (
    Classic,
    ClassicStatic,
    Compensated,
    CompensatedFilter,
    Estimator,
    Kalman,
    Onboard,
    RegulatedKalman,
)
from ..estimation.discrete import step_function
from ..estimation.kalman import ekf_step_function, steady_filter
from ..estimation.models import filter_coefficient
from ..estimation.noise import kalman_design_noise
from ..estimation.readings import static_reading_function
from ..estimation.regulated_kalman import (
    classic_gain,
    least_squares_correction,
    regulated_layout,
    regulated_steady_state,
    regulated_step_function,
)
from ..model import check_input_axes, check_output_axes, param_vector, theta_rad, zero_order_vector
from ..redundancy.compensated_n import step_n_function
from ..redundancy.gyros import gyro_dynamics_n_function, gyro_param_vector_n
from ..redundancy.model import n_gyro_param_vector
from ..redundancy.onboard_n import OnboardN, classic_gain_n, correction_n, steady_filter_n

__all__ = ["STEP_BUILDERS", "STEP_BUILDERS_N", "STEP_NAME", "OnboardStep", "StatePart", "StepModel", "onboard_step", "step_model", "supported_families"]


#: the name of the step's CasADi Function (the prefix of its generated C symbols)
STEP_NAME = "gyroblock_onboard_casadi"


@dataclass(frozen=True)
class StatePart:
    """A named slice of an estimator's memory: ``size`` numbers, what they are (with units)."""

    name: str
    size: int
    description: str


#: ``(memory, beta, Q, started) -> (memory_next, omega)`` on CasADi SX (started: 0 or 1)
StepExpression = Callable[[ca.SX, ca.SX, ca.SX, ca.SX], tuple[ca.SX, ca.SX]]


@dataclass(frozen=True)
class StepModel:
    """A family's step without the started flag: its memory's parts, their values before the first
    sample, and the step as CasADi expressions (:data:`StepExpression`)."""

    parts: tuple[StatePart, ...]
    initial: np.ndarray
    expression: StepExpression

    @property
    def size(self) -> int:
        return sum(p.size for p in self.parts)


@dataclass(frozen=True)
class OnboardStep:
    """One sample of ``estimator`` on ``onboard`` (module docstring).

    Attributes
    ----------
    estimator : Estimator
    onboard : Onboard or OnboardN
        The computer: nominal block and gyros, rate (h = 1 / rate_hz), sensor noise (a block of n
        gyros: :class:`~gyroblock.redundancy.onboard_n.OnboardN`, the builders of :data:`STEP_BUILDERS_N`).
    function : casadi.Function
        ``(state (nz,), beta (3,), Q (3,)) -> (state_next (nz,), omega (3,))``, SX, every constant
        a number.
    initial : (nz,) ndarray
        The state before the first sample (``initial[0] = 0``).
    parts : tuple of StatePart
        The state's layout, ``started`` first.
    """

    estimator: Estimator
    onboard: Onboard | OnboardN
    function: ca.Function
    initial: np.ndarray
    parts: tuple[StatePart, ...]

    @property
    def n_gyros(self) -> int:
        """Gyros of the block (the length of beta and Q)."""
        return int(self.function.size1_in(1))

    @property
    def state_size(self) -> int:
        """Numbers of the state, nz."""
        return int(self.initial.size)

    def run(self, beta: Any, Q: Any) -> np.ndarray:
        """The step over samples from the initial state: omega (n, 3), rad/s.

        Parameters
        ----------
        beta, Q : (n, N) array_like
            The measured samples, one row per sample (rad; units of Q).
        """
        b, q = np.asarray(beta, float), np.asarray(Q, float)
        if b.ndim != 2 or b.shape[1] != self.n_gyros or q.shape != b.shape or not b.shape[0]:
            raise InvalidParameterError(f"beta and Q must be (n, {self.n_gyros}) arrays of the same shape with n >= 1, "
                                        f"got {b.shape} and {q.shape}")
        chain = self.function.mapaccum
        _, omega = evaluate_in_chunks(lambda size: chain(f"{self.function.name()}_{size}", size), b.shape[0],
                                      [self.initial, b.T, q.T], per_step=[1, 2], n_accum=1)
        return np.ascontiguousarray(omega.T)


def _block_constants(onboard: Onboard) -> tuple[np.ndarray, np.ndarray, float]:
    """(theta (9,) rad, p the zero-order onboard vector, h s) of the computer."""
    return theta_rad(onboard.orientation), zero_order_vector(onboard.params), onboard.sample_period("the onboard code")


def _classic(e: Estimator, onboard: Onboard) -> StepModel:
    C = e.linear_model(onboard).C  # -N_in^{-1} diag(1/H): the reading is linear in Q, its model exact

    def expression(z: ca.SX, beta: ca.SX, Q: ca.SX, started: ca.SX) -> tuple[ca.SX, ca.SX]:
        return z, ca.mtimes(ca.DM(C), Q)

    return StepModel((), np.zeros(0), expression)


def _classic_static(e: Estimator, onboard: Onboard) -> StepModel:
    theta, p, _ = _block_constants(onboard)
    C = Classic().linear_model(onboard).C
    newton = static_reading_function(1)

    def expression(z: ca.SX, beta: ca.SX, Q: ca.SX, started: ca.SX) -> tuple[ca.SX, ca.SX]:
        x, _ = newton(ca.mtimes(ca.DM(C), Q), beta, Q, theta, p)  # Newton from the classic reading
        return z, x

    return StepModel((), np.zeros(0), expression)


#: the compensated step's memory: x and the previous sample's signals
_SIGNALS = (StatePart("x", 3, "the estimate of (2) at the previous sample, rad/s"),
            StatePart("beta_prev", 3, "beta at the previous sample, rad (0 before the first: at rest)"),
            StatePart("dbeta_prev", 3, "beta' at the previous sample, rad/s (0 before the first)"),
            StatePart("ddbeta_prev", 3, "beta'' at the previous sample, rad/s^2"),
            StatePart("Q_prev", 3, "Q at the previous sample"))


def _compensated(e: Estimator, onboard: Onboard) -> StepModel:
    check_output_axes(onboard.orientation)
    theta, p, h = _block_constants(onboard)
    f = step_function(e.method)

    def expression(z: ca.SX, beta: ca.SX, Q: ca.SX, started: ca.SX) -> tuple[ca.SX, ca.SX]:
        x, s_prev = z[0:3], z[3:15]
        db = (beta - s_prev[0:3]) / h  # finite_differences: first-order backward differences
        ddb = (db - s_prev[3:6]) / h
        s_new = ca.vertcat(beta, db, ddb, Q)
        x_step, _ = f(x, ca.vertcat(s_prev, s_new), theta, p, h)
        x_new = ca.if_else(started, x_step, x)  # x_0 = 0: the first sample is not a step
        return ca.vertcat(x_new, s_new), x_new

    return StepModel(_SIGNALS, np.zeros(15), expression)


def _compensated_filter(e: Estimator, onboard: Onboard) -> StepModel:
    inner = step_model(e.unfiltered, onboard)
    a = float(filter_coefficient(e.cutoff_hz, onboard.sample_period("the onboard code")))
    b = 1.0 - a
    n = inner.size
    sections = tuple(StatePart(f"y{j + 1}", 3, f"output of low-pass section {j + 1} at the previous sample, rad/s")
                     for j in range(e.order))

    def expression(z: ca.SX, beta: ca.SX, Q: ca.SX, started: ca.SX) -> tuple[ca.SX, ca.SX]:
        zi, u = inner.expression(z[0:n], beta, Q, started)
        out, y = [zi], u
        u0 = u  # every section starts on the first unfiltered estimate (lowpass: y_-1 = u_0)
        for j in range(e.order):
            prev = ca.if_else(started, z[n + 3 * j : n + 3 * j + 3], u0)
            y = b * y + a * prev
            out.append(y)
        return ca.vertcat(*out), y

    return StepModel(inner.parts + sections, np.concatenate([inner.initial, np.zeros(3 * e.order)]), expression)


def _steady_state(e: Estimator, solve: Callable[[Onboard, float], Any], onboard: Onboard, what: str) -> Any:
    """``solve(onboard, q)``: a Kalman family's steady filter at rest (its starting covariance), or a
    named error where scipy's DARE has no finite solution (LinAlgError, a ValueError)."""
    try:
        with np.errstate(invalid="ignore", over="ignore"):  # a DARE that fails says so below, once
            return solve(onboard, float(e.q))
    except (ValueError, ArithmeticError) as exc:
        raise InvalidParameterError(f"q={e.q!r} rad^2/s^3: {what} has no steady state on this computer ({exc}); "
                                    f"expected a q of the order of the default tunings {type(e).default_tunings}"
                                    ) from None


def _kalman(e: Estimator, onboard: Onboard) -> StepModel:
    theta, p, h = _block_constants(onboard)
    f = ekf_step_function(e.substeps(onboard), compiled=False)
    P0 = _steady_state(e, steady_filter, onboard, "the Kalman filter").P_filt.reshape(-1, order="F")
    r2, sq2 = kalman_design_noise(onboard.noise)
    parts = (StatePart("xi", 9, "the filter's state (beta rad, beta' rad/s, w rad/s) after the previous sample"),
             StatePart("P", 81, "its error covariance, column-major 9x9"),
             StatePart("Q_prev", 3, "Q at the previous sample (held over the sample by the model)"))

    def expression(z: ca.SX, beta: ca.SX, Q: ca.SX, started: ca.SX) -> tuple[ca.SX, ca.SX]:
        xi, P, q_prev = z[0:9], z[9:90], z[90:93]
        xi_step, P_step = f(xi, P, beta, q_prev, theta, p, h, float(e.q), r2, sq2)
        xi_new = ca.if_else(started, xi_step, ca.vertcat(beta, ca.DM.zeros(6)))  # ekf_run's xi_0
        P_new = ca.if_else(started, P_step, ca.DM(P0))
        return ca.vertcat(xi_new, P_new, Q), xi_new[6:9]

    return StepModel(parts, np.concatenate([np.zeros(9), P0, np.zeros(3)]), expression)


def _regulated_kalman(e: Estimator, onboard: Onboard) -> StepModel:
    theta = theta_rad(onboard.orientation)
    h = onboard.sample_period("the onboard code")
    p, orders = param_vector(onboard.params)  # the filter models the regulators: the full parameter vector
    nx, ib, _ = regulated_layout(orders)
    ks = _steady_state(e, regulated_steady_state, onboard, "the regulated Kalman filter")  # P_0, the fixed gain
    f = regulated_step_function(orders, ks.n_sub, e.gain == "extended", compiled=False)
    C = least_squares_correction(ks, classic_gain(onboard)) if e.least_squares else None  # regulated_run's
    return _regulated_model(e, f, nx, ib, ks, theta, p, h, C)


def _regulated_model(e: Estimator, f: ca.Function, nx: int, ib: Any, ks: Any, theta: Any, p: Any, h: float,
                     C: Any) -> StepModel:
    """The regulated filter's one-sample step of three or n gyros (``f``: its step Function, ``ks`` its steady
    filter, ``C`` the least-squares correction or None). With the extended gain the state is X and its
    covariance P; with the steady gain P stays P_0 (the steady covariance), a constant, not state."""
    P0 = ks.P_filt.reshape(-1, order="F")
    Qd, R, K = (ca.DM(m.reshape(-1, order="F")) for m in (ks.Qd, ks.R, ks.K))
    extended = e.gain == "extended"
    parts = (StatePart("X", nx, "the filter's state (gimbals, regulators, w rad/s) after the previous sample"),)
    if extended:
        parts += (StatePart("P", nx * nx, f"its error covariance, column-major {nx}x{nx}"),)

    def expression(z: ca.SX, beta: ca.SX, Q: ca.SX, started: ca.SX) -> tuple[ca.SX, ca.SX]:
        X, P = z[0:nx], (z[nx:nx + nx * nx] if extended else ca.DM(P0))
        X_step, P_step, nu = f(X, P, ca.vertcat(beta, Q), ca.DM(theta), ca.DM(p), h, Qd, R, K)
        X0 = ca.SX.zeros(nx)
        X0[ib] = beta  # the runs' X_0: the first measured beta, the rest at rest
        X_new = ca.if_else(started, X_step, X0)
        omega = X_new[nx - 3:nx] if C is None else X_new[nx - 3:nx] + started * ca.mtimes(ca.DM(C), nu)
        z_new = ca.vertcat(X_new, ca.if_else(started, P_step, ca.DM(P0))) if extended else X_new
        return z_new, omega

    return StepModel(parts, np.concatenate([np.zeros(nx), P0]) if extended else np.zeros(nx), expression)


# --- a block of n gyros (the computer of gyroblock.redundancy.onboard_n): the same steps of its estimators


def _classic_n(e: Estimator, onboard: OnboardN) -> StepModel:
    C = classic_gain_n(onboard)  # the least-squares reading of n gyros, x = C Q

    def expression(z: ca.SX, beta: ca.SX, Q: ca.SX, started: ca.SX) -> tuple[ca.SX, ca.SX]:
        return z, ca.mtimes(ca.DM(C), Q)

    return StepModel((), np.zeros(0), expression)


def _compensated_n(e: Estimator, onboard: OnboardN) -> StepModel:
    n, h = onboard.n, onboard.h
    f = step_n_function(n, e.method, onboard.inverse.combination)
    p, gw = n_gyro_param_vector(onboard.block), onboard.inverse.weights(n)
    parts = (StatePart("x", 3, "the estimate of (2) at the previous sample, rad/s"),
             StatePart("beta_prev", n, "beta at the previous sample, rad (0 before the first: at rest)"),
             StatePart("dbeta_prev", n, "beta' at the previous sample, rad/s (0 before the first)"),
             StatePart("ddbeta_prev", n, "beta'' at the previous sample, rad/s^2"),
             StatePart("Q_prev", n, "Q at the previous sample"))

    def expression(z: ca.SX, beta: ca.SX, Q: ca.SX, started: ca.SX) -> tuple[ca.SX, ca.SX]:
        x, s_prev = z[0:3], z[3:3 + 4 * n]
        db = (beta - s_prev[0:n]) / h  # finite_differences: first-order backward differences
        ddb = (db - s_prev[n:2 * n]) / h
        s_new = ca.vertcat(beta, db, ddb, Q)
        x_step, _ = f(x, ca.vertcat(s_prev, s_new), ca.DM(onboard.theta), ca.DM(p), ca.DM(gw), h)
        return ca.vertcat(ca.if_else(started, x_step, x), s_new), ca.if_else(started, x_step, x)

    return StepModel(parts, np.zeros(3 + 4 * n), expression)


def _regulated_kalman_n(e: Estimator, onboard: OnboardN) -> StepModel:
    p, orders = gyro_param_vector_n(onboard.block)  # the filter models the regulators
    nx, ib, _ = regulated_layout(orders)
    ks = _steady_state(e, steady_filter_n, onboard, "the regulated Kalman filter")  # P_0, the fixed gain
    f = regulated_step_function(orders, ks.n_sub, e.gain == "extended", compiled=False,
                                dynamics=gyro_dynamics_n_function)
    C = correction_n(e, onboard)
    return _regulated_model(e, f, nx, ib, ks, onboard.theta, p, onboard.h, C)


#: family class -> builder of its :class:`StepModel` (one entry per family, looked up by the exact class)
STEP_BUILDERS: Mapping[type, Callable[[Any, Onboard], StepModel]] = MappingProxyType({
    Classic: _classic, ClassicStatic: _classic_static, Compensated: _compensated,
    CompensatedFilter: _compensated_filter, Kalman: _kalman, RegulatedKalman: _regulated_kalman})
#: the same for the computer of n gyros (:class:`~gyroblock.redundancy.onboard_n.OnboardN`)
STEP_BUILDERS_N: Mapping[type, Callable[[Any, OnboardN], StepModel]] = MappingProxyType({
    Classic: _classic_n, Compensated: _compensated_n, CompensatedFilter: _compensated_filter,
    RegulatedKalman: _regulated_kalman_n})


def supported_families(n_gyros: int = 3) -> tuple[str, ...]:
    """The names of the families with a step on a block of ``n_gyros`` (those of :data:`STEP_BUILDERS`,
    :data:`STEP_BUILDERS_N` for n != 3)."""
    return tuple(c.name for c in (STEP_BUILDERS if n_gyros == 3 else STEP_BUILDERS_N))


def step_model(e: Estimator, onboard: Onboard | OnboardN) -> StepModel:
    """The :class:`StepModel` of ``e`` on ``onboard``, from the builder of its class."""
    if not isinstance(e, Estimator):
        raise InvalidParameterError(f"estimator must be an Estimator, got {e!r}")
    n = len(onboard.params)
    build = (STEP_BUILDERS if isinstance(onboard, Onboard) else STEP_BUILDERS_N).get(type(e))
    if build is None:
        error = InvalidParameterError if n == 3 else UnsupportedBlockError  # (n gyros: what the block allows)
        raise error(f"estimator {e.label!r} ({type(e).__name__}) has no onboard step on a block of {n} gyros; "
                    f"expected one of the families {supported_families(n)}")
    return build(e, onboard)


def onboard_step(estimator: Estimator, onboard: Onboard | OnboardN) -> OnboardStep:
    """The step of ``estimator`` on ``onboard`` (module docstring) as one CasADi Function.

    Raises
    ------
    InvalidParameterError
        A family without a step, a continuous computer (the code needs a rate).
    SingularOrientationError
        The nominal block's N_in (or, for a family that integrates (2), M) is singular.
    """
    onboard.sample_period("the onboard code (one step per sample)")
    if isinstance(onboard, Onboard):  # (the n-gyro computer's experiment checks its axes)
        check_input_axes(onboard.orientation)
    m = step_model(estimator, onboard)
    n = len(onboard.params)
    z, beta, Q = ca.SX.sym("state", 1 + m.size), ca.SX.sym("beta", n), ca.SX.sym("Q", n)
    started = z[0]
    memory = z[1:] if m.size else ca.SX(0, 1)  # (a 1x1 SX sliced past its end is 1x0)
    mem, omega = m.expression(memory, beta, Q, started)
    f = ca.Function(STEP_NAME, [z, beta, Q], [ca.vertcat(ca.DM.ones(1), mem), omega],
                    ["state", "beta", "Q"], ["state_next", "omega"])
    parts = (StatePart("started", 1, "0 before the first sample, 1 after it"),) + m.parts
    return OnboardStep(estimator, onboard, f, np.concatenate([[0.0], m.initial]), parts)
