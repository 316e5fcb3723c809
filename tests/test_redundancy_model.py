"""The n-gyro inverse problem (2), its linearization F and criterion J (gyroblock.redundancy.model)."""

import numpy as np
import pytest
from scipy.optimize import brentq

import gyroblock as gb
from gyroblock import model as m3
from gyroblock.block import UnsupportedBlockError
from gyroblock.errors import InvalidParameterError
from gyroblock.redundancy import geometry as geo
from gyroblock.redundancy import model as rm

RNG = np.random.default_rng(7)


@pytest.fixture(scope="module")
def designs():
    """Three-gyro designs of gb.design at several theta21 (the reference of the n = 3 path)."""
    return [gb.design(t) for t in (30.0, 40.0, 50.0)]


@pytest.mark.parametrize("combination", rm.COMBINATIONS)
def test_three_gyros_give_the_three_gyro_inverse_problem(combination):
    """For n = 3 every combination L gives the x' of gyroblock.model's (2) (L M invertible cancels)."""
    b = gb.Block.from_euler(RNG.uniform(-180, 180, (3, 3)))
    f3 = m3.inverse_problem_function((0, 0, 0))
    fn = rm.inverse_problem_n_function(3, combination)
    p3 = m3.zero_order_vector(b.params)
    pn = rm.n_gyro_param_vector(b)
    for _ in range(5):
        x, beta, dbeta, ddbeta, Q = RNG.normal(0, 0.1, 3), RNG.normal(0, 0.02, 3), RNG.normal(0, 0.1, 3), \
            RNG.normal(0, 1, 3), RNG.normal(0, 0.1, 3)
        ref = f3(rm.block_theta(b), p3, x, beta, dbeta, ddbeta, Q).full().ravel()
        got = fn(rm.block_theta(b), pn, np.ones(3), x, beta, dbeta, ddbeta, Q).full().ravel()
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-10 * np.max(np.abs(ref)))


def test_three_gyro_F_and_J_equal_the_design_results(designs):
    """F and J of the n-gyro path equal gyroblock.model's and gb.design's to 1e-10 (several theta21)."""
    for d in designs:
        J, P, F = rm.n_gyro_cost(d.block)
        np.testing.assert_allclose(F, m3.linearized_F(orientation=d.block.orientation), rtol=0, atol=1e-10)
        assert abs(J - d.J) <= 1e-10 * d.J
        np.testing.assert_allclose(P, d.P, rtol=1e-10, atol=1e-10 * np.max(np.abs(d.P)))


@pytest.mark.parametrize("combination", rm.COMBINATIONS)
def test_F_is_the_least_squares_linearization(combination):
    """CasADi's Jacobian equals the closed form F = -(L M)^{-1} L N_in, L = N_in^T W or M^T W."""
    b = gb.Block.from_euler(RNG.uniform(-180, 180, (5, 3)))
    w = RNG.uniform(0.5, 2.0, 5)
    M, N = b.output_axes, b.input_axes
    L = (N if combination == "rate" else M).T @ np.diag(w)
    F = rm.linearized_F_n(b, rm.InverseOptions(combination, tuple(w)))
    np.testing.assert_allclose(F, -np.linalg.solve(L @ M, L @ N), atol=1e-12)


def _steady_beta(H, A, B, kappa, N, w):
    """beta of one gyro at the steady state of (1) under a constant rate: kappa beta = -H d2.w - B (d2.w)(d3.w)."""
    def resid(beta):
        D = gb.gimbal_matrix(beta) @ N
        return kappa * beta + H * D[1] @ w + B * (D[1] @ w) * (D[2] @ w)
    return brentq(resid, -0.5, 0.5, xtol=1e-15)


def test_the_true_rate_is_a_rest_point_of_five_gyros():
    """With exact steady signals of (1) (constant w, nonlinear in beta), x = w solves all n equations: x' = 0."""
    b = gb.Block.from_euler(RNG.uniform(-180, 180, (5, 3)))
    w = np.array([0.3, -0.2, 0.25])
    g = gb.PAPER_GYRO
    beta = np.array([_steady_beta(g.H, g.A, g.B, g.kappa, N, w) for N in b.dcms])
    f = rm.inverse_problem_n_function(5, "rate")
    dx = f(rm.block_theta(b), rm.n_gyro_param_vector(b), np.ones(5), w, beta, np.zeros(5), np.zeros(5),
           g.kappa * beta).full().ravel()
    assert np.max(np.abs(dx)) < 1e-9 * g.H / g.A * np.linalg.norm(w)


def test_a_tight_frame_never_gives_a_stable_inverse_problem():
    """trace(N_in^T M) = sum_i n2.n1 = 0, so F = -(n/3)(N_in^T M)^{-1} has an eigenvalue with Re >= 0."""
    for H in (geo.cone_axes(4), geo.dodecahedron_axes()):
        for _ in range(20):
            b = geo.block_from_axes(H, RNG.uniform(-np.pi, np.pi, len(H)))
            assert abs(np.trace(b.input_axes.T @ b.output_axes)) < 1e-12
            assert np.max(np.linalg.eigvals(rm.linearized_F_n(b)).real) >= -1e-9


def test_refusals():
    with pytest.raises(InvalidParameterError, match="combination"):
        rm.InverseOptions("both")
    with pytest.raises(InvalidParameterError, match="gyro_weights"):
        rm.InverseOptions(gyro_weights=(1.0, -1.0, 1.0))
    with pytest.raises(InvalidParameterError, match="one weight per gyro"):
        rm.linearized_F_n(gb.Block.from_euler(np.zeros((4, 3))), rm.InverseOptions(gyro_weights=(1.0, 1.0, 1.0)))
    with pytest.raises(UnsupportedBlockError, match="free"):
        rm.n_gyro_cost(gb.Block.free(4))
    with pytest.raises(gb.SingularOrientationError, match="L M"):
        rm.linearized_F_n(gb.Block.from_euler(np.zeros((4, 3))))
