"""The design NLP, built once per free set: J = trace(W P) over the free Euler angles.

For the linearized closed loop y' = F y (tau units, F = -M^{-1} N_in of
:func:`gyroblock.model.linearized_F_function`) the cost of criterion (8) from y(0) = y0 is
``y0^T P y0`` with ``F^T P + P F + (I + F^T diag(a) F) = 0``
(:func:`gyroblock.matrix_equations.lyapunov_sym`), and the objective is ``J = trace(W P)``.

Stability is a constraint enforced as a barrier: the log of P's leading principal minors is NaN
outside the stable set (and where M is singular), so IPOPT's line search cuts back every step that
would leave it; its weight mu = 1e-12 moves J by far less than the solver tolerance. P > 0 is
equivalent to F Hurwitz because I + F^T diag(a) F > 0. The conditioning constraints
``M M^T - s^2 I >= 0`` and ``N_in N_in^T - s^2 I >= 0`` (leading minors) bound the smallest
singular values of the output- and input-axis matrices from below.

All nine angles are inputs; the free set picks which of them are the NLP variables ``x`` and the
others, with the weights, W, the bounds and mu, are the NLP parameters ``p``, so one solver serves
every point of a sweep. The solvers run on CasADi-generated C compiled into the cache of
:mod:`gyroblock.codegen` when a compiler is available.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import casadi as ca

from ..codegen import compile_nlp
from ..matrix_equations import leading_minors_sym, lyapunov_sym
from ..model import linearized_F_function
from ..solver_options import ipopt_options

__all__ = ["BARRIER_MU", "FREE_IDX", "FREE_SETS", "IPOPT_OPTIONS", "SOLVER_KIND", "nlp_parts", "phase1_solver",
           "solver"]

#: the free sets of :func:`gyroblock.design`
FREE_SETS = ("theta3", "theta21+theta3", "gyro2+gyro3")
#: indices, in the 9 stacked angles, of the free variables of each free set
FREE_IDX = {"theta3": (6, 7, 8), "theta21+theta3": (3, 6, 7, 8), "gyro2+gyro3": (3, 4, 5, 6, 7, 8)}
#: weight of the log barrier on P's leading minors
BARRIER_MU = 1e-12

#: IPOPT options of the design NLP. tol 1e-10 converges well-conditioned points to
#: J/J_lqr - 1 ~ 1e-12; near-singular optima (n13 -> 0, J ~ 1e3) need the acceptable exit
#: (measured: 40-80 iterations); the slowest successful solves take ~80 iterations.
IPOPT_OPTIONS = ipopt_options(tol=1e-10, max_iter=150, acceptable_tol=1e-7, acceptable_iter=5)

#: how each built solver evaluates its functions: "compiled C (cached)" or "symbolic"
SOLVER_KIND: dict[tuple[str, bool], str] = {}


def _angles(free: str) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(x, theta_p, theta): the free angles, the 9 given angles and the 9 angles used."""
    idx = FREE_IDX[free]
    x = ca.SX.sym("x", len(idx))
    theta_p = ca.SX.sym("theta_p", 9)
    th = [theta_p[i] for i in range(9)]
    for k, i in enumerate(idx):
        th[i] = x[k]
    return x, theta_p, ca.vertcat(*th)


@cache
def nlp_parts(free: str = "theta3", conditioning: bool = False) -> dict[str, Any]:
    """The NLP over the free angles (radians) as expressions: x, p, J, f = J + barrier, g, P, F.

    ``p = [theta_p (9), a (3), vec(W) (9), s_out, s_in, mu]``.
    """
    x, theta_p, theta = _angles(free)
    a = ca.SX.sym("a", 3)
    Wj = ca.SX.sym("W", 3, 3)
    s_out = ca.SX.sym("s_out")
    s_in = ca.SX.sym("s_in")
    mu = ca.SX.sym("mu")
    F, M, Nin = linearized_F_function()(theta)
    Q = ca.SX.eye(3) + ca.mtimes([F.T, ca.diag(a), F])
    P = lyapunov_sym(F, Q)
    J = ca.sum1(ca.sum2(Wj * P))
    barrier = -mu * ca.sum1(ca.log(ca.vertcat(*leading_minors_sym(P))))
    g = ca.vertcat(
        *leading_minors_sym(ca.mtimes(M, M.T) - s_out**2 * ca.SX.eye(3)),
        *leading_minors_sym(ca.mtimes(Nin, Nin.T) - s_in**2 * ca.SX.eye(3)),
    ) if conditioning else ca.SX(0, 1)
    p = ca.vertcat(theta_p, a, ca.vec(Wj), s_out, s_in, mu)
    return {"x": x, "p": p, "J": J, "f": J + barrier, "g": g, "P": P, "F": F}


@cache
def solver(free: str = "theta3", conditioning: bool = False) -> ca.Function:
    """The IPOPT solver of a free set, built once per process (compiled when possible)."""
    parts = nlp_parts(free, conditioning)
    nlp = {"x": parts["x"], "p": parts["p"], "f": parts["f"], "g": parts["g"]}
    name = f"gyroblock_design_{free.replace('+', '_')}{'_cond' if conditioning else ''}"
    S = ca.nlpsol(name, "ipopt", nlp, dict(IPOPT_OPTIONS))
    C = compile_nlp(S, name, IPOPT_OPTIONS)
    SOLVER_KIND[(free, conditioning)] = "symbolic" if C is None else "compiled C (cached)"
    return C or S


@cache
def phase1_solver() -> ca.Function:
    """Phase 1: find a stable orientation of gyro 3 by minimizing the spectral abscissa.

    ``min s`` over (theta3, s) with ``(F - s I)^T P + P (F - s I) + I = 0`` and P > 0 (barrier
    as in the main NLP): s decreases to just above max Re lambda(F); s < 0 gives a stable start.
    """
    x, theta_p, theta = _angles("theta3")
    s = ca.SX.sym("s")
    F = linearized_F_function()(theta)[0]
    P = lyapunov_sym(F - s * ca.SX.eye(3), ca.SX.eye(3))
    f = s - 1e-6 * ca.sum1(ca.log(ca.vertcat(*leading_minors_sym(P))))
    return ca.nlpsol("gyroblock_phase1", "ipopt", {"x": ca.vertcat(x, s), "p": theta_p, "f": f},
                     ipopt_options(tol=1e-8, max_iter=200))
