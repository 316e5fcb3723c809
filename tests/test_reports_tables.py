"""Tests of gyroblock.tables: schema, rows, failed rows, formats, round trips, atomic writes."""

from __future__ import annotations

import json
import math
import re
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

import gyroblock as gb
from gyroblock import paper_data as pdat
from gyroblock.reports import schema as sc, table_io as tio, tables as tb
from gyroblock.orientation import BlockOrientation, dcm

REPO = Path(__file__).resolve().parent.parent
GRID = [0.0, 30.0, 47.0, 100.0, 180.0]
FAST_DESIGNS = [n for n, d in tb.NAMED_DESIGNS.items() if not d.slow]
DATE = "2026-01-02T03:04:05Z"


@pytest.fixture(scope="module")
def orient():
    return tb.orientation_table(GRID)


@pytest.fixture(scope="module")
def named():
    return tb.designs_table(FAST_DESIGNS)


# --------------------------------------------------------------------------------------------
# schema


def test_every_column_is_documented_with_units_and_in_the_readme():
    readme = (REPO / "README.md").read_text()
    for c in set(sc.ORIENTATION_COLUMNS) | set(sc.DESIGN_COLUMNS):
        assert c in sc.COLUMNS and sc.COLUMNS[c].strip(), c
    for c in sc.COLUMNS:
        assert f"`{c}`" in readme, f"column {c} not documented in README.md"
    assert len(sc.ORIENTATION_COLUMNS) == len(set(sc.ORIENTATION_COLUMNS))
    assert len(sc.DESIGN_COLUMNS) == len(set(sc.DESIGN_COLUMNS))
    for t, cols in sc.DISPLAY_COLUMNS.items():
        assert set(cols) <= set(sc.ORIENTATION_COLUMNS if t == "orientation" else sc.DESIGN_COLUMNS)
    s = sc.schema()
    assert list(s.column) == list(sc.COLUMNS)


# --------------------------------------------------------------------------------------------
# the orientation table


def test_orientation_rows_are_the_package_results(orient):
    assert list(orient.columns) == sc.ORIENTATION_COLUMNS
    assert list(orient.theta21_deg) == GRID
    r = orient.set_index("theta21_deg")
    d = gb.design(47.0)
    row = r.loc[47.0]
    assert row.success and row.realizable and abs(row.closed_form_gap) < 1e-8
    assert row.J == pytest.approx(d.J, rel=1e-8) and row.J_lqr == pytest.approx(d.J_lqr, rel=1e-12)
    th = np.array([row.theta3_1_deg, row.theta3_2_deg, row.theta3_3_deg])
    N = dcm(th)
    np.testing.assert_allclose([row[f"n3_{i}{j}"] for i in (1, 2, 3) for j in (1, 2, 3)], N.ravel(), atol=1e-14)
    ev = np.array(row.eigenvalues)
    np.testing.assert_allclose(np.sort_complex(ev), np.sort_complex(np.asarray(d.eigenvalues)), atol=1e-7)
    assert row.max_real_eig == pytest.approx(float(np.max(ev.real)))
    # the simulation columns are gyroblock.simulate's for that orientation
    sim = gb.simulate(BlockOrientation.paper(47.0, th), None, 0.10472, row.sim_t_end_s, n_points=4001, rtol=1e-8,
                      atol=1e-11)
    assert row.sim_status == sim.status == "ok" and not row.sim_diverged
    assert row.overshoot_mean_pct == pytest.approx(sim.overshoot_mean_pct, rel=1e-9)
    assert row.settling_time_s == pytest.approx(np.max(sim.settling_time_s), rel=1e-9)
    assert row.settling_ratio == pytest.approx(sim.settling_ratio, rel=1e-9)
    # outside the realizable band the design is above the bound
    assert r.loc[100.0].success and not r.loc[100.0].realizable and r.loc[100.0].closed_form_gap > 0.1


def test_failed_rows_say_why_and_have_nan_numbers(orient):
    for t in (0.0, 180.0):
        row = orient[orient.theta21_deg == t].iloc[0]
        assert not row.success and "rank W" in row.status
        assert row.eigenvalues is None
        for c in ("theta3_1_deg", "n3_11", "J", "closed_form_gap", "max_real_eig", "sigma_min_output",
                  "overshoot_mean_pct", "settling_time_s"):
            assert math.isnan(row[c]), c
        assert row.sim_status.startswith("not simulated")


def test_orientation_without_simulation():
    df = tb.orientation_table([30.0], simulate=False)
    assert df.sim_status[0] == "not simulated: simulate=False" and math.isnan(df.overshoot_mean_pct[0])
    assert df.attrs["parameters"]["simulate"] is False


