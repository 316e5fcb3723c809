"""Tests of the command-line interface (gyroblock.cli, python -m gyroblock)."""

import dataclasses
import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
import pytest

import gyroblock as gb
from gyroblock import notebooks as nbs
from gyroblock.cli import COMMANDS, main
from tests.conftest import write_sleeper_notebook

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
    (["design", "1e300"], "theta21_deg must be an angle within +-1e+06 deg"),  # was: success at 0 deg
    (["paper-route", "--", "-1e300"], "theta21_deg must be an angle within"),
    (["simulate", "40", "--theta3", "0", "1e300", "0"], "theta3_deg must be an angle within"),
    (["sweep", "--start", "1e7", "--stop", "1.0000001e7"], "theta21_deg must be an angle within"),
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
    (["tables", "--out", "{tmp}", "--step", "1e-300"], "expected at most 100000"),
    (["sweep", "--step", "5e-324"], "expected at most 100000"),  # 360 / 5e-324 overflows to inf
    (["sweep", "--stop", "1e308", "--step", "1e-300"], "expected at most 100000"),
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


def test_a_grid_too_large_for_the_memory_is_one_line_naming_n_points(capsys, monkeypatch):
    monkeypatch.setenv("GYROBLOCK_MAX_MEMORY", "1G")  # the machine's own limit varies; refused before any work
    rc, out, err = run_cli(capsys, "simulate", "40", "--theta3", "283.5", "23.9", "190.1", "--n-points", "2000001")
    assert rc == 1 and out == ""
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("gyroblock: error: simulate over n_points=2000001"), err
    assert "needs about 6.06 GiB" in lines[0] and "lower n_points" in lines[0]


@pytest.mark.parametrize("argv", [["tables", "--step", "1e-300"], ["sweep", "--step", "5e-324"],
                                  ["sweep", "--stop", "1e308", "--step", "1e-300"]])
def test_a_step_too_small_is_refused_with_compact_numbers(capsys, tmp_path, argv):
    rc, _, err = run_cli(capsys, *argv, "--out", str(tmp_path / ("rows.csv" if argv[0] == "sweep" else "t")))
    assert rc == 1 and "step=" in err and "points" in err
    assert not re.search(r"\d{17}", err), err  # was: a 300-digit point count


@pytest.mark.parametrize("command", [["tables", "--no-progress"], ["sweep", "--no-progress"], ["run", "--small"]],
                         ids=lambda c: c[0])
