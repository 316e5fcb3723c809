"""Tests of gyroblock.reports.table_io: writers, round trips, readers that refuse damaged files, atomic writes.

The tables here are small synthetic ones with documented columns (no computation): the formats,
not the numbers, are under test. LaTeX is compiled when pdflatex is installed.
"""

from __future__ import annotations

import json
import math
import os
import signal
import shutil
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

import gyroblock as gb
from gyroblock.reports import schema as sc
from gyroblock.reports import table_io as tio
from tests.conftest import compile_latex

DATE = "2026-01-02T03:04:05Z"


@pytest.fixture
def table():
    """A small table with every column type: float, bool, int, text, complex list; NaN and None in places."""
    df = pd.DataFrame({
        "theta21_deg": [0.0, 10.0, 20.0],
        "branch": [0, 0, 1],
        "J": [math.nan, 12.5, 1.0 / 3.0],
        "eigenvalues": [None, (complex(-1, 2), complex(-1, -2), complex(-3, 0)), (complex(-0.5, 0),) * 3],
        "success": [False, True, True],
        "status": ["rank W < 3", "Solve_Succeeded", "Solve_Succeeded"],
    })
    df["eigenvalues"] = df["eigenvalues"].astype(object)
    df["status"] = df["status"].astype(object)
    return df


def _listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# --------------------------------------------------------------------------------------------
# round trips and formats


def test_csv_and_json_round_trip(tmp_path, table):
    files = tio.write_table(table, tmp_path, "t", date=DATE)
    assert set(files) == set(tio.FORMATS) and all(p.is_file() for p in files.values())
    for fmt in ("json", "csv"):
        back = tio.read_table(files[fmt])
        pd.testing.assert_frame_equal(back, table)  # same numbers, NaN in the same places, complex eigenvalues
    assert not list(tmp_path.glob(".*"))  # no temporary files left


