"""What notebooks 01, 03, 04 and 05 record is what gyroblock computes (each notebook executed once per
session with its small parameters, by the ``executed`` fixture of tests/conftest.py)."""

from __future__ import annotations

import json
from pathlib import Path

import nbformat
import numpy as np
import pandas as pd
import pytest

import gyroblock as gb
from gyroblock import notebooks as nbs
from gyroblock import paper_method as pm
from gyroblock.conventions import CONVENTIONS
from gyroblock.reports import audit as ga
from gyroblock.reports import schema as sc
from gyroblock.reports import table_io as tio
from gyroblock.reports import tables as tb
from tests.conftest import assert_executed_without_errors
from tests.conftest import assert_figure_file, assert_table_file
from tests.conftest import FOREIGN_POINTERS

NB_DIR = Path(__file__).resolve().parent.parent / "notebooks"
NB01, NB03, NB04, NB05 = "01_model_and_paper_route", "03_simulation", "04_tables", "05_reproduction_audit"
MINE = (NB01, NB03, NB04, NB05)


def _code_cells(nb):
    return [c for c in nb.cells if c.cell_type == "code"]


@pytest.mark.parametrize("name", MINE)
def test_notebook_is_self_contained_and_writes_outside_the_repository(name):
    """No pointer to files a user does not have; the default out_dir is ../results (not notebooks/)."""
    nb = nbformat.read(NB_DIR / nbs.NOTEBOOKS[name].file, as_version=4)
    text = "\n".join(c.source for c in nb.cells)
    for bad in FOREIGN_POINTERS:
        assert bad not in text, (name, bad)
    assert "Aleshkin" in text  # the paper, cited by its bibliographic reference
    assert nbs.notebook_parameters(name)["out_dir"] == '"../results"'


def test_notebook_01_exists_with_the_documented_parameters():
    nb = nbformat.read(NB_DIR / nbs.NOTEBOOKS[NB01].file, as_version=4)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    params = nbs.notebook_parameters(NB01)
    assert params["theta21_deg"] == "140.0"
    assert params["convention"] == '"paper-printed"'
    assert params["weights"] == "(1.0, 1.0, 1.0)"
    assert params["interactive"] == "False"


@pytest.mark.notebook(NB01)
def test_notebook_01_records_what_gyroblock_computes(executed):
    path, out = executed(NB01)
    assert_executed_without_errors(path)
    small = nbs.NOTEBOOKS[NB01].parameters("small")
    s = json.loads((out / "summary.json").read_text())
    r = gb.paper_route(small["theta21_deg"], small["convention"], small["weights"], integrate=True)
    np.testing.assert_allclose(s["A"], r.A, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s["A_ode"], r.A_ode, rtol=0, atol=1e-12)
    assert s["J_lqr"] == pytest.approx(r.J_lqr, abs=1e-12)
    assert s["realizable"] is r.realizable is True
    assert s["n_admissible"] == len(r.admissible_branches) == 4
    assert s["sylvester"] is True
    # the printed orientations (N^3 at 140, theta^3 at 220) in both conventions: all unstable
    assert s["printed_cases_unstable"] == 4
    grid = np.arange(0.0, 360.0, small["band_step_deg"])
    for c in CONVENTIONS:
        want = pm.realizable_intervals(pm.band_scan(grid, c, small["weights"]))
        assert [tuple(b) for b in s["realizable_bands_deg"][c]] == want
    assert_figure_file(out / "figures" / "01_band_scan.png")
    scan = pd.read_csv(out / "tables" / "01_band_scan.csv")
    for c in CONVENTIONS:
        want = pm.band_scan(grid, c, small["weights"])
        got = scan[scan.convention == c].drop(columns="convention").reset_index(drop=True)
        pd.testing.assert_frame_equal(got, want, check_dtype=False, rtol=1e-12)
    branches = pd.read_csv(out / "tables" / "01_branches.csv", keep_default_na=False, na_values=[""])
    assert list(branches.admissible) == [b.admissible for b in r.branches]
    orient = pd.read_csv(out / "tables" / "01_printed_orientations.csv")
    assert len(orient) == 4 and not orient.stable.any()
    # the printed-A comparison prints the deviation and the convention it passes in, from the run
    nb = nbformat.read(path, as_version=4)
    text = "".join(o.get("text", "") for c in _code_cells(nb) for o in c.outputs)
    dev = np.max(np.abs(gb.paper_route(140.0, "paper-printed").A - gb.paper_data.EXAMPLE_A))
    assert f"paper-printed: max |computed - printed| = {dev:.2e}" in text
    assert "in: ['paper-printed']" in text


