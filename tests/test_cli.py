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
    (["run"], "--out"),
    (["run", "--out", "{tmp}", "--only", "02_nope"], "--only"),
    (["run", "--out", "{file}/sub"], "Not a directory"),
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