def test_json_is_strict_and_has_the_metadata(table):
    meta = tio.table_metadata(table, "orientation", parameters={"step": 10.0}, date=DATE)
    data = json.loads(tio.to_json_text(table, meta), parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    m = data["metadata"]
    assert m["date"] == DATE and m["n_rows"] == 3 and m["schema_version"] == tio.JSON_SCHEMA_VERSION
    assert set(m["versions"]) == {"gyroblock", "python", "numpy", "scipy", "casadi", "pandas"}
    assert {c: v["type"] for c, v in m["columns"].items()} == {
        "theta21_deg": "float", "branch": "int", "J": "float", "eigenvalues": "complex_list", "success": "bool",
        "status": "str"}
    assert m["columns"]["J"]["description"] == sc.COLUMNS["J"]
    rows = data["rows"]
    assert rows[0]["J"] is None and rows[0]["eigenvalues"] is None  # NaN -> null
    assert rows[1]["eigenvalues"] == [[-1.0, 2.0], [-1.0, -2.0], [-3.0, 0.0]]


def test_date_defaults_to_now_utc(table):
    import re

    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", tio.table_metadata(table)["date"])


@given(st.lists(st.complex_numbers(allow_nan=True, allow_infinity=True), min_size=1, max_size=4))
def test_complex_list_text_round_trip(values):
    back = tio.parse_complex_list(tio.format_complex_list(values))
    for a, b in zip(values, back):
        for x, y in ((a.real, b.real), (a.imag, b.imag)):
            assert (math.isnan(x) and math.isnan(y)) or x == y


def test_complex_list_edge_cases():
    assert tio.format_complex_list(None) == "" and tio.parse_complex_list("") is None
    assert tio.parse_complex_list(float("nan")) is None
    with pytest.raises(gb.InvalidParameterError, match="eigenvalues"):
        tio.parse_complex_list("1+2j;abc")


def test_cells_are_formatted_for_a_report():
    assert tio.format_cell("theta21_deg", 40.0, integer=True) == "40"
    assert tio.format_cell("theta21_deg", 40.25) == "40.250"
    assert tio.format_cell("n3_12", -0.61354) == "-0.6135"
    assert tio.format_cell("settling_time_s", 0.00678) == "6.78"
    assert tio.format_cell("overshoot_mean_pct", 26.5888) == "26.6"
    assert tio.format_cell("J", float("nan")) == "" and tio.format_cell("success", True) == "yes"


# --------------------------------------------------------------------------------------------
# excerpts: LaTeX and Markdown


@pytest.fixture
def wide():
    """36 rows every 5 deg, the orientation excerpt's columns, two distinct statuses."""
    th = np.arange(0.0, 180.0, 5.0)
    rng = np.random.default_rng(0)
    df = pd.DataFrame({"theta21_deg": th})
    for c in sc.EXCERPTS["orientation"].columns:
        if c not in df:
            df[c] = rng.uniform(-1, 1, th.size) if c.startswith("n3_") else rng.uniform(0, 400, th.size)
    # every other row at the widest formats: J in e-notation, sigma_min ~ 1e-7 (near 180 deg), huge overshoot
    wide_values = {"J": 1.2345e7, "closed_form_gap": 1234.5, "max_real_eig": -1.5e-6, "sigma_min_output": 7e-7,
                   "sigma_min_input": 2e-3, "overshoot_mean_pct": 1234.5, "overshoot_worst_pct": 12345.0,
                   "overshoot_rms_pct": 1234.5, "theta3_1_deg": 359.999, "theta3_2_deg": -89.999}
    for c, v in wide_values.items():
        df.loc[::2, c] = v
    df["branch"] = (th > 90).astype("int64") + 10
    df["status"] = np.where(th > 100, "Solve_Succeeded", "no stable orientation found (searched 1296 starts)")
    df["sim_status"] = "ok"
    return df


def test_orientation_excerpt_every_10_deg_with_numbered_notes(wide):
    parts, notes = tio.excerpt_frames(wide, sc.EXCERPTS["orientation"])
    assert len(parts) == len(sc.EXCERPTS["orientation"].parts)
    for _title, frame in parts:
        assert list(frame["theta21_deg"]) == [f"{int(v)}" for v in np.arange(0, 180, 10)]  # integers on an integer grid
    assert notes == ["no stable orientation found (searched 1296 starts)", "Solve_Succeeded"]  # each text once
    assert set(parts[-1][1]["note"]) == {"1", "2"}
    md = tio.to_markdown_text(wide, sc.EXCERPTS["orientation"], caption="cap")
    assert md.count("| θ²₁ (deg) |") == len(parts)
    assert "1. no stable orientation found" in md and "2. Solve_Succeeded" in md
    assert md.count("Solve_Succeeded") == 1  # once, as a note
    for line in (x for x in md.splitlines() if x.startswith("|")):
        assert line.endswith("|")


def test_latex_is_booktabs_escaped_and_ascii(wide):
    tex = tio.to_latex_text(wide, sc.EXCERPTS["orientation"], caption="orientation_table 100%")
    n = len(sc.EXCERPTS["orientation"].parts)
    for rule in (r"\toprule", r"\midrule", r"\bottomrule"):
        assert tex.count(rule) == n
    assert r"orientation\_table 100\%" in tex and "\\begin{enumerate}" in tex
    assert tex.isascii()
    long = tio.to_latex_text(pd.concat([wide] * 2, ignore_index=True), ["theta21_deg", "J", "status"])
    assert r"\begin{longtable}" in long and r"\endhead" in long and "p{5cm}" in long


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="pdflatex is not installed")
def test_latex_compiles_and_fits_a_page(tmp_path, wide):
    """With a Debian LaTeX (texlive-latex-base + texlive-latex-recommended): no error, no overfull box."""
    (tmp_path / "t.tex").write_text(tio.to_latex_text(wide, sc.EXCERPTS["orientation"], caption="orientation"))
    (tmp_path / "l.tex").write_text(tio.to_latex_text(pd.concat([wide] * 2, ignore_index=True),
                                                      ["theta21_deg", "J", "status"], caption="long"))
    status, log = compile_latex(tmp_path, "\\input{t.tex}\n\\clearpage\n\\input{l.tex}")
    assert status == 0, log[-2000:]
    assert "Overfull \\hbox" not in log and "Overfull \\vbox" not in log


# --------------------------------------------------------------------------------------------
# readers refuse damaged files


def _written(tmp_path, table, fmt):
    return tio.write_table(table, tmp_path, "t", ("csv", "json"), date=DATE)[fmt]


