"""Tests of gyroblock.reports.writers: the JSON metadata, the LaTeX and Markdown excerpts, nothing written on failure.

The tables here are small synthetic ones with documented columns (no computation): the formats,
not the numbers, are under test. LaTeX is compiled when pdflatex is installed. Reading the files
back: tests/test_reports_readers.py.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pandas as pd
import pytest

import gyroblock as gb
from gyroblock.reports import schema as sc
from gyroblock.reports import writers
from tests.conftest import compile_latex
from tests.table_samples import DATE, estimator_sample_table, listing, sample_table


@pytest.fixture
def table():
    return sample_table()


# --------------------------------------------------------------------------------------------
# JSON


def test_json_is_strict_and_has_the_metadata(table):
    meta = writers.table_metadata(table, "orientation", parameters={"step": 10.0}, date=DATE)
    data = json.loads(writers.to_json_text(table, meta), parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    m = data["metadata"]
    assert m["date"] == DATE and m["n_rows"] == 3 and m["schema_version"] == writers.JSON_SCHEMA_VERSION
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

    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", writers.table_metadata(table)["date"])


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
    parts, notes = writers.excerpt_frames(wide, sc.EXCERPTS["orientation"])
    assert len(parts) == len(sc.EXCERPTS["orientation"].parts)
    for _title, frame in parts:
        assert list(frame["theta21_deg"]) == [f"{int(v)}" for v in np.arange(0, 180, 10)]  # integers on an integer grid
    # each text once; a bare solver success says nothing: no note
    assert notes == ["no stable orientation found (searched 1296 starts)"]
    assert set(parts[-1][1]["note"]) == {"1", ""}
    md = writers.to_markdown_text(wide, sc.EXCERPTS["orientation"], caption="cap")
    assert md.count("| θ²₁ (deg) |") == len(parts)
    assert "1. no stable orientation found" in md and "Solve_Succeeded" not in md


def test_only_notes_that_say_something():
    df = pd.DataFrame({"theta21_deg": [10.0, 20.0, 30.0], "J": [1.0, 2.0, 3.0],
                       "status": ["Solve_Succeeded", "Solve_Succeeded; mirror image of theta21 = 340 deg",
                                  "Solved_To_Acceptable_Level"], "sim_status": ["ok", "ok", "not settled"]})
    ex = sc.Excerpt(parts=(("", ("theta21_deg", "J")),), note_column=("status", "sim_status"))
    parts, notes = writers.excerpt_frames(df, ex)
    assert notes == [writers.MIRROR_NOTE, writers.SOLVER_WORDS["Solved_To_Acceptable_Level"] + "; not settled"]
    assert list(parts[0][1]["note"]) == ["", "1", "2"]
    tex = writers.to_latex_text(df, ex)
    assert r"mirror image of the design at 360 deg - $\theta^2_1$" in tex and "Solve\\_Succeeded" not in tex


def test_notes_of_many_angles_that_say_one_thing_are_one_note():
    """The mirrored rows of a sweep (190..350 deg) share one note, not one per angle; "ok (...)" keeps its words;
    "not simulated: no design" beside the reason there is no design is not said twice; a mirror angle that is not
    360 - theta21 is kept as it is written."""
    th = np.arange(190.0, 360.0, 10.0)
    status = [f"Solve_Succeeded; mirror image of theta21 = {360 - t:g} deg" for t in th]
    df = pd.DataFrame({"theta21_deg": th, "J": 1.0, "status": status, "sim_status": "ok"})
    df.loc[0, "sim_status"] = "ok (span capped at 2 s; auto: 2.18 s)"
    ex = sc.Excerpt(parts=(("", ("theta21_deg", "J")),), note_column=("status", "sim_status"))
    _, notes = writers.excerpt_frames(df, ex)
    assert notes == [writers.MIRROR_NOTE + "; simulated span capped at 2 s, the automatic span being 2.18 s",
                     writers.MIRROR_NOTE]
    md = writers.to_markdown_text(df, ex)
    assert "1. mirror image of the design at 360 deg - θ²₁" in md  # its symbols as the Markdown caption's
    assert writers.note_parts(["rank W < 3", "not simulated: no design"]) == ["rank W < 3"]
    assert writers.note_parts(["not simulated: no design"]) == ["not simulated: no design"]
    assert writers.note_parts(["mirror image of theta21 = 47 deg"], 300.0) == ["mirror image of theta21 = 47 deg"]
    assert writers.note_parts(["ok (metrics grid limited) (span capped at 2 s; auto: 5 s)"]) == [
        "metrics grid limited", "simulated span capped at 2 s, the automatic span being 5 s"]


def test_latex_numbers_are_typeset():
    assert writers.latex_number("1.4449e+05") == r"$1.4449 \times 10^{5}$"
    assert writers.latex_number("3.88e-03") == r"$3.88 \times 10^{-3}$"
    assert writers.latex_number("-0.5") == "$-0.5$" and writers.latex_number("12.5") == "12.5"
    assert writers.latex_cell("a_b") == r"a\_b" and writers.latex_cell("") == ""
    df = pd.DataFrame({"theta21_deg": [10.0], "J": [1.4449e5], "sigma_min_output": [3.88e-4]})
    tex = writers.to_latex_text(df, caption="J against theta21, gyro 1 N1 = I")
    assert r"$1.4449 \times 10^{5}$" in tex and r"$3.880 \times 10^{-4}$" in tex and "e+05" not in tex
    assert r"against $\theta^2_1$, gyro 1 $N^1 = I$" in tex


def test_latex_is_booktabs_escaped_and_ascii(wide):
    tex = writers.to_latex_text(wide, sc.EXCERPTS["orientation"], caption="orientation_table 100%")
    n = len(sc.EXCERPTS["orientation"].parts)
    for rule in (r"\toprule", r"\midrule", r"\bottomrule"):
        assert tex.count(rule) == n
    assert r"orientation\_table 100\%" in tex and "\\begin{enumerate}" in tex
    assert tex.isascii()
    long = writers.to_latex_text(pd.concat([wide] * 2, ignore_index=True), ["theta21_deg", "J", "status"])
    assert r"\begin{longtable}" in long and r"\endhead" in long and "p{5cm}" in long


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="pdflatex is not installed")
def test_latex_compiles_and_fits_a_page(tmp_path, wide):
    """With a Debian LaTeX (texlive-latex-base + texlive-latex-recommended): no error, no overfull box."""
    (tmp_path / "t.tex").write_text(writers.to_latex_text(wide, sc.EXCERPTS["orientation"], caption="orientation"))
    (tmp_path / "l.tex").write_text(writers.to_latex_text(pd.concat([wide] * 2, ignore_index=True),
                                                          ["theta21_deg", "J", "status"], caption="long"))
    (tmp_path / "e.tex").write_text(writers.to_latex_text(estimator_sample_table(), sc.EXCERPTS["estimators"],
                                                          caption="estimators, tuning value and unit"))
    status, log = compile_latex(tmp_path, "\\input{t.tex}\n\\clearpage\n\\input{l.tex}\n\\clearpage\n\\input{e.tex}")
    assert status == 0, log[-2000:]
    assert "Overfull \\hbox" not in log and "Overfull \\vbox" not in log


# --------------------------------------------------------------------------------------------
# writing


def test_a_serializer_failure_writes_nothing(tmp_path, monkeypatch, table):
    def broken(*args, **kwargs):
        raise TypeError("cannot serialize")

    monkeypatch.setattr(writers.json, "dumps", broken)
    with pytest.raises(TypeError, match="cannot serialize"):
        writers.write_table(table, tmp_path, "t")
    assert listing(tmp_path) == []


def test_bad_arguments(tmp_path, table):
    with pytest.raises(gb.InvalidParameterError, match="formats"):
        writers.write_table(table, tmp_path, "t", ("xls",))
    with pytest.raises(gb.InvalidParameterError, match="stem"):
        writers.write_table(table, tmp_path, "a/b")


def test_markdown_and_latex_carry_the_same_columns(wide):
    """Every part of an excerpt has as many columns in Markdown as in LaTeX (the same cells, two syntaxes)."""
    import re

    ex = sc.EXCERPTS["orientation"]
    tex = writers.to_latex_text(wide, ex)
    md = writers.to_markdown_text(wide, ex)
    tex_cols = [len(re.sub(r"p\{[^}]*\}", "p", f)) for f in re.findall(r"\\begin\{tabular\}\{([^\n]*)\}\n", tex)]
    md_cols = [line.count("|") - 1 for line in md.splitlines() if line.startswith("|---") or line.startswith("|--")]
    assert len(tex_cols) == len(md_cols) == len(ex.parts) and tex_cols == md_cols


def test_the_estimator_excerpt_gives_the_tuning_a_value_and_a_unit_column():
    """A filter's cutoff and a Kalman filter's q never share a unit-less column: value and unit side by side,
    the same columns in Markdown and LaTeX, the unit typeset in each."""
    import re

    t = estimator_sample_table()
    ex = sc.EXCERPTS["estimators"]
    md = writers.to_markdown_text(t, ex)
    tex = writers.to_latex_text(t, ex)
    assert "| compensated+filter | 50 | Hz |" in md and "| kalman | 1e-06 | rad²/s³ |" in md
    assert r"kalman & $1 \times 10^{-6}$ & rad$^2$/s$^3$ &" in tex and "e+00" not in tex + md
    heads = [line for line in md.splitlines() if line.startswith("| estimator")]
    assert len(heads) == len(ex.parts) and all(h.startswith("| estimator | tuning | unit |") for h in heads)
    tex_cols = [len(re.sub(r"p\{[^}]*\}", "p", f)) for f in re.findall(r"\\begin\{tabular\}\{([^\n]*)\}\n", tex)]
    assert tex_cols == [h.count("|") - 1 for h in heads]
    # the status that says something is a note; "ok" is none
    assert "1. diverged in 1 of 3 runs" in md and "\n2. " not in md
