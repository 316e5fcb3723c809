"""The design NLP, built once per free set: J = trace(W P) over the free Euler angles.

For the linearized closed loop y' = F y (tau units, F = -M^{-1} N_in of
:func:`gyroblock.model.linearized_F_function`) the cost of criterion (8) from y(0) = y0 is
``y0^T P y0`` with ``F^T P + P F + (I + F^T diag(a) F) = 0``
(:func:`gyroblock.matrix_equations.lyapunov_sym`), and the objective is ``J = trace(W P)``.

Stability is a constraint enforced as a barrier: the log of P's leading principal minors is NaN
outside the stable set (and where M is singular), so IPOPT's line search cuts back every step that
would leave it; its weight mu = 1e-12 moves J by far less than the solver tolerance. P > 0 is
equivalent to F Hurwitz because I + F^T diag(a) F > 0. The conditioning constraints
``M M^T - s^2 I >= 0`` and ``N_in N_in^T - s^2 I >= 0`` (the coefficients of their
characteristic polynomials, :func:`gyroblock.matrix_equations.psd_invariants_sym`) bound the
smallest singular values of the output- and input-axis matrices from below.

All nine angles are inputs; the free set picks which of them are the NLP variables ``x`` and the
others, with the weights, W, the bounds, mu and the objective scale, are the NLP parameters
``p``, so one solver serves every point of a sweep. The objective is ``J / J_scale`` plus the
barrier: J of the near-singular designs reaches 1e7, and a solver's absolute tolerance on the
gradient must not depend on J's magnitude (``J_scale = 1`` for the grid starts, J of the start
for warm starts).

Two solvers per free set: IPOPT (:func:`solver`, every start from the grid and every
constrained problem) and, for the unconstrained gyro-3 problem warm-started from a neighbouring
optimum, CasADi's ``sqpmethod`` with the ``qrqp`` QP solver and the exact Hessian
(:func:`sqp_solver`): a warm point converges in 2-6 Newton steps, and without IPOPT's per-solve
set-up it takes about a tenth of IPOPT's time (measured by ``make bench``). Its result is
accepted only when it is verified and the Newton decrement (:func:`derivatives`) says it is a
minimum; otherwise IPOPT solves from the same start. All of them run on CasADi-generated C
compiled into the cache of :mod:`gyroblock.codegen` when a compiler is available.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import casadi as ca

from ..codegen import compile_function, compile_nlp, compiled_library
from ..layout import Layout
from ..matrix_equations import leading_minors_sym, lyapunov_sym, psd_invariants_sym
from ..model import linearized_F_function
from ..solver_options import ipopt_options

__all__ = ["ANGLES", "BARRIER_MU", "FALLBACK_OPTIONS", "FREE_ANGLES", "FREE_IDX", "FREE_SETS", "NLP_P", "IPOPT_OPTIONS", "SOLVER_KIND", "SQP_OPTIONS",
           "derivatives",
           "nlp_parts", "phase1_solver", "solver", "sqp_solver"]

#: the nine angles of a block of three gyros, in the order of every angle vector of the design
ANGLES = Layout(gyro1=3, gyro2=3, gyro3=3)
#: the parameter vector ``p`` of the design NLPs: the nine angles (rad; the free ones are
#: overwritten by x), the weights a_j, vec(W) (column-major), the conditioning bounds, the barrier
#: weight and the objective scale
NLP_P = Layout(theta=9, a=3, W=9, s_out=1, s_in=1, mu=1, J_scale=1)
#: the free sets of :func:`gyroblock.design`, each as the (gyro, angle) pieces it frees
FREE_ANGLES = {
    "theta3": (("gyro3", 0), ("gyro3", 1), ("gyro3", 2)),
    "theta21+theta3": (("gyro2", 0), ("gyro3", 0), ("gyro3", 1), ("gyro3", 2)),
    "gyro2+gyro3": (("gyro2", 0), ("gyro2", 1), ("gyro2", 2), ("gyro3", 0), ("gyro3", 1), ("gyro3", 2)),
}
FREE_SETS = tuple(FREE_ANGLES)
#: positions, in :data:`ANGLES`, of the free variables of each free set
FREE_IDX = {free: tuple(ANGLES.index(g, k) for g, k in pieces) for free, pieces in FREE_ANGLES.items()}
#: weight of the log barrier on P's leading minors
BARRIER_MU = 1e-12

#: IPOPT options of the design NLP. tol 1e-10 converges well-conditioned points to
#: J/J_lqr - 1 ~ 1e-12; near-singular optima (n13 -> 0, J ~ 1e3) need the acceptable exit
#: (measured: 40-80 iterations); the slowest successful solves take ~80 iterations. The
#: conditioning constraints are met to 1e-9 (IPOPT's defaults, 1e-4 and 1e-2 at the acceptable
#: level, let sigma_min fall 1e-4 below its bound, which the independent check then rejects).
IPOPT_OPTIONS = ipopt_options(tol=1e-10, max_iter=150, acceptable_tol=1e-7, acceptable_iter=5, constr_viol_tol=1e-9,
                              acceptable_constr_viol_tol=1e-9)

#: IPOPT options of the fallback after a failed warm sqpmethod solve: the same tolerances, 30
#: iterations (a warm start converges in a few, or not at all: measured over the 1 deg sweep,
#: the fallbacks that did not converge in 30 did not in 150 either)
FALLBACK_OPTIONS = ipopt_options(tol=1e-10, max_iter=30, acceptable_tol=1e-7, acceptable_iter=5, constr_viol_tol=1e-9,
                                 acceptable_constr_viol_tol=1e-9)

#: sqpmethod options of the warm solves: exact Hessian convexified by reflecting negative
#: eigenvalues (a Newton step that always descends), qrqp for the unconstrained QP, a backtracking
#: line search long enough to cut a step back into the stable set (the barrier is NaN outside it);
#: 40 iterations (warm points need 2-6, near-singular ones up to ~30).
SQP_OPTIONS = {
    "qpsol": "qrqp", "qpsol_options": {"print_iter": False, "print_header": False, "error_on_fail": False},
    "hessian_approximation": "exact", "convexify_strategy": "eigen-reflect", "max_iter": 40, "max_iter_ls": 12,
    "tol_pr": 1e-12, "tol_du": 1e-10, "min_step_size": 1e-12, "print_iteration": False, "print_header": False,
    "print_status": False, "print_time": False, "error_on_fail": False, "show_eval_warnings": False,
    "calc_lam_p": False,
}

#: how each built solver evaluates its functions: "compiled C (cached)" or "symbolic"
SOLVER_KIND: dict[tuple[str, bool], str] = {}


def _angles(free: str) -> tuple[ca.SX, ca.SX, dict[str, ca.SX]]:
    """(x, p, pieces): the free angles, the parameter vector of :data:`NLP_P` and its pieces by
    name, with ``pieces["theta_used"]`` the 9 angles the model uses (the given ones, the free ones
    from x)."""
    idx = FREE_IDX[free]
    x = ca.SX.sym("x", len(idx))
    p, pieces = NLP_P.symbols()
    th = [pieces["theta"][i] for i in range(ANGLES.size)]
    for k, i in enumerate(idx):
        th[i] = x[k]
    return x, p, {**pieces, "theta_used": ca.vertcat(*th)}


@cache
def nlp_parts(free: str = "theta3", conditioning: bool = False) -> dict[str, Any]:
    """The NLP over the free angles (radians) as expressions: x, p, J, f = J/J_scale + barrier, g, P, F.

    ``p`` laid out by :data:`NLP_P`.
    """
    x, p, par = _angles(free)
    theta = par["theta_used"]
    a, Wj, s_out, s_in, mu, scale = (par["a"], ca.reshape(par["W"], 3, 3), par["s_out"], par["s_in"], par["mu"],
                                      par["J_scale"])
    F, M, Nin = linearized_F_function()(theta)
    Q = ca.SX.eye(3) + ca.mtimes([F.T, ca.diag(a), F])
    P = lyapunov_sym(F, Q)
    J = ca.sum1(ca.sum2(Wj * P))
    barrier = -mu * ca.sum1(ca.log(ca.vertcat(*leading_minors_sym(P))))
    g = ca.vertcat(
        *psd_invariants_sym(ca.mtimes(M, M.T) - s_out**2 * ca.SX.eye(3)),
        *psd_invariants_sym(ca.mtimes(Nin, Nin.T) - s_in**2 * ca.SX.eye(3)),
    ) if conditioning else ca.SX(0, 1)
    return {"x": x, "p": p, "J": J, "f": J / scale + barrier, "g": g, "P": P, "F": F}


@cache
def solver(free: str = "theta3", conditioning: bool = False, fallback: bool = False) -> ca.Function:
    """The IPOPT solver of a free set, built once per process (compiled when possible).

    ``fallback`` selects :data:`FALLBACK_OPTIONS` (the same NLP and compiled code).
    """
    parts = nlp_parts(free, conditioning)
    nlp = {"x": parts["x"], "p": parts["p"], "f": parts["f"], "g": parts["g"]}
    name = f"gyroblock_design_{free.replace('+', '_')}{'_cond' if conditioning else ''}"
    opts = FALLBACK_OPTIONS if fallback else IPOPT_OPTIONS
    S = ca.nlpsol(name, "ipopt", nlp, dict(opts))
    C = compile_nlp(S, name, opts)
    SOLVER_KIND[(free, conditioning)] = "symbolic" if C is None else "compiled C (cached)"
    return C or S


@cache
def sqp_solver(free: str = "theta3") -> ca.Function:
    """The sqpmethod solver of the unconstrained problem of a free set (compiled when possible).

    Building it also builds what a warm solve may need next (:func:`derivatives`, the IPOPT
    fallback), so that their one-time set-up is not paid in the middle of a sweep.
    """
    derivatives(free)
    solver(free, False, True)
    parts = nlp_parts(free, False)
    nlp = {"x": parts["x"], "p": parts["p"], "f": parts["f"]}
    name = f"gyroblock_sqp_{free.replace('+', '_')}"
    S = ca.nlpsol(name, "sqpmethod", nlp, dict(SQP_OPTIONS))
    lib = compiled_library(lambda fn: S.generate_dependencies(fn, {"with_header": False}), name)
    if lib is not None:
        try:
            C = ca.nlpsol(name, "sqpmethod", str(lib), dict(SQP_OPTIONS))
            SOLVER_KIND[(f"sqp:{free}", False)] = "compiled C (cached)"
            return C
        except RuntimeError:  # a library that does not load: keep the symbolic solver
            pass
    SOLVER_KIND[(f"sqp:{free}", False)] = "symbolic"
    return S


@cache
def derivatives(free: str = "theta3") -> ca.Function:
    """``(x, p) -> (f, grad f, hess f)`` of the unconstrained NLP (compiled when possible).

    For the Newton decrement ``grad^T hess^{-1} grad`` that accepts a warm solve as a minimum.
    """
    parts = nlp_parts(free, False)
    x, f = parts["x"], parts["f"]
    H, g = ca.hessian(f, x)
    fun = ca.Function(f"gyroblock_newton_{free.replace('+', '_')}", [x, parts["p"]], [f, g, H])
    return compile_function(fun) or fun


@cache
def phase1_solver() -> ca.Function:
    """Phase 1: find a stable orientation of gyro 3 by minimizing the spectral abscissa.

    ``min s`` over (theta3, s) with ``(F - s I)^T P + P (F - s I) + I = 0`` and P > 0 (barrier
    as in the main NLP): s decreases to just above max Re lambda(F); s < 0 gives a stable start.
    """
    x, _, par = _angles("theta3")
    s = ca.SX.sym("s")
    F = linearized_F_function()(par["theta_used"])[0]
    P = lyapunov_sym(F - s * ca.SX.eye(3), ca.SX.eye(3))
    f = s - 1e-6 * ca.sum1(ca.log(ca.vertcat(*leading_minors_sym(P))))
    opts = ipopt_options(tol=1e-8, max_iter=200)
    S = ca.nlpsol("gyroblock_phase1", "ipopt", {"x": ca.vertcat(x, s), "p": par["theta"], "f": f}, dict(opts))
    C = compile_nlp(S, "gyroblock_phase1", opts)
    SOLVER_KIND[("phase1", False)] = "symbolic" if C is None else "compiled C (cached)"
    return C or S
