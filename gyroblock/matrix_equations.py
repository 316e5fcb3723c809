"""Matrix equations of both design routes: Riccati, Lyapunov, Sylvester's criterion.

One home for the linear-algebra kernels that the paper's route (:mod:`gyroblock.paper_method`)
and the direct design (:mod:`gyroblock.direct_design`) share:

* :func:`solve_care` — the stabilizing solution of the continuous algebraic Riccati equation
  with a cross term, the steady state of the paper's Riccati equations (9);
* :func:`lyapunov` / :func:`lyapunov_sym` — the cost matrix P of a linear closed loop,
  ``F^T P + P F + Q = 0``, numerically and as a CasADi expression (the NLP's objective);
* :func:`sylvester_criterion` / :func:`leading_minors_sym` — positive definiteness by the leading
  principal minors (the paper's admissibility test, and the NLP's stability barrier).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.linalg as sla

from .errors import ConvergenceError

__all__ = ["leading_minors_sym", "lyapunov", "lyapunov_sym", "solve_care", "sylvester_criterion"]


def solve_care(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: float | np.ndarray, s: np.ndarray | None = None
               ) -> np.ndarray:
    """Stabilizing X of ``a^T X + X a - (X b + s) r^{-1} (b^T X + s^T) + q = 0``.

    Laub's Schur method on the Hamiltonian ``[[a~, -b r^{-1} b^T], [-q~, -a~^T]]`` with the
    cross term removed (``a~ = a - b r^{-1} s^T``, ``q~ = q - s r^{-1} s^T``):
    ``X = U_2 U_1^{-1}`` from the ordered real Schur form's stable invariant subspace.

    Parameters
    ----------
    a : (n, n) ndarray
    b : (n,) or (n, m) ndarray
    q : (n, n) ndarray
        Symmetric.
    r : float or (m, m) ndarray
        Symmetric positive definite.
    s : (n,) or (n, m) ndarray, optional
        Cross term (default 0).

    Returns
    -------
    X : (n, n) ndarray
        Symmetric.

    Raises
    ------
    ConvergenceError
        If the Hamiltonian has eigenvalues on the imaginary axis (no stabilizing solution).
    """
    a = np.asarray(a, float)
    n = a.shape[0]
    B = np.asarray(b, float).reshape(n, -1)
    R = np.atleast_2d(np.asarray(r, float))
    S = np.zeros_like(B) if s is None else np.asarray(s, float).reshape(n, -1)
    Rinv_Bt = np.linalg.solve(R, B.T)
    Rinv_St = np.linalg.solve(R, S.T)
    at = a - B @ Rinv_St
    qt = np.asarray(q, float) - S @ Rinv_St
    H = np.block([[at, -B @ Rinv_Bt], [-qt, -at.T]])
    _, Z, sdim = sla.schur(H, output="real", sort="lhp")
    if sdim != n:
        raise ConvergenceError(f"the Hamiltonian has {sdim} stable eigenvalues, expected {n}: no stabilizing solution")
    U1, U2 = Z[:n, :n], Z[n:, :n]
    X = np.linalg.solve(U1.T, U2.T).T
    return 0.5 * (X + X.T)


def lyapunov(F: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """P with ``F^T P + P F + Q = 0`` (symmetrized).

    Finite but meaningless for a non-Hurwitz F: callers check stability (eigenvalues of F in
    the open left half-plane, equivalently P > 0 when Q > 0).
    """
    P = sla.solve_continuous_lyapunov(np.asarray(F, float).T, -np.asarray(Q, float))
    return 0.5 * (P + P.T)


_IU = [(i, j) for i in range(3) for j in range(i, 3)]


def lyapunov_sym(F: ca.SX, Q: ca.SX) -> ca.SX:
    """Symbolic 3x3 P with ``F^T P + P F + Q = 0``.

    The Lyapunov operator on the six unknowns of the symmetric P, solved as a 6x6 linear system
    (CasADi ``solve``), so that J = trace(P) is an explicit expression of the orientation.
    """
    cols = []
    for i, j in _IU:
        E = ca.SX.zeros(3, 3)
        E[i, j] = 1
        E[j, i] = 1
        L = ca.mtimes(F.T, E) + ca.mtimes(E, F)
        cols.append(ca.vertcat(*[L[k, l] for k, l in _IU]))
    p6 = ca.solve(ca.horzcat(*cols), -ca.vertcat(*[Q[k, l] for k, l in _IU]))
    P = ca.SX.zeros(3, 3)
    for v, (i, j) in enumerate(_IU):
        P[i, j] = p6[v]
        P[j, i] = p6[v]
    return P


def sylvester_criterion(A: np.ndarray) -> bool:
    """Sylvester's criterion for a symmetric 3x3 A: A11 > 0, A11 A22 - A12^2 > 0, det A > 0."""
    A = np.asarray(A, dtype=float)
    return bool(A[0, 0] > 0 and np.linalg.det(A[:2, :2]) > 0 and np.linalg.det(A) > 0)


def leading_minors_sym(S: ca.SX) -> list[ca.SX]:
    """Leading principal minors of a symbolic 3x3 matrix (Sylvester's criterion as expressions)."""
    return [S[0, 0], S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0], ca.det(S)]
