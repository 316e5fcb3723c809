"""Tests of gyroblock.matrix_equations.solve_care on the SLICOT CAREX benchmark, in the style of
scipy's ``scipy/linalg/tests/test_solvers.py`` (``TestSolveContinuousAre``).

The cases are CAREX examples 1-20 with their default parameters, from

    P. Benner, A. J. Laub, V. Mehrmann: "A Collection of Benchmark Examples for the Numerical
    Solution of Algebraic Riccati Equations I: Continuous-Time Case", Tech. Report SPC 95_22,
    Fak. f. Mathematik, TU Chemnitz-Zwickau (Germany), 1995,

as scipy's test suite transcribes them (examples 6, 15 and 18 are read from the data files scipy
ships with its tests). The required residual digits are scipy's own (``min_decimal``): the
solver must be as accurate as scipy on every case scipy solves. Examples 12, 17, 19 and 20 are
scipy's known failures (residuals the size of the data) and are not part of the stated scope;
example 7 is checked against its closed-form solution instead of the residual, which is large
only because x11 = 2e12.
"""

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

import gyroblock as gb
from gyroblock.conventions import base_orientation
from gyroblock.matrix_equations import solve_care
from gyroblock.model import reduced_system

DATA = Path(sla.__file__).parent / "tests" / "data"


def _carex(k):
    d = np.load(DATA / f"carex_{k}_data.npz")
    return d["A"], d["B"], d["Q"], d["R"]


