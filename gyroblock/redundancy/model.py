"""The block model (1)-(4) for n >= 3 gyros: the inverse problem (2) solved by weighted least squares.

Each gyro i contributes one equation (2), written as the three-gyro model writes it
(:func:`gyroblock.model.inverse_problem_function`), divided by A_i so that the coefficient of x'
is the constant output axis n^i_1 (beta enters only through D^i = K(beta_i) N^i)::

    n^i_1 . x' = r_i(x) = -beta_i'' - (c_i beta_i' + Q_i + H_i d^i_2 . x + B_i (d^i_2 . x)(d^i_3 . x)) / A_i

With n > 3 gyros these are n equations for the three rates, consistent for exact signals (the
true rate satisfies every one of them). The onboard computer solves them through a 3 x n
combination matrix L, ``L M x' = L r(x)`` (M: (n, 3), rows n^i_1), for one of two choices:

* ``"rate"`` (the default): ``L = N_in^T W``. At the steady state (x' = 0) it reads
  ``N_in^T W r(x) = 0``, the normal equations of the weighted least-squares rate of the n steady
  equations ``H_i n^i_2 . x = -Q_i``: the classical static estimate, whose error is
  ``(N_in^T W N_in)^{-1}``-shaped and which is noise-optimal iff ``N_in^T N_in = (n/3) I``
  (W = I, identical gyros).
* ``"derivative"``: ``L = M^T W``, the weighted least-squares x' of the n equations at each
  instant. Its steady state is an oblique projection: for n > 3 its static error is never below
  the "rate" one (Gauss-Markov).

W = diag(gyro_weights) (default I). For n = 3 both give L M invertible times the three-gyro
system: the same x' as :func:`gyroblock.model.inverse_problem_function` for every L.

Linearizing at x = 0, beta = 0 (the proper motion (4); signals enter (2) affinely, so they drop out)
gives ``y' = F_t y``; for identical gyros, in tau = (H/A) t::

    F = -(L M)^{-1} L N_in        (n = 3: F = -M^{-1} N_in, gyroblock.model.linearized_F)

derived here by CasADi's Jacobian of the inverse problem, not written by hand. Criterion (8) along
``y' = F y`` is ``J = trace(P)``, ``F^T P + P F + I + F^T diag(a) F = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any

import casadi as ca
import numpy as np

from ..block import Block, as_block, require_gyros
from ..errors import InvalidParameterError, SingularOrientationError
from ..matrix_equations import lyapunov, lyapunov_sym
from ..orientation import dcm_rad, gimbal_matrix
from ..params import as_weights
from ..validation import choice, finite_array, options_of

__all__ = [
    "COMBINATIONS",
    "InverseOptions",
    "as_inverse_options",
    "axes_F_n_function",
    "axes_of",
    "block_theta",
    "combination_matrix",
    "inverse_problem_n_function",
    "linearized_F_n",
    "linearized_F_n_function",
    "n_gyro_J",
    "n_gyro_cost",
    "n_gyro_cost_function",
    "n_gyro_param_vector",
    "require_designed",
]

#: the ways the n equations (2) are combined into three (module docstring)
COMBINATIONS = ("rate", "derivative")
#: smallest singular value of L M below which (2) is declared unsolvable for x'
SINGULAR_LM_TOL = 1e-9


@dataclass(frozen=True)
class InverseOptions:
    """How the onboard computer solves the n equations (2) for the three rates.

    Attributes
    ----------
    combination : {"rate", "derivative"}
        L = N_in^T W (steady state = weighted least-squares rate) or L = M^T W (least-squares x').
    gyro_weights : tuple of n floats or None
        The diagonal of W (> 0 each); None: W = I.
    """

    combination: str = "rate"
    gyro_weights: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        choice(self.combination, "combination", COMBINATIONS)
        if self.gyro_weights is not None:
            w = finite_array(self.gyro_weights, "gyro_weights")
            if w.ndim != 1 or np.any(w <= 0):
                raise InvalidParameterError(f"gyro_weights must be a sequence of positive weights (one per gyro), "
                                            f"got {self.gyro_weights!r}")
            object.__setattr__(self, "gyro_weights", tuple(float(v) for v in w))

    def weights(self, n: int) -> np.ndarray:
        """(n,) diagonal of W."""
        if self.gyro_weights is None:
            return np.ones(n)
        if len(self.gyro_weights) != n:
            raise InvalidParameterError(f"gyro_weights must have one weight per gyro ({n}), got {len(self.gyro_weights)}")
        return np.asarray(self.gyro_weights, float)


def as_inverse_options(options: Any) -> InverseOptions:
    """None (the default InverseOptions) or an :class:`InverseOptions`."""
    return options_of(options, InverseOptions)


def require_designed(block: Any, what: str) -> Block:
    """``block`` as a :class:`Block` of 3..12 gyros with every angle given."""
    b = as_block(block)
    return require_gyros(b, range(3, 13), what, allow_free=False)


def block_theta(block: Block) -> np.ndarray:
    """(3n,) radians: the gyros' Euler angles stacked, the ``theta`` input of the symbolic functions."""
    return np.radians(block.euler_deg.reshape(-1))


def n_gyro_param_vector(block: Block) -> np.ndarray:
    """(4n,) ``[H, A, B, c]`` of each gyro stacked: what (2) reads (the computer measures Q)."""
    return np.concatenate([[g.H, g.A, g.B, g.c] for g in block.params])


def combination_matrix(M: Any, N_in: Any, gw: Any, combination: str) -> Any:
    """L (3, n) of the module docstring, for CasADi or numpy M, N_in (n, 3) and W's diagonal gw (n,)."""
    base = N_in if combination == "rate" else M
    if isinstance(base, (ca.SX, ca.MX)):
        return ca.mtimes(base.T, ca.diag(gw))
    return np.asarray(base).T * np.asarray(gw, float)[None, :]


def _axes(theta: ca.SX, n: int) -> list[ca.SX]:
    return [dcm_rad(theta[3 * i], theta[3 * i + 1], theta[3 * i + 2]) for i in range(n)]


def _equations(Ns: list[Any], p: Any, gw: Any, x: Any, beta: Any, dbeta: Any, ddbeta: Any, Q: Any,
               combination: str) -> Any:
    """x' of (2) for the gyros of DCMs ``Ns`` (a list of n (3, 3) SX), combined by L."""
    n = len(Ns)
    rows, rhs = [], []
    for i in range(n):
        H, A, B, c = p[4 * i], p[4 * i + 1], p[4 * i + 2], p[4 * i + 3]
        D = ca.mtimes(gimbal_matrix(beta[i]), Ns[i])  # D^i = K^i N^i
        x2, x3 = ca.dot(D[1, :].T, x), ca.dot(D[2, :].T, x)
        rows.append(D[0, :])
        rhs.append(-ddbeta[i] - (c * dbeta[i] + Q[i] + H * x2 + B * x2 * x3) / A)
    M = ca.vertcat(*rows)
    N_in = ca.vertcat(*[N[1, :] for N in Ns])
    L = combination_matrix(M, N_in, gw, combination)
    return ca.solve(ca.mtimes(L, M), ca.mtimes(L, ca.vertcat(*rhs)))


@cache
def inverse_problem_n_function(n: int, combination: str = "rate") -> ca.Function:
    """Inverse problem (2) of n gyros, combined by L (module docstring): ``L M x' = L r(x)``.

    Inputs: ``theta`` (3n,) rad, ``p`` (4n,) per gyro [H, A, B, c], ``gw`` (n,) the diagonal of W,
    ``x`` (3,) rad/s, ``beta``, ``dbeta``, ``ddbeta``, ``Q`` (each (n,)). Output: ``dx`` (3,) rad/s^2.
    """
    choice(combination, "combination", COMBINATIONS)
    theta, p, gw, x = ca.SX.sym("theta", 3 * n), ca.SX.sym("p", 4 * n), ca.SX.sym("gw", n), ca.SX.sym("x", 3)
    beta, dbeta, ddbeta, Q = (ca.SX.sym(s, n) for s in ("beta", "dbeta", "ddbeta", "Q"))
    dx = _equations(_axes(theta, n), p, gw, x, beta, dbeta, ddbeta, Q, combination)
    return ca.Function("inverse_problem_n", [theta, p, gw, x, beta, dbeta, ddbeta, Q], [dx],
                       ["theta", "p", "gw", "x", "beta", "dbeta", "ddbeta", "Q"], ["dx"])


@cache
def axes_F_n_function(n: int, combination: str = "rate") -> ca.Function:
    """Linearized proper motion (4) of n identical gyros in tau = (H/A) t, from the gyros' axes.

    The Jacobian of (2) (as :func:`inverse_problem_n_function` builds it) in x at x = 0,
    beta = 0 and zero signals, for H = A = 1, B = c = 0 (in tau units the Jacobian does not depend
    on them; B and c do not enter the linearization at x = 0). Inputs ``M``, ``N_in``, ``S``
    (n, 3): output, input and spin axes as rows; ``gw`` (n,). Outputs ``F`` (3, 3) and ``LM``
    (3, 3), the matrix (2) is solved with.
    """
    choice(combination, "combination", COMBINATIONS)
    M, N_in, S = (ca.SX.sym(s, n, 3) for s in ("M", "N_in", "S"))
    gw, x = ca.SX.sym("gw", n), ca.SX.sym("x", 3)
    Ns = [ca.vertcat(M[i, :], N_in[i, :], S[i, :]) for i in range(n)]
    z = ca.DM.zeros(n)
    dx = _equations(Ns, ca.DM(np.tile([1.0, 1.0, 0.0, 0.0], n)), gw, x, z, z, z, z, combination)
    F = ca.substitute(ca.jacobian(dx, x), x, ca.DM.zeros(3))
    LM = ca.mtimes(combination_matrix(M, N_in, gw, combination), M)
    return ca.Function("axes_F_n", [M, N_in, S, gw], [F, LM], ["M", "N_in", "S", "gw"], ["F", "LM"])


def axes_of(theta: Any, n: int) -> tuple[Any, Any, Any]:
    """(M, N_in, S), each (n, 3) SX: the rows of the gyros' DCMs N^i(theta^i) (theta (3n,) rad, SX)."""
    Ns = _axes(theta, n)
    return tuple(ca.vertcat(*[N[k, :] for N in Ns]) for k in range(3))  # type: ignore[return-value]


@cache
def linearized_F_n_function(n: int, combination: str = "rate") -> ca.Function:
    """:func:`axes_F_n_function` of the gyros' Euler angles: inputs ``theta`` (3n,) rad, ``gw`` (n,);
    outputs ``F`` (3, 3), ``M``, ``N_in`` (n, 3) and ``LM`` (3, 3)."""
    theta, gw = ca.SX.sym("theta", 3 * n), ca.SX.sym("gw", n)
    M, N_in, S = axes_of(theta, n)
    F, LM = axes_F_n_function(n, combination)(M, N_in, S, gw)
    return ca.Function("linearized_F_n", [theta, gw], [F, M, N_in, LM], ["theta", "gw"], ["F", "M", "N_in", "LM"])


@cache
def n_gyro_cost_function(n: int, combination: str = "rate") -> ca.Function:
    """Criterion (8) of n identical gyros along ``y' = F y``: P and ``J = trace(P)``.

    ``F^T P + P F + (I + F^T diag(a) F) = 0`` (:func:`gyroblock.matrix_equations.lyapunov_sym`).
    Inputs ``theta`` (3n,), ``gw`` (n,), ``a`` (3,); outputs ``J``, ``P`` (3, 3), ``F`` (3, 3).
    """
    theta, gw, a = ca.SX.sym("theta", 3 * n), ca.SX.sym("gw", n), ca.SX.sym("a", 3)
    F = linearized_F_n_function(n, combination)(theta, gw)[0]
    P = lyapunov_sym(F, ca.SX.eye(3) + ca.mtimes([F.T, ca.diag(a), F]))
    return ca.Function("n_gyro_cost", [theta, gw, a], [ca.trace(P), P, F], ["theta", "gw", "a"], ["J", "P", "F"])


def _solvable(block: Block, options: InverseOptions) -> tuple[np.ndarray, np.ndarray]:
    gw = options.weights(block.n)
    out = linearized_F_n_function(block.n, options.combination).call({"theta": block_theta(block), "gw": gw})
    smin = np.linalg.svd(out["LM"].full(), compute_uv=False)[-1]
    if smin < SINGULAR_LM_TOL:
        raise SingularOrientationError(
            f"block: the matrix L M that (2) is solved with is singular (smallest singular value {smin:.3g} < "
            f"{SINGULAR_LM_TOL:g}, combination {options.combination!r}); expected output axes that L does not "
            "project to a plane")
    return out["F"].full(), gw


def linearized_F_n(block: Any, options: InverseOptions | None = None) -> np.ndarray:
    """F (3, 3) of the linearized proper motion (4) of a designed block of n identical gyros, tau units.

    Raises
    ------
    UnsupportedBlockError
        Free angles, or gyros of different parameters (tau = (H/A) t is then not common).
    SingularOrientationError
        L M singular: (2) cannot be solved for x'.
    """
    b = require_gyros(require_designed(block, "linearized_F_n"), range(3, 13), "linearized_F_n", identical=True)
    return _solvable(b, as_inverse_options(options))[0]


def n_gyro_cost(block: Any, weights: Any = (1.0, 1.0, 1.0), options: InverseOptions | None = None
                ) -> tuple[float, np.ndarray, np.ndarray]:
    """(J, P, F) of criterion (8) for a designed block of n identical gyros (J finite only if F is Hurwitz).

    Returns
    -------
    J : float
        trace(P); NaN when F is not Hurwitz (P is then meaningless).
    P, F : (3, 3) ndarray
    """
    b = require_gyros(require_designed(block, "n_gyro_cost"), range(3, 13), "n_gyro_cost", identical=True)
    opts = as_inverse_options(options)
    F, _ = _solvable(b, opts)
    a = as_weights(weights)
    W = a.diag
    P = lyapunov(F, np.eye(3) + F.T @ W @ F)
    stable = bool(np.max(np.linalg.eigvals(F).real) < 0)
    return (float(np.trace(P)) if stable else float("nan")), P, F


def n_gyro_J(block: Any, weights: Any = (1.0, 1.0, 1.0), options: InverseOptions | None = None) -> float:
    """J = trace(P) of :func:`n_gyro_cost` (NaN when the inverse problem is not asymptotically stable)."""
    return n_gyro_cost(block, weights, options)[0]
