"""Tests of gyroblock.robustness.estimator_tuning: the run set against compare_estimators, the continuous
tuning against the coarse grid and against its own settling target."""

import math

import pytest

import gyroblock as gb
from gyroblock.errors import InvalidParameterError
from gyroblock.estimation import Classic, CompensatedFilter, RegulatedKalman, make_estimator
from gyroblock.robustness.engine import step_experiment
from gyroblock.robustness.estimator_tuning import RunSet, tune

T21 = 40.0


@pytest.fixture(scope="module")
def runs(j_optimal_40, reference_budget):
    return RunSet(step_experiment(T21, j_optimal_40.theta3_deg, reference_budget, seed=2), 3)


def test_the_run_set_gives_the_rows_of_compare_estimators(runs, j_optimal_40, reference_budget):
    """The same runs (seed, draws, start) and the same definitions: the same numbers."""
    e = RegulatedKalman(1e-6)
    df = gb.compare_estimators(T21, j_optimal_40.theta3_deg, reference_budget, estimators=[e], runs=3, seed=2)
    row = runs.evaluate(e)
    for k in ("total_error_p95_pct", "settling_time_s", "bias_p95_pct", "noise_rms_rad_s", "gyro_settling_time_s"):
        assert row[k] == pytest.approx(float(df[k].iloc[0]), rel=1e-12), k
    assert row["overshoot_pct"] >= 0.0


def test_the_continuous_optimum_is_no_worse_than_the_grid(runs):
    r = tune(RegulatedKalman, runs)
    grid = [runs.evaluate(make_estimator(RegulatedKalman.name, q))["total_error_p95_pct"]
            for q in RegulatedKalman.default_tunings]
    assert r.row["total_error_p95_pct"] <= min(grid) * (1 + 1e-9)
    assert r.met and math.isnan(r.settling_target_s) and r.tuning == r.min_error_tuning


@pytest.mark.parametrize("target", [0.010, 0.004])
def test_a_settling_target_is_met_by_the_slowest_tuning_that_meets_it(runs, target):
    """The error grows with the tuning above its optimum: the best within T is the slowest that settles
    within T; 2 search tolerances slower (10 % in q) must miss it."""
    r = tune(RegulatedKalman, runs, settling_s=target)
    assert r.met and r.row["settling_time_s"] <= target
    slower = runs.evaluate(RegulatedKalman(r.tuning / 10 ** 0.04))
    assert slower["settling_time_s"] > target
    assert r.row["total_error_p95_pct"] >= runs.evaluate(RegulatedKalman(r.min_error_tuning))["total_error_p95_pct"]


def test_an_unreachable_target_says_so(runs):
    r = tune(CompensatedFilter, runs, settling_s=1e-4)
    assert not r.met and "no tuning within the bounds settles within" in r.status
    assert r.row["settling_time_s"] > 1e-4


def test_an_untuned_family_or_a_bad_target_is_refused(runs):
    with pytest.raises(InvalidParameterError, match="no continuous tuning"):
        tune(Classic, runs)
    with pytest.raises(InvalidParameterError, match="settling_s"):
        tune(RegulatedKalman, runs, settling_s=-1.0)


def test_a_fragile_block_takes_the_first_crossing_of_the_target(reference_budget):
    """On the Kalman-optimal block at 40 deg (its output axes nearly degenerate) the settling time is not
    monotone in q: 11.4 ms at 1e-6, 11.6 ms at 3e-5. The best tuning within 11.5 ms is the slowest that
    settles within it (about 1e-6), not a faster one past the hump with three times the noise."""
    rs = RunSet(step_experiment(gb.Block.paper(T21, (50.645, 1.731, 274.448)), None, reference_budget, seed=0), 3)
    hump = rs.evaluate(RegulatedKalman(3e-5))
    assert hump["settling_time_s"] > rs.evaluate(RegulatedKalman(1e-6))["settling_time_s"]  # not monotone
    r = tune(RegulatedKalman, rs, settling_s=0.0115)
    assert r.met and r.tuning < 3e-6 and r.row["total_error_p95_pct"] < hump["total_error_p95_pct"]
