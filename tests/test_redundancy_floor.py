"""The static floor and noise of the n-gyro estimate (gyroblock.redundancy.floor)."""

import math

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.estimation.static_error import static_error_covariance, static_error_floor_pct
from gyroblock.redundancy import floor as fl
from gyroblock.redundancy import geometry as geo
from gyroblock.redundancy.model import InverseOptions

W = 0.10472 * np.ones(3)
BUDGET = gb.ErrorBudget.reference()
RNG = np.random.default_rng(3)


@pytest.fixture(scope="module")
def three():
    return gb.design(40.0).block


def test_three_gyros_give_the_three_gyro_floor(three):
    """n = 3 through the n-gyro path: the same covariance (1e-12) and the same seeded p95 floor."""
    for comb in ("rate", "derivative"):
        V = fl.static_error_covariance_n(three, BUDGET, W, InverseOptions(comb))
        ref = static_error_covariance(three.orientation, BUDGET, W)
        np.testing.assert_allclose(V, ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))
    assert fl.static_error_floor_pct_n(three, BUDGET, W) == pytest.approx(
        static_error_floor_pct(three.orientation, BUDGET, W), rel=1e-12)


def test_the_floor_is_the_first_order_error_of_the_least_squares_rate():
    """A drawn misalignment and scale error, put into the exact steady readings and solved by least
    squares, errs by G delta g: the sample covariance of many draws matches the formula (3 sigma of a
    4000-draw estimate, ~ 5 %)."""
    b = geo.block_from_axes(geo.dodecahedron_axes(), RNG.uniform(-np.pi, np.pi, 6))
    sm, sp = 1e-3, 2e-3
    budget = gb.ErrorBudget(misalignment_arcmin=sm * 10800 / math.pi, param_spread=sp)
    N = b.dcms
    H = b.input_axes
    errs = []
    for _ in range(4000):
        t = RNG.normal(0, sm, (6, 3))
        s = RNG.normal(0, sp, 6)
        h_true = H - t[:, 2:3] * N[:, 0] + t[:, 0:1] * N[:, 2]
        g_true = (1 + s) * (h_true @ W)
        x = np.linalg.lstsq(H, g_true, rcond=None)[0]
        errs.append(x - W)
    V = fl.static_error_covariance_n(b, budget, W)
    Vs = np.cov(np.array(errs).T)
    np.testing.assert_allclose(np.diag(Vs), np.diag(V), rtol=0.15)


def test_noise_of_a_tight_frame_follows_the_sqrt_3_over_n_law():
    """Per-sample noise of the least-squares estimate on a tight frame: sigma^2 (3/n) I."""
    s2 = gb.error_budget.rate_equivalent_noise(BUDGET.noise, [gb.PAPER_GYRO]) ** 2
    for n in (3, 4, 5, 6):
        b = geo.block_from_axes(geo.cone_axes(n))
        V = fl.noise_covariance_n(b, BUDGET)
        np.testing.assert_allclose(V, s2 * 3.0 / n * np.eye(3), rtol=1e-12, atol=1e-12 * s2)


def test_the_isotropic_coefficient_is_the_mean_D_over_directions():
    """E D_ii over uniformly random rate directions (100000 draws, 1 %)."""
    budget = gb.ErrorBudget(misalignment_arcmin=2.0, param_spread=1e-3)
    w = RNG.normal(size=(100000, 3))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    sm = 2.0 * math.pi / 10800
    D = sm**2 * (w[:, 0] ** 2 + w[:, 2] ** 2) + 1e-6 * w[:, 1] ** 2
    assert fl.isotropic_floor_coefficient(budget, 1.0) == pytest.approx(D.mean(), rel=0.01)


def test_without_gyro_drops_that_gyro():
    b = geo.block_from_axes(geo.cone_axes(5))
    r = fl.without_gyro(b, 2)
    assert r.n == 4
    np.testing.assert_allclose(r.input_axes, np.delete(b.input_axes, 2, axis=0), atol=1e-12)


def test_a_free_block_is_refused():
    with pytest.raises(gb.UnsupportedBlockError, match="free"):
        fl.static_error_covariance_n(gb.Block.free(4), BUDGET, W)
