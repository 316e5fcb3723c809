"""Tests of the command-line interface (gyroblock.cli, python -m gyroblock)."""

import json
import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
import pytest

import gyroblock as gb
from gyroblock import notebooks as nbs
from gyroblock.cli import COMMANDS, main

NB01 = "01_model_and_paper_route"


def run_cli(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize("convention, t21", [("paper-printed", 140.0), ("physical", 40.0), ("physical", 100.0)])
def test_paper_route_json_matches_the_api(capsys, convention, t21):
    rc, out, err = run_cli(capsys, "paper-route", str(t21), "--convention", convention, "--json")
    assert rc == 0 and err == ""
    d = json.loads(out)
    r = gb.paper_route(t21, convention)
    assert d["theta21_deg"] == t21 and d["convention"] == convention and d["weights"] == [1.0, 1.0, 1.0]
    np.testing.assert_allclose(d["A"], r.A, rtol=0, atol=1e-12)
    np.testing.assert_allclose(d["K"], r.K, rtol=0, atol=1e-12)
    np.testing.assert_allclose(d["F_lqr"], r.F_lqr, rtol=0, atol=1e-12)
    assert d["J_lqr"] == r.J_lqr and d["sylvester"] is r.sylvester and d["realizable"] is r.realizable
    assert d["A_ode"] is None
    ev = np.array([e["re"] + 1j * e["im"] for e in d["eigenvalues"]])
    np.testing.assert_allclose(ev, r.eigenvalues, atol=1e-12)
    assert len(d["branches"]) == len(r.branches)
    assert d["n_admissible"] == len(r.admissible_branches) == sum(b["admissible"] for b in d["branches"])
    for bj, b in zip(d["branches"], r.branches):
        assert bj["admissible"] is b.admissible and bj["reason"] == b.reason and bj["proper"] is b.proper
        np.testing.assert_allclose(bj["N3"], b.N3, atol=1e-12)
        if b.proper:
            np.testing.assert_allclose(bj["theta3_deg"], b.theta3_deg, atol=1e-12)
        else:  # improper branches have no Euler angles: NaN in the API, null in strict JSON
            assert bj["theta3_deg"] == [None, None, None]


def test_paper_route_weights_and_integrate(capsys):
    rc, out, _ = run_cli(capsys, "paper-route", "200", "--weights", "0.5", "2", "1.5", "--integrate", "--json")
    assert rc == 0
    d = json.loads(out)
    r = gb.paper_route(200.0, "physical", (0.5, 2.0, 1.5), integrate=True)
    assert d["weights"] == [0.5, 2.0, 1.5]
    np.testing.assert_allclose(d["A"], r.A, rtol=0, atol=1e-12)
    np.testing.assert_allclose(d["A_ode"], r.A_ode, rtol=0, atol=1e-12)


def test_paper_route_text_output(capsys):
    rc, out, err = run_cli(capsys, "paper-route", "140", "--convention", "paper-printed")
    assert rc == 0 and err == ""
    r = gb.paper_route(140.0, "paper-printed")
    assert f"J_lqr = trace(A) = {r.J_lqr:.6f}" in out
    assert f"admissible: {len(r.admissible_branches)}, realizable: True" in out
    assert out.count("admissible\n") == len(r.admissible_branches)


BAD = [
    (["paper-route", "0"], "theta21_deg"),
    (["paper-route", "180"], "rank W"),
    (["paper-route", "360", "--convention", "paper-printed"], "not controllable"),
    (["paper-route", "nan"], "theta21_deg must be finite"),
    (["paper-route", "inf"], "theta21_deg must be finite"),
    (["paper-route", "abc"], "invalid float value"),
    (["paper-route", "140", "--weights", "1", "1", "0"], "a_3"),
    (["paper-route", "140", "--weights", "1", "-1", "1"], "weights"),
    (["paper-route", "140", "--weights", "1", "1"], "--weights"),
    (["paper-route", "140", "--convention", "printed"], "--convention"),
    (["paper-route"], "THETA21"),
    (["bogus"], "invalid choice"),
    ([], "COMMAND"),
    (["run", "--only"], "--only"),
    (["run", "--out", "{tmp}", "--only", "02_nope"], "--only"),
    (["run", "--out", "{file}/sub"], "is a file, not a folder"),
    (["design", "0"], "rank W"),
    (["design", "180"], "rank W"),
    (["design", "nan"], "theta21_deg must be finite"),
    (["design", "40", "--free", "theta2"], "--free"),
    (["design", "40", "--min-singular-value", "1.5"], "min_singular_value"),
    (["design", "40", "--weights", "1", "1", "-1"], "weights"),
    (["sweep", "--step", "0"], "step must be > 0"),
    (["sweep", "--start", "10", "--stop", "5"], "stop must be > start"),
    (["sweep", "--start", "nan"], "start must be finite"),
    (["sweep", "--out", "{tmp}/rows.txt"], "--out must end in .csv or .json"),
    (["sweep", "--out", "{file}/rows.csv"], "is a file, not a folder"),
    (["simulate", "180"], "rank W"),
    (["simulate", "40", "--theta3", "1", "2"], "--theta3"),
    (["simulate", "40", "--theta3", "0", "45", "0", "--t-end", "-1"], "t_end"),
    (["simulate", "40", "--t-end", "soon"], "--t-end"),
    (["tables", "--out", "{file}/sub"], "is a file, not a folder"),
    (["tables", "--out", "{tmp}", "--step", "0"], "step must be > 0"),
    (["tables", "--out", "{tmp}", "--formats", "xls"], "--formats"),
    (["tables", "--out", "{tmp}", "--designs", "nope"], "designs must be names"),
]


@pytest.mark.parametrize("argv, fragment", BAD, ids=[" ".join(a) or "(empty)" for a, _ in BAD])
def test_bad_input_is_one_line_on_stderr(capsys, tmp_path, argv, fragment):
    f = tmp_path / "a_file"
    f.write_text("x")
    argv = [a.format(tmp=tmp_path / "out", file=f) for a in argv]
    rc, out, err = run_cli(capsys, *argv)
    assert rc != 0
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("gyroblock: error: ") and fragment in lines[0]
    # nothing written anywhere: no results folder, no partial or temporary file
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a_file"]


def test_python_m_gyroblock_bad_input_has_no_traceback():
    p = subprocess.run([sys.executable, "-m", "gyroblock", "paper-route", "180"], check=False, capture_output=True, text=True)
    assert p.returncode == 1 and p.stdout == ""
    assert p.stderr.startswith("gyroblock: error: ") and p.stderr.count("\n") == 1
    assert "Traceback" not in p.stderr


def test_console_script_entry_point():
    script = Path(sys.executable).with_name("gyroblock")
    if not script.exists():
        pytest.skip("console script not installed (pip install -e .)")
    p = subprocess.run([str(script), "paper-route", "140", "--convention", "paper-printed", "--json"],
                       check=False, capture_output=True, text=True)
    assert p.returncode == 0
    np.testing.assert_allclose(json.loads(p.stdout)["A"], gb.paper_route(140.0, "paper-printed").A, atol=1e-12)


def test_help_and_version(capsys):
    rc, out, _ = run_cli(capsys, "--help")
    assert rc == 0
    for name in COMMANDS:
        assert name in out
    rc, out, _ = run_cli(capsys, "--version")
    assert rc == 0 and gb.__version__ in out


@pytest.mark.slow
def test_run_executes_the_notebooks_into_the_results_folder(capsys, tmp_path, monkeypatch):
    monkeypatch.setitem(nbs.NOTEBOOKS, "99_not_written", nbs.NotebookSpec(file="99_not_written.ipynb"))
    monkeypatch.setattr(nbs, "unregistered_notebooks", lambda: [nbs.notebooks_dir() / "98_stray.ipynb"])
    out_dir = tmp_path / "results"
    rc, out, err = run_cli(capsys, "run", "--out", str(out_dir), "--small", "--no-progress",
                           "--only", NB01, "99_not_written")
    # notebook 04 was not run: run wrote the export tables itself, with 04's small parameters
    from gyroblock.reports import schema as sc, table_io as tio

    for stem in sc.TABLE_STEMS.values():
        for fmt in tio.FORMATS:
            assert (out_dir / "tables" / f"{stem}.{fmt}").is_file()
    orient = tio.read_json_table(out_dir / "tables" / "orientation_table.json")
    assert orient.attrs["metadata"]["parameters"]["theta21_deg"]["step"] == nbs.NOTEBOOKS["04_tables"].small["theta21_step"]
    assert "export tables (small parameters" in out
    assert rc == 0, err
    assert "skipping 99_not_written" in err and "does not exist yet" in err
    assert "not running 98_stray.ipynb: it has no entry" in err
    for sub in ("notebooks", "tables", "figures"):
        assert (out_dir / sub).is_dir()
        assert str(out_dir / sub) in out
    executed = out_dir / "notebooks" / f"{NB01}.ipynb"
    nb = nbformat.read(executed, as_version=4)
    assert all(c.execution_count is not None for c in nb.cells if c.cell_type == "code")
    assert not [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert (out_dir / "figures" / "01_band_scan.png").is_file()
    s = json.loads((out_dir / "summary.json").read_text())
    assert s["band_step_deg"] == nbs.NOTEBOOKS[NB01].small["band_step_deg"]
    assert "[1/1] " + NB01 in out and "ran 1 notebook(s)" in out


# --------------------------------------------------------------------------------------------
# design, sweep, simulate, tables


def test_every_command_has_help(capsys):
    for name in ("design", "sweep", "simulate", "tables", "run", "paper-route"):
        rc, out, _err = run_cli(capsys, name, "--help")
        assert rc == 0 and f"usage: gyroblock {name}" in out, name


def test_design_json_matches_the_api(capsys):
    rc, out, err = run_cli(capsys, "design", "47", "--json")
    assert rc == 0 and err == ""
    d = json.loads(out)
    ref = gb.design(47.0)
    assert d["success"] is True and d["free"] == "theta3" and d["status"] == ref.status
    assert d["J"] == pytest.approx(ref.J, rel=1e-10) and d["J_lqr"] == pytest.approx(ref.J_lqr, rel=1e-12)
    np.testing.assert_allclose(d["theta3_deg"], ref.theta3_deg, atol=1e-8)
    np.testing.assert_allclose(d["N3"], ref.N3, atol=1e-10)
    assert len(d["eigenvalues"]) == 3 and all(len(p) == 2 for p in d["eigenvalues"])


def test_design_text_and_free_sets(capsys):
    rc, out, _ = run_cli(capsys, "design", "40")
    assert rc == 0 and "J = " in out and "status: Solve_Succeeded" in out
    rc, out, _ = run_cli(capsys, "design", "--free", "gyro2+gyro3", "--min-singular-value", "0.3", "--json")
    d = json.loads(out)
    assert rc == 0 and d["free"] == "gyro2+gyro3" and min(d["sigma_min_output"], d["sigma_min_input"]) >= 0.3 - 1e-6
    assert d["J_lqr"] is None  # NaN -> null


@pytest.mark.parametrize("suffix", ["csv", "json"])
def test_sweep_writes_a_table_that_reads_back(capsys, tmp_path, suffix):
    from gyroblock.reports import table_io as tio

    target = tmp_path / "sub" / f"rows.{suffix}"
    rc, out, _err = run_cli(capsys, "sweep", "--start", "30", "--stop", "60", "--step", "10", "--out", str(target),
                           "--no-progress")
    assert rc == 0 and "3 points" in out and str(target) in out
    back = tio.read_table(target)
    ref = gb.sweep([30.0, 40.0, 50.0], progress=False)
    assert list(back.theta21_deg) == [30.0, 40.0, 50.0]
    np.testing.assert_allclose(back.J, ref.J, rtol=1e-10)
    assert list(back.success) == list(ref.success) and list(back.status) == list(ref.status)
    assert sorted(p.name for p in target.parent.iterdir()) == [target.name]


def test_sweep_json_on_stdout(capsys):
    rc, out, _ = run_cli(capsys, "sweep", "--start", "170", "--stop", "190", "--step", "10", "--json", "--no-progress")
    assert rc == 0
    d = json.loads(out)
    assert d["metadata"]["convention"] == "physical" and d["metadata"]["parameters"]["theta21_deg"]["n"] == 2
    row180 = d["rows"][1]
    assert row180["theta21_deg"] == 180.0 and row180["success"] is False and row180["J"] is None
    assert "rank W" in row180["status"]


def test_simulate(capsys):
    rc, out, err = run_cli(capsys, "simulate", "40", "--n-points", "1001", "--rtol", "1e-9", "--atol", "1e-11", "--json")
    assert rc == 0 and err == ""
    d = json.loads(out)
    from gyroblock.paper_method import closed_form_design as paper_route_design
    from gyroblock.simulation import simulate_step

    th = gb.design(40.0).theta3_deg
    s = simulate_step(40.0, th, n_points=1001, rtol=1e-9, atol=1e-11)
    assert d["status"] == s.status == "ok" and d["diverged"] is False
    assert d["metrics"]["sigma_mean_pct"] == pytest.approx(s.overshoot_mean_pct, rel=1e-9)
    np.testing.assert_allclose(d["theta3_deg"], th, atol=1e-8)
    # the default design is the J optimum: the same closed loop as the closed form (10)-(12)
    F = gb.linearized_F(40.0, d["theta3_deg"])
    np.testing.assert_allclose(F, gb.linearized_F(40.0, paper_route_design(40.0).theta3_deg), atol=1e-6)
    rc, out, _ = run_cli(capsys, "simulate", "140", "--theta3", "170.627", "36.917", "230.125", "--n-points", "501")
    assert rc == 0 and "status: diverged" in out  # the printed orientation, unstable as printed
    rc, out, _ = run_cli(capsys, "simulate", "40", "--t-end", "auto", "--n-points", "501")
    assert rc == 0 and "t_end = 0.1 s" in out


def test_tables_command(capsys, tmp_path):
    from gyroblock.reports import schema as sc, table_io as tio

    out_dir = tmp_path / "t"
    rc, out, err = run_cli(capsys, "tables", "--out", str(out_dir), "--step", "90", "--formats", "csv", "json",
                           "--designs", "printed_N3_140", "band_edge_upper", "--no-progress")
    assert rc == 0, err
    assert sorted(p.name for p in out_dir.iterdir()) == sorted(
        f"{s}.{f}" for s in sc.TABLE_STEMS.values() for f in ("csv", "json"))
    orient = tio.read_csv_table(out_dir / "orientation_table.csv")
    assert list(orient.theta21_deg) == [0.0, 90.0, 180.0, 270.0]
    named = tio.read_json_table(out_dir / "named_designs.json")
    assert list(named.name) == ["printed_N3_140", "band_edge_upper"]
    assert "orientation table: 4 rows" in out and str(out_dir) in out


def test_tables_interrupted_by_a_serialization_error_leaves_no_file(capsys, tmp_path, monkeypatch):
    from gyroblock.reports import table_io as tio

    def broken(*args, **kwargs):
        raise ValueError("cannot serialize this table")

    monkeypatch.setattr(tio, "to_json_text", broken)
    out_dir = tmp_path / "t"
    rc, _out, err = run_cli(capsys, "tables", "--out", str(out_dir), "--step", "180", "--only", "orientation",
                           "--no-simulation", "--no-progress")
    assert rc == 1 and err.count("\n") == 1 and "cannot serialize" in err
    assert list(out_dir.iterdir()) == []


def test_run_rejects_an_unwritable_folder_before_running(capsys, tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(nbs, "run_notebook", lambda *a, **k: calls.append(a))
    f = tmp_path / "f"
    f.write_text("x")
    rc, _out, err = run_cli(capsys, "run", "--out", str(f / "results"))
    assert rc == 1 and not calls and err.count("\n") == 1
