"""Fault detection, isolation and reconfiguration by simulation (gyroblock.redundancy.fault_simulation)."""

import math

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.errors import InvalidParameterError
from gyroblock.redundancy import fault_simulation as fd
from gyroblock.redundancy import geometry as geo

SMALL = fd.FDIOptions(faults=("q-bias",), sizes=(0.5, 20.0), fa_seconds=2.0)


@pytest.fixture(scope="module")
def six():
    return geo.block_from_axes(geo.dodecahedron_axes())


@pytest.fixture(scope="module")
def table(six):
    return fd.fdi(six, runs=40, seed=1, options=SMALL)


def test_step_response_is_the_second_order_gyro_s():
    """Under-damped closed form of A beta'' + c beta' + kappa beta = kappa (paper's gyro), to 1e-10."""
    g = gb.PAPER_GYRO
    b = geo.block_from_axes(geo.cone_axes(4))
    h = 1 / 2000
    y = fd.step_response(b, 0, h, 400)
    wn, z = math.sqrt(g.kappa / g.A), g.c / (2 * math.sqrt(g.A * g.kappa))
    wd = wn * math.sqrt(1 - z * z)
    t = np.arange(400) * h
    ref = 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    np.testing.assert_allclose(y, ref, atol=1e-10)


def test_the_table_has_the_interface_columns(table):
    assert tuple(table.columns) == fd.FDI_COLUMNS
    assert list(table["fault"]) == ["q-bias", "q-bias"] and list(table["size_sigma"]) == [0.5, 20.0]


def test_a_large_fault_is_detected_at_once_and_isolated_and_a_small_one_mostly_not(table):
    """20 sigma: noncentrality 400 against a threshold of ~21: detected on its first sample, the
    right gyro named, the n - 1 rate within its floor's reach; 0.5 sigma: noncentrality 0.25, seldom."""
    big, small = table.iloc[1], table.iloc[0]
    assert big["detection_prob"] == 1.0 and big["isolation_prob"] == 1.0 and big["delay_s"] == 0.0
    assert big["reconfigured_p95_pct"] <= 1.5 * big["floor_n_minus_1_pct"]
    assert small["detection_prob"] < 0.5
    assert 0.0 <= big["false_alarm_per_sample"] < 1e-2


def test_runs_are_seeded(six, table):
    again = fd.fdi(six, runs=40, seed=1, options=SMALL)
    assert again.equals(table)


def test_four_gyros_detect_but_do_not_isolate():
    t = fd.fdi(geo.block_from_axes(geo.cone_axes(4)), runs=20, seed=0,
               options=fd.FDIOptions(faults=("stuck-gimbal",), fa_seconds=1.0))
    assert t["detection_prob"].iloc[0] == 1.0 and math.isnan(t["isolation_prob"].iloc[0])


def test_refusals(six):
    with pytest.raises(InvalidParameterError, match="n >= 4"):
        fd.fdi(geo.block_from_axes(geo.cone_axes(3)))
    with pytest.raises(InvalidParameterError, match="rate_hz"):
        fd.fdi(six, budget=gb.ErrorBudget(misalignment_arcmin=1.0))
    with pytest.raises(InvalidParameterError, match="faults"):
        fd.FDIOptions(faults=("meltdown",))
    with pytest.raises(InvalidParameterError, match="sizes"):
        fd.FDIOptions(sizes=(-1.0,))


def test_without_misalignment_the_false_alarm_rate_is_the_stated_one(six):
    """Noise alone (no misalignment, no spread): the per-sample rate is alpha = 1e-2 within 4 binomial
    sigmas of the 20000 fault-free samples (and most runs see one)."""
    budget = gb.ErrorBudget(noise=gb.SensorNoise(beta_rad=1e-6, Q=1e-6), rate_hz=2000.0)
    opts = fd.FDIOptions(false_alarm=1e-2, faults=("q-bias",), sizes=(10.0,), fa_seconds=10.0, pre_samples=1)
    row = fd.fdi(six, budget=budget, runs=40, seed=2, options=opts).iloc[0]
    n = 20000 + 40
    assert abs(row["false_alarm_per_sample"] - 1e-2) < 4 * math.sqrt(1e-2 * 0.99 / n)
    assert row["runs_with_false_alarm"] > 0.9


def test_too_many_runs_are_refused_before_any_work():
    # before: runs=10**20 (accepted as an integer) looped for ever in the hostile-input test
    from gyroblock.redundancy.geometry import block_from_axes, cone_axes

    with pytest.raises(gb.ResourceLimitError, match=r"fdi runs=100000000000000000000"):
        gb.fdi(block_from_axes(cone_axes(4)), runs=10**20)