# --------------------------------------------------------------------------------------------
# the named designs


def test_named_designs(named):
    assert list(named.columns) == sc.DESIGN_COLUMNS
    r = named.set_index("name")
    # printed orientations: unstable as printed, reported honestly, simulation diverges
    for n in ("printed_N3_140", "printed_theta3_220"):
        row = r.loc[n]
        assert not row.success and row.status.startswith("unstable as printed")
        assert row.max_real_eig > 0 and math.isnan(row.J) and row.free == "none"
        assert row.sim_diverged and row.sim_status.startswith("diverged") and math.isnan(row.overshoot_mean_pct)
    # the paper-printed convention design at 140 deg: its P is the printed A
    pp = r.loc["paper_printed_140"]
    assert pp.success and pp.convention == "paper-printed" and (pp.a1, pp.a2, pp.a3) == (0.0, 1.0, 1.0)
    assert pp.theta1_1_deg == 180.0 and pp.J == pytest.approx(np.trace(pdat.EXAMPLE_A), abs=1e-3)
    assert "max |P - printed A| = 1.7" in pp.status
    # band edges: LQR bound attained
    for n in ("band_edge_upper", "band_edge_lower"):
        row = r.loc[n]
        assert row.success and row.realizable and abs(row.closed_form_gap) < 1e-8
    assert r.loc["band_edge_upper"].theta21_deg == 47.0 and r.loc["band_edge_lower"].theta21_deg == 313.0
    # the paper's band edge in the physical convention: no realizable orientation
    ph = r.loc["physical_220"]
    assert not ph.realizable
    if ph.success:
        assert ph.closed_form_gap > 1.0 and "outside the realizable band" in ph.status
    else:
        assert math.isnan(ph.J)
    # free six-angle design: conditioning bound active and reported
    fr = r.loc["free_six_angle"]
    assert fr.success and fr.free == "gyro2+gyro3" and fr.min_singular_value == 0.3
    assert min(fr.sigma_min_output, fr.sigma_min_input) >= 0.3 - 1e-6 and math.isnan(fr.J_lqr)


def test_designs_table_rejects_unknown_names():
    with pytest.raises(gb.InvalidParameterError, match="names"):
        tb.designs_table(["nope"])
    with pytest.raises(gb.InvalidParameterError, match="names"):
        tb.designs_table([])


@pytest.mark.slow
def test_joint_optimum_row():
    df = tb.designs_table(["joint_optimum"], simulate=False)
    row = df.iloc[0]
    assert row.success and row.free == "theta21+theta3"
    assert row.J == pytest.approx(11.196, abs=2e-3)
    assert min(row.theta21_deg % 360, 360 - row.theta21_deg % 360) == pytest.approx(52.6, abs=0.5)


# --------------------------------------------------------------------------------------------
# formats and round trips


@pytest.mark.parametrize("which", ["orient", "named"])
def test_csv_and_json_round_trip(tmp_path, request, which):
    df = request.getfixturevalue(which)
    files = tio.write_table(df, tmp_path, "t", date=DATE)
    assert set(files) == set(tio.FORMATS) and all(p.is_file() for p in files.values())
    for fmt in ("json", "csv"):
        back = tio.read_table(files[fmt])
        pd.testing.assert_frame_equal(back, df)  # same numbers, NaN in the same places, complex eigenvalues
        for c in df.columns:
            if df[c].dtype == float:
                np.testing.assert_array_equal(np.isnan(back[c].to_numpy()), np.isnan(df[c].to_numpy()))
    assert not list(tmp_path.glob(".*"))  # no temporary files left


def test_json_is_strict_and_has_the_metadata(tmp_path, orient):
    meta = tio.table_metadata(orient, "orientation", weights=(1, 1, 1), date=datetime(2026, 1, 2, 3, 4, 5, tzinfo=UTC))
    text = tio.to_json_text(orient, meta)
    data = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    m = data["metadata"]
    assert m["date"] == DATE and m["convention"] == "physical" and m["weights"] == [1.0, 1.0, 1.0]
    assert set(m["versions"]) == {"gyroblock", "python", "numpy", "scipy", "casadi", "pandas"}
    assert m["versions"]["gyroblock"] == gb.__version__
    assert m["parameters"]["theta21_deg"] == {"values": GRID}
    assert m["parameters"]["simulation"]["rtol"] == 1e-8
    assert list(m["columns"]) == sc.ORIENTATION_COLUMNS and m["columns"]["J"]["description"] == sc.COLUMNS["J"]
    rows = data["rows"]
    assert rows[0]["J"] is None and rows[0]["eigenvalues"] is None  # NaN -> null
    ev = rows[1]["eigenvalues"]
    assert len(ev) == 3 and all(len(p) == 2 for p in ev)  # [re, im] pairs
    np.testing.assert_array_equal([complex(*p) for p in ev], orient.eigenvalues[1])


