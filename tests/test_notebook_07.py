"""notebooks/07_estimation.ipynb: committed clean, and its small run records gyroblock's own numbers."""

from __future__ import annotations

import json
from pathlib import Path

import nbformat
import numpy as np
import pandas as pd
import pytest

from tests.conftest import assert_figure_file
import gyroblock as gb
from gyroblock import notebooks as nbs

NAME = "07_estimation"
NB = Path(__file__).resolve().parent.parent / "notebooks" / "07_estimation.ipynb"


def test_notebook_07_is_clean_with_its_parameters():
    nb = nbformat.read(NB, as_version=4)
    tagged = [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1 and 'out_dir = "../results"' in tagged[0].source
    assert all(c.outputs == [] and c.execution_count is None for c in nb.cells if c.cell_type == "code")
    params = nbs.notebook_parameters(NAME)
    for size in nbs.SIZES:
        assert set(nbs.NOTEBOOKS[NAME].parameters(size)) <= set(params)
    # the defaults are the reference budget of the recommendation
    ref = gb.ErrorBudget.reference()
    assert float(params["misalignment_arcmin"]) == ref.misalignment_arcmin
    assert float(params["param_spread"]) == ref.param_spread and float(params["rate_hz"]) == ref.rate_hz


@pytest.mark.notebook(NAME)
def test_notebook_07_records_the_comparison(executed, j_optimal_40):
    _, out = executed(NAME)
    s = json.loads((out / "07_summary.json").read_text())
    small = nbs.NOTEBOOKS[NAME].parameters("small")
    assert s["runs"] == small["runs"] and s["is_reference_budget"]
    assert s["exact_budget"]["compensated"]["bias_p95_pct"] < 1e-10  # the exact simulation's x
    rec = s["recommendation"]
    assert len(rec["lines"]) == 4 and rec["orientation"] in small["candidates"]
    # the conclusion's numbers are those of the saved tables, which are gyroblock's (same call, same seed)
    table = pd.read_csv(out / "tables" / f"07_estimators_{rec['orientation'].replace('+', '_')}.csv")
    row = table[table["label"] == rec["estimator"]].iloc[0]
    assert rec["total_error_p95_pct"] == pytest.approx(row["total_error_p95_pct"], rel=1e-12)
    assert f"{rec['total_error_p95_pct']:.3g} %" in rec["lines"][1]
    d40 = j_optimal_40  # gb.design(40.0)
    ref = gb.compare_estimators(40.0, d40.theta3_deg, gb.ErrorBudget.reference(), estimators=["classic"],
                                runs=small["runs"], seed=0)
    j = pd.read_csv(out / "tables" / "07_estimators_J-optimal.csv")
    np.testing.assert_allclose(j.loc[j["estimator"] == "classic", "total_error_p95_pct"],
                               ref["total_error_p95_pct"], rtol=1e-12)
    assert s["goals_J_optimal"]["classic_total_error_p95_pct"] == pytest.approx(float(ref["total_error_p95_pct"].iloc[0]),
                                                                               rel=1e-12)
    for f in ("07_tradeoff_J_optimal", "07_responses", "07_noise_pareto", "07_kalman_orientation"):
        assert_figure_file(out / "figures" / f"{f}.png")
    assert "Kalman filter's rate error varies by a factor" in s["kalman_finding"]


@pytest.mark.notebook(NAME)
def test_notebook_07_exports_the_recommendation_table_and_its_figure(executed):
    from gyroblock.estimation.static_error import static_error_floor_pct
    from gyroblock.paper_data import STEP_RAD_S
    from gyroblock.reports.recommendation_table import RECOMMENDATION_COLUMNS
    from gyroblock.robustness.estimator_comparison import tuning_unit

    _, out = executed(NAME)
    small = nbs.NOTEBOOKS[NAME].parameters("small")
    s = json.loads((out / "07_summary.json").read_text())
    stem = out / "tables" / "07_recommendation_table"
    assert all(stem.with_suffix(f".{f}").is_file() for f in ("csv", "tex", "md"))
    t = pd.read_csv(stem.with_suffix(".csv"), keep_default_na=False, na_values=[""])
    assert list(t.columns) == list(RECOMMENDATION_COLUMNS)
    assert list(t["theta21_deg"]) == small["recommendation_theta21_deg"]
    ref = gb.ErrorBudget.reference()
    row = t.set_index("theta21_deg").loc[40.0]
    # independent references on the row's own block (gyro 3 as the CSV gives it, round-trip floats): the classic
    # reading of compare_estimators on the same runs and seed, the static floor computed here; the ratio is the ratio
    th3 = [float(row[f"theta3_{k}_deg"]) for k in (1, 2, 3)]
    classic = gb.compare_estimators(40.0, th3, ref, estimators=["classic"], runs=small["recommendation_runs"], seed=0)
    assert row["classic_total_error_p95_pct"] == pytest.approx(float(classic["total_error_p95_pct"].iloc[0]), rel=1e-12)
    floor = static_error_floor_pct(gb.BlockOrientation.paper(40.0, th3), ref, np.full(3, STEP_RAD_S))
    assert row["floor_pct"] == pytest.approx(floor, rel=1e-12)
    assert row["x_floor"] == pytest.approx(row["total_error_p95_pct"] / row["floor_pct"], rel=1e-12)
    assert row["tuning_unit"] == tuning_unit(gb.estimation.ESTIMATORS[row["estimator"]].tuning_name) and row["reason"] != row["reason"]  # NaN: no note
    none = t.set_index("theta21_deg").loc[180.0]  # a multiple of 180 deg: no design, and the row says so
    assert none["mounting"] == "no design" and "no design at" in none["reason"] and np.isnan(none["total_error_p95_pct"])
    # the figure of the recommended configuration at the notebook's theta21, and the conclusions from the run
    assert_figure_file(out / "figures" / "07_recommended_response.png")
    r = s["recommended"]
    assert r["total_error_p95_pct"] == pytest.approx(row["total_error_p95_pct"], rel=1e-12)
    lines = s["conclusions"]
    assert lines[0] == r["why"] and f"({r['classic_total_error_p95_pct'] / 10:.3g} %)" in lines[1]
    met = r["total_error_p95_pct"] <= r["classic_total_error_p95_pct"] / 10
    assert ("is met" in lines[1]) == met and ("is missed" in lines[1]) == (not met)
    assert "none at 180 deg" in lines[2]
