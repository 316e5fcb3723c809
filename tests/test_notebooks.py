"""Tests of the notebooks and their runner (gyroblock.notebooks).

Every registered notebook whose file exists is executed with its ``small`` parameters; the records
of notebooks 01, 03, 04 and 05 are checked in tests/test_notebook_records.py.
"""

import json
import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
import pytest

import gyroblock as gb
from gyroblock import notebooks as nbs
from gyroblock import paper_method as pm
from tests.conftest import assert_executed_without_errors, assert_figure_file, write_sleeper_notebook

REPO = Path(__file__).resolve().parent.parent
NB_DIR = REPO / "notebooks"
NB01 = "01_model_and_paper_route"


def _code_cells(nb):
    return [c for c in nb.cells if c.cell_type == "code"]


def _check_clean(nb, label):
    for i, c in enumerate(_code_cells(nb)):
        assert c.get("outputs", []) == [], f"{label}: code cell {i} has outputs"
        assert c.get("execution_count") is None, f"{label}: code cell {i} has an execution count"
    tagged = [c for c in nb.cells if "parameters" in c.get("metadata", {}).get("tags", [])]
    assert len(tagged) == 1, f"{label}: expected exactly one cell tagged 'parameters', found {len(tagged)}"
    assert tagged[0].cell_type == "code"
    assert nb.metadata.get("kernelspec", {}).get("language") == "python", f"{label}: kernelspec language is not python"


ALL_FILES = sorted(NB_DIR.glob("*.ipynb"))


@pytest.mark.parametrize("path", ALL_FILES, ids=[p.name for p in ALL_FILES])
def test_notebook_files_are_clean_and_parametrized(path):
    """Committed without outputs or execution counts, with one 'parameters' cell."""
    _check_clean(nbformat.read(path, as_version=4), str(path.name))
    raw = json.loads(path.read_text())  # nbformat 4.5: every cell has a unique id (nbformat's reader adds
    ids = [c.get("id") for c in raw["cells"]]  # missing ones in memory only, with a warning)
    assert all(ids) and len(set(ids)) == len(ids), f"{path.name}: cells without an id or with the same id"
    rel = path.relative_to(REPO).as_posix()
    shown = subprocess.run(["git", "-C", str(REPO), "show", f"HEAD:{rel}"], check=False, capture_output=True, text=True)
    if shown.returncode == 0:  # tracked: the committed version must be clean too
        _check_clean(nbformat.reads(shown.stdout, as_version=4), f"HEAD:{rel}")


# --------------------------------------------------------------------------------------------
# registry


def test_registry_entries_are_consistent():
    files = [s.file for s in nbs.NOTEBOOKS.values()]
    assert len(files) == len(set(files))
    available = nbs.available_notebooks()
    missing = nbs.missing_notebooks()
    assert NB01 in available
    assert set(available) | set(missing) == set(nbs.NOTEBOOKS) and not set(available) & set(missing)
    for name, spec in available.items():
        defined = set(nbs.notebook_parameters(name))
        for size in nbs.SIZES:
            assert set(spec.parameters(size)) <= defined, f"{name}: {size} parameters not in its parameters cell"


def test_missing_entries_are_skipped(monkeypatch):
    monkeypatch.setitem(nbs.NOTEBOOKS, "99_not_written", nbs.NotebookSpec(file="99_not_written.ipynb"))
    assert "99_not_written" not in nbs.available_notebooks()
    assert nbs.missing_notebooks()["99_not_written"] == NB_DIR / "99_not_written.ipynb"
    with pytest.raises(nbs.NotebookError, match="99_not_written.*does not exist"):
        nbs.run_notebook("99_not_written", "unused")


def test_unregistered_notebooks(monkeypatch):
    assert all(p.name not in {s.file for s in nbs.NOTEBOOKS.values()} for p in nbs.unregistered_notebooks())
    monkeypatch.delitem(nbs.NOTEBOOKS, NB01)
    assert NB_DIR / nbs.NotebookSpec(file=f"{NB01}.ipynb").file in nbs.unregistered_notebooks()


def test_spec_validation_and_copies():
    with pytest.raises(gb.InvalidParameterError, match="file"):
        nbs.NotebookSpec(file="sub/x.ipynb")
    with pytest.raises(gb.InvalidParameterError, match="file"):
        nbs.NotebookSpec(file="x.py")
    spec = nbs.NOTEBOOKS[NB01]
    p = spec.parameters("small")
    p["theta21_deg"] = -1.0
    assert spec.parameters("small")["theta21_deg"] == 140.0
    with pytest.raises(gb.InvalidParameterError, match="size"):
        spec.parameters("tiny")


def test_run_notebook_rejects_bad_arguments(tmp_path):
    with pytest.raises(gb.InvalidParameterError, match="name"):
        nbs.run_notebook("01", tmp_path)
    with pytest.raises(nbs.NotebookError, match=r"\['theta_21'\].*not defined"):
        nbs.run_notebook(NB01, tmp_path, parameters={"theta_21": 100.0})
    with pytest.raises(gb.InvalidParameterError, match="size"):
        nbs.run_notebook(NB01, tmp_path, size="medium")


