"""The paper's Riccati equations (9): right-hand side, steady state by ODE and by ARE, the LQR gain.

``A' = C^T A + A C + Q - (A b + N)(A b + N)^T / R`` on the reduced system (7)
(:class:`gyroblock.model.ReducedSystem`): :func:`riccati_ode_solution` integrates it from A = 0
as the paper did, :func:`riccati_are_solution` solves A' = 0 directly
(:func:`gyroblock.matrix_equations.solve_care`), and :func:`lqr_gain` gives U = -K y.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConvergenceError
from ..matrix_equations import solve_care
from ..model import ReducedSystem

__all__ = ["lqr_gain", "riccati_are_solution", "riccati_ode_solution", "riccati_rhs"]


def riccati_rhs(A: np.ndarray, system: ReducedSystem) -> np.ndarray:
    """Right-hand side of the Riccati equations (9) in matrix form.

    ``A' = C^T A + A C + Q - (A b + N)(A b + N)^T / R``; for the paper's placement and a_j
    weights this is, entry by entry, the six printed equations (9).
    """
    Ab = A @ system.b + system.N
    return system.C.T @ A + A @ system.C + system.Q - np.outer(Ab, Ab) / system.R


_IU = np.triu_indices(3)


def _sym_from_vec(v: np.ndarray) -> np.ndarray:
    A = np.zeros((3, 3))
    A[_IU] = v
    return A + np.triu(A, 1).T


def riccati_ode_solution(
    system: ReducedSystem, tol: float = 1e-12, segment: float = 25.0, max_time: float = 5000.0
) -> tuple[np.ndarray, float]:
    """Integrate (9) from A(0) = 0 to steady state, as the paper did.

    Integration proceeds in segments of ``segment`` (tau units) until
    ``max |A'| < tol * max(1, max |A|)^2`` (relative to the quadratic term of (9): near
    rank W < 3 the entries of A grow large and A'= 0 is met only to rounding of |A|^2).

    Returns
    -------
    A : (3, 3) ndarray
    tau_end : float
        Integration time needed.

    Raises
    ------
    ConvergenceError
        If no steady state is reached by ``max_time``.
    """

    from scipy.integrate import solve_ivp  # lazy: scipy.integrate takes 0.25 s of every import gyroblock

    def f(_t: float, v: np.ndarray) -> np.ndarray:
        return riccati_rhs(_sym_from_vec(v), system)[_IU]

    v = np.zeros(6)
    t = 0.0
    while t < max_time:
        sol = solve_ivp(f, (t, t + segment), v, method="DOP853", rtol=1e-13, atol=1e-14)
        if not sol.success:  # pragma: no cover - scipy failure path
            raise ConvergenceError(f"Riccati integration failed at tau={t}: {sol.message}")
        v = sol.y[:, -1]
        t += segment
        if not np.all(np.isfinite(v)):
            raise ConvergenceError(f"Riccati integration diverged by tau={t}")
        if np.max(np.abs(f(t, v))) < tol * max(1.0, np.max(np.abs(v))) ** 2:
            return _sym_from_vec(v), t
    raise ConvergenceError(f"Riccati equations (9) did not reach steady state (|A'| < {tol} max|A|^2) by tau={max_time}")


def riccati_are_solution(system: ReducedSystem) -> np.ndarray:
    """Stabilizing solution of the algebraic Riccati equation (9) with A' = 0.

    ``C^T A + A C + Q - (A b + N)(A b + N)^T / R = 0`` (:func:`gyroblock.matrix_equations.solve_care`).

    Raises
    ------
    ConvergenceError
        If the Hamiltonian has eigenvalues on the imaginary axis (no stabilizing solution).
    """
    return solve_care(system.C, system.b, system.Q, system.R, system.N)


def lqr_gain(A: np.ndarray, system: ReducedSystem) -> np.ndarray:
    """K with U = -K y = -(1/R)(b^T A + N^T) y (for a_3 = R: U = -(1/a3)(A13 y1 + A23 y2 + A33 y3))."""
    return (system.b @ A + system.N) / system.R
