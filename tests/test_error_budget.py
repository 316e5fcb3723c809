"""Tests of gyroblock.error_budget: the budget's values, validation, and the one SensorNoise."""

import math

import numpy as np
import pytest

import gyroblock as gb
from gyroblock import error_budget as eb
from gyroblock import estimation
from gyroblock.error_budget import SensorNoise, rate_equivalent_noise
from gyroblock.errors import InvalidParameterError
from gyroblock.estimation import sensors
from gyroblock.estimation import Compensated, Onboard
from gyroblock.params import as_gyro_triple

TH3_40 = (283.5124756509727, 23.905055982026134, 190.12661292138444)  # the J-optimal gyro 3 at 40 deg


def test_reference_and_exact_budgets():
    r = gb.ErrorBudget.reference()
    assert (r.misalignment_arcmin, r.param_spread, r.rate_hz) == (1.0, 3e-4, 2000.0)
    assert (r.noise.beta_rad, r.noise.Q) == (1e-6, 1e-6) and r.h == 5e-4 and r.sampled and not r.is_exact
    x = gb.ErrorBudget.exact()
    assert x.is_exact and not x.sampled and x.h is None and x.noise.is_zero
    assert r.as_dict() == {"misalignment_arcmin": 1.0, "param_spread": 3e-4,
                           "noise": {"beta_rad": 1e-6, "Q": 1e-6, "beta_quant_rad": 0.0, "Q_quant": 0.0},
                           "rate_hz": 2000.0}
    assert r.without_noise().noise.is_zero and r.without_noise().rate_hz == 2000.0
    assert r.replace(rate_hz=1000.0).h == 1e-3 and r == gb.ErrorBudget.reference()  # frozen, comparable
    # a dict of noise fields is accepted
    assert gb.ErrorBudget(noise={"beta_rad": 2e-6}, rate_hz=10.0).noise == gb.SensorNoise(beta_rad=2e-6)


def test_one_sensor_noise_class_everywhere():
    assert gb.SensorNoise is eb.SensorNoise is estimation.SensorNoise is sensors.SensorNoise
    assert "ErrorBudget" in gb.__all__ and "SensorNoise" in gb.__all__ and "compare_estimators" in gb.__all__


def test_rate_equivalent_noise_formula():
    # paper gyro: kappa = 10, H = 1: sqrt((10 s_b)^2 + s_Q^2); quantization as q^2/12
    n = gb.SensorNoise(beta_rad=1e-6, Q=1e-6)
    assert eb.rate_equivalent_noise(n, (gb.PAPER_GYRO,) * 3) == pytest.approx(math.sqrt(101) * 1e-6, rel=1e-12)
    q = gb.SensorNoise(beta_quant_rad=math.sqrt(12) * 1e-6)
    assert q.beta_total == pytest.approx(1e-6, rel=1e-12)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(misalignment_arcmin=-1.0), "budget.misalignment_arcmin must be >= 0"),
        (dict(param_spread=-1e-3), "budget.param_spread must be >= 0"),
        (dict(rate_hz=0.0), "budget.rate_hz must be > 0"),
        (dict(rate_hz=float("nan")), "budget.rate_hz"),
        (dict(noise=gb.SensorNoise(beta_rad=1e-6)), "budget.noise needs budget.rate_hz"),
        (dict(noise={"beta": 1e-6}, rate_hz=10.0), "unknown keys"),
        (dict(noise="loud", rate_hz=10.0), "noise must be None, a SensorNoise"),
        (dict(noise={"Q": -1.0}, rate_hz=10.0), "noise.Q must be >= 0"),
    ],
)
def test_bad_budgets_are_named(kw, match):
    with pytest.raises(InvalidParameterError, match=match):
        gb.ErrorBudget(**kw)


def test_bad_budget_objects_and_fields():
    with pytest.raises(InvalidParameterError, match="budget must be a gyroblock.ErrorBudget"):
        eb.as_budget({"rate_hz": 2000.0})
    assert eb.as_budget(None) == gb.ErrorBudget.reference()
    with pytest.raises(InvalidParameterError, match="ErrorBudget has no fields"):
        gb.ErrorBudget.reference().replace(rate=1.0)


@pytest.mark.parametrize("field, value, match", [
    ("beta_rad", 1e300, r"noise.beta_rad must be in \[0, 3.14159\] rad \(pi: half a turn"),
    ("beta_quant_rad", 4.0, r"noise.beta_quant_rad must be in \[0, 3.14159\] rad"),
    ("Q", 1e300, r"noise.Q must be in \[0, 1e\+100\]"),
    ("Q_quant", 1e101, r"noise.Q_quant must be in \[0, 1e\+100\]"),
])
def test_noise_beyond_its_range_is_named(field, value, match):
    # the issue: beta_rad=1e300 was accepted and later raised OverflowError(34) squaring it
    with pytest.raises(gb.InvalidParameterError, match=match):
        gb.ErrorBudget(noise={field: value}, rate_hz=2000.0)
    with pytest.raises(gb.InvalidParameterError, match=match):
        SensorNoise(**{field: value})


def test_noise_at_its_limits_is_finite_everywhere():
    nz = SensorNoise(beta_rad=math.pi, Q=1e100, beta_quant_rad=math.pi, Q_quant=1e100)
    assert math.isfinite(nz.beta_total) and math.isfinite(nz.Q_total)
    assert math.isfinite(rate_equivalent_noise(nz, as_gyro_triple(None)))
    b = gb.ErrorBudget(noise=nz, rate_hz=2000.0)
    V = Compensated().noise_covariance(Onboard.of(gb.BlockOrientation.paper(40.0, TH3_40), None, b))
    assert np.all(np.isfinite(V))
