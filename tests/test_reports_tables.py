"""Tests of gyroblock.reports.tables, named_designs, table_rows and schema: the rows are the package's results,
failed rows say why, the export writes every format, the excerpts fit a page (I/O itself:
tests/test_reports_writers.py, test_reports_readers.py and test_reports_commit.py)."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import gyroblock as gb
from gyroblock import paper_data as pdat
from gyroblock.experiments import direction_columns
from gyroblock.orientation import BlockOrientation, dcm
from gyroblock.paper_method import realizable_bands
from gyroblock.reports import schema as sc
from gyroblock.reports import table_io as tio
from gyroblock.reports import tables as tb
from gyroblock.robustness import estimator_comparison as ec
from gyroblock.simulation import step_profile
from tests.conftest import compile_latex

REPO = Path(__file__).resolve().parent.parent
GRID = [0.0, 30.0, 47.0, 100.0, 180.0]
#: the named designs tested here (the joint optimum is slow: its own test); band edges on a 10 deg scan
NAMED = ["printed_N3_140", "paper_printed_140", "band_edge_upper", "band_edge_lower", "physical_220", "free_six_angle"]
BAND_STEP = 20.0
DATE = "2026-01-02T03:04:05Z"


@pytest.fixture(scope="module")
def orient():
    return tb.orientation_table(GRID)


@pytest.fixture(scope="module")
def named():
    return tb.designs_table(NAMED, band_step_deg=BAND_STEP)


# --------------------------------------------------------------------------------------------
# schema


def test_every_column_is_documented_with_units_and_in_the_readme():
    readme = (REPO / "README.md").read_text()
    for c in set(sc.ORIENTATION_COLUMNS) | set(sc.DESIGN_COLUMNS):
        assert c in sc.COLUMNS and sc.COLUMNS[c].strip(), c
    missing = [c for c in sc.COLUMNS if f"`{c}`" not in readme]
    assert not missing, f"columns not documented in README.md (rows: gyroblock.reports.schema.schema_markdown()): {missing}"
    assert len(sc.ORIENTATION_COLUMNS) == len(set(sc.ORIENTATION_COLUMNS))
    assert len(sc.DESIGN_COLUMNS) == len(set(sc.DESIGN_COLUMNS))
    own = {"orientation": sc.ORIENTATION_COLUMNS, "designs": sc.DESIGN_COLUMNS,
           "estimators": set(sc.ESTIMATOR_COLUMNS) | set(sc.COLUMNS)}
    for t, ex in sc.EXCERPTS.items():
        assert set(ex.columns) - {"row"} <= set(own[t])
        assert all(c in sc.LATEX_LABELS and c in sc.MARKDOWN_LABELS for c in ex.columns)
    # the estimator comparison tables: every column of compare_estimators and tradeoff documented, typed, in the README
    assert set(ec.COLUMNS) | {"frontier"} <= set(sc.ESTIMATOR_COLUMNS) | set(sc.COLUMNS)
    assert all(sc.column_type(c) in tio.KINDS for c in sc.ESTIMATOR_COLUMNS)
    assert not [c for c in sc.ESTIMATOR_COLUMNS if f"`{c}`" not in readme]
    s = sc.schema()
    assert list(s.column) == list(sc.COLUMNS) and set(s.type) <= set(tio.KINDS)
    assert sc.schema_markdown().count("\n") == len(sc.COLUMNS)


def test_no_symbol_is_used_for_two_things():
    """sigma is a singular value only; overshoot is OS (the labels and descriptions of the tables)."""
    for c in ("overshoot_1_pct", "overshoot_mean_pct", "overshoot_worst_pct"):
        assert "sigma" not in sc.COLUMNS[c] and "sigma" not in sc.LATEX_LABELS.get(c, "")
        assert "σ" not in sc.MARKDOWN_LABELS.get(c, "")
    for c in ("sigma_min_output", "sigma_min_input"):
        assert "sigma" in sc.LATEX_LABELS[c] and "σ" in sc.MARKDOWN_LABELS[c]


# --------------------------------------------------------------------------------------------
# the orientation table


def test_orientation_rows_are_the_package_results(orient):
    assert list(orient.columns) == [c for c in sc.ORIENTATION_COLUMNS if c not in sc.SWEEP_COLUMNS or c in orient]
    assert list(orient.theta21_deg) == GRID
    r = orient.set_index("theta21_deg")
    d = gb.design(47.0)
    row = r.loc[47.0]
    assert row.success and row.realizable and abs(row.closed_form_gap) < 1e-8
    assert row.J == pytest.approx(d.J, rel=1e-8) and row.J_lqr == pytest.approx(d.J_lqr, rel=1e-12)
    th = np.array([row.theta3_1_deg, row.theta3_2_deg, row.theta3_3_deg])
    np.testing.assert_allclose([row[f"n3_{i}{j}"] for i in (1, 2, 3) for j in (1, 2, 3)], dcm(th).ravel(), atol=1e-14)
    ev = np.array(row.eigenvalues)
    np.testing.assert_allclose(np.sort_complex(ev), np.sort_complex(np.asarray(d.eigenvalues)), atol=1e-7)
    assert row.max_real_eig == pytest.approx(float(np.max(ev.real)))
    # the simulation columns are gyroblock.simulate's for that orientation
    o = BlockOrientation.paper(47.0, th)
    sim = gb.simulate(o, None, 0.10472, row.sim_t_end_s, n_points=4001, rtol=1e-8, atol=1e-11)
    assert row.sim_status == sim.status == "ok" and row.sim_outcome == "converged" and not row.sim_diverged
    assert row.overshoot_mean_pct == pytest.approx(sim.overshoot_mean_pct, rel=1e-9)
    assert row.settling_time_s == pytest.approx(np.max(sim.settling_time_s), rel=1e-9)
    assert row.settling_ratio == pytest.approx(sim.settling_ratio, rel=1e-9)
    # the direction columns are step_response's summary of the row's F
    for k, v in direction_columns(o).items():
        assert row[k] == pytest.approx(v, rel=1e-12)
    # outside the realizable band the design is above the bound
    assert r.loc[100.0].success and not r.loc[100.0].realizable and r.loc[100.0].closed_form_gap > 0.1


def test_sweep_columns_are_taken_when_the_sweep_has_them(orient):
    sw = gb.sweep(GRID[:2], progress=False)
    for c in sc.SWEEP_COLUMNS:
        assert (c in orient.columns) == (c in sw.columns)
        if c in sw.columns:
            np.testing.assert_array_equal(orient[c].to_numpy()[:2], sw[c].to_numpy())


def test_failed_rows_say_why_and_have_nan_numbers(orient):
    for t in (0.0, 180.0):
        row = orient[orient.theta21_deg == t].iloc[0]
        assert not row.success and "rank W" in row.status
        assert row.eigenvalues is None
        for c in ("theta3_1_deg", "n3_11", "J", "closed_form_gap", "max_real_eig", "sigma_min_output",
                  "overshoot_mean_pct", "overshoot_worst_pct", "settling_time_s"):
            assert math.isnan(row[c]), c
        assert row.sim_status.startswith("not simulated") and row.sim_outcome == "not simulated"


def test_orientation_without_simulation():
    df = tb.orientation_table([30.0], simulate=False)
    assert df.sim_status[0] == "not simulated: simulate=False" and math.isnan(df.overshoot_mean_pct[0])
    assert df.attrs["parameters"]["simulate"] is False


def test_the_orientation_table_of_the_paper_printed_block_is_that_blocks_design_and_run():
    """Every column of a row is the block's: its design (J, mounting margin with gyro 1 turned 180 deg),
    the paper's step on it, and a caption that names its convention."""
    blk = gb.Block.paper(0.0, convention="paper-printed")
    df = tb.orientation_table([140.0], block=blk, sim=tb.SimulationSettings(n_points=801))
    row = df.iloc[0]
    d = gb.design(gb.Block.paper(140.0, convention="paper-printed"))
    assert row.success and row.J == pytest.approx(d.J, rel=1e-10)
    assert row.mounting_margin_deg == pytest.approx(d.mounting.margin_deg, rel=1e-9)
    s = gb.simulate(d.block, None, step_profile(pdat.STEP_RAD_S), float(row.sim_t_end_s), n_points=801, rtol=1e-8,
                    atol=1e-11)
    np.testing.assert_allclose([row.overshoot_1_pct, row.overshoot_2_pct, row.overshoot_3_pct], s.overshoot_pct,
                               rtol=1e-9)
    assert df.attrs["parameters"]["block"]["convention"] == "paper-printed"
    assert "(paper-printed convention, gyro 1 N1 = diag(1, -1, -1)" in tb.table_caption("orientation", df)
    assert "(physical convention, gyro 1 N1 = I" in tb.table_caption("orientation", tb.orientation_table([30.0],
                                                                                                    simulate=False))


