"""Tests of gyroblock.robustness.estimator_front: the front's dominance identities, its points against
compare_estimators, the floor against the static-error module."""

import math

import numpy as np
import pytest

import gyroblock as gb
from gyroblock.errors import InvalidParameterError
from gyroblock.estimation.static_error import static_error_floor_pct
from gyroblock.robustness.estimator_front import estimator_frontier, pareto_mask

T21 = 40.0


@pytest.fixture(scope="module")
def frontier(j_optimal_40, reference_budget):
    return estimator_frontier(j_optimal_40.block, reference_budget, runs=2, seed=0)


def test_pareto_mask_against_a_brute_force_count():
    rng = np.random.default_rng(0)
    ts, te = rng.random(40), rng.random(40)
    ts[3] = np.nan
    mask = pareto_mask(ts, te)
    for i in range(40):
        if not np.isfinite(ts[i]):
            assert not mask[i]
            continue
        dominated = any(np.isfinite(ts[j]) and ts[j] <= ts[i] and te[j] <= te[i] and (ts[j] < ts[i] or te[j] < te[i])
                        for j in range(40))
        assert mask[i] == (not dominated)
    assert pareto_mask(np.array([1.0, 1.0]), np.array([2.0, 2.0])).all()  # ties dominate neither


def test_the_front_dominates_every_other_point(frontier):
    front = frontier.front
    assert front and [p.settling_time_s for p in front] == sorted(p.settling_time_s for p in front)
    # along the front: faster, larger error (else the slower point would be dominated)
    errs = [p.total_error_p95_pct for p in front]
    assert all(a >= b for a, b in zip(errs, errs[1:]))
    for p in frontier.points:
        if p.front or not (math.isfinite(p.settling_time_s) and math.isfinite(p.total_error_p95_pct)):
            continue
        assert any(f.settling_time_s <= p.settling_time_s and f.total_error_p95_pct <= p.total_error_p95_pct
                   for f in front), p.estimator.label


def test_points_are_the_rows_of_compare_estimators(frontier, j_optimal_40, reference_budget):
    pts = [p for p in frontier.points if p.optimum][:1] + [frontier.best()]
    df = gb.compare_estimators(T21, j_optimal_40.theta3_deg, reference_budget, estimators=[p.estimator for p in pts],
                               runs=2, seed=0)
    for p, (_, r) in zip(pts, df.iterrows()):
        assert p.settling_time_s == pytest.approx(r["settling_time_s"], rel=1e-12)
        assert p.total_error_p95_pct == pytest.approx(r["total_error_p95_pct"], rel=1e-12)
    assert frontier.classic_total_error_p95_pct > 3 * frontier.floor_pct  # its ~1 % nonlinearity against 0.27 %


def test_the_floor_and_the_table(frontier, j_optimal_40, reference_budget):
    o = j_optimal_40.orientation
    assert frontier.floor_pct == static_error_floor_pct(o, reference_budget, np.full(3, gb.paper_data.STEP_RAD_S))
    t = frontier.table()
    assert len(t) == len(frontier.points) and t["front"].sum() == len(frontier.front)
    np.testing.assert_allclose(t["x_floor"], t["total_error_p95_pct"] / frontier.floor_pct)
    # one unit a row, the family's: a filter's cutoff in Hz, a Kalman q in rad^2/s^3, none untuned
    units = {(p.estimator.tuning_name or "", u) for p, u in zip(frontier.points, t["tuning_unit"])}
    assert units <= {("", ""), ("cutoff_hz", "Hz"), ("q_rad2_s3", "rad^2/s^3")} and len(units) == 3
    assert t["optimum"].sum() == sum(1 for c in gb.estimation.ESTIMATORS.values() if c.tuning_field)
    b = frontier.best(0.010)
    assert b.settling_time_s <= 0.010
    assert all(p.total_error_p95_pct >= b.total_error_p95_pct for p in frontier.points if p.settling_time_s <= 0.010)
    with pytest.raises(InvalidParameterError, match="no estimator settles within"):
        frontier.best(1e-6)


def test_bad_input_is_named(reference_budget):
    with pytest.raises(InvalidParameterError, match="block must be a gyroblock.Block"):
        estimator_frontier(40.0, reference_budget)
    with pytest.raises(InvalidParameterError, match="families"):
        estimator_frontier(gb.design(40.0).block, reference_budget, families=["nope"])
