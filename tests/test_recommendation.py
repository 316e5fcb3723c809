"""Tests of gyroblock.robustness.recommendation: the recommendation against the two candidate blocks (J-optimal and
front-designed) judged on the same runs, the mounting margin and the front it is chosen from; the blocks without a
recommendation say why."""

import json
import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

import gyroblock as gb
from gyroblock.errors import InvalidParameterError
from gyroblock.estimation import RegulatedKalman
from gyroblock.robustness.estimator_front import estimator_frontier
from gyroblock.robustness.front_design import FrontDesignOptions, front_design
from gyroblock.robustness.recommendation import FRONT, GIVEN, J_OPTIMAL

RUNS = 2
#: one NLP round from two starts (the choice's checks hold for any design the front design returns)
FRONT_OPTIONS = FrontDesignOptions(runs=RUNS, seed=0, iterations=1, n_starts=2)


@pytest.fixture(scope="module")
def rec():
    return gb.recommend(40.0, runs=RUNS, front=FRONT_OPTIONS)


def test_the_orientation_is_the_better_of_the_two_candidates_on_the_same_runs(rec, j_optimal_40):
    """The front-designed block when it is mountable and beats the J-optimal one at the target, else the J-optimal."""
    assert rec.mountable and rec.mounting_verdict == "mountable"
    ej, ef = rec.j_optimal_total_error_p95_pct, rec.front_total_error_p95_pct
    assert math.isfinite(ej) and math.isfinite(ef)  # both candidates judged on the runs
    fd = front_design(40.0, options=replace(FRONT_OPTIONS, settling_s=rec.settling_target_s))
    assert fd.mountable
    if rec.design == FRONT:
        assert ef < ej and rec.total_error_p95_pct == ef and rec.front_design_status == fd.status
        np.testing.assert_allclose(rec.theta3_deg, fd.theta3_deg, rtol=0, atol=1e-9)
        assert "designed for the estimator's front is mounted" in rec.why and f"{ej:.4g} %" in rec.why
    else:
        assert rec.design == J_OPTIMAL and ef >= ej and rec.total_error_p95_pct == ej
        np.testing.assert_allclose(rec.theta3_deg, j_optimal_40.theta3_deg, rtol=0, atol=1e-9)
        assert "The J-optimal orientation is mounted" in rec.why and f"{ef:.4g} %" in rec.why
    N3 = np.array(rec.N3)
    np.testing.assert_allclose(N3 @ N3.T, np.eye(3), atol=1e-12)  # a rotation
    np.testing.assert_allclose(N3, gb.dcm(rec.theta3_deg), atol=1e-15)
    m = gb.mounting_margin(gb.Block.paper(40.0, rec.theta3_deg).orientation)
    assert rec.mounting_margin_deg == pytest.approx(m.margin_deg, rel=1e-12)


def test_the_estimator_is_the_least_error_within_the_target(rec, reference_budget):
    """The same runs (seed 0): no point of the block's front (of the families it was judged over) that settles
    within the target has a smaller error."""
    fams = [RegulatedKalman.name] if rec.design == FRONT else None
    f = estimator_frontier(gb.Block.paper(40.0, rec.theta3_deg), reference_budget, runs=RUNS, seed=0, families=fams)
    assert rec.settling_target_s == pytest.approx(f.gyro_settling_time_s, rel=1e-6) and rec.meets_target
    assert rec.settling_time_s <= rec.settling_target_s
    assert rec.total_error_p95_pct <= f.best(rec.settling_target_s).total_error_p95_pct * (1 + 1e-12)
    assert rec.floor_pct == f.floor_pct and rec.classic_total_error_p95_pct == f.classic_total_error_p95_pct
    assert rec.x_floor == pytest.approx(rec.total_error_p95_pct / rec.floor_pct)
    assert f"{rec.total_error_p95_pct:.4g} %" in rec.why and rec.estimator.label in rec.why
    d = rec.as_dict()
    json.dumps(d, allow_nan=False)
    assert d["estimator"]["label"] == rec.estimator.label and d["theta3_deg"] == list(rec.theta3_deg)
    assert d["design"] == rec.design


