"""Tests of gyroblock.robustness.recommendation: the recommendation against the design, the mounting margin and
the front it is chosen from; the blocks without a recommendation say why."""

import json
import math

import numpy as np
import pandas as pd
import pytest

import gyroblock as gb
from gyroblock.errors import InvalidParameterError
from gyroblock.robustness.estimator_front import estimator_frontier

RUNS = 2


@pytest.fixture(scope="module")
def rec():
    return gb.recommend(40.0, runs=RUNS)


def test_the_orientation_is_the_mountable_design(rec, j_optimal_40):
    assert rec.mountable and rec.mounting_verdict == "mountable"
    np.testing.assert_allclose(rec.theta3_deg, j_optimal_40.theta3_deg, rtol=0, atol=1e-9)
    N3 = np.array(rec.N3)
    np.testing.assert_allclose(N3 @ N3.T, np.eye(3), atol=1e-12)  # a rotation
    np.testing.assert_allclose(N3, gb.dcm(rec.theta3_deg), atol=1e-15)
    assert rec.mounting_margin_deg == pytest.approx(gb.mounting_margin(j_optimal_40.orientation).margin_deg, rel=1e-12)


def test_the_estimator_is_the_least_error_within_the_target(rec, j_optimal_40, reference_budget):
    """The same runs (seed 0): no point of the front that settles within the target has a smaller error."""
    f = estimator_frontier(j_optimal_40.block, reference_budget, runs=RUNS, seed=0)
    assert rec.settling_target_s == pytest.approx(f.gyro_settling_time_s) and rec.meets_target
    assert rec.settling_time_s <= rec.settling_target_s
    assert rec.total_error_p95_pct <= f.best(rec.settling_target_s).total_error_p95_pct * (1 + 1e-12)
    assert rec.floor_pct == f.floor_pct and rec.classic_total_error_p95_pct == f.classic_total_error_p95_pct
    assert rec.x_floor == pytest.approx(rec.total_error_p95_pct / rec.floor_pct)
    assert f"{rec.total_error_p95_pct:.4g} %" in rec.why and rec.estimator.label in rec.why
    d = rec.as_dict()
    json.dumps(d, allow_nan=False)
    assert d["estimator"]["label"] == rec.estimator.label and d["theta3_deg"] == list(rec.theta3_deg)


def test_a_settling_target_is_met(reference_budget):
    r = gb.recommend(40.0, reference_budget, settling_s=0.006, runs=RUNS)
    assert r.meets_target and r.settling_time_s <= 0.006 and r.settling_target_s == 0.006
    assert "settle within 6 ms" in r.why


def test_blocks_without_a_recommendation_say_why():
    r = gb.recommend(180.0, runs=1)  # the paper's placement is uncontrollable there
    assert not r.mountable and r.estimator is None and "no design at theta^2_1 = 180 deg" in r.why
    assert all(math.isnan(v) for v in r.theta3_deg)
    bad = gb.recommend(gb.Block.paper(40.0, (0.0, 0.0, 0.0)), runs=1)  # gyro 3 parallel to gyro 1: M singular
    assert not bad.mountable and bad.estimator is None and "NOT MOUNTABLE" in bad.why
    json.dumps(bad.as_dict(), allow_nan=False)


def test_bad_input_is_named():
    with pytest.raises(InvalidParameterError, match="block_or_theta21"):
        gb.recommend("forty")
    with pytest.raises(InvalidParameterError, match="rate_hz"):
        gb.recommend(40.0, gb.ErrorBudget.exact())
    with pytest.raises(InvalidParameterError, match="settling_s"):
        gb.recommend(40.0, settling_s=0.0)


def test_the_table_over_theta21_has_a_row_for_every_angle(rec):
    from gyroblock.robustness.recommendation import recommendation_rows

    t = recommendation_rows([40.0, 180.0], runs=RUNS)
    assert list(t["theta21_deg"]) == [40.0, 180.0] and list(t["mountable"]) == [True, False]
    r = t.iloc[0]
    assert r["estimator"] == rec.estimator.label and r["total_error_p95_pct"] == rec.total_error_p95_pct
    assert pd.isna(t.iloc[1]["estimator"]) and "no design" in t.iloc[1]["why"]
    with pytest.raises(InvalidParameterError, match="theta21_deg"):
        recommendation_rows([])
