"""The design NLPs of an n-gyro block (CasADi + IPOPT), built once per (n, free set, criterion).

Criteria, for identical gyros (the floor and noise are then one shape, :mod:`.floor`):

* ``"floor"`` — ``f = trace(G G^T)``, ``G = (L N_in)^{-1} L`` the static estimate's gain: the
  isotropic static floor and the per-sample noise of the least-squares estimate are both this
  times a budget's constant (for L = N_in^T, f = trace((N_in^T N_in)^{-1}) >= 9/n, equality iff
  N_in^T N_in = (n/3) I).
* ``"one-failure"`` — ``min t`` subject to ``t >= trace(G_k G_k^T)`` for every k, G_k the gain of
  the n - 1 gyros left when gyro k is lost: the worst floor after any one failure.
* ``"transient"`` — J = trace(P) of criterion (8) along the n-gyro ``y' = F y``
  (:func:`gyroblock.redundancy.model.n_gyro_cost_function`), with P > 0 (F Hurwitz) kept by a
  log barrier on P's leading minors (NaN outside the stable set, so the line search cuts back)
  and the conditioning constraints ``M^T M - s^2 I >= 0``, ``N_in^T N_in - s^2 I >= 0`` (their
  characteristic coefficients, :func:`gyroblock.matrix_equations.psd_invariants_sym`).
* the floor criteria *capped* — the same objectives subject to ``J <= J_cap`` (with the barrier):
  the floor-optimal input axes (``N_in^T N_in = (n/3) I``) never give an asymptotically stable
  inverse problem: with L = N_in^T, ``F = -(n/3)(N_in^T M)^{-1}`` and
  ``trace(N_in^T M) = sum_i n^i_2 . n^i_1 = 0``, so the eigenvalues of ``N_in^T M`` cannot all
  have positive real parts; a working block trades floor for J.

NLPs are ``{'x', 'f', 'g', 'p'}`` dicts; ``p`` carries the given angles (rad), W's diagonal,
the weights a, the conditioning bound s and the barrier weight mu.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import casadi as ca

from ..layout import Layout
from ..matrix_equations import leading_minors_sym, lyapunov_sym, psd_invariants_sym
from ..solver_options import ipopt_options
from .model import axes_F_n_function, axes_of, combination_matrix

__all__ = ["CRITERIA", "IPOPT_OPTIONS", "TRANSIENT_OPTIONS", "cost_function", "design_nlp", "design_solver", "gain_trace", "nlp_layout"]

#: the criteria of the n-gyro design
CRITERIA = ("floor", "transient", "one-failure")
#: IPOPT options: tol 1e-13 so that N_in^T N_in of the floor optimum is (n/3) I to ~1e-10
IPOPT_OPTIONS = ipopt_options(tol=1e-13, max_iter=300, acceptable_tol=1e-9, acceptable_iter=10,
                              constr_viol_tol=1e-10)
#: IPOPT options of the transient and capped problems (J ~ 10, barrier-bounded; constraints to 1e-9)
TRANSIENT_OPTIONS = ipopt_options(tol=1e-10, max_iter=200, acceptable_tol=1e-7, acceptable_iter=5, constr_viol_tol=1e-9,
                             acceptable_constr_viol_tol=1e-9)
#: weight of the log barrier on P's leading minors
BARRIER_MU = 1e-10


def nlp_layout(n: int) -> Layout:
    """The parameter vector ``p``: every angle (rad; the free ones are overwritten by x), W's diagonal,
    the weights a of (8), the conditioning bound s, the barrier weight mu, the cap on J and the
    largest |cos| allowed between two input axes."""
    return Layout(theta=3 * n, gw=n, a=3, s=1, mu=1, J_cap=1, c_max=1)


def gain_trace(N_in: Any, M: Any, gw: Any, combination: str) -> Any:
    """``trace(G G^T)``, ``G = (L N_in)^{-1} L`` (SX): the floor and noise factor of identical gyros."""
    L = combination_matrix(M, N_in, gw, combination)
    G = ca.solve(ca.mtimes(L, N_in), L)
    return ca.sumsqr(G)


def _drop(A: Any, k: int) -> Any:
    n = A.shape[0]
    return ca.vertcat(*[A[i, :] for i in range(n) if i != k])


def _J_and_barrier(M: Any, N_in: Any, S: Any, gw: Any, a: Any, mu: Any, combination: str) -> tuple[Any, Any]:
    n = M.shape[0]
    F = axes_F_n_function(n, combination)(M, N_in, S, gw)[0]
    P = lyapunov_sym(F, ca.SX.eye(3) + ca.mtimes([F.T, ca.diag(a), F]))
    barrier = -mu * ca.sum1(ca.log(ca.vertcat(*leading_minors_sym(P))))
    return ca.trace(P), barrier


@cache
def design_nlp(n: int, free: tuple[bool, ...], criterion: str, combination: str = "rate",
               capped: bool = False, separated: bool = False) -> dict[str, Any]:
    """The NLP over the free angles (``free``: (3n,) mask) as expressions: x, p, f, g.

    For ``"one-failure"`` the last entry of x is the epigraph variable t. ``capped`` (the floor
    criteria) adds ``J <= J_cap`` and the stability barrier: a block whose inverse problem works.
    """
    lay = nlp_layout(n)
    p, par = lay.symbols()
    idx = [i for i, f in enumerate(free) if f]
    x = ca.SX.sym("x", len(idx))
    th = [par["theta"][i] for i in range(3 * n)]
    for k, i in enumerate(idx):
        th[i] = x[k]
    M, N_in, S = axes_of(ca.vertcat(*th), n)
    gw = par["gw"]
    g = ca.SX(0, 1)
    J, barrier = _J_and_barrier(M, N_in, S, gw, par["a"], par["mu"], combination)
    if criterion == "floor":
        f = gain_trace(N_in, M, gw, combination)
    elif criterion == "one-failure":
        t = ca.SX.sym("t")
        x = ca.vertcat(x, t)
        f = t
        g = ca.vertcat(*[t - gain_trace(_drop(N_in, k), _drop(M, k), _drop(gw, k), combination) for k in range(n)])
    else:
        f = J + barrier
        s2 = par["s"] ** 2 * ca.SX.eye(3)
        g = ca.vertcat(*psd_invariants_sym(ca.mtimes(M.T, M) - s2), *psd_invariants_sym(ca.mtimes(N_in.T, N_in) - s2))
    if capped and criterion != "transient":
        f = f + barrier
        g = ca.vertcat(g, (par["J_cap"] - J) / par["J_cap"])
    if separated:
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
        g = ca.vertcat(g, *[par["c_max"] ** 2 - ca.dot(N_in[i, :], N_in[j, :]) ** 2 for i, j in pairs])
    return {"x": x, "p": p, "f": f, "g": g, "J": J}


@cache
def design_solver(n: int, free: tuple[bool, ...], criterion: str, combination: str = "rate",
                  capped: bool = False, separated: bool = False) -> ca.Function:
    """IPOPT on :func:`design_nlp` (``g >= 0``)."""
    parts = design_nlp(n, free, criterion, combination, capped, separated)
    nlp = {k: parts[k] for k in ("x", "p", "f", "g")}
    opts = IPOPT_OPTIONS if criterion != "transient" and not capped else TRANSIENT_OPTIONS
    name = f"gyroblock_redundant_{criterion.replace('-', '_')}_{n}{'_capped' if capped else ''}{'_sep' if separated else ''}"
    return ca.nlpsol(name, "ipopt", nlp, dict(opts))


@cache
def cost_function(n: int, free: tuple[bool, ...], combination: str = "rate") -> ca.Function:
    """``(x, p) -> J`` of the NLPs (for screening starts)."""
    parts = design_nlp(n, free, "floor", combination)
    return ca.Function("redundant_J", [parts["x"], parts["p"]], [parts["J"]], ["x", "p"], ["J"])
