"""Executes notebooks/03_simulation.ipynb with papermill (small parameters) and checks what it records."""

from __future__ import annotations

import json
from pathlib import Path

import nbformat
import numpy as np
import pytest

from tests.conftest import module

sim = module("simulate")

NB = Path(__file__).resolve().parent.parent / "notebooks" / "03_simulation.ipynb"
SMALL = {"theta21_step_deg": 10.0, "n_points": 1001, "t_end": 0.08, "rtol": 1e-9, "atol": 1e-11}


def test_notebook_03_is_clean():
    nb = nbformat.read(NB, as_version=4)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    tagged = [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1
    for name in ("theta21_deg", "design_source", "theta21_step_deg", "profile", "t_end", "rtol", "atol", "out_dir",
                 "interactive = False"):
        assert name in tagged[0].source
    for c in nb.cells:
        if c.cell_type == "code":
            assert c.outputs == [] and c.execution_count is None


@pytest.mark.notebook
def test_notebook_03_runs_and_records_the_simulation(tmp_path):
    pm = pytest.importorskip("papermill")
    params = dict(SMALL, out_dir=str(tmp_path))
    pm.execute_notebook(str(NB), str(tmp_path / "03.ipynb"), parameters=params, kernel_name="python3",
                        cwd=str(tmp_path), progress_bar=False)
    rec = json.loads((tmp_path / "tables" / "03_simulation_summary.json").read_text())
    for f in ("fig2_overshoot", "fig3_step_response"):
        assert (tmp_path / "figures" / f"{f}.png").stat().st_size > 1000
        assert (tmp_path / "figures" / f"{f}.pdf").stat().st_size > 1000
    # the notebook's numbers are gyroblock's (same call outside the notebook)
    d = sim.paper_route_design(40.0)
    s = sim.simulate_step(40.0, d.theta3_deg, t_end=SMALL["t_end"], n_points=SMALL["n_points"], rtol=SMALL["rtol"],
                          atol=SMALL["atol"])
    np.testing.assert_allclose(rec["theta3_deg"], d.theta3_deg, rtol=1e-12)
    np.testing.assert_allclose(rec["overshoot_pct"], s.overshoot_pct, rtol=1e-10)
    np.testing.assert_allclose(rec["classic_error_pct"], s.classic_error_pct, rtol=1e-10)
    assert rec["status"] == "ok" and max(abs(v) for v in rec["static_error_pct"]) < 1e-6
    # the sweep: every paper-route design of the coarse grid was simulated
    grid = np.arange(-180.0, 180.0 + 1e-9, 10.0)
    grid = grid[np.abs(np.mod(grid + 90.0, 180.0) - 90.0) > 1e-9]
    n = sum(sim.paper_route_design(t).success for t in grid)
    assert rec["sweep_points"] == len(grid) and rec["sweep_designs"] == n > 0
