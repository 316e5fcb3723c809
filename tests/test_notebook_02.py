"""Executes notebooks/02_direct_design.ipynb with papermill (small parameters) and checks its record."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

NB = Path(__file__).resolve().parent.parent / "notebooks" / "02_direct_design.ipynb"
SMALL = {"theta21_step": 30.0}


@pytest.mark.notebook
def test_notebook_02_runs_and_records_the_design(tmp_path):
    pm = pytest.importorskip("papermill")
    pm.execute_notebook(str(NB), str(tmp_path / "02.ipynb"), parameters=dict(SMALL, out_dir=str(tmp_path)),
                        kernel_name="python3", cwd=str(tmp_path), progress_bar=False)
    s = json.loads((tmp_path / "02_summary.json").read_text())
    assert s["points"] == 12 and s["succeeded"] >= 9  # 0, 180 (rank W < 3) and ~150 may fail
    assert s["realizable"] >= 2 and s["max_gap_in_band"] < 1e-8
    assert s["min_J_minus_Jlqr"] >= -1e-9
    assert s["joint"]["success"] and s["joint"]["J"] <= s["best_sweep_J"] + 1e-9
    assert s["free6"]["success"] and min(s["free6"]["sigma_min_output"], s["free6"]["sigma_min_input"]) >= 0.3 - 1e-6
    for f in ("02_J_landscape", "02_theta3", "02_conditioning"):
        assert (tmp_path / "figures" / f"{f}.png").stat().st_size > 1000
    assert (tmp_path / "tables" / "02_sweep.csv").exists()
