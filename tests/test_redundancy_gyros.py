"""The gyros' equations (1) for n gyros and the block's step (gyroblock.redundancy.gyros)."""

import numpy as np
import pytest

import gyroblock as gb
from gyroblock import model as m3
from gyroblock.redundancy import design as ds
from gyroblock.redundancy import gyros as gy
from gyroblock.redundancy.model import block_theta

RNG = np.random.default_rng(13)
LEAD = gb.GyroParams(reg_den=(1.0, 0.01), reg_num=(1.0, 0.002))  # a first-order regulator


@pytest.mark.parametrize("params", [gb.PAPER_GYRO, LEAD])
def test_three_gyros_give_the_three_gyro_equations(params):
    """(1) of the n-gyro path equals gyroblock.model's for n = 3 (random state, rate and acceleration; 1e-12)."""
    b = gb.Block.from_euler(RNG.uniform(-180, 180, (3, 3)), params=params)
    p, orders = gy.gyro_param_vector_n(b)
    p3, orders3 = m3.param_vector(b.params)
    assert orders == orders3
    np.testing.assert_allclose(p, p3, rtol=0, atol=0)
    z = RNG.normal(0, 0.01, sum(2 + ell for ell in orders))
    w, dw = RNG.normal(0, 0.2, 3), RNG.normal(0, 1.0, 3)
    ref = m3.gyro_dynamics_function(orders3)(block_theta(b), p3, z, w, dw)
    got = gy.gyro_dynamics_n_function(orders)(block_theta(b), p, z, w, dw)
    for a, r in zip(got, ref):
        np.testing.assert_allclose(a.full(), r.full(), rtol=1e-12, atol=1e-12)


def test_the_three_gyro_step_is_the_simulator_s():
    """step_n of a designed three-gyro block reproduces gb.simulate_step's x (CVODES both; 1e-7 rad/s)."""
    d = gb.design(40.0)
    ref = gb.simulate_step(d.block).signals
    s = gy.step_n(d.block, t_end=0.02, n_points=81)
    k = [int(np.argmin(np.abs(ref.t - t))) for t in s.t]
    assert np.max(np.abs(ref.t[k] - s.t)) < 1e-12
    np.testing.assert_allclose(s.x, ref.x[k], atol=1e-7)


def test_a_six_gyro_block_computes_the_rate_exactly_and_faster_than_its_gyros():
    """Exact signals: x -> w to rounding (the static error is computational only); x settles (2 %)
    before the gyros' classic least-squares reading -Q/H does."""
    r = ds.design_redundant(gb.Block.free(6), "transient", ds.RedundantDesignOptions(n_starts=2))
    s = gy.step_n(r.block, t_end=0.1, n_points=401)
    assert np.max(np.abs(s.x[-1] - s.w)) < 1e-9 * np.max(np.abs(s.w))
    classic = s.classic(r.block)

    assert gy.settling_time(s.t, s.x, s.w) < gy.settling_time(s.t, classic, s.w)


def test_settling_time_is_the_last_exit_from_the_band():
    t = np.linspace(0, 1, 11)
    y = np.ones((11, 3))
    y[:4] = 0.5
    y[6, 1] = 1.05  # a late excursion outside 2 %
    assert gy.settling_time(t, y, np.ones(3)) == pytest.approx(0.7)
    assert np.isnan(gy.settling_time(t, np.zeros((11, 3)), np.ones(3)))