def test_a_settling_target_is_met(reference_budget, j_optimal_40):
    r = gb.recommend(40.0, reference_budget, settling_s=0.006, runs=RUNS, front=False)  # the J-optimal block only
    assert r.meets_target and r.settling_time_s <= 0.006 and r.settling_target_s == 0.006
    assert "settle within 6 ms" in r.why and r.design == J_OPTIMAL and "front=False" in r.why
    assert math.isnan(r.front_total_error_p95_pct) and r.j_optimal_total_error_p95_pct == r.total_error_p95_pct
    np.testing.assert_allclose(r.theta3_deg, j_optimal_40.theta3_deg, rtol=0, atol=1e-9)
    assert gb.recommend(40.0, reference_budget, settling_s=0.006, runs=RUNS, front=False) is r  # seeded: cached


def test_a_given_block_is_evaluated_as_it_is(j_optimal_40):
    g = gb.recommend(j_optimal_40.block, settling_s=0.006, runs=RUNS)  # the J-optimal judgement of the test above
    assert g.design == GIVEN and g.theta21_deg == 40.0 and "not redesigned" in g.front_design_status
    assert g.theta3_deg == tuple(j_optimal_40.block.angles_deg[2]) and math.isnan(g.front_total_error_p95_pct)
    assert g.j_optimal_total_error_p95_pct == g.total_error_p95_pct and not g.why.startswith("The ")


def test_blocks_without_a_recommendation_say_why():
    r = gb.recommend(180.0, runs=1)  # the paper's placement is uncontrollable there
    assert not r.mountable and r.estimator is None and "no design at theta^2_1 = 180 deg" in r.why
    assert all(math.isnan(v) for v in r.theta3_deg)
    bad = gb.recommend(gb.Block.paper(40.0, (0.0, 0.0, 0.0)), runs=1)  # gyro 3 parallel to gyro 1: M singular
    assert not bad.mountable and bad.estimator is None and "NOT MOUNTABLE" in bad.why
    assert bad.theta21_deg == 40.0  # a given block in the paper's placement: its theta^2_1
    json.dumps(bad.as_dict(), allow_nan=False)


def test_bad_input_is_named():
    with pytest.raises(InvalidParameterError, match="block_or_theta21"):
        gb.recommend("forty")
    with pytest.raises(InvalidParameterError, match="block_or_theta21"):
        gb.recommend(True)
    with pytest.raises(InvalidParameterError, match="rate_hz"):
        gb.recommend(40.0, gb.ErrorBudget.exact())
    with pytest.raises(InvalidParameterError, match="settling_s"):
        gb.recommend(40.0, settling_s=0.0)
    with pytest.raises(InvalidParameterError, match="front"):
        gb.recommend(40.0, front="yes")


def test_the_table_over_theta21_has_a_row_for_every_angle(rec):
    from gyroblock.robustness.recommendation import recommendation_rows

    t = recommendation_rows([40.0, 180.0], runs=RUNS, front=FRONT_OPTIONS)  # rec's arguments: its recommendation
    assert list(t["theta21_deg"]) == [40.0, 180.0] and list(t["mountable"]) == [True, False]
    r = t.iloc[0]
    assert r["estimator"] == rec.estimator.label and r["total_error_p95_pct"] == rec.total_error_p95_pct
    assert r["design"] == rec.design and r["why"] == rec.why
    assert pd.isna(t.iloc[1]["estimator"]) and "no design" in t.iloc[1]["why"]
    with pytest.raises(InvalidParameterError, match="theta21_deg"):
        recommendation_rows([])


def test_a_block_on_which_nothing_settles_is_no_recommendation(monkeypatch, j_optimal_40):
    # every configuration's settling time NaN (nothing settles within the runs' span; seen at 210 deg):
    # a row without estimator that says so, not min() of an empty sequence
    from types import SimpleNamespace

    from gyroblock.robustness import recommendation as rm

    point = SimpleNamespace(settling_time_s=math.nan, total_error_p95_pct=math.nan)
    fake = SimpleNamespace(points=(point, point), gyro_settling_time_s=0.035)
    monkeypatch.setattr(rm, "_front_of", lambda *a: (None, fake))
    r = gb.recommend(j_optimal_40.block, runs=1, seed=987_654)  # a seed no other test caches
    assert r.mountable and r.estimator is None  # the block can be mounted; nothing to run on it
    assert "no estimator configuration of the 2 evaluated settles within 0.9 s" in r.why