@pytest.mark.parametrize("kind, fragment", [("loop", "is a symbolic link loop"), ("dangling", "which does not exist")])
def test_an_out_that_cannot_be_a_folder_is_named(capsys, tmp_path, command, kind, fragment):
    a, b = tmp_path / "a", tmp_path / "b"
    if kind == "loop":
        a.symlink_to(b)
        b.symlink_to(a)
    else:
        a.symlink_to(tmp_path / "missing")
    for folder in (a, a / "sub"):
        out = folder / "rows.csv" if command[0] == "sweep" else folder
        rc, stdout, err = run_cli(capsys, *command, "--out", str(out))
        lines = err.splitlines()
        assert rc == 1 and stdout == "" and len(lines) == 1, err
        assert lines[0].startswith("gyroblock: error: --out: ") and fragment in lines[0], lines[0]
        assert f"{str(a)!r}" in lines[0] and "not a usable folder" in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == (["a", "b"] if kind == "loop" else ["a"])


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
@pytest.mark.notebook(NB01)
def test_run_executes_the_notebooks_into_the_results_folder(capsys, tmp_path, monkeypatch, executed):
    # the notebook itself is executed once per session (the `executed` fixture, shared with
    # tests/test_notebooks.py); here, what `run` does around it: folders, messages, the export
    # tables when notebook 04 is not run, papermill's progress bar off when stderr is no terminal
    import shutil

    from gyroblock.cli import output_commands
    from gyroblock.reports import schema as sc, table_io as tio

    calls = []
    _path, src = executed(NB01)  # before run_notebook is replaced below

    def run_notebook(name, out, kernel_name="python3", progress=True, size="full"):
        calls.append((name, size, progress))
        shutil.copytree(src, out, dirs_exist_ok=True)
        return Path(out) / "notebooks" / f"{name}.ipynb"

    real_write_tables = output_commands.write_tables  # what `run` calls
    export_calls = []

    def write_tables(*a, **k):
        # run asks for notebook 04's small parameters; the tables' own code is tested in
        # test_reports_tables, so here one design and no step-response columns
        export_calls.append(k)
        return real_write_tables(*a, **{**k, "designs": ["printed_N3_140"], "simulate": False})

    monkeypatch.setattr(nbs, "run_notebook", run_notebook)
    monkeypatch.setattr(output_commands, "write_tables", write_tables)
    monkeypatch.setitem(nbs.NOTEBOOKS, "99_not_written", nbs.NotebookSpec(file="99_not_written.ipynb"))
    monkeypatch.setattr(nbs, "unregistered_notebooks", lambda: [nbs.notebooks_dir() / "98_stray.ipynb"])
    out_dir = tmp_path / "results"
    rc, out, err = run_cli(capsys, "run", "--out", str(out_dir), "--small", "--only", NB01, "99_not_written")
    assert rc == 0, err
    assert calls == [(NB01, "small", False)]  # capsys' stderr is no terminal: no per-cell bar
    small04 = nbs.NOTEBOOKS["04_tables"].small
    assert [(k["step"], k["designs"]) for k in export_calls] == [(small04["theta21_step"], list(small04["designs"]))]
    # notebook 04 was not run: run wrote the export tables itself, with 04's small parameters
    for stem in sc.TABLE_STEMS.values():
        for fmt in tio.FORMATS:
            assert (out_dir / "tables" / f"{stem}.{fmt}").is_file()
    orient = tio.read_json_table(out_dir / "tables" / "orientation_table.json")
    assert orient.attrs["metadata"]["parameters"]["theta21_deg"]["step"] == nbs.NOTEBOOKS["04_tables"].small["theta21_step"]
    assert "export tables (small parameters" in out
    assert "skipping 99_not_written" in err and "does not exist yet" in err
    assert "not running 98_stray.ipynb: it has no entry" in err
    for sub in ("notebooks", "tables", "figures"):
        assert (out_dir / sub).is_dir()
        assert str(out_dir / sub) in out
    nb = nbformat.read(out_dir / "notebooks" / f"{NB01}.ipynb", as_version=4)
    assert all(c.execution_count is not None for c in nb.cells if c.cell_type == "code")
    assert (out_dir / "figures" / "01_band_scan.png").is_file()
    s = json.loads((out_dir / "summary.json").read_text())
    assert s["band_step_deg"] == nbs.NOTEBOOKS[NB01].small["band_step_deg"]
    assert "[1/1] " + NB01 in out and "ran 1 notebook(s)" in out


def test_a_notebook_kernel_runs_encrypted_without_the_tcp_warning(tmp_path, monkeypatch, capfd):
    # ipykernel >= 7 warns "Kernel is running over TCP without encryption" on stderr once per
    # kernel (so once per notebook of make run / make test) unless the kernel manager provisions
    # CurveZMQ keys; run_notebook asks for them (transport_encryption="auto")
    nb = nbformat.v4.new_notebook()
    cell = nbformat.v4.new_code_cell("x = 1")
    cell.metadata["tags"] = ["parameters"]
    nb.cells = [cell, nbformat.v4.new_code_cell("print(x + 1)")]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    (tmp_path / "nbs").mkdir()
    nbformat.write(nb, tmp_path / "nbs" / "00_tiny.ipynb")
    monkeypatch.setattr(nbs, "notebooks_dir", lambda: tmp_path / "nbs")
    monkeypatch.setitem(nbs.NOTEBOOKS, "00_tiny", nbs.NotebookSpec(file="00_tiny.ipynb", small={"x": 2}))
    path = nbs.run_notebook("00_tiny", tmp_path / "out", size="small", progress=False)
    done = nbformat.read(path, as_version=4)
    assert done.cells[-1].outputs[0]["text"] == "3\n"
    err = capfd.readouterr().err  # the kernel's stderr is this process's file descriptor 2
    assert "without encryption" not in err


# a `gyroblock run` of sleeping notebooks (tests/conftest.py: write_sleeper_notebook) in a subprocess:
# argv = source folder, tags (one notebook each), results folder, --jobs
RUN_HARNESS = r'''
import sys
from pathlib import Path
from gyroblock import notebooks as nbs
from gyroblock.cli import main

src, tags, out, jobs = Path(sys.argv[1]), sys.argv[2].split(","), sys.argv[3], sys.argv[4]
nbs.notebooks_dir = lambda: src
nbs.NOTEBOOKS.clear()
for tag in tags:
    nbs.NOTEBOOKS[f"sleep_{tag}"] = nbs.NotebookSpec(file="sleeper.ipynb", small={"seconds": 600.0, "tag": tag})
sys.exit(main(["run", "--small", "--no-tables", "--no-progress", "--out", out, "--jobs", jobs]))
'''