@pytest.mark.notebook(NB01, "01_custom")
def test_notebook_01_honours_its_parameters(notebook_run, executed):
    # the registered runs are non-interactive: no widget in the executed notebook
    plain = nbformat.read(executed(NB01)[0], as_version=4)
    assert "widgets" not in plain.metadata
    path, out = notebook_run("01_custom")  # theta21 40, physical, weights (1, 2, 0.5), 45 deg grid
    assert_executed_without_errors(path)
    s = json.loads((out / "summary.json").read_text())
    r = gb.paper_route(40.0, "physical", (1.0, 2.0, 0.5))
    assert s["convention"] == "physical" and s["weights"] == [1.0, 2.0, 0.5]
    np.testing.assert_allclose(s["A"], r.A, rtol=0, atol=1e-12)
    assert s["n_admissible"] == len(r.admissible_branches)
    grid = np.arange(0.0, 360.0, 45.0)
    for c in CONVENTIONS:  # a coarse grid (bands found or not) does not break the band cell
        want = pm.realizable_intervals(pm.band_scan(grid, c, (1.0, 2.0, 0.5)))
        assert [tuple(b) for b in s["realizable_bands_deg"][c]] == want


@pytest.mark.parametrize("name", list(nbs.available_notebooks()))
def test_interactive_cells_are_guarded_and_compile(name):
    """Widgets only behind ``if interactive:`` (never under the runner, which leaves it False), and
    that code compiles (it is not executed in CI: see tests/conftest.py)."""
    import ast

    nb = nbformat.read(Path(nbs.notebooks_dir()) / nbs.NOTEBOOKS[name].file, as_version=4)
    found = 0
    for c in nb.cells:
        if c.cell_type != "code":
            continue
        tree = ast.parse(c.source)
        compile(tree, name, "exec")
        inside = {id(n) for top in tree.body if isinstance(top, ast.If) and isinstance(top.test, ast.Name)
                  and top.test.id == "interactive" for n in ast.walk(top)}
        for n in ast.walk(tree):
            names = ([a.name for a in n.names] if isinstance(n, ast.Import)
                     else [n.module or ""] if isinstance(n, ast.ImportFrom) else [])
            if any(m.split(".")[0] == "ipywidgets" for m in names):
                found += 1
                assert id(n) in inside, f"{name}: ipywidgets imported outside 'if interactive:'"
    assert found, f"{name}: no interactive controls at all"


@pytest.mark.notebook(NB03)
def test_notebook_03_records_the_simulation(executed):
    from gyroblock.experiments import overshoot_sweep, simulate_step
    from gyroblock.paper_method import closed_form_design

    path, out = executed(NB03)
    assert_executed_without_errors(path)
    small = nbs.NOTEBOOKS[NB03].parameters("small")
    rec = json.loads((out / "tables" / "03_simulation_summary.json").read_text())
    for f in ("fig2_overshoot", "fig3_step_response"):
        assert_figure_file(out / "figures" / f"{f}.png")
    d = closed_form_design(40.0)
    s = simulate_step(40.0, d.theta3_deg, t_end=small["t_end"], n_points=small["n_points"], rtol=small["rtol"],
                      atol=small["atol"])
    np.testing.assert_allclose(rec["theta3_deg"], d.theta3_deg, rtol=1e-12)
    np.testing.assert_allclose(rec["overshoot_pct"], s.overshoot_pct, rtol=1e-10)
    np.testing.assert_allclose(rec["classic_error_pct"], s.classic_error_pct, rtol=1e-10)
    assert rec["status"] == "ok" and rec["outcome"] == "converged" and max(abs(v) for v in rec["static_error_pct"]) < 1e-6
    # the t_end check: the same overshoots over the spans (to the event location's 4e-8 of the amplitude)
    assert rec["t_end_overshoot_spread_pct"] < 1e-4
    lo, hi = small["theta21_range_deg"]
    grid = np.arange(lo, hi + 1e-9, small["theta21_step_deg"])
    grid = grid[np.abs(np.mod(grid + 90.0, 180.0) - 90.0) > 1e-9]
    ref = overshoot_sweep(grid, design=closed_form_design)
    assert rec["sweep_points"] == len(grid) and rec["sweep_designs"] == int(ref.success.sum()) > 0
    ok = ref[ref.outcome == "converged"]
    assert rec["sweep_overshoot_mean_pct"] == pytest.approx(
        {f"{t:g}": v for t, v in zip(ok.theta21_deg, ok.overshoot_mean_pct)}, rel=1e-9)