# (CAREX example number, a, b, q, r, residual digits required: scipy's min_decimal)
CASES = [
    (1, np.diag([1.0], 1), np.array([[0.0], [1.0]]), np.diag([1.0, 2.0]), 1.0, 14),
    (2, np.array([[4, 3], [-4.5, -3.5]]), np.array([[1.0], [-1.0]]), np.array([[9, 6], [6, 4.0]]), 1.0, 12),
    (3, np.array([[0, 1, 0, 0], [0, -1.89, 0.39, -5.53], [0, -0.034, -2.98, 2.43], [0.034, -0.0011, -0.99, -0.21]]),
     np.array([[0, 0], [0.36, -1.6], [-0.95, -0.032], [0.03, 0]]),
     np.array([[2.313, 2.727, 0.688, 0.023], [2.727, 4.271, 1.148, 0.323], [0.688, 1.148, 0.313, 0.102],
               [0.023, 0.323, 0.102, 0.083]]), np.eye(2), 13),
    (4, np.array([[-0.991, 0.529, 0, 0, 0, 0, 0, 0], [0.522, -1.051, 0.596, 0, 0, 0, 0, 0],
                  [0, 0.522, -1.118, 0.596, 0, 0, 0, 0], [0, 0, 0.522, -1.548, 0.718, 0, 0, 0],
                  [0, 0, 0, 0.922, -1.64, 0.799, 0, 0], [0, 0, 0, 0, 0.922, -1.721, 0.901, 0],
                  [0, 0, 0, 0, 0, 0.922, -1.823, 1.021], [0, 0, 0, 0, 0, 0, 0.922, -1.943]]),
     np.array([[3.84, 4.00, 37.60, 3.08, 2.36, 2.88, 3.08, 3.00],
               [-2.88, -3.04, -2.80, -2.32, -3.32, -3.82, -4.12, -3.96]]).T * 0.001,
     np.array([[1.0, 0, 0, 0, 0.5, 0, 0, 0.1], [0, 1.0, 0, 0, 0.1, 0, 0, 0], [0, 0, 1.0, 0, 0, 0.5, 0, 0],
               [0, 0, 0, 1.0, 0, 0, 0, 0], [0.5, 0.1, 0, 0, 0.1, 0, 0, 0], [0, 0, 0.5, 0, 0, 0.1, 0, 0],
               [0, 0, 0, 0, 0, 0, 0.1, 0], [0.1, 0, 0, 0, 0, 0, 0, 0.1]]), np.eye(2), 14),
    (5, np.array([[-4.019, 5.120, 0, 0, -2.082, 0, 0, 0, 0.870], [-0.346, 0.986, 0, 0, -2.340, 0, 0, 0, 0.970],
                  [-7.909, 15.407, -4.069, 0, -6.450, 0, 0, 0, 2.680],
                  [-21.816, 35.606, -0.339, -3.870, -17.800, 0, 0, 0, 7.390],
                  [-60.196, 98.188, -7.907, 0.340, -53.008, 0, 0, 0, 20.400],
                  [0, 0, 0, 0, 94.000, -147.200, 0, 53.200, 0], [0, 0, 0, 0, 0, 94.000, -147.200, 0, 0],
                  [0, 0, 0, 0, 0, 12.800, 0.000, -31.600, 0], [0, 0, 0, 0, 12.800, 0.000, 0.000, 18.800, -31.600]]),
     np.array([[0.010, -0.011, -0.151], [0.003, -0.021, 0], [0.009, -0.059, 0], [0.024, -0.162, 0],
               [0.068, -0.445, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]), np.eye(9), np.eye(3), 11),
    (6, *_carex(6), 6),
    (8, np.diag([-0.1, -0.02]), np.array([[0.100, 0.000], [0.001, 0.010]]), np.array([[100, 1000], [1000, 10000.0]]),
     np.ones((2, 2)) + np.diag([1e-6, 0]), 5),
    (9, np.array([[0, 1e6], [0, 0]]), np.array([[0.0], [1.0]]), np.eye(2), 1.0, 7),
    (10, np.array([[1.0000001, 1], [1.0, 1.0000001]]), np.eye(2), np.eye(2), np.eye(2), 14),
    (11, np.array([[3, 1.0], [4, 2]]), np.array([[1.0], [1]]), np.array([[-11, -5], [-5, -2.0]]), 1.0, 14),
    (13, np.array([[0, 0.4, 0, 0], [0, 0, 0.345, 0], [0, -0.524e6, -0.465e6, 0.262e6], [0, 0, 0, -1e6]]),
     np.array([[0, 0, 0, 1e6]]).T, np.diag([1.0, 0, 1, 0]), 1.0, 9),
    (14, np.array([[-1e-6, 1, 0, 0], [-1, -1e-6, 0, 0], [0, 0, 1e-6, 1], [0, 0, -1, 1e-6]]), np.ones((4, 1)),
     np.ones((4, 4)), 1.0, 14),
    (15, *_carex(15), 13),
    (16, np.eye(64, k=-1) - 2 * np.eye(64) + np.rot90(sla.block_diag(1, np.zeros((62, 62)), 1)) + np.eye(64, k=1),
     np.eye(64), np.eye(64), np.eye(64), 14),
    (18, *_carex(18), 12),
]


def care_residual(x, a, b, q, r, s=None):
    """a^T X + X a - (X b + s) r^-1 (b^T X + s^T) + q, as scipy's test computes it."""
    b = np.asarray(b, float).reshape(a.shape[0], -1)
    xb = x @ b + (0 if s is None else np.asarray(s, float).reshape(b.shape))
    return x @ a + a.T @ x + q - xb @ np.linalg.solve(np.atleast_2d(r), xb.T)


@pytest.mark.parametrize("k, a, b, q, r, decimal", CASES, ids=[f"carex{c[0]}" for c in CASES])
def test_carex_residual_as_accurate_as_scipy(k, a, b, q, r, decimal):
    a, b, q = (np.asarray(v, float) for v in (a, b, q))
    x = solve_care(a, b, q, r)
    np.testing.assert_array_almost_equal(care_residual(x, a, b, q, r), 0.0, decimal=decimal)
    np.testing.assert_allclose(x, x.T, rtol=0, atol=0)  # symmetrized
    # stabilizing: the closed loop a - b r^-1 b^T X is Hurwitz
    K = np.linalg.solve(np.atleast_2d(r), b.T @ x)
    assert np.linalg.eigvals(a - b @ K).real.max() < 0


def test_carex7_against_its_closed_form():
    # a = diag(1, -2), b = (eps, 0), q = ones, r = 1: the (1,1), (1,2), (2,2) equations give
    # x11 = (1 + sqrt(1 + eps^2)) / eps^2 (the root with 1 - eps^2 x11 < 0, stabilizing),
    # x12 = 1 / (1 + eps^2 x11), x22 = (1 - eps^2 x12^2) / 4.
    eps = 1e-6
    x = solve_care(np.diag([1.0, -2.0]), np.array([eps, 0.0]), np.ones((2, 2)), 1.0)
    x11 = (1 + np.sqrt(1 + eps**2)) / eps**2
    x12 = 1 / (1 + eps**2 * x11)
    exact = np.array([[x11, x12], [x12, (1 - eps**2 * x12**2) / 4]])
    # x11 comes from a Hamiltonian whose entries span 1e-12..1: 1e-11 relative, 5 digits better
    # than the unbalanced Schur method this replaced; the O(1) entries to a few ulps
    np.testing.assert_allclose(x, exact, rtol=1e-11)


def test_state_scaling_does_not_break_it():
    # x -> T x with T = diag(1, 1e6, 1e12): a' = T^-1 a T, b' = T^-1 b, q' = T q T, s' = T s,
    # and X' = T X T exactly (x^T X x = z^T X' z for x = T z); the balancing removes the scaling (the unbalanced Schur
    # method failed on 10 of these 100 draws)
    rng = np.random.default_rng(2024)
    T = np.diag([1.0, 1e6, 1e12])
    Ti = np.diag(1 / np.diag(T))
    worst = 0.0
    for _ in range(100):
        a = rng.normal(size=(3, 3))
        b = rng.normal(size=(3, 1))
        L = rng.normal(size=(3, 3))
        q = L @ L.T
        r = rng.uniform(0.5, 2.0)
        s = 0.1 * rng.normal(size=(3, 1))
        X = solve_care(a, b, q, r, s)  # the unscaled problem (its residual checked below)
        Xs = solve_care(Ti @ a @ T, Ti @ b, T @ q @ T, r, T @ s)
        assert np.abs(care_residual(X, a, b, q, r, s)).max() < 1e-10 * max(1.0, np.abs(X).max())
        worst = max(worst, np.abs(Ti @ Xs @ Ti - X).max() / np.abs(X).max())
    # the scaled coefficients span 24 decades and the balancing scales by powers of 2, so the
    # condition of the scaled problem is not quite that of the original: 1e-8 relative to max|X|
    # (measured 2.2e-11)
    assert worst < 1e-8


@pytest.mark.parametrize("t21", [10.0, 40.0, 100.0, 140.0, 200.0, 330.0])
def test_the_papers_3x3_problems_equal_scipy(t21):
    rs = reduced_system(base_orientation(t21, "physical"), (1.0, 1.0, 1.0))
    X = solve_care(rs.C, rs.b, rs.Q, rs.R, rs.N)
    ref = sla.solve_continuous_are(rs.C, rs.b.reshape(3, 1), rs.Q, np.array([[rs.R]]), s=rs.N.reshape(3, 1))
    # the same algorithm on the same LAPACK: equal to a few ulps of max|X|
    np.testing.assert_allclose(X, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    np.testing.assert_allclose(care_residual(X, rs.C, rs.b, rs.Q, rs.R, rs.N), 0.0, atol=1e-12 * np.abs(X).max())


def test_no_stabilizing_solution_is_a_convergence_error():
    # a has eigenvalues +-i and b = 0: the Hamiltonian has eigenvalues on the imaginary axis
    with pytest.raises(gb.ConvergenceError, match="stable eigenvalues|imaginary axis"):
        solve_care(np.array([[0.0, 1.0], [-1.0, 0.0]]), np.zeros(2), np.eye(2), 1.0)
    # (a, b) not stabilizable: the unstable mode 1 is not reached by b
    with pytest.raises(gb.ConvergenceError):
        solve_care(np.diag([1.0, -1.0]), np.array([0.0, 1.0]), np.zeros((2, 2)), 1.0)
    with pytest.raises(gb.ConvergenceError, match="not finite"):
        solve_care(np.array([[np.nan, 0.0], [0.0, 1.0]]), np.ones(2), np.eye(2), 1.0)
    with pytest.raises(gb.ShapeError):
        solve_care(np.ones((2, 3)), np.ones(2), np.eye(2), 1.0)