# --------------------------------------------------------------------------------------------
# the named designs


def test_named_designs(named):
    assert list(named.columns) == sc.DESIGN_COLUMNS
    r = named.set_index("name")
    row = r.loc["printed_N3_140"]  # unstable as printed, reported honestly, simulation diverges
    assert not row.success and row.status.startswith("unstable as printed")
    assert row.max_real_eig > 0 and math.isnan(row.J) and row.free == "none"
    assert row.sim_diverged and row.sim_outcome == "diverged" and math.isnan(row.overshoot_mean_pct)
    pp = r.loc["paper_printed_140"]  # the paper-printed convention design at 140 deg: its P is the printed A
    assert pp.success and pp.convention == "paper-printed" and (pp.a1, pp.a2, pp.a3) == (0.0, 1.0, 1.0)
    d = gb.design(gb.Block.paper(140.0, convention="paper-printed"), weights=(0.0, 1.0, 1.0))
    assert pp.theta1_1_deg == 180.0 and pp.J == pytest.approx(d.J, rel=1e-9)
    assert f"max |P - printed A| = {np.max(np.abs(d.P - pdat.EXAMPLE_A)):.2e}" in pp.status
    # band edges (of the scan on the same grid): LQR bound attained
    lo, hi = max(realizable_bands("physical", BAND_STEP), key=lambda b: (b[1] - b[0]) % 360.0)
    assert r.loc["band_edge_upper"].theta21_deg == hi and r.loc["band_edge_lower"].theta21_deg == lo
    for n in ("band_edge_upper", "band_edge_lower"):
        assert r.loc[n].success and r.loc[n].realizable and abs(r.loc[n].closed_form_gap) < 1e-8
    ph = r.loc["physical_220"]
    assert not ph.realizable
    if ph.success:
        assert ph.closed_form_gap > 1.0 and "outside the realizable band" in ph.status
    fr = r.loc["free_six_angle"]  # conditioning bound active and reported
    assert fr.success and fr.free == "gyro2+gyro3" and fr.min_singular_value == 0.3
    assert min(fr.sigma_min_output, fr.sigma_min_input) >= 0.3 - 1e-6 and math.isnan(fr.J_lqr)
    assert named.attrs["parameters"]["physical_band_deg"] == [lo, hi]


