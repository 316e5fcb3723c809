"""The onboard algorithm (2) on a sampled computer: finite differences and discrete schemes.

With a sampling rate, the onboard computer receives samples of beta and Q at ``h = 1 / rate_hz``;
beta' and beta'' are backward differences of the sampled beta (:func:`finite_differences`), and
(2) (the right-hand side :func:`gyroblock.model.inverse_problem_function`) runs as a
discrete-time integrator (:func:`sampled_onboard`).

Discrete schemes and their honest limits
----------------------------------------
The inverse problem is stiff: its eigenvalues are ``(H/A) lambda(F)``, about -500..-3000 1/s for
the designs here. Explicit (forward) Euler is stable only when ``|1 + h lambda| < 1`` for every
eigenvalue: for the J-optimal block at 40 deg (lambda = -1000, -469 +- 883j 1/s) it needs about
h < 1.2 ms for the real pole but h < 1.2 ms * 0.47 for the complex pair, i.e. a rate above
about 1.9 kHz, and it blows up below (a test shows it). Backward Euler (the default) and the
trapezoidal rule are A-stable at every rate; (2) is linear in x' and nearly linear in x (the B
term), so each implicit step is solved by three Newton iterations (quadratic convergence from
x_k; the residual is checked). Backward Euler with first-order backward differences telescopes
the beta'' term exactly (``h beta''_{k+1} = beta'_{k+1} - beta'_k``), so its discrete algorithm is
the one of the "u = M x + beta'" form of (2), first-order accurate in h. The price of measuring
the output-axis rates through differentiated beta is noise: white beta noise of standard
deviation s reaches beta' as about ``sqrt(2) s / h``, which x carries almost unfiltered (x
contains ``-M^{-1} beta'``). Faster sampling shortens the delay (h/2) and raises that noise: the
trade-off is shown by :func:`gyroblock.noise_amplification` against ``rate_hz``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import cache, lru_cache
from typing import Any

import casadi as ca
import numpy as np

from ..casadi_io import evaluate_in_chunks
from ..codegen import compile_function
from ..errors import InvalidParameterError
from ..model import gyro_param_len, inverse_problem_function, theta_rad, zero_order_vector
from ..orientation import BlockOrientation
from ..params import as_gyro_triple
from ..validation import choice, finite_array, finite_scalar, positive_scalar

__all__ = ["METHODS", "NEWTON_ITERS", "check_rate", "compiled_step", "discrete_integrator", "finite_differences", "sampled_onboard", "scheme_step",
           "step_function"]

#: discrete schemes of the onboard algorithm
METHODS = ("backward_euler", "trapezoidal", "forward_euler")
#: Newton iterations per implicit step
NEWTON_ITERS = 3


def check_rate(value: Any, allow_none: bool = True) -> float | None:
    """A sampling rate in Hz (> 0), or None (the continuous onboard algorithm) when allowed."""
    if value is None and allow_none:
        return None
    v = finite_scalar(value, "rate_hz")
    if v <= 0:
        raise InvalidParameterError(f"rate_hz must be > 0 (Hz) or None for the continuous onboard algorithm, got {v!r}")
    return v


def finite_differences(beta: Any, h: float, dbeta0: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """beta' and beta'' of sampled beta by first-order backward differences.

    ``beta'_k = (beta_k - beta_{k-1}) / h``, ``beta''_k = (beta'_k - beta'_{k-1}) / h``. The
    history before the first sample is the block at rest (beta = 0) when ``dbeta0`` is None, else
    the straight line through beta_0 with slope ``dbeta0`` (a differentiator already running when
    the computer starts at t = 0+: beta'_0 = dbeta0, beta''_0 = 0). Delay h/2 per difference; white noise of
    std s becomes ``sqrt(2) s / h`` on beta' and ``sqrt(6) s / h^2`` on beta'' (whose effect on x
    backward Euler cancels back to the order of beta', see the module docstring).

    Parameters
    ----------
    beta : (n, 3) array_like
        Samples, rad, from t = 0.
    h : float
        Sampling period, s.
    """
    b = np.asarray(beta, float)
    if dbeta0 is None:
        b_m1 = np.zeros((1, b.shape[1]))
        d_m1 = np.zeros((1, b.shape[1]))
    else:
        d0 = np.asarray(dbeta0, float).reshape(1, -1)
        b_m1 = b[:1] - h * d0
        d_m1 = d0
    prev = np.vstack([b_m1, b[:-1]])
    db = (b - prev) / h
    prev_d = np.vstack([d_m1, db[:-1]])
    ddb = (db - prev_d) / h
    return db, ddb


def scheme_step(rhs: Callable[[ca.SX, int], ca.SX], x: ca.SX, h: ca.SX, inputs: Sequence[ca.SX], method: str
                ) -> tuple[ca.SX, ca.SX]:
    """One step of ``method`` for ``x' = rhs``: x_{k+1} and the residual of its implicit equation (CasADi SX).

    ``rhs(xx, k)`` is the right-hand side at x = xx with the signals of the step's end k (0: the
    sample k, 1: k+1); ``inputs`` every other symbol it reads. Backward Euler solves ``z = x + h
    rhs(z, 1)``, the trapezoidal rule ``z = x + h (rhs(x, 0) + rhs(z, 1)) / 2``, each by
    :data:`NEWTON_ITERS` Newton iterations from x; forward Euler is explicit (residual 0). Any size of
    x and of the signals: the n-gyro computer (:mod:`gyroblock.redundancy.compensated_n`) steps its own (2).
    """
    if method == "forward_euler":
        return x + h * rhs(x, 0), ca.SX.zeros(1)
    z = ca.SX.sym("z", x.numel())
    if method == "backward_euler":
        g = z - x - h * rhs(z, 1)
    else:  # trapezoidal
        g = z - x - 0.5 * h * (rhs(x, 0) + rhs(z, 1))
    G = ca.Function("g", [z, x, *inputs, h], [g, ca.jacobian(g, z)])
    xn = x
    for _ in range(NEWTON_ITERS):
        gv, Jv = G(xn, x, *inputs, h)
        xn = xn - ca.solve(Jv, gv)
    return xn, ca.norm_inf(G(xn, x, *inputs, h)[0])


@cache
def step_function(method: str) -> ca.Function:
    """One step x_k -> x_{k+1} of the discrete onboard algorithm (2), CasADi.

    Inputs: ``x`` (3,), ``s`` (24,) = signals at k and k+1 (beta, beta', beta'', Q each (3,)),
    ``theta`` (9,) rad, ``p`` onboard parameters, ``h`` s. Output ``x_next`` and the residual
    of the implicit equation (0 for forward Euler; :func:`scheme_step`).
    """
    f = inverse_problem_function((0, 0, 0))
    x = ca.SX.sym("x", 3)
    s = ca.SX.sym("s", 24)
    theta = ca.SX.sym("theta", 9)
    p = ca.SX.sym("p", 3 * gyro_param_len(0))
    h = ca.SX.sym("h")

    def rhs(xx: ca.SX, k: int) -> ca.SX:
        o = 12 * k
        return f(theta, p, xx, s[o : o + 3], s[o + 3 : o + 6], s[o + 6 : o + 9], s[o + 9 : o + 12])

    xn, res = scheme_step(rhs, x, h, [s, theta, p], method)
    return ca.Function(f"onboard_{method}", [x, s, theta, p, h], [xn, res], ["x", "s", "theta", "p", "h"],
                       ["x_next", "residual"])


@cache
def compiled_step(method: str) -> ca.Function:
    """:func:`step_function` compiled C when possible (evaluation only; the same expressions)."""
    f = step_function(method)
    return compile_function(f) or f


@lru_cache(maxsize=32)
def discrete_integrator(method: str, n_steps: int) -> ca.Function:
    """``n_steps`` steps of :func:`step_function` chained (CasADi ``mapaccum``), on its compiled step.

    About 10 kB of CasADi graph a step: :func:`sampled_onboard` runs chains of at most
    :data:`gyroblock.casadi_io.CHUNK_STEPS` steps (:func:`gyroblock.casadi_io.evaluate_in_chunks`).
    """
    return compiled_step(method).mapaccum(f"onboard_{method}_{n_steps}", n_steps)


def sampled_onboard(
    orientation: BlockOrientation,
    params: Any,
    rate_hz: float,
    beta: Any,
    Q: Any,
    *,
    method: str = "backward_euler",
    x0: Any = None,
    dbeta0: Any = None,
) -> tuple[np.ndarray, float]:
    """The onboard algorithm (2) as a discrete-time integrator fed with sampled signals.

    Parameters
    ----------
    orientation, params :
        What the onboard computer believes (nominal mounting and gyros).
    rate_hz : float
        Sampling and computing rate, Hz.
    beta, Q : (n, 3) array_like
        Measured samples at ``t_k = k / rate_hz``, k = 0..n-1 (rad; units of Q).
    method : {"backward_euler", "trapezoidal", "forward_euler"}
        Discrete scheme (module docstring); the inputs of a step are the samples at its ends.
    x0 : (3,), optional
        x at t = 0, rad/s (default 0).
    dbeta0 : (3,), optional
        History of the differentiator (:func:`finite_differences`): None = at rest before the
        first sample.

    Returns
    -------
    x : (n, 3) ndarray
        Estimates at the sample times, rad/s (inf/NaN after a blow-up of an unstable scheme).
    residual : float
        Largest residual of the implicit equations (0 for forward Euler).
    """
    choice(method, "method", METHODS)
    h = 1.0 / positive_scalar(rate_hz, "rate_hz")
    b = np.asarray(beta, float)
    q = np.asarray(Q, float)
    n = b.shape[0]
    db, ddb = finite_differences(b, h, dbeta0)
    S = np.hstack([b, db, ddb, q])  # (n, 12)
    pairs = np.hstack([S[:-1], S[1:]]).T  # (24, n-1)
    xx0 = np.zeros(3) if x0 is None else finite_array(x0, "x0", shape=(3,))
    if n < 2:
        return np.repeat(xx0[None, :], n, axis=0), 0.0
    xs, r = evaluate_in_chunks(lambda size: discrete_integrator(method, size), n - 1,
                               [xx0, pairs, theta_rad(orientation), zero_order_vector(as_gyro_triple(params)), h],
                               per_step=[1], n_accum=1)
    x = np.vstack([xx0[None, :], xs.T])
    r = r.ravel()
    return x, float(np.max(r)) if r.size else 0.0
