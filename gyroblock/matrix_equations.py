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
from scipy.linalg import lapack

from .errors import ConvergenceError, ShapeError

__all__ = ["leading_minors_sym", "lyapunov", "lyapunov_sym", "psd_invariants_sym", "solve_care", "sylvester_criterion"]


def solve_care(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: float | np.ndarray, s: np.ndarray | None = None
               ) -> np.ndarray:
    """Stabilizing X of ``a^T X + X a - (X b + s) r^{-1} (b^T X + s^T) + q = 0``.

    The algorithm of :func:`scipy.linalg.solve_continuous_are` (Arnold and Laub's generalized
    Schur method on the extended pencil, with Benner's symplectic balancing), written directly on
    LAPACK so that the 3x3 problems of both design routes cost a quarter of scipy's call:

    1. the extended Hamiltonian pencil ``[[a, 0, b], [-q, -a^T, -s], [s^T, b^T, r]] - lambda
       diag(I, I, 0)``, so that ``r`` is never inverted;
    2. balancing: ``dgebal`` of its magnitudes, made symplectic (``diag(D, D^-1)`` on the state
       and co-state blocks), which removes state scaling (a ``diag(1, 1e6, 1e12)`` change of
       state coordinates leaves the computed solution exact to rounding);
    3. the ``m`` input columns deflated by a QR factorization, leaving a ``2n x 2n`` pencil;
    4. its real generalized Schur form (``dgges``), the ``n`` stable eigenvalues reordered first
       (``dtgsen``), their deflating subspace ``[U1; U2]``;
    5. ``X = U2 U1^{-1}`` by LU, refused when U1 is numerically singular (reciprocal condition
       number below machine epsilon) or ``U1^T U2`` is not symmetric (eigenvalues too close to the
       imaginary axis: the subspace found is not the Lagrangian stable one), then un-scaled.

    Scope and accuracy: any size; the same residuals as scipy to the digit on the SLICOT CAREX
    benchmark (tests/test_matrix_equations.py: the 15 of its 20 cases scipy solves, at scipy's
    tolerances). Speed on the paper's 3x3 problem with a scalar ``r``
    (``python -m gyroblock.bench riccati``, measured on two cores): about 0.25 ms, against 1.1 ms
    for scipy's function and 0.21 ms for the unbalanced Hamiltonian Schur method it replaces (which
    failed CAREX 6, 9, 13 and 15 and broke under state scaling). Both depend on the BLAS threads:
    inside a band scan on a loaded machine (358 solves between other numpy work) a call took
    6.7 ms with OpenBLAS's default threads and 0.30 ms with ``OPENBLAS_NUM_THREADS=1`` (the
    threads' wake-up, not the algorithm; for 3x3 matrices one thread is always enough).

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
    ShapeError
        Inconsistent shapes.
    ConvergenceError
        No stabilizing solution found: not exactly n stable eigenvalues (some on the imaginary
        axis or infinite), U1 singular, or the symmetry check failed.
    """
    H, n, m = _extended_pencil(a, b, q, r, s)
    sca = _balance(H, n, m)
    AA, BB = _deflated(H, n, m)
    U = _stable_subspace(AA, BB, n)
    return _solution(U, n, sca)


