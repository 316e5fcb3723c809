"""Tests of gyroblock.experiments: the paper's step, the Fig. 2 sweep and its direction columns."""

from __future__ import annotations

import numpy as np
import pytest

import gyroblock as gb
from gyroblock import experiments as exp
from gyroblock import paper_data
from gyroblock.paper_method import closed_form_design
from gyroblock.step_response import direction_overshoot_summary

T21 = 40.0
W0 = paper_data.STEP_RAD_S


def test_simulate_step_uses_the_design_when_theta3_is_not_given():
    d = closed_form_design(T21)
    s1 = exp.simulate_step(T21, design=closed_form_design, n_points=501)
    s2 = exp.simulate_step(theta21_deg=T21, theta3_deg=d.theta3_deg, n_points=501)
    np.testing.assert_array_equal(s1.x, s2.x)
    np.testing.assert_allclose(s1.omega[-1], W0)
    with pytest.raises(gb.InvalidParameterError, match="no design"):
        exp.simulate_step(120.0, design=closed_form_design)


def test_all_closed_form_branches_share_F_and_nearly_the_overshoot():
    # the branches realize the same closed loop F, so x's transients differ only by the
    # nonlinear terms (beta rotation, B term): overshoots within 1 % relative
    r = gb.paper_route(T21, "physical")
    sig = [exp.simulate_step(T21, b.theta3_deg, n_points=1001).overshoot_pct for b in r.admissible_branches]
    assert len(sig) == 4
    for s in sig[1:]:
        np.testing.assert_allclose(s, sig[0], rtol=1e-2)


def test_overshoot_sweep_with_given_design():
    df = exp.overshoot_sweep([0.0, 20.0, 40.0, 120.0], design=closed_form_design, n_points=1001)
    assert list(df["success"]) == [False, True, True, False]
    assert df.loc[[0, 3], "overshoot_mean_pct"].isna().all() and list(df.loc[[0, 3], "outcome"]) == ["no design"] * 2
    row = df.iloc[2]
    s = exp.simulate_step(40.0, design=closed_form_design, rtol=1e-8, atol=1e-11, n_points=1001)
    for j in range(3):
        assert row[f"overshoot_{j + 1}_pct"] == pytest.approx(s.overshoot_pct[j], rel=1e-12)
        assert row[f"theta3_{j + 1}_deg"] == pytest.approx(closed_form_design(40.0).theta3_deg[j], rel=1e-12)
    assert row["J"] == pytest.approx(gb.paper_route(40.0).J_lqr, rel=1e-12)
    # the direction columns are step_response's summary of the row's F
    d = direction_overshoot_summary(gb.linearized_F(40.0, row[["theta3_1_deg", "theta3_2_deg", "theta3_3_deg"]]))
    assert row["overshoot_worst_pct"] == pytest.approx(d["worst_pct"], rel=1e-12)
    assert row["overshoot_rms_pct"] == pytest.approx(d["rms_pct"], rel=1e-12)
    assert row["overshoot_best_pct"] <= row["overshoot_mean_pct"] <= row["overshoot_worst_pct"] * 1.01
    # overshoot falls as theta21 moves away from the uncontrollable 0 deg (slow eigenvalue -> 0)
    assert df.loc[1, "overshoot_mean_pct"] > df.loc[2, "overshoot_mean_pct"]
    assert df.attrs["wall_time_s"] > 0
    p = df.attrs["parameters"]
    assert p["design"].endswith("closed_form_design") and p["n_points"] == 1001 and p["directions"] == 26


def test_overshoot_sweep_accepts_any_design_callable():
    class D:
        def __init__(self, t):
            self.theta3_deg = np.array(closed_form_design(40.0).theta3_deg)
            self.success = t > 30

    calls = []

    def design(theta21_deg):
        calls.append(theta21_deg)
        return D(theta21_deg)

    df = exp.overshoot_sweep([10.0, 40.0], design=design, t_end=0.05, n_points=501)
    assert calls == [10.0, 40.0]
    assert list(df["success"]) == [False, True]
    assert np.isfinite(df.loc[1, "overshoot_1_pct"]) and df.loc[1, "t_end_s"] == 0.05


def test_direction_columns_of_an_unstable_block_are_nan():
    o = gb.BlockOrientation.paper(140.0, paper_data.EXAMPLE_THETA3_DEG)
    assert all(np.isnan(v) for v in exp.direction_columns(o).values())