@pytest.mark.notebook(NB04)
def test_notebook_04_writes_the_export_tables(executed):
    path, out = executed(NB04)
    assert_executed_without_errors(path)
    small = nbs.NOTEBOOKS[NB04].parameters("small")
    for stem in sc.TABLE_STEMS.values():
        for fmt in tio.FORMATS:
            assert_table_file(out / "tables" / f"{stem}.{fmt}")
    assert_figure_file(out / "figures" / "04_orientation_overshoot.png")
    s = json.loads((out / "tables" / "04_tables_summary.json").read_text())
    assert s["roundtrip"] == {f"{t}.{f}": True for t in ("orientation", "designs") for f in ("json", "csv")}
    orient = tio.read_json_table(out / "tables" / "orientation_table.json")
    grid = tb.theta21_grid(0.0, 360.0, small["theta21_step"])
    assert list(orient.theta21_deg) == list(grid) and s["rows"] == len(grid)
    assert s["rows_with_design"] == int(orient.success.sum())
    assert s["sim_outcomes"] == orient.sim_outcome.value_counts().to_dict()
    ref = gb.sweep(grid, progress=False)
    pd.testing.assert_series_equal(orient.success, ref.success, check_names=False)
    np.testing.assert_allclose(orient.J, ref.J, rtol=1e-9)
    assert s["sweep_columns"] == [c for c in sc.SWEEP_COLUMNS if c in ref.columns]
    named = tio.read_csv_table(out / "tables" / "named_designs.csv")
    assert list(named.name) == small["designs"]
    assert s["designs"]["paper_printed_140"]["J"] == pytest.approx(
        gb.design(gb.Block.paper(140.0, convention="paper-printed"), weights=(0, 1, 1)).J, rel=1e-9)
    assert s["designs"]["printed_N3_140"]["success"] is False
    assert s["designs"]["printed_N3_140"]["sim_outcome"] == "diverged"
    meta = orient.attrs["metadata"]
    assert meta["convention"] == "physical" and meta["versions"]["gyroblock"] == gb.__version__
    md = (out / "tables" / "orientation_table.md").read_text()
    assert "Notes:" in md and "| θ²₁ (deg) |" in md


@pytest.mark.notebook(NB05)
def test_notebook_05_records_the_audit(executed):
    path, out = executed(NB05)
    assert_executed_without_errors(path)
    s = json.loads((out / "tables" / "05_audit_summary.json").read_text())
    back = tio.read_json_table(out / "tables" / "05_audit.json")
    assert s["counts"] == ga.status_counts(back) and s["rows"] == len(back)
    assert s["status"] == {f"{r.section} | {r.quantity}": r.status for r in back.itertuples()}
    # rows recomputed independently of the notebook: the Riccati section and the candidates of 3.3 %
    routes = {c: gb.paper_route(140.0, c) for c in CONVENTIONS}
    ric = pd.DataFrame(ga.riccati_rows(routes))
    got = back[back.section == ric.section[0]].reset_index(drop=True)
    np.testing.assert_allclose(got.paper_printed, ric.paper_printed, rtol=1e-12)
    assert list(got.status) == list(ric.status)
    assert s["relabelling"]["distance"] < 1e-4
    cand = pd.read_csv(out / "tables" / "05_classic_error_candidates.csv")
    assert s["classic_candidates"] == len(cand) and len(s["classic_matches"]) == int(cand.matches_printed.sum())
    for f in ("05_fig3_physical", "05_fig3_paper_printed"):
        assert_figure_file(out / "figures" / f"{f}.png")
    for fmt in tio.FORMATS:
        assert (out / "tables" / f"05_audit.{fmt}").is_file()