@pytest.mark.parametrize("sig, jobs", [("SIGTERM", 2), ("SIGINT", 1)])  # a pool of kernels; one, in-process
def test_a_signal_stops_run_leaving_no_process_and_the_previous_notebooks(process_tree, tmp_path, sig, jobs):
    # a second run into a folder with complete notebooks, stopped while its kernels execute:
    # - before, SIGTERM killed `run` on the spot and left its pool workers (and their kernels'
    #   children) alive for ever; now it exits 143 like Ctrl-C exits 130, with one line;
    # - before, papermill wrote each notebook in place as it ran, so the previous complete
    #   notebooks were overwritten by partial ones; now they are kept byte for byte
    src, out = tmp_path / "src", tmp_path / "results"
    src.mkdir()
    write_sleeper_notebook(src / "sleeper.ipynb")
    (out / "notebooks").mkdir(parents=True)
    tags = ["a", "b"][:jobs]  # one notebook per kernel, all running when the signal comes
    previous = {}
    for t in tags:
        path = out / "notebooks" / f"sleep_{t}.ipynb"
        path.write_text(f'{{"previous": "complete notebook {t}"}}\n')
        previous[path.name] = path.read_bytes()
    tree = process_tree(RUN_HARNESS, src, ",".join(tags), out, jobs)
    tree.wait_until(lambda: all((out / f"started_{t}").exists() for t in tags), "every kernel runs its notebook",
                    root_alive=True)
    tree.root.send_signal(getattr(signal, sig))
    rc, stdout, err = tree.finish()
    word, status = {"SIGTERM": ("terminated", 143), "SIGINT": ("interrupted", 130)}[sig]
    assert rc == status, err
    assert {p.name: p.read_bytes() for p in (out / "notebooks").iterdir()} == previous  # and no temporary
    assert err.splitlines()[-1:] == [f"gyroblock: error: {word}"] and "Traceback" not in err, err
    # the pool's workers, the kernels and whatever they started: all gone
    tree.wait_until(lambda: not tree.processes(), "no process of the run is left")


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


def test_design_json_carries_its_block_and_simulate_block_runs_it(capsys, tmp_path):
    """design --json's "block" is the gb.Block of the design; simulate --block of that record is
    simulate THETA21 --theta3 of its angles, number for number."""
    rc, out, _ = run_cli(capsys, "design", "47", "--json")
    rec = json.loads(out)
    assert rc == 0 and gb.Block.from_dict(rec["block"]) == gb.design(47.0).block
    (tmp_path / "d.json").write_text(out)
    rc_b, out_b, _ = run_cli(capsys, "simulate", "--block", str(tmp_path / "d.json"), "--n-points", "201", "--json")
    rc_a, out_a, _ = run_cli(capsys, "simulate", "47", "--theta3", *map(repr, rec["theta3_deg"]), "--n-points", "201",
                             "--json")
    b, a = json.loads(out_b), json.loads(out_a)
    assert rc_b == rc_a == 0
    assert b.pop("block") == rec["block"] and [a.pop(k) for k in ("theta21_deg", "theta3_deg")]
    del a["wall_time_s"], b["wall_time_s"]
    assert b == a  # every metric, the angles, the eigenvalues and the verdict
    (tmp_path / "free.json").write_text(gb.Block.paper(47.0).to_json())  # gyro 3 free: the design of THETA21 47
    rc, out, _ = run_cli(capsys, "design", "--block", str(tmp_path / "free.json"), "--json")
    assert rc == 0 and json.loads(out)["J"] == pytest.approx(rec["J"], rel=1e-12)


@pytest.mark.parametrize("argv, words", [
    (["design", "--block", "d.json"], "every angle given: nothing to design"),
    (["design", "40", "--block", "free.json"], "expected no THETA21 and no --free"),
    (["simulate", "--block", "free.json"], "needs every angle of the block given"),
    (["simulate", "40", "--block", "d.json"], "expected no THETA21 and no --theta3"),
    (["simulate", "--block", "missing.json"], "--block: cannot read"),
    (["design", "--block", "bad.json"], "must be an object with schema"),
])
def test_a_bad_block_file_is_refused_by_name(capsys, tmp_path, monkeypatch, argv, words):
    monkeypatch.chdir(tmp_path)
    Path("d.json").write_text(json.dumps({"block": gb.Block.paper(40.0, (10.0, 20.0, 30.0)).to_dict()}))
    Path("free.json").write_text(gb.Block.paper(40.0).to_json())
    Path("bad.json").write_text('{"a": 1}')
    rc, _out, err = run_cli(capsys, *argv)
    assert rc != 0 and words in err and "Traceback" not in err


