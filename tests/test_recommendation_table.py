"""Tests of gyroblock.reports.recommendation_table: one unit per column, the three files, the notes."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pandas as pd
import pytest

import gyroblock as gb
from gyroblock.errors import InvalidParameterError
from gyroblock.estimation import ESTIMATORS, Classic, CompensatedFilter, Kalman, RegulatedKalman
from gyroblock.orientation import dcm
from gyroblock.reports import recommendation_table as rt
from gyroblock.robustness.recommendation import J_OPTIMAL
from gyroblock.robustness.estimator_comparison import tuning_unit


@pytest.fixture(scope="module")
def recs():
    """Three recommendations: a Kalman one and a filter one (hand-made numbers on a real Recommendation,
    so that every field gb.recommend fills is there), and gb.recommend's own row at 180 deg (no design)."""
    none = gb.recommend(180.0, runs=1)
    th3 = (283.51, 23.91, 190.13)
    kal = dataclasses.replace(
        none, theta21_deg=40.0, theta3_deg=th3, N3=tuple(map(tuple, dcm(th3))), mountable=True,
        mounting_margin_deg=16.9, mounting_verdict="mountable", estimator=RegulatedKalman(q=2.02e-9),
        settling_time_s=0.0202, overshoot_pct=9.3, total_error_p95_pct=0.266, floor_pct=0.2731,
        classic_total_error_p95_pct=1.249, gyro_settling_time_s=0.0349, settling_target_s=0.0349, meets_target=True,
        runs=50, why="the numbers", design=J_OPTIMAL)
    fil = dataclasses.replace(kal, theta21_deg=320.0, estimator=CompensatedFilter(cutoff_hz=87.5), meets_target=False,
                              settling_time_s=0.04)
    return [kal, fil, none]


def test_each_family_has_one_tuning_unit():
    # the table reads its units from estimator_comparison.tuning_unit (one mapping for every table)
    assert tuning_unit(CompensatedFilter.tuning_name) == "Hz"
    assert tuning_unit(Kalman.tuning_name) == tuning_unit(RegulatedKalman.tuning_name) == "rad^2/s^3"
    assert tuning_unit(Classic.tuning_name) == ""
    for cls in ESTIMATORS.values():  # every registered family: a unit exactly when it has a tuning
        assert (tuning_unit(cls.tuning_name) != "") == (cls.tuning_field is not None)


def test_the_table_has_one_unit_per_column(recs):
    t = rt.recommendation_table(recs)
    assert list(t.columns) == list(rt.RECOMMENDATION_COLUMNS) and len(t) == 3
    assert pd.api.types.is_float_dtype(t["tuning"])  # a value, never a value with its unit
    assert list(t["tuning_unit"]) == ["rad^2/s^3", "Hz", ""]
    assert list(t["tuning"][:2]) == [2.02e-9, 87.5] and np.isnan(t["tuning"][2])
    np.testing.assert_allclose(t["x_floor"][:2], t["total_error_p95_pct"][:2] / t["floor_pct"][:2], rtol=1e-15)
    assert list(t["meets_target"]) == [True, False, None]
    # the row without a design: empty numbers, its reason the recommendation's own, gyro 3's angles NaN
    none = t.iloc[2]
    assert none["estimator"] == "" and none["mounting"] == "no design" and np.isnan(none["total_error_p95_pct"])
    assert "no design at theta21 = 180 deg" in none["reason"] and t["reason"][0] == t["reason"][1] == ""
    with pytest.raises(InvalidParameterError, match="non-empty list"):
        rt.recommendation_table([])
    with pytest.raises(InvalidParameterError, match="gb.recommend results"):
        rt.recommendation_table([recs[0], {"theta21_deg": 40.0}])