def test_designs_table_rejects_unknown_names():
    with pytest.raises(gb.InvalidParameterError, match="names"):
        tb.designs_table(["nope"])
    with pytest.raises(gb.InvalidParameterError, match="names"):
        tb.designs_table([])


@pytest.mark.slow
def test_joint_optimum_row():
    """The row is the joint design (one solve, the expensive part): its J is trace(P) of its own angles,
    and no worse than the best theta^3 at its own theta^2_1."""
    df = tb.designs_table(["joint_optimum"], simulate=False)
    row = df.iloc[0]
    assert row.success and row.free == "theta21+theta3" and row.theta1_1_deg == 0.0
    th3 = [row.theta3_1_deg, row.theta3_2_deg, row.theta3_3_deg]
    F = gb.linearized_F(row.theta21_deg, th3)
    assert row.J == pytest.approx(np.trace(gb.cost_matrix(F)), rel=1e-9)
    assert row.J <= gb.design(row.theta21_deg).J * (1 + 1e-6)  # 1e-6: IPOPT's tolerance on both


# --------------------------------------------------------------------------------------------
# export


def test_export_writes_every_format_and_reads_back(tmp_path, orient, named):
    res = tb.export_tables({"orientation": orient, "designs": named}, tmp_path / "out", date=DATE)
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == sorted(f"{stem}.{f}" for stem in sc.TABLE_STEMS.values() for f in tio.FORMATS)
    for t, files in res.files.items():
        for fmt in ("json", "csv"):
            pd.testing.assert_frame_equal(tio.read_table(files[fmt]), res.tables[t])
        meta = tio.read_json_table(files["json"]).attrs["metadata"]
        assert meta["date"] == DATE and meta["table"] == t and meta["n_rows"] == len(res.tables[t])
    md = res.files["designs"]["md"].read_text()
    assert "Notes:" in md and md.count("unstable as printed") == 1  # each status once, as a note
    assert res.files["orientation"]["tex"].read_text().isascii()


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="pdflatex is not installed")
def test_exported_latex_compiles_and_fits_a_page(tmp_path, orient, named):
    res = tb.export_tables({"orientation": orient, "designs": named}, tmp_path, ("tex",), date=DATE)
    status, log = compile_latex(tmp_path, "\n\\clearpage\n".join(f"\\input{{{p.name}}}"
                                                                 for p in (res.files[t]["tex"] for t in res.files)))
    assert status == 0, log[-2000:]
    assert "Overfull \\hbox" not in log and "Overfull \\vbox" not in log


def test_write_tables_checks_its_arguments_before_work(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(NotADirectoryError):
        tb.write_tables(f / "sub", theta21_deg=[30.0])
    with pytest.raises(gb.InvalidParameterError, match="designs"):
        tb.write_tables(tmp_path / "x", designs=["nope"])
    assert not (tmp_path / "x").exists()
    with pytest.raises(gb.InvalidParameterError, match="step"):
        tb.theta21_grid(0, 360, 0)
    with pytest.raises(gb.InvalidParameterError, match="stop"):
        tb.theta21_grid(10, 5, 1)
    with pytest.raises(gb.InvalidParameterError, match="start"):
        tb.theta21_grid(float("nan"), 5, 1)
    np.testing.assert_array_equal(tb.theta21_grid(0, 360, 90), [0, 90, 180, 270])


def test_overshoot_frame_keeps_every_row_for_the_gaps(orient):
    f = tb.overshoot_frame(orient)
    assert len(f) == len(orient) and f.theta21_deg.is_monotonic_increasing
    assert f.loc[f.theta21_deg == 0.0, "overshoot_mean_pct"].isna().all()