def full_disk(monkeypatch, folder):
    """Writing into ``folder`` fails as on a full disk: a file opened there for writing (by path,
    or by descriptor as ``os.fdopen`` does) takes half of the first text written to it, then
    raises ``OSError(ENOSPC)``."""
    import builtins
    import errno
    import io
    import os

    real_open = io.open
    folder = Path(folder).resolve()

    def inside(file):
        if isinstance(file, int):
            st = os.fstat(file)
            return any(os.path.samestat(st, os.stat(p)) for p in folder.iterdir())
        try:
            return Path(os.fspath(file)).resolve().parent == folder
        except TypeError:
            return False

    class Full:
        def __init__(self, fh):
            self.fh = fh

        def write(self, text):
            self.fh.write(text[: len(text) // 2])
            self.fh.flush()
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        def __getattr__(self, name):
            return getattr(self.fh, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

    def fake_open(file, mode="r", *args, **kwargs):
        writing = any(c in mode for c in "wax+") and inside(file)
        fh = real_open(file, mode, *args, **kwargs)
        return Full(fh) if writing else fh

    monkeypatch.setattr(builtins, "open", fake_open)
    monkeypatch.setattr(io, "open", fake_open)


def test_a_full_disk_leaves_the_previous_notebook_and_says_so(tmp_path, monkeypatch):
    # before: papermill wrote the executed notebook in place, so a full disk left a truncated,
    # invalid notebook over the previous one, and a raw OSError; now the notebook is written
    # atomically: the previous file is kept, no temporary is left, and the error is the package's
    import errno
    import os

    src, out = tmp_path / "src", tmp_path / "out"
    src.mkdir()
    write_sleeper_notebook(src / "sleeper.ipynb")
    monkeypatch.setattr(nbs, "notebooks_dir", lambda: src)
    monkeypatch.setitem(nbs.NOTEBOOKS, "sleep_a", nbs.NotebookSpec(file="sleeper.ipynb", small={"seconds": 0.0}))
    target = out / "notebooks" / "sleep_a.ipynb"
    target.parent.mkdir(parents=True)
    target.write_text('{"previous": "complete notebook"}\n')
    before = target.read_bytes()
    full_disk(monkeypatch, target.parent)
    with pytest.raises(nbs.NotebookError) as info:
        nbs.run_notebook("sleep_a", out, size="small", progress=False)
    msg = str(info.value)
    assert isinstance(info.value, gb.GyroblockError) and "\n" not in msg
    assert "'sleep_a'" in msg and str(target) in msg and os.strerror(errno.ENOSPC) in msg, msg
    assert (out / "started_a").is_file()  # the notebook did run: only its write failed
    assert target.read_bytes() == before and [p.name for p in target.parent.iterdir()] == [target.name]


# --------------------------------------------------------------------------------------------
# helpers


def test_band_scan_matches_paper_route():
    grid = [0.0, 140.0, 180.0, 230.0]
    df = pm.band_scan(grid, "paper-printed")
    assert list(df.theta21_deg) == grid
    assert list(df.controllable) == [False, True, False, True]
    assert list(df.realizable) == [False, True, False, False]
    r = gb.paper_route(140.0, "paper-printed")
    row = df.iloc[1]
    assert row.J_lqr == r.J_lqr and row.n_admissible == len(r.admissible_branches) == 4
    assert row.max_re_eig == pytest.approx(np.max(r.eigenvalues.real), abs=0)
    assert np.isnan(df.J_lqr[0]) and np.isnan(df.J_lqr[2])
    with pytest.raises(gb.InvalidParameterError, match="convention"):
        pm.band_scan(grid, "printed")
    with pytest.raises(gb.InvalidParameterError, match="theta21_deg"):
        pm.band_scan([140.0, np.nan])


def _scan(th, ok, ctrl=None):
    import pandas as pd

    ctrl = [True] * len(th) if ctrl is None else ctrl
    return pd.DataFrame({"theta21_deg": th, "realizable": ok, "controllable": ctrl})


def test_realizable_intervals():
    th = list(range(0, 360, 30))  # 0, 30, ..., 330: covers the circle
    ok = [False, True, False, False, True, True, False, False, False, False, True, True]
    ctrl = [False] + [True] * 5 + [False] + [True] * 5
    # 0 deg is not controllable but lies inside the run 300..30: joined across 0
    assert pm.realizable_intervals(_scan(th, ok, ctrl)) == [(300.0, 30.0), (120.0, 150.0)]
    # a grid that does not cover the circle is not joined
    half = _scan([0.0, 10.0, 20.0, 30.0], [True, False, False, True])
    assert pm.realizable_intervals(half) == [(0.0, 0.0), (30.0, 30.0)]
    # non-controllable points are never reported as edges; a run of them alone is no band
    assert pm.realizable_intervals(_scan([170.0, 180.0, 190.0], [True, False, True], [True, False, True])) == [(170.0, 190.0)]
    assert pm.realizable_intervals(_scan([180.0], [False], [False])) == []


def test_branch_table():
    r = gb.paper_route(140.0, "paper-printed")
    t = pm.branch_table(r)
    assert len(t) == len(r.branches)
    assert int(t.admissible.sum()) == len(r.admissible_branches)
    adm = t[t.admissible]
    got = adm[["theta3_1", "theta3_2", "theta3_3"]].to_numpy()
    want = np.array([b.theta3_deg for b in r.admissible_branches])
    np.testing.assert_array_equal(got, want)
    assert (t.reason[~t.proper] != "").all() and (t.reason[t.admissible] == "").all()


# --------------------------------------------------------------------------------------------
# executing the notebooks


AVAILABLE = list(nbs.available_notebooks())


@pytest.mark.notebook
@pytest.mark.parametrize("name", AVAILABLE)
def test_registered_notebook_runs_with_small_parameters(name, executed):
    path, out = executed(name)
    assert path == out / "notebooks" / f"{name}.ipynb"
    assert_executed_without_errors(path)


@pytest.mark.notebook("01_failing")
def test_a_failing_cell_is_reported_with_notebook_and_cell(notebook_run):
    # theta21 = 180 deg: the reduced system is not controllable, paper_route raises in a cell
    exc, out = notebook_run("01_failing")
    assert isinstance(exc, nbs.NotebookError)
    msg = str(exc)
    assert NB01 in msg and "failed in cell" in msg and "UncontrollableError" in msg
    assert "\n" not in msg
    assert (out / "notebooks" / f"{NB01}.ipynb").is_file()  # partial output kept


# --------------------------------------------------------------------------------------------
# notebooks 04 (export tables) and 05 (reproduction audit)

NB04 = "04_tables"
NB05 = "05_reproduction_audit"


def test_registry_has_the_documented_parameter_sets():
    assert nbs.NOTEBOOKS["02_direct_design"].full == {
        "theta21_start": 0.0, "theta21_stop": 360.0, "theta21_step": 1.0, "free": "theta3",
        "weights": [1.0, 1.0, 1.0], "min_singular_value": 0.3}
    assert nbs.NOTEBOOKS["06_robustness"].full == {"runs": 100, "rate_hz": 2000.0, "seed": 0}
    # the small sets only shrink the work: they never switch the notebooks' conventions or weights
    for name, spec in nbs.NOTEBOOKS.items():
        for key in ("convention", "weights", "free"):
            if key in spec.small and key in spec.full:
                assert spec.small[key] == spec.full[key], (name, key)
    from gyroblock.reports.tables import NAMED_DESIGNS

    for size in nbs.SIZES:
        d = nbs.NOTEBOOKS[NB04].parameters(size).get("designs", "all")
        assert d == "all" or set(d) <= set(NAMED_DESIGNS)
    for name in nbs.available_notebooks():  # every notebook takes out_dir and interactive
        assert {"out_dir", "interactive"} <= set(nbs.notebook_parameters(name)), name


# --------------------------------------------------------------------------------------------
# values recorded by notebooks 02, 03 and 06 (each notebook is executed once, by `executed`)


@pytest.mark.notebook("02_direct_design")
def test_notebook_02_records_the_design(executed):
    _, out = executed("02_direct_design")
    s = json.loads((out / "02_summary.json").read_text())
    assert s["points"] == 12 and s["succeeded"] >= 9  # 0, 180 (rank W < 3) and ~150 may fail
    assert s["realizable"] >= 2 and s["max_gap_in_band"] < 1e-8
    assert s["min_J_minus_Jlqr"] >= -1e-9
    assert s["joint"]["success"] and s["joint"]["J"] <= s["best_sweep_J"] + 1e-9
    assert s["free6"]["success"] and min(s["free6"]["sigma_min_output"], s["free6"]["sigma_min_input"]) >= 0.3 - 1e-6
    for f in ("02_J_landscape", "02_theta3", "02_conditioning"):
        assert_figure_file(out / "figures" / f"{f}.png")
    assert (out / "tables" / "02_sweep.csv").exists()


@pytest.mark.notebook("06_robustness")
def test_notebook_06_records_the_monte_carlo(executed):
    _, out = executed("06_robustness")
    summary = json.loads((out / "06_summary.json").read_text())
    assert summary["runs"] == nbs.NOTEBOOKS["06_robustness"].parameters("small")["runs"]
    assert summary["zero_spread_max_rel_diff"] < 5e-3
    assert (out / "tables" / "06_recommendation.csv").is_file()
    for f in ("06_distributions", "06_pareto"):
        assert (out / "figures" / f"{f}.png").is_file()


def test_papermill_is_imported_without_the_rfc3987_parser():
    """A fresh process: papermill and nbformat work, jsonschema's 2.2 s IRI parser was not built, and no
    entry is left in sys.modules that would keep a later ``import rfc3987_syntax`` from working."""
    code = (
        "import sys\n"
        "from gyroblock import notebooks as nbs\n"
        "pm = nbs.import_papermill()\n"
        "import nbformat\n"
        "nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell('1')])\n"
        "nbformat.validate(nb)\n"
        "assert 'rfc3987_syntax' not in sys.modules and pm is nbs.import_papermill()\n"  # no blocking entry left:
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
