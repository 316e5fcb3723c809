"""Parity residuals, thresholds and isolation (gyroblock.redundancy.parity)."""

import math

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.errors import InvalidParameterError
from gyroblock.redundancy import geometry as geo
from gyroblock.redundancy import parity as pa

RNG = np.random.default_rng(5)
W = np.full(3, 0.10472)
BUDGET = gb.ErrorBudget.reference()


@pytest.mark.parametrize("H", [geo.cone_axes(4), geo.cone_axes(5), geo.dodecahedron_axes()])
def test_parity_matrix_annihilates_H_and_is_orthonormal(H):
    V = pa.parity_matrix(H)
    assert V.shape == (len(H) - 3, len(H))
    np.testing.assert_allclose(V @ H, 0, atol=1e-12)
    np.testing.assert_allclose(V @ V.T, np.eye(len(H) - 3), atol=1e-12)


def test_the_threshold_gives_the_stated_false_alarm_rate():
    """Gaussian parity of covariance S: P(p^T S^-1 p > T) = alpha (200000 draws, 4 binomial sigmas)."""
    S = np.array([[2.0, 0.3, 0.1], [0.3, 1.0, -0.2], [0.1, -0.2, 0.5]])
    p = RNG.multivariate_normal(np.zeros(3), S, 200000)
    alpha = 0.01
    rate = np.mean(pa.statistic(p, S) > pa.detection_threshold(3, alpha))
    assert abs(rate - alpha) < 4 * math.sqrt(alpha * (1 - alpha) / 200000)


def test_the_parity_covariance_is_that_of_the_misalignment_bias_and_noise():
    """Drawn blocks of the budget (mounting rotations, scale errors) and noise: sample covariance of V m
    against S(w) (3000 draws, 12 %)."""
    b = geo.block_from_axes(geo.dodecahedron_axes(), RNG.uniform(-np.pi, np.pi, 6))
    N, V = b.dcms, pa.parity_matrix(b.input_axes)
    sm = BUDGET.misalignment_arcmin * math.pi / 10800
    sig = pa.reading_noise(b, BUDGET)
    ps = []
    for _ in range(3000):
        t = RNG.normal(0, sm, (6, 3))
        s = RNG.normal(0, BUDGET.param_spread, 6)
        m = (1 + s) * ((N[:, 1] - t[:, 2:3] * N[:, 0] + t[:, 0:1] * N[:, 2]) @ W) + RNG.normal(0, 1, 6) * sig
        ps.append(V @ m)
    np.testing.assert_allclose(np.cov(np.array(ps).T), pa.parity_covariance(b, BUDGET, W), rtol=0.12,
                               atol=0.12 * np.max(np.abs(pa.parity_covariance(b, BUDGET, W))))


def test_isolation_names_the_faulty_gyro_and_sigma_f_is_the_fault_estimate_spread():
    b = geo.block_from_axes(geo.dodecahedron_axes())
    V, S = pa.parity_matrix(b.input_axes), pa.parity_covariance(b, BUDGET, W)
    sf = pa.fault_sigma(V, S)
    L = np.linalg.cholesky(S)
    for i in range(6):
        p = 30 * sf[i] * V[:, i] + (L @ RNG.normal(size=(3, 200))).T
        assert np.all(pa.isolate(p, V, S) == i)
    # the generalized-likelihood estimate of a fault on gyro 0 from pure noise has standard deviation sigma_f
    Si = np.linalg.inv(S)
    e = (L @ RNG.normal(size=(3, 50000))).T
    fhat = (e @ Si @ V[:, 0]) / (V[:, 0] @ Si @ V[:, 0])
    assert np.std(fhat) == pytest.approx(sf[0], rel=0.02)


def test_refusals():
    with pytest.raises(InvalidParameterError, match="n >= 4"):
        pa.parity_matrix(geo.cone_axes(3))
    with pytest.raises(InvalidParameterError, match="probability"):
        pa.detection_threshold(2, 1.5)
    with pytest.raises(InvalidParameterError, match="span"):
        pa.parity_matrix(np.array([[1.0, 0, 0]] * 4))


def test_window_isolation_finds_a_noise_burst():
    """A zero-mean burst on one gyro: the mean parity says nothing, the summed likelihoods name it."""
    b = geo.block_from_axes(geo.dodecahedron_axes())
    V, S = pa.parity_matrix(b.input_axes), pa.parity_covariance(b, BUDGET, W)
    sf = pa.fault_sigma(V, S)
    L = np.linalg.cholesky(S)
    for i in range(6):
        P = np.outer(RNG.choice([-1.0, 1.0], 16) * 10 * sf[i], V[:, i]) + (L @ RNG.normal(size=(3, 16))).T
        assert pa.isolate_window(P, V, S) == i
    assert pa.isolate_window(V[:, 2] * sf[2], V, S) == pa.isolate(V[:, 2] * sf[2], V, S) == 2