def test_truncated_csv_is_refused(tmp_path, table):
    p = _written(tmp_path, table, "csv")
    text = p.read_text()
    p.write_text(text[: len(text) - 20])  # cut inside the last record
    with pytest.raises(tio.TableFormatError, match="truncated") as info:
        tio.read_csv_table(p)
    assert str(p) in str(info.value)
    p.write_text(text[: text.rindex("\n", 0, len(text) - 1) + 1])  # a whole record removed
    with pytest.raises(tio.TableFormatError, match="has 2 rows, the metadata of t.json says 3"):
        tio.read_csv_table(p)


def test_csv_cells_of_the_wrong_type_are_refused(tmp_path, table):
    p = _written(tmp_path, table, "csv")
    lines = p.read_text().splitlines()
    header = lines[0].split(",")
    for col, bad in (("success", "1"), ("J", "True"), ("branch", "1.5")):
        cells = lines[2].split(",")
        cells[header.index(col)] = bad
        p.write_text("\n".join([lines[0], lines[1], ",".join(cells), *lines[3:]]) + "\n")
        with pytest.raises(tio.TableFormatError) as info:
            tio.read_csv_table(p)
        assert info.value.row == 1 and info.value.column == col and str(p) in str(info.value)


def test_csv_missing_a_column_of_its_table_is_refused(tmp_path, table):
    p = _written(tmp_path, table, "csv")
    table.drop(columns="J").to_csv(p, index=False, lineterminator="\n")
    with pytest.raises(tio.TableFormatError, match="lacks the columns") as info:
        tio.read_csv_table(p)
    assert info.value.column == "J"


def test_csv_without_companion_json_uses_the_schema(tmp_path, table):
    p = tio.write_table(table, tmp_path, "alone", ("csv",))["csv"]
    pd.testing.assert_frame_equal(tio.read_csv_table(p), table)
    p.write_text(p.read_text().replace("True", "yes", 1))
    with pytest.raises(tio.TableFormatError, match="True or False"):
        tio.read_csv_table(p)


@pytest.mark.parametrize("edit, match, column", [
    (lambda d: d["rows"][1].update(success=1), "true or false", "success"),
    (lambda d: d["rows"][1].update(success="true"), "true or false", "success"),
    (lambda d: d["rows"][1].update(success=None), "true or false", "success"),
    (lambda d: d["rows"][1].update(J=True), "a number or null", "J"),
    (lambda d: d["rows"][1].update(branch=0.5), "an integer", "branch"),
    (lambda d: d["rows"][1].update(status=3), "text or null", "status"),
    (lambda d: d["rows"][1].update(eigenvalues=[1, 2]), "pairs", "eigenvalues"),
    (lambda d: d["rows"][1].pop("J"), "missing", "J"),
    (lambda d: d["rows"][1].update(extra=1.0), "not in the metadata", "extra"),
])
def test_json_cells_of_the_wrong_type_or_missing_are_refused(tmp_path, table, edit, match, column):
    p = _written(tmp_path, table, "json")
    data = json.loads(p.read_text())
    edit(data)
    p.write_text(json.dumps(data))
    with pytest.raises(tio.TableFormatError, match=match) as info:
        tio.read_json_table(p)
    assert info.value.row == 1 and info.value.column == column and str(p) in str(info.value)