def test_design_text_and_free_sets(capsys):
    rc, out, _ = run_cli(capsys, "design", "40")
    assert rc == 0 and "J = " in out and "status: " in out and "no design" not in out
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
    from gyroblock.experiments import simulate_step
    from gyroblock.paper_method import closed_form_design as paper_route_design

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
                           "--designs", "printed_N3_140", "physical_220", "--no-progress", "--no-simulation")
    assert rc == 0, err
    assert sorted(p.name for p in out_dir.iterdir()) == sorted(
        f"{s}.{f}" for s in sc.TABLE_STEMS.values() for f in ("csv", "json"))
    orient = tio.read_csv_table(out_dir / "orientation_table.csv")
    assert list(orient.theta21_deg) == [0.0, 90.0, 180.0, 270.0]
    named = tio.read_json_table(out_dir / "named_designs.json")
    assert list(named.name) == ["printed_N3_140", "physical_220"]
    assert "orientation table: 4 rows" in out and str(out_dir) in out


def test_tables_interrupted_by_a_serialization_error_leaves_no_file(capsys, tmp_path, monkeypatch):
    from gyroblock.reports import writers  # where render_table looks up to_json_text (table_io re-exports it)

    def broken(*args, **kwargs):
        raise ValueError("cannot serialize this table")

    monkeypatch.setattr(writers, "to_json_text", broken)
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


# --------------------------------------------------------------------------------------------
# Ctrl-C: every interrupt stops the run (exit 130), leaves the old output and no temporary file,
# and no completed run's result depends on an interrupt

INTERRUPT_HARNESS = r'''
import contextlib, io, json, os, random, signal, sys, threading, time
from pathlib import Path
import pandas as pd
from gyroblock.cli import main

work, hits_wanted, seed = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
rng = random.Random(seed)
ARGV = {
    "sweep": lambda out: ["sweep", "--start", "30", "--stop", "50", "--step", "10", "--out", str(out), "--no-progress"],
    "tables": lambda out: ["tables", "--out", str(out), "--step", "120", "--only", "orientation", "--formats", "csv",
                           "--no-progress"],
}
CSV = {"sweep": "a.csv", "tables": "orientation_table.csv"}


def run(argv, clock):
    with contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main(argv)
        except KeyboardInterrupt:  # main let the interrupt escape: a defect, recorded as "during"
            clock["escaped"] = clock["end"] = time.perf_counter()
            raise
        clock["end"] = time.perf_counter()  # main has returned
        return rc


def rows(path):
    df = pd.read_csv(path)
    return df[[c for c in df.columns if "time" not in c]].to_json()  # wall times differ between runs


ref = {}
for kind in ARGV:
    folder = work / f"ref_{kind}"
    folder.mkdir()
    target = folder / "a.csv" if kind == "sweep" else folder / "t"
    assert run(ARGV[kind](target), {}) == 0  # warm: caches and compiled code loaded
    took = []
    for _ in range(3):  # the fastest of three: a trial on a less loaded machine is not quicker
        t0 = time.perf_counter()
        assert run(ARGV[kind](target), {}) == 0
        took.append(time.perf_counter() - t0)
    csv = target if kind == "sweep" else target / CSV[kind]
    ref[kind] = (min(took), rows(csv))

# trials until `hits_wanted` signals of each kind have landed inside a run (at most 12 per kind):
# a signal that lands after the run is a valid trial too, but it does not exercise the race
out, i = [], 0
while i < 24 and any(sum(t["during"] for t in out if t["kind"] == k) < hits_wanted for k in ARGV):
    kind = ("sweep", "tables")[i % 2]
    i += 1
    folder = work / f"trial{i}"
    folder.mkdir()
    target = folder / "a.csv" if kind == "sweep" else folder / "t"
    csv = target if kind == "sweep" else target / CSV[kind]
    csv.parent.mkdir(exist_ok=True)
    csv.write_text("old\n")
    clock, rc = {}, None
    delay = rng.uniform(0.005, 0.7 * ref[kind][0])
    timer = threading.Timer(delay, lambda: (clock.__setitem__("fired", time.perf_counter()),
                                            os.kill(os.getpid(), signal.SIGINT)))
    try:
        timer.start()
        rc = run(ARGV[kind](target), clock)
        timer.join()
        time.sleep(0.05)  # a signal sent just after main returned is delivered here
    except KeyboardInterrupt:
        pass  # the signal came after main had returned
    # inside the run: fired before main returned (a signal handled after main had returned, even
    # before "end" was recorded, raised KeyboardInterrupt in this harness instead)
    during = "fired" in clock and "end" in clock and clock["fired"] < clock["end"]
    files = sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))
    rec = {"kind": kind, "delay": delay, "rc": rc, "during": during, "files": files,
           "old_kept": csv.read_text() == "old\n", "escaped": "escaped" in clock}
    # a complete output is the uninterrupted run's, whether or not the signal came in time
    rec["same_as_uninterrupted"] = not rec["old_kept"] and rows(csv) == ref[kind][1]
    out.append(rec)
print(json.dumps(out), flush=True)

# the console-script path: an external SIGINT to this process, exit status from sys.exit(main())
final = work / "final"
final.mkdir()
(final / "a.csv").write_text("old\n")
print("FINAL", file=sys.stderr, flush=True)
sys.exit(main(["sweep", "--start", "20", "--stop", "160", "--step", "2", "--out", str(final / "a.csv"),
               "--no-progress"]))
'''