def test_date_defaults_to_now_utc(orient):
    m = tio.table_metadata(orient)
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", m["date"])


def test_latex_booktabs_and_escaping(named):
    tex = tio.to_latex_text(named, sc.DISPLAY_COLUMNS["designs"], caption="named_designs")
    for rule in (r"\toprule", r"\midrule", r"\bottomrule"):
        assert tex.count(rule) == 1
    assert r"printed\_N3\_140" in tex and r"named\_designs" in tex
    body = tex.split(r"\midrule")[1].split(r"\bottomrule")[0]
    assert "_" not in body.replace(r"\_", "")  # every underscore in the cells escaped
    assert " & 140.000 & " in body  # degrees with three decimals
    assert body.count(r"\\") == len(named)
    long = tio.to_latex_text(pd.concat([named] * 10), sc.DISPLAY_COLUMNS["designs"])
    assert r"\begin{longtable}" in long and r"\endhead" in long


def test_markdown_pipe_table(orient):
    md = tio.to_markdown_text(orient, sc.DISPLAY_COLUMNS["orientation"])
    lines = md.strip().splitlines()
    assert len(lines) == len(orient) + 2 and all(line.startswith("|") and line.endswith("|") for line in lines)
    assert set(lines[1]) <= set("|-:")
    assert lines[3].split("|")[1].strip() == "30.000"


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


# --------------------------------------------------------------------------------------------
# atomic writes and bad input


def _listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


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


def test_a_serializer_failure_writes_nothing(tmp_path, monkeypatch, named):
    def broken(*args, **kwargs):
        raise TypeError("cannot serialize")

    monkeypatch.setattr(tio.json, "dumps", broken)
    with pytest.raises(TypeError, match="cannot serialize"):
        tio.write_table(named, tmp_path, "named")
    assert _listing(tmp_path) == []


def test_a_failure_in_the_rename_leaves_no_temporary(tmp_path, monkeypatch, named):
    def broken(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(tio.os, "replace", broken)
    with pytest.raises(OSError, match="No space"):
        tio.write_table(named, tmp_path, "named", ("csv",))
    assert _listing(tmp_path) == []


def test_written_files_have_ordinary_permissions(tmp_path, named):
    p = tio.write_table(named, tmp_path, "named", ("md",))["md"]
    assert p.stat().st_mode & 0o044 == 0o044  # readable by group and others (umask 022), not mkstemp's 0600


def test_bad_arguments(tmp_path, orient):
    with pytest.raises(gb.InvalidParameterError, match="formats"):
        tio.write_table(orient, tmp_path, "t", ("xls",))
    with pytest.raises(gb.InvalidParameterError, match="stem"):
        tio.write_table(orient, tmp_path, "a/b")
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(NotADirectoryError, match="is a file"):
        tio.check_writable(f / "sub")
    with pytest.raises(NotADirectoryError):
        tb.write_tables(f / "sub", theta21_deg=[30.0])
    assert _listing(tmp_path) == ["file"]
    with pytest.raises(gb.InvalidParameterError, match="step"):
        tb.theta21_grid(0, 360, 0)
    with pytest.raises(gb.InvalidParameterError, match="stop"):
        tb.theta21_grid(10, 5, 1)
    with pytest.raises(gb.InvalidParameterError, match="start"):
        tb.theta21_grid(float("nan"), 5, 1)
    np.testing.assert_array_equal(tb.theta21_grid(0, 360, 90), [0, 90, 180, 270])
    with pytest.raises(gb.InvalidParameterError, match="designs"):
        tb.write_tables(tmp_path / "x", designs=["nope"])
    assert not (tmp_path / "x").exists()
    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2]")
    with pytest.raises(gb.InvalidParameterError, match="not a gyroblock JSON table"):
        tio.read_json_table(bad)


def test_write_tables_exports_both_tables(tmp_path):
    res = tb.write_tables(tmp_path / "out", theta21_deg=[30.0, 180.0], designs=["printed_N3_140", "band_edge_upper"],
                          date=DATE, progress=False)
    names = _listing(tmp_path / "out")
    assert names == sorted(f"{stem}.{f}" for stem in sc.TABLE_STEMS.values() for f in tio.FORMATS)
    for t, files in res.files.items():
        back = tio.read_json_table(files["json"])
        pd.testing.assert_frame_equal(back, res.tables[t])
        assert back.attrs["metadata"]["date"] == DATE and back.attrs["metadata"]["table"] == t
    assert res.tables["designs"].attrs["parameters"]["physical_band_deg"] == [313.0, 47.0]
