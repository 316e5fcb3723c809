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
def test_notebook_07_records_the_comparison(executed):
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
    d40 = gb.design(40.0)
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