#: signal -> (exit status, message) of a command it stops
STOPPED = {"SIGINT": (130, "gyroblock: error: interrupted\n"), "SIGTERM": (143, "gyroblock: error: terminated\n")}


@pytest.mark.parametrize("sig", sorted(STOPPED))
def test_an_error_caused_by_an_interrupt_is_the_interrupt(capsys, monkeypatch, sig):
    # numpy reading a CasADi matrix turns a KeyboardInterrupt raised inside it into SystemError
    # (measured, CasADi 3.8): the command was interrupted, not broken
    import gyroblock.cli as cli

    stop = KeyboardInterrupt if sig == "SIGINT" else gb.errors.Terminated

    def mangled(args):
        try:
            raise stop
        except stop as ki:
            raise SystemError("<function DM.__array__> returned a result with an exception set") from ki

    monkeypatch.setitem(cli.COMMANDS, "design", dataclasses.replace(cli.COMMANDS["design"], run=mangled))
    rc, out, err = run_cli(capsys, "design", "40")
    assert (rc, err) == STOPPED[sig]
    assert cli.COMMANDS["run"].defer_interrupts is False and cli.COMMANDS["sweep"].defer_interrupts


def test_a_ctrl_c_during_a_command_is_delivered_at_a_checkpoint(capsys, monkeypatch, tmp_path):
    # the command goes on to its next checkpoint (here: before its file is committed) and stops
    from gyroblock.cli import design_commands

    target = tmp_path / "a.csv"
    target.write_text("old\n")
    real = design_commands.sweep  # what `sweep` calls

    def sweep_then_ctrl_c(*args, **kwargs):
        df = real(*args, **kwargs)
        os.kill(os.getpid(), signal.SIGINT)  # recorded by the command's deferral, not raised here
        return df

    monkeypatch.setattr(design_commands, "sweep", sweep_then_ctrl_c)
    rc, out, err = run_cli(capsys, "sweep", "--start", "40", "--stop", "41", "--out", str(target), "--no-progress")
    assert (rc, err) == STOPPED["SIGINT"] and out == ""
    assert target.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["a.csv"]


SWEEP_THEN_SIGTERM = r'''
import os, signal, sys
import gyroblock.cli as cli
from gyroblock.cli import design_commands

real = design_commands.sweep  # what `sweep` calls


def sweep_then_sigterm(*args, **kwargs):
    df = real(*args, **kwargs)
    os.kill(os.getpid(), signal.SIGTERM)  # recorded by the command's deferral, not raised here
    return df


design_commands.sweep = sweep_then_sigterm
sys.exit(cli.main(["sweep", "--start", "40", "--stop", "41", "--out", sys.argv[1], "--no-progress"]))
'''


def test_sigterm_during_a_command_stops_it_as_ctrl_c_does(tmp_path):
    # before: the default action killed the process on the spot (exit -15, no message); now the
    # signal is held back to the next checkpoint (before the file is committed), the old file
    # is kept, and the console script exits 143 with one line (in a subprocess: SIGTERM's default
    # action would stop this test run if it came back)
    target = tmp_path / "a.csv"
    target.write_text("old\n")
    p = subprocess.run([sys.executable, "-c", SWEEP_THEN_SIGTERM, str(target)], capture_output=True, text=True,
                       timeout=120)
    assert (p.returncode, p.stderr) == STOPPED["SIGTERM"] and p.stdout == ""
    assert target.read_text() == "old\n" and sorted(q.name for q in tmp_path.iterdir()) == ["a.csv"]