def _extended_pencil(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: float | np.ndarray, s: np.ndarray | None
                     ) -> tuple[np.ndarray, int, int]:
    """Step 1 of :func:`solve_care`: ``H = [[a, 0, b], [-q, -a^T, -s], [s^T, b^T, r]]`` (the pencil's
    ``J = diag(I, I, 0)`` is implicit), with n and m; shapes checked, coefficients finite."""
    A = np.asarray(a, float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise ShapeError(f"a must be a non-empty square matrix, got shape {A.shape}")
    n = A.shape[0]
    B = np.asarray(b, float).reshape(n, -1)
    m = B.shape[1]
    Q = np.asarray(q, float)
    R = np.asarray(r, float)
    if Q.shape != (n, n) or R.size != m * m or m == 0:
        raise ShapeError(f"q must be ({n}, {n}) and r ({m}, {m}), got {Q.shape} and {R.shape}")
    n2 = 2 * n
    H = np.zeros((n2 + m, n2 + m))
    H[:n, :n] = A
    H[:n, n2:] = B
    H[n:n2, :n] = -Q
    H[n:n2, n:n2] = -A.T
    H[n2:, n:n2] = B.T
    H[n2:, n2:] = R.reshape(m, m)
    if s is not None:
        S = np.asarray(s, float).reshape(n, m)
        H[n:n2, n2:] = -S
        H[n2:, :n] = S.T
    if not np.all(np.isfinite(H)):
        raise ConvergenceError("the Riccati equation's coefficients are not finite")
    return H, n, m


def _balance(H: np.ndarray, n: int, m: int) -> np.ndarray | None:
    """Step 2 of :func:`solve_care`, in place: ``H`` balanced symplectically; the scaling (None: none).

    ``dgebal`` of ``|H| + |J|`` without its diagonal (J = diag(I, 0) is kept by the similarity),
    its state and co-state scalings made ``D, D^-1``.
    """
    n2 = 2 * n
    Mag = np.abs(H)
    Mag[_diag(n2)] = 1.0
    Mag[_diag(n2 + m)] = 0.0
    d = lapack.dgebal(Mag, scale=1, permute=0)[3]
    sca = None
    if np.any(d != 1.0):
        ld = np.log2(d)
        t = np.round(0.5 * (ld[n:n2] - ld[:n]))
        sca = np.exp2(np.concatenate([t, -t, ld[n2:]]))
        H *= sca[:, None] / sca[None, :]
    return sca


def _deflated(H: np.ndarray, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Step 3 of :func:`solve_care`: the m input columns deflated, rows m: of ``Q^T [H[:, :2n], J[:, :2n]]``
    (``H[:, 2n:] = Q R`` by QR): the ``2n x 2n`` pencil (AA, BB)."""
    n2 = 2 * n
    qr, tau = lapack.dgeqrf(H[:, n2:])[:2]
    W = np.zeros((n2 + m, 2 * n2))
    W[:, :n2] = H[:, :n2]
    W[_diag(n2)[0], n2 + _diag(n2)[1]] = 1.0
    W = lapack.dormqr("L", "T", qr, tau, W, lwork=max(1, 2 * n2 * 64))[0]
    return W[m:, :n2], W[m:, n2:]


def _stable_subspace(AA: np.ndarray, BB: np.ndarray, n: int) -> np.ndarray:
    """Step 4 of :func:`solve_care`: the deflating subspace ``[U1; U2]`` (2n x n) of the n stable
    eigenvalues of the pencil (AA, BB): its real generalized Schur form, stable eigenvalues first.

    Raises ConvergenceError when the QZ iteration fails or there are not exactly n stable eigenvalues.
    """
    AA, BB, _, alphar, _, beta, _, Z, _, info = lapack.dgges(
        _no_sort, AA, BB, jobvsl=0, jobvsr=1, sort_t=0, overwrite_a=1, overwrite_b=1)
    if info != 0:
        raise ConvergenceError(f"the QZ iteration of the Riccati pencil failed (LAPACK dgges info={info})")
    stable = (alphar < 0) & (beta > 0)
    if int(stable.sum()) != n:
        raise ConvergenceError(
            f"the Hamiltonian pencil has {int(stable.sum())} stable eigenvalues, expected {n}: no stabilizing solution"
        )
    return lapack.dtgsen(stable.astype(np.int32), AA, BB, Z, Z, ijob=0, wantq=0, wantz=1)[6]


def _solution(U: np.ndarray, n: int, sca: np.ndarray | None) -> np.ndarray:
    """Step 5 of :func:`solve_care`: ``X = U2 U1^{-1}`` by LU, un-scaled and symmetrized, with scipy's two
    checks (U1 not numerically singular, ``U1^T U2`` symmetric), each a ConvergenceError."""
    U1, U2 = U[:n, :n], U[n:, :n]
    lu, piv, info = lapack.dgetrf(U1)
    rcond = lapack.dgecon(lu, float(np.abs(U1).sum(axis=0).max()), norm="1")[0] if info == 0 else 0.0
    if not rcond >= _EPS:
        raise ConvergenceError(f"no finite stabilizing solution: U1 is singular (reciprocal condition {rcond:.1e})")
    X = lapack.dgetrs(lu, piv, np.ascontiguousarray(U2.T), trans=1)[0].T
    if sca is not None:
        X = X * (sca[:n, None] * sca[None, :n])
    sym = U1.T @ U2
    if np.abs(sym - sym.T).sum(axis=0).max() > max(np.spacing(1000.0), 0.1 * np.abs(sym).sum(axis=0).max()):
        raise ConvergenceError("the Hamiltonian pencil has eigenvalues too close to the imaginary axis")
    return 0.5 * (X + X.T)


_EPS = float(np.finfo(float).eps)


def _no_sort(*_: float) -> None:
    """dgges's selection callback, unused (sort_t=0: the reordering is dtgsen's)."""


def _diag(k: int) -> tuple[np.ndarray, np.ndarray]:
    i = np.arange(k)
    return i, i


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


def psd_invariants_sym(S: ca.SX) -> list[ca.SX]:
    """The coefficients (trace, sum of the principal 2x2 minors, determinant) of a symbolic
    symmetric 3x3 matrix's characteristic polynomial: all >= 0 iff S is positive *semi*definite.

    ``det(lambda I - S) = lambda^3 - e1 lambda^2 + e2 lambda - e3`` with e_k the elementary
    symmetric functions of the eigenvalues; for real eigenvalues e1, e2, e3 >= 0 iff every
    eigenvalue is >= 0 (by Descartes' rule, a negative root would need a sign change of the
    polynomial in -lambda). The leading minors (:func:`leading_minors_sym`) are no such test with
    ">= 0": two negative eigenvalues can pass it.
    """
    e2 = (S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0] + S[0, 0] * S[2, 2] - S[0, 2] * S[2, 0]
          + S[1, 1] * S[2, 2] - S[1, 2] * S[2, 1])
    return [S[0, 0] + S[1, 1] + S[2, 2], e2, ca.det(S)]


def leading_minors_sym(S: ca.SX) -> list[ca.SX]:
    """Leading principal minors of a symbolic 3x3 matrix (Sylvester's criterion as expressions)."""
    return [S[0, 0], S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0], ca.det(S)]