def test_json_table_damaged_as_a_whole_is_refused(tmp_path, table):
    p = _written(tmp_path, table, "json")
    text = p.read_text()
    data = json.loads(text)
    p.write_text(text[: len(text) // 2])
    with pytest.raises(tio.TableFormatError, match=r"not valid JSON \(line \d+") as info:
        tio.read_json_table(p)
    assert str(p) in str(info.value)
    p.write_bytes(text.encode()[:40] + b"\xff\xfe" + text.encode()[40:])
    with pytest.raises(tio.TableFormatError, match="not UTF-8"):
        tio.read_json_table(p)
    data["rows"].pop()
    p.write_text(json.dumps(data))
    with pytest.raises(tio.TableFormatError, match="has 2 rows, its metadata says 3"):
        tio.read_json_table(p)
    del data["metadata"]["columns"]["J"]
    data["metadata"]["n_rows"] = 2
    p.write_text(json.dumps(data))
    with pytest.raises(tio.TableFormatError, match="not in the metadata"):
        tio.read_json_table(p)
    data = json.loads(text)
    data["metadata"]["columns"]["success"]["type"] = "float"
    p.write_text(json.dumps(data))
    with pytest.raises(tio.TableFormatError, match="schema documents 'bool'"):
        tio.read_json_table(p)
    p.write_text("[1, 2]")
    with pytest.raises(gb.InvalidParameterError, match="not a gyroblock JSON table"):
        tio.read_json_table(p)
    assert issubclass(tio.TableFormatError, gb.GyroblockError) and issubclass(tio.TableFormatError, ValueError)


# --------------------------------------------------------------------------------------------
# atomic writes


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_atomic_write_leaves_no_partial_file(tmp_path, exc):
    target = tmp_path / "t.json"

    def half(fh):
        fh.write('{"half": ')
        raise exc

    with pytest.raises(type(exc)):
        tio.atomic_write(target, half)
    assert _listing(tmp_path) == []
    target.write_text("old")
    with pytest.raises(type(exc)):
        tio.atomic_write(target, half)
    assert _listing(tmp_path) == ["t.json"] and target.read_text() == "old"


def test_stale_temporaries_of_the_same_target_are_removed(tmp_path):
    """A killed write leaves .<name>.XXXX.tmp; the next write of that target removes it (not others')."""
    stale = tmp_path / ".t.csv.abcd1234.tmp"
    stale.write_text("")
    other = tmp_path / ".u.csv.abcd1234.tmp"
    other.write_text("")
    fresh = tmp_path / ".t.csv.fresh999.tmp"  # a write in progress elsewhere: recent, kept
    fresh.write_text("")
    old = time.time() - 2 * tio.STALE_TEMPORARY_S
    os.utime(stale, (old, old))
    os.utime(other, (old, old))
    tio.atomic_write_text(tmp_path / "t.csv", "a\n1\n")
    assert _listing(tmp_path) == [".t.csv.fresh999.tmp", ".u.csv.abcd1234.tmp", "t.csv"]


def test_a_serializer_failure_writes_nothing(tmp_path, monkeypatch, table):
    def broken(*args, **kwargs):
        raise TypeError("cannot serialize")

    monkeypatch.setattr(tio.json, "dumps", broken)
    with pytest.raises(TypeError, match="cannot serialize"):
        tio.write_table(table, tmp_path, "t")
    assert _listing(tmp_path) == []


def test_a_failure_in_the_rename_leaves_no_temporary(tmp_path, monkeypatch, table):
    def broken(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(tio.os, "replace", broken)
    with pytest.raises(OSError, match="No space"):
        tio.write_table(table, tmp_path, "t", ("csv",))
    assert _listing(tmp_path) == []


def test_a_multi_file_write_is_one_commit(tmp_path, monkeypatch):
    """Several files: all staged, then all renamed; a failure while staging changes nothing, a
    rename that fails once past the commit point is completed from the journal."""
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("old a")
    with pytest.raises(UnicodeEncodeError):  # the second text cannot be written as UTF-8: staging fails
        tio.atomic_write_texts({a: "new a", b: "new \udc80"})
    assert _listing(tmp_path) == ["a.csv"] and a.read_text() == "old a"
    real, calls = os.replace, []

    def second_fails_once(src, dst):
        if Path(dst).suffix == ".csv":
            calls.append(dst)
            if len(calls) == 2:
                raise OSError(5, "Input/output error")
        real(src, dst)

    monkeypatch.setattr(tio.os, "replace", second_fails_once)
    assert tio.atomic_write_texts({a: "new a", b: "new b"}) == [a, b]
    assert (a.read_text(), b.read_text()) == ("new a", "new b") and _listing(tmp_path) == ["a.csv", "b.csv"]
    assert calls == [a, b, b]  # b renamed again by the roll-forward
    monkeypatch.setattr(tio.os, "replace", real)
    assert tio.atomic_write_texts({a: "A", b: "B"}) == [a, b]
    assert (a.read_text(), b.read_text()) == ("A", "B") and _listing(tmp_path) == ["a.csv", "b.csv"]


def test_an_interrupt_recorded_before_the_commit_keeps_the_old_files(tmp_path):
    """Under a deferral (a CLI command), a Ctrl-C recorded during the work stops the commit."""
    from gyroblock.interrupts import deferred_interrupt

    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("old a")
    with pytest.raises(KeyboardInterrupt):
        with deferred_interrupt():
            os.kill(os.getpid(), signal.SIGINT)  # recorded, not raised
            tio.atomic_write_texts({a: "new a", b: "new b"})
    assert _listing(tmp_path) == ["a.csv"] and a.read_text() == "old a"


def test_the_write_probe_is_removed_under_an_interrupt(tmp_path):
    from gyroblock.interrupts import deferred_interrupt

    with pytest.raises(KeyboardInterrupt):
        with deferred_interrupt():
            os.kill(os.getpid(), signal.SIGINT)
            tio.check_writable(tmp_path / "out")
            raise AssertionError("not reached: the probe's end is a checkpoint")
    assert _listing(tmp_path) == ["out"] and _listing(tmp_path / "out") == []


def test_written_files_have_ordinary_permissions(tmp_path, table):
    p = tio.write_table(table, tmp_path, "t", ("md",))["md"]
    assert p.stat().st_mode & 0o044 == 0o044  # readable by group and others (umask 022), not mkstemp's 0600


def test_bad_arguments(tmp_path, table):
    with pytest.raises(gb.InvalidParameterError, match="formats"):
        tio.write_table(table, tmp_path, "t", ("xls",))
    with pytest.raises(gb.InvalidParameterError, match="stem"):
        tio.write_table(table, tmp_path, "a/b")
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(NotADirectoryError, match="is a file"):
        tio.check_writable(f / "sub")
    with pytest.raises(gb.InvalidParameterError, match="must end in"):
        tio.read_table(tmp_path / "x.xlsx")


# --------------------------------------------------------------------------------------------
# commits: concurrent, interrupted (item 6 of "Green on every machine": a hostile test of the commit)

#: the files of one command's commit (two tables, two formats), as the export writes them
SET = ("orientation_table.csv", "orientation_table.json", "named_designs.csv", "named_designs.json",
       "orientation_table.md", "named_designs.md")


def _texts(folder: Path, tag: str) -> dict[Path, str]:
    return {folder / name: f"{tag}\n" for name in SET}


def _tags(folder: Path) -> dict[str, str]:
    """file -> the tag of the commit that wrote it (every file of SET that exists)."""
    return {name: (folder / name).read_text() for name in SET if (folder / name).exists()}


def _leftovers(folder: Path) -> list[str]:
    """Temporaries, the journal, the lock file: anything but the set itself."""
    return sorted(p.name for p in folder.iterdir() if p.name not in SET)


def test_concurrent_commits_into_one_folder_never_interleave(tmp_path, monkeypatch):
    """Commit B starts while commit A has renamed its first file: B waits for the folder's lock.

    Deterministic: A's first rename starts B (another thread: its own open file description, so
    the flock conflicts as between processes) and A goes on only once B has either finished
    (no lock: B's files land between A's renames, the fault) or called ``fcntl.flock`` to wait.
    """
    import fcntl
    import threading

    _a = tio.atomic_write_texts(_texts(tmp_path, "old"))
    real_replace, real_flock = os.replace, fcntl.flock
    b_waits_or_ends = threading.Event()
    errors: list[BaseException] = []

    def commit_b():
        try:
            tio.atomic_write_texts(_texts(tmp_path, "B"))
        except BaseException as exc:  # noqa: BLE001 - reported by the main thread
            errors.append(exc)
        finally:
            b_waits_or_ends.set()

    b = threading.Thread(target=commit_b, name="commit-B")
    started = []

    def replace(src, dst):
        real_replace(src, dst)
        if threading.current_thread() is threading.main_thread() and Path(dst).name in SET and not started:
            started.append(True)
            b.start()
            assert b_waits_or_ends.wait(60), "commit B neither ended nor waited for the folder lock"

    def flock(fd, op):
        if threading.current_thread() is b and op & fcntl.LOCK_EX:
            b_waits_or_ends.set()  # B is about to wait: A holds the lock
        return real_flock(fd, op)

    monkeypatch.setattr(os, "replace", replace)
    monkeypatch.setattr(fcntl, "flock", flock)
    tio.atomic_write_texts(_texts(tmp_path, "A"))
    b.join(60)
    assert not b.is_alive() and not errors, errors
    assert set(_tags(tmp_path).values()) == {"B\n"}, _tags(tmp_path)  # B after A, whole
    assert _leftovers(tmp_path) == []


def _commit_in_a_process(folder: str, tag: str, rounds: int, barrier) -> None:
    barrier.wait()
    for k in range(rounds):
        tio.atomic_write_texts(_texts(Path(folder), f"{tag}{k}"))


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_concurrent_processes_leave_one_complete_set(tmp_path):
    """Two processes commit the same set into one folder at once, several trials: one commit's set wins whole."""
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    for trial in range(5):
        folder = tmp_path / f"trial{trial}"
        folder.mkdir()
        barrier = ctx.Barrier(2)
        procs = [ctx.Process(target=_commit_in_a_process, args=(str(folder), tag, 2, barrier)) for tag in "PQ"]
        for p in procs:
            p.start()
        for p in procs:
            p.join(60)
        assert [p.exitcode for p in procs] == [0, 0]
        tags = set(_tags(folder).values())
        assert len(tags) == 1 and len(_tags(folder)) == len(SET), (trial, _tags(folder))
        assert _leftovers(folder) == []


def _killed_after_first_rename(folder: str, signum: int = signal.SIGKILL) -> None:
    """A commit signalled (SIGKILL; or SIGTERM with its default action, which the commit holds back) between
    its first and second rename."""
    real = os.replace
    signal.signal(signal.SIGTERM, signal.SIG_DFL)

    sent = []

    def replace(src, dst):
        real(src, dst)
        if Path(dst).name in SET and not sent:  # one signal, after the first rename
            sent.append(signum)
            os.kill(os.getpid(), signum)

    os.replace = replace
    tio.atomic_write_texts(_texts(Path(folder), "new"))


def _killed_while_staging(folder: str, signum: int) -> None:
    """A commit killed while it writes its second temporary (before any rename)."""
    texts = iter(_texts(Path(folder), "new").items())
    target, text = next(texts)

    def write(fh):
        fh.write(text[:2])
        fh.flush()
        os.kill(os.getpid(), signum)

    tio.atomic_write(target, write)


def _run_killed(fn, folder: Path, signum: int = signal.SIGKILL, exitcode: int | None = None) -> None:
    import multiprocessing

    p = multiprocessing.get_context("fork").Process(target=fn, args=(str(folder), signum))
    p.start()
    p.join(60)
    assert p.exitcode == (-signum if exitcode is None else exitcode)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_sigterm_between_renames_lets_the_commit_finish_then_stops(tmp_path):
    # SIGTERM (its default action in place) is held back during a commit (gyroblock.interrupts)
    # and delivered at its end as Terminated: one complete new set, nothing to recover, exit 143
    tio.atomic_write_texts(_texts(tmp_path, "old"))
    _run_killed(_killed_after_first_rename, tmp_path, signal.SIGTERM, exitcode=143)
    assert set(_tags(tmp_path).values()) == {"new\n"} and len(_tags(tmp_path)) == len(SET)
    assert _leftovers(tmp_path) == [] and tio.recover_commit(tmp_path) is None


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
@pytest.mark.parametrize("signum", [signal.SIGKILL], ids=["SIGKILL"])
@pytest.mark.parametrize("recover", ["recover_commit", "check_writable", "next commit"])
def test_a_commit_killed_between_renames_is_rolled_forward(tmp_path, recover, signum):
    tio.atomic_write_texts(_texts(tmp_path, "old"))
    _run_killed(_killed_after_first_rename, tmp_path, signum)
    assert sorted(_tags(tmp_path).values()) == ["new\n"] + ["old\n"] * (len(SET) - 1)  # the mixed set a kill leaves
    assert _leftovers(tmp_path)  # and its temporaries
    if recover == "recover_commit":
        assert tio.recover_commit(tmp_path) == "rolled forward"
        assert tio.recover_commit(tmp_path) is None  # nothing left to do
    elif recover == "check_writable":  # what the next `gyroblock tables` does first
        tio.check_writable(tmp_path)
    else:
        tio.atomic_write_text(tmp_path / "other.txt", "x")
        (tmp_path / "other.txt").unlink()
    assert set(_tags(tmp_path).values()) == {"new\n"} and len(_tags(tmp_path)) == len(SET)
    assert _leftovers(tmp_path) == []


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_commit_killed_while_staging_is_rolled_back(tmp_path):
    tio.atomic_write_texts(_texts(tmp_path, "old"))
    _run_killed(_killed_while_staging, tmp_path)
    assert _leftovers(tmp_path)  # a fresh temporary, younger than STALE_TEMPORARY_S
    tio.atomic_write_text(tmp_path / "other.txt", "x")
    (tmp_path / "other.txt").unlink()
    assert set(_tags(tmp_path).values()) == {"old\n"} and len(_tags(tmp_path)) == len(SET)
    assert _leftovers(tmp_path) == []


def test_a_rename_failing_after_the_commit_point_is_completed_later(tmp_path, monkeypatch):
    """Past the commit point the journal decides: a rename that keeps failing raises a CommitError
    and leaves the journal; the next commit into the folder completes the interrupted one first."""
    tio.atomic_write_texts(_texts(tmp_path, "old"))
    real, calls = os.replace, []

    def fails_from_the_second(src, dst):
        if Path(dst).name in SET:
            calls.append(dst)
            if len(calls) >= 2:
                raise OSError(5, "Input/output error")
        real(src, dst)

    monkeypatch.setattr(os, "replace", fails_from_the_second)
    with pytest.raises(tio.CommitError, match="journal") as info:
        tio.atomic_write_texts(_texts(tmp_path, "new"))
    assert isinstance(info.value, gb.GyroblockError) and isinstance(info.value, OSError)
    assert str(tmp_path) in str(info.value)
    monkeypatch.setattr(os, "replace", real)
    assert tio.recover_commit(tmp_path) == "rolled forward"
    assert set(_tags(tmp_path).values()) == {"new\n"} and _leftovers(tmp_path) == []


def test_a_damaged_or_hostile_journal_is_refused(tmp_path):
    tio.atomic_write_texts(_texts(tmp_path, "old"))
    journal = tmp_path / tio.JOURNAL_NAME
    for text in ("{not json", json.dumps({"state": "commit", "files": [["../../etc/x", "orientation_table.csv"]]}),
                 json.dumps({"state": "commit", "files": [[".x.tmp", "/abs/target"]]}),
                 json.dumps({"state": "done", "files": []})):
        journal.write_text(text)
        with pytest.raises(tio.CommitError, match=tio.JOURNAL_NAME):
            tio.recover_commit(tmp_path)
    assert set(_tags(tmp_path).values()) == {"old\n"}  # nothing renamed


def test_one_commit_is_one_folder(tmp_path):
    (tmp_path / "sub").mkdir()
    with pytest.raises(gb.InvalidParameterError, match="one folder"):
        tio.atomic_write_texts({tmp_path / "a.csv": "a", tmp_path / "sub" / "b.csv": "b"})
    assert _listing(tmp_path) == ["sub"]


# --------------------------------------------------------------------------------------------
# hostile files: the readers refuse what gyroblock does not write, naming file, field and expectation


def test_infinities_round_trip_exactly(tmp_path, table):
    table.loc[0, "J"] = math.inf
    table.loc[1, "J"] = -math.inf
    table.at[2, "eigenvalues"] = (complex(math.inf, -math.inf), complex(-1.0, math.nan), complex(0.5, 0))
    files = tio.write_table(table, tmp_path, "t", ("csv", "json"), date=DATE)
    rows = json.loads(files["json"].read_text())["rows"]
    assert [r["J"] for r in rows] == ["inf", "-inf", 1.0 / 3.0]  # the documented encoding; NaN stays null
    assert rows[2]["eigenvalues"][:2] == [["inf", "-inf"], [-1.0, None]]
    for fmt in ("json", "csv"):
        back = tio.read_table(files[fmt])
        pd.testing.assert_frame_equal(back, table)
        assert back["J"].tolist()[:2] == [math.inf, -math.inf]


def test_a_csv_with_a_utf8_bom_is_read(tmp_path, table):
    """Spreadsheets write "CSV UTF-8" with a byte-order mark: it is an encoding mark, not content."""
    files = tio.write_table(table, tmp_path, "t", ("csv", "json"), date=DATE)
    for p in (files["csv"], files["json"]):
        p.write_bytes(b"\xef\xbb\xbf" + p.read_bytes())
    for fmt in ("csv", "json"):
        pd.testing.assert_frame_equal(tio.read_table(files[fmt]), table)
    files["json"].unlink()
    pd.testing.assert_frame_equal(tio.read_csv_table(files["csv"]), table)
    odd = tmp_path / "odd.csv"  # an undocumented first column (read as pandas infers it)
    odd.write_bytes(b"\xef\xbb\xbfzz,J\n1,2.5\n")
    assert tio.read_csv_table(odd).to_dict("list") == {"zz": [1], "J": [2.5]}


@pytest.mark.parametrize("n_rows", ["3", 3.0, True, -1, None])
def test_a_row_count_of_the_wrong_type_is_refused(tmp_path, table, n_rows):
    files = tio.write_table(table, tmp_path, "t", ("csv", "json"), date=DATE)
    data = json.loads(files["json"].read_text())
    data["metadata"]["n_rows"] = n_rows
    files["json"].write_text(json.dumps(data))
    for fmt in ("json", "csv"):  # the CSV is checked against the JSON beside it
        with pytest.raises(tio.TableFormatError, match="'n_rows' must be a non-negative integer") as info:
            tio.read_table(files[fmt])
        assert str(files["json"]) in str(info.value) and repr(n_rows) in str(info.value)


@pytest.mark.parametrize("where, row, column", [("row", 1, "J"), ("metadata", None, None)])
def test_duplicate_json_keys_are_refused(tmp_path, table, where, row, column):
    p = _written(tmp_path, table, "json")
    text = p.read_text()
    if where == "row":
        head, _, tail = text.partition('"rows": [')
        first = tail.index("}") + 1
        second = tail.index("{", first)
        tail = tail[:second + 1] + '"J": 99.0, ' + tail[second + 1:]  # row 1 gets J twice
        text = head + '"rows": [' + tail
    else:
        text = text.replace('"metadata": {', '"metadata": {"n_rows": 3, ', 1)
    p.write_text(text)
    with pytest.raises(tio.TableFormatError, match="duplicate key") as info:
        tio.read_json_table(p)
    assert (info.value.row, info.value.column) == (row, column) and str(p) in str(info.value)
    assert "n_rows" in str(info.value) or where == "row"


@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity", "1e400", "-1e999"])
@pytest.mark.parametrize("where", ["cell", "metadata"])
def test_non_standard_json_numbers_are_refused(tmp_path, table, token, where):
    p = _written(tmp_path, table, "json")
    data = json.loads(p.read_text())
    if where == "cell":
        data["rows"][1]["J"] = "@@"
    else:
        data["metadata"]["parameters"]["step"] = "@@"
    p.write_text(json.dumps(data).replace('"@@"', token))
    with pytest.raises(tio.TableFormatError, match=token.lstrip("-")) as info:
        tio.read_json_table(p)
    if where == "cell":
        assert (info.value.row, info.value.column) == (1, "J")
    else:
        assert "metadata.parameters.step" in str(info.value)


@pytest.mark.parametrize("column, value", [("J", 10**400), ("branch", 10**400), ("branch", 2**63),
                                           ("eigenvalues", [[10**400, 0]])], ids=["J", "branch", "branch-2**63", "eig"])
def test_json_numbers_beyond_the_column_type_are_refused(tmp_path, table, column, value):
    p = _written(tmp_path, table, "json")
    data = json.loads(p.read_text())
    data["rows"][1][column] = value
    p.write_text(json.dumps(data))
    with pytest.raises(tio.TableFormatError, match="range") as info:
        tio.read_json_table(p)
    assert (info.value.row, info.value.column) == (1, column)
    assert "1" * 30 not in str(info.value).replace("0", "1")  # the huge number is shown abridged


@pytest.mark.parametrize("column, bad", [
    ("J", "1_000"), ("J", " 1.5"), ("J", "nan"), ("J", "Infinity"), ("J", "1e400"), ("J", "1" + "0" * 400),
    ("J", "0x10"), ("branch", "1_0"), ("branch", "+1"), ("branch", " 1"), ("branch", "1" + "0" * 400),
    ("eigenvalues", "1_0+2j;-1-1j;0+0j"), ("eigenvalues", "infj;1+2j;0j"),
], ids=lambda v: v if len(v) < 20 else f"{v[:3]}...({len(v)})")
def test_non_standard_csv_numbers_are_refused(tmp_path, table, column, bad):
    p = _written(tmp_path, table, "csv")
    lines = p.read_text().splitlines()
    header = lines[0].split(",")
    cells = lines[2].split(",")
    cells[header.index(column)] = bad
    p.write_text("\n".join([lines[0], lines[1], ",".join(cells), *lines[3:]]) + "\n")
    with pytest.raises(tio.TableFormatError) as info:
        tio.read_csv_table(p)
    assert (info.value.row, info.value.column) == (1, column) and "expected" in str(info.value)
    assert "0" * 60 not in str(info.value)