def test_ctrl_c_stops_sweep_and_tables_every_time(tmp_path):
    import signal
    import time

    p = subprocess.Popen([sys.executable, "-c", INTERRUPT_HARNESS, str(tmp_path), "3", "12345"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        first = p.stdout.readline()
        if not first:  # the harness died before reporting: show why
            p.wait(timeout=60)
            raise AssertionError(f"interrupt harness failed (exit {p.returncode}): {p.stderr.read()[-3000:]}")
        trials = json.loads(first)
        err_lines = []
        for line in p.stderr:
            err_lines.append(line)
            if line.strip() == "FINAL":
                break
        time.sleep(0.2)  # inside the 70-point sweep (about 1.5 s), past its start-up
        p.send_signal(signal.SIGINT)
        rest_out, rest_err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    err = "".join(err_lines) + rest_err
    hit = [t for t in trials if t["during"]]
    # three signals of each kind landed inside a run: the race is exercised for both commands
    for kind in ("sweep", "tables"):
        assert sum(t["kind"] == kind for t in hit) >= 3, trials
    for t in trials:
        want = ["a.csv"] if t["kind"] == "sweep" else ["t", "t/orientation_table.csv"]
        assert t["files"] == want, t  # no temporary or partial file left
        if t["during"]:
            assert t["rc"] == 130 and not t["escaped"], t  # stopped, every time, with its exit status
            # the old file kept; or, if the signal came while the finished output was being
            # committed (the renames run with SIGINT held back), the complete new one
            assert t["old_kept"] or t["same_as_uninterrupted"], t
        else:  # finished before the signal: the same rows as an uninterrupted run
            assert t["rc"] in (0, None) and t["same_as_uninterrupted"], t
    # nearly every signal that landed inside a run found it before its commit
    assert sum(t["old_kept"] for t in hit) >= len(hit) - 1, trials
    assert "KeyboardInterrupt" not in err  # CasADi never saw (and swallowed) the interrupt
    assert err.count("gyroblock: error: interrupted") == len(hit) + 1
    assert p.returncode == 130
    assert (tmp_path / "final" / "a.csv").read_text() == "old\n"
    assert sorted(q.name for q in (tmp_path / "final").iterdir()) == ["a.csv"]


# --------------------------------------------------------------------------------------------
# failed designs: the JSON is printed (success false, nulls), the text says what is missing


def test_a_failed_design_prints_its_json(capsys):
    rc, out, err = run_cli(capsys, "design", "47", "--free", "gyro2+gyro3", "--min-singular-value", "0.99", "--json")
    assert rc == 1
    d = json.loads(out)
    from gyroblock.cli import DESIGN_FIELDS

    assert list(d) == list(DESIGN_FIELDS)
    assert d["success"] is False and d["status"] and d["J"] is None
    assert d["N3"] is None or all(v is None for row in d["N3"] for v in row)  # NaN in the API: null
    assert d["free"] == "gyro2+gyro3" and d["min_singular_value"] == 0.99
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("gyroblock: error: no verified design at theta21 = 47")


def test_design_record_takes_results_that_raise_for_missing_values():
    # a failed result may answer its attributes with NaN or raise a clear error: the record has
    # null either way
    from gyroblock.cli import design_record

    class Failed:
        success, status, free, weights, theta21_deg = False, "no design: infeasible", "theta3", (1.0, 1.0, 1.0), 47.0

        def __getattr__(self, name):
            raise gb.InvalidParameterError(f"no design: {self.status}")

    rec = design_record(Failed())
    assert rec["success"] is False and rec["theta21_deg"] == 47.0 and rec["N3"] is None and rec["J"] is None
    json.dumps(rec, allow_nan=False)


def test_design_text_shows_N3(capsys):
    rc, out, _ = run_cli(capsys, "design", "40")
    assert rc == 0
    ref = gb.design(40.0)
    lines = out.splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("N^3 (rows: output, input, spin axis"))
    printed = np.array([[float(v) for v in lines[k + 1 + r].split()] for r in range(3)])
    np.testing.assert_allclose(printed, ref.N3, atol=5e-7)  # printed with 6 decimals
    assert gb.is_proper_rotation(printed, tol=1e-5)