def test_the_files_say_the_same_numbers(recs, tmp_path):
    t = rt.recommendation_table(recs)
    cap = rt.recommendation_caption(t, "the reference budget")
    assert "the gyros' own settling time" in cap and "; 50 Monte Carlo runs per angle" in cap
    paths = rt.write_recommendation_table(t, tmp_path, "rec", cap)
    assert sorted(paths) == ["csv", "md", "tex"] and sorted(p.name for p in tmp_path.iterdir()) == ["rec.csv", "rec.md",
                                                                                                     "rec.tex"]
    back = pd.read_csv(paths["csv"], keep_default_na=False, na_values=[""])
    np.testing.assert_array_equal(back["total_error_p95_pct"].to_numpy(float), t["total_error_p95_pct"].to_numpy(float))
    np.testing.assert_array_equal(back["tuning"].to_numpy(float), t["tuning"].to_numpy(float))
    tex = paths["tex"].read_text()
    assert tex.count(r"\begin{tabular}") == 3  # three parts, each a portrait page wide
    assert r"$2.02 \times 10^{-9}$" in tex and r"$\theta^2_1$" in tex and r"rad$^2$/s$^3$" in tex
    # one note only: the row without a design (the others' numbers say it all)
    assert tex.count(r"\item ") == 1 and "no design at" in tex
    md = paths["md"].read_text()
    head = next(line for line in md.splitlines() if line.startswith("| θ²₁"))
    assert head.count("|") - 1 == len(rt.RECOMMENDATION_EXCERPT.columns) + 1  # every LaTeX column, and the note
    assert re.search(r"\| 40 \| J-optimal \| 283\.510 \| 23\.910 \| 190\.130 \| 16\.900 \| mountable \| kalman-regulated \| "
                     r"2\.02e-09 \| rad²/s³ \| 20\.20 \| 34\.90 \| 34\.90 \| yes \|", md)
    with pytest.raises(InvalidParameterError, match="formats must be"):
        rt.write_recommendation_table(t, tmp_path, "rec", cap, formats=("json",))
    with pytest.raises(InvalidParameterError, match="recommendation_table"):
        rt.write_recommendation_table(t.drop(columns="reason"), tmp_path, "rec", cap)


def test_the_latex_parts_fit_a_portrait_page(recs):
    """Each part's width at the writers' 3 pt column gap: its paragraph columns' widths and about 1.6 cm
    per number column (the widest header, e.g. 'mounting margin' at footnotesize) within a 16 cm text width."""
    widths = dict(rt.RECOMMENDATION_EXCERPT.text_width_cm)
    text = {"mounting", "estimator", "tuning_unit", "meets_target"}
    for _, cols in rt.RECOMMENDATION_EXCERPT.parts:
        width = sum(widths[c] if c in text else 1.6 for c in cols) + 0.2 * len(cols)
        assert width <= 16.0, (cols, width)


def test_recommend_each_keeps_an_angle_where_recommend_raises(monkeypatch, j_optimal_40):
    """A builtin error of gb.recommend at one angle is a row naming it (with the design's angles and margin);
    bad input is still refused by name."""
    def broken(t21, budget=None, settling_s=None, *, runs=50, seed=0):
        raise ValueError("min() arg is an empty sequence")

    assert rt.recommend_each([180.0], runs=1)[0].mounting_verdict == "no design"  # gb.recommend's own row
    monkeypatch.setattr(rt, "recommend", broken)
    (row,) = rt.recommend_each([40.0], runs=3)
    d = j_optimal_40  # gb.design(40.0), computed once for the session
    assert isinstance(row, rt.Unrecommended) and row.estimator is None and row.runs == 3
    np.testing.assert_allclose(row.theta3_deg, d.theta3_deg, rtol=0, atol=0)
    assert row.mounting_margin_deg == pytest.approx(d.mounting_margin_deg, rel=1e-12)
    assert row.why.startswith("gb.recommend raised ValueError: min() arg is an empty sequence")
    t = rt.recommendation_table([row])
    assert t["reason"][0] == row.why and t["mounting"][0] == "mountable" and np.isnan(t["floor_pct"][0])
    with pytest.raises(InvalidParameterError, match="theta21_deg"):
        rt.recommend_each([float("nan")])
    with pytest.raises(InvalidParameterError, match="sequence of angles"):
        rt.recommend_each(40.0)


def test_recommend_each_on_an_executor_gives_the_rows_in_order():
    # the angles are chunks of gyroblock.execution.run_chunks: any executor, the rows in the angles' order
    from concurrent.futures import ThreadPoolExecutor

    serial = rt.recommend_each([180.0, 0.0], runs=1)
    with ThreadPoolExecutor(2) as pool:
        pooled = rt.recommend_each([180.0, 0.0], runs=1, executor=pool)
    assert [r.theta21_deg for r in pooled] == [180.0, 0.0] and pooled == serial
