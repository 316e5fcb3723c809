"""Tests of gyroblock.reports.readers: round trips, and readers that refuse damaged or hostile files.

The tables here are small synthetic ones with documented columns (no computation), written by
gyroblock.reports.writers: the formats, not the numbers, are under test.
"""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest

import gyroblock as gb
from gyroblock.reports import readers, writers
from tests.table_samples import DATE, estimator_sample_table, sample_table


@pytest.fixture
def table():
    return sample_table()


# --------------------------------------------------------------------------------------------
# round trips


def test_csv_and_json_round_trip(tmp_path, table):
    files = writers.write_table(table, tmp_path, "t", date=DATE)
    assert set(files) == set(writers.FORMATS) and all(p.is_file() for p in files.values())
    for fmt in ("json", "csv"):
        back = readers.read_table(files[fmt])
        pd.testing.assert_frame_equal(back, table)  # same numbers, NaN in the same places, complex eigenvalues
    assert not list(tmp_path.glob(".*"))  # no temporary files left


# --------------------------------------------------------------------------------------------
# readers refuse damaged files


def _written(tmp_path, table, fmt):
    return writers.write_table(table, tmp_path, "t", ("csv", "json"), date=DATE)[fmt]


def test_truncated_csv_is_refused(tmp_path, table):
    p = _written(tmp_path, table, "csv")
    text = p.read_text()
    p.write_text(text[: len(text) - 20])  # cut inside the last record
    with pytest.raises(readers.TableFormatError, match="truncated") as info:
        readers.read_csv_table(p)
    assert str(p) in str(info.value)
    p.write_text(text[: text.rindex("\n", 0, len(text) - 1) + 1])  # a whole record removed
    with pytest.raises(readers.TableFormatError, match="has 2 rows, the metadata of t.json says 3"):
        readers.read_csv_table(p)


def test_csv_cells_of_the_wrong_type_are_refused(tmp_path, table):
    p = _written(tmp_path, table, "csv")
    lines = p.read_text().splitlines()
    header = lines[0].split(",")
    for col, bad in (("success", "1"), ("J", "True"), ("branch", "1.5")):
        cells = lines[2].split(",")
        cells[header.index(col)] = bad
        p.write_text("\n".join([lines[0], lines[1], ",".join(cells), *lines[3:]]) + "\n")
        with pytest.raises(readers.TableFormatError) as info:
            readers.read_csv_table(p)
        assert info.value.row == 1 and info.value.column == col and str(p) in str(info.value)


def test_csv_missing_a_column_of_its_table_is_refused(tmp_path, table):
    p = _written(tmp_path, table, "csv")
    table.drop(columns="J").to_csv(p, index=False, lineterminator="\n")
    with pytest.raises(readers.TableFormatError, match="lacks the columns") as info:
        readers.read_csv_table(p)
    assert info.value.column == "J"


def test_csv_without_companion_json_uses_the_schema(tmp_path, table):
    p = writers.write_table(table, tmp_path, "alone", ("csv",))["csv"]
    pd.testing.assert_frame_equal(readers.read_csv_table(p), table)
    p.write_text(p.read_text().replace("True", "yes", 1))
    with pytest.raises(readers.TableFormatError, match="True or False"):
        readers.read_csv_table(p)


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
    with pytest.raises(readers.TableFormatError, match=match) as info:
        readers.read_json_table(p)
    assert info.value.row == 1 and info.value.column == column and str(p) in str(info.value)


def test_json_table_damaged_as_a_whole_is_refused(tmp_path, table):
    p = _written(tmp_path, table, "json")
    text = p.read_text()
    data = json.loads(text)
    p.write_text(text[: len(text) // 2])
    with pytest.raises(readers.TableFormatError, match=r"not valid JSON \(line \d+") as info:
        readers.read_json_table(p)
    assert str(p) in str(info.value)
    p.write_bytes(text.encode()[:40] + b"\xff\xfe" + text.encode()[40:])
    with pytest.raises(readers.TableFormatError, match="not UTF-8"):
        readers.read_json_table(p)
    data["rows"].pop()
    p.write_text(json.dumps(data))
    with pytest.raises(readers.TableFormatError, match="has 2 rows, its metadata says 3"):
        readers.read_json_table(p)
    del data["metadata"]["columns"]["J"]
    data["metadata"]["n_rows"] = 2
    p.write_text(json.dumps(data))
    with pytest.raises(readers.TableFormatError, match="not in the metadata"):
        readers.read_json_table(p)
    data = json.loads(text)
    data["metadata"]["columns"]["success"]["type"] = "float"
    p.write_text(json.dumps(data))
    with pytest.raises(readers.TableFormatError, match="schema documents 'bool'"):
        readers.read_json_table(p)
    p.write_text("[1, 2]")
    with pytest.raises(gb.InvalidParameterError, match="not a gyroblock JSON table"):
        readers.read_json_table(p)
    assert issubclass(readers.TableFormatError, gb.GyroblockError) and issubclass(readers.TableFormatError, ValueError)


def test_bad_arguments(tmp_path):
    with pytest.raises(gb.InvalidParameterError, match="must end in"):
        readers.read_table(tmp_path / "x.xlsx")


# --------------------------------------------------------------------------------------------
# hostile files: the readers refuse what gyroblock does not write, naming file, field and expectation


def test_infinities_round_trip_exactly(tmp_path, table):
    table.loc[0, "J"] = math.inf
    table.loc[1, "J"] = -math.inf
    table.at[2, "eigenvalues"] = (complex(math.inf, -math.inf), complex(-1.0, math.nan), complex(0.5, 0))
    files = writers.write_table(table, tmp_path, "t", ("csv", "json"), date=DATE)
    rows = json.loads(files["json"].read_text())["rows"]
    assert [r["J"] for r in rows] == ["inf", "-inf", 1.0 / 3.0]  # the documented encoding; NaN stays null
    assert rows[2]["eigenvalues"][:2] == [["inf", "-inf"], [-1.0, None]]
    for fmt in ("json", "csv"):
        back = readers.read_table(files[fmt])
        pd.testing.assert_frame_equal(back, table)
        assert back["J"].tolist()[:2] == [math.inf, -math.inf]


def test_a_csv_with_a_utf8_bom_is_read(tmp_path, table):
    """Spreadsheets write "CSV UTF-8" with a byte-order mark: it is an encoding mark, not content."""
    files = writers.write_table(table, tmp_path, "t", ("csv", "json"), date=DATE)
    for p in (files["csv"], files["json"]):
        p.write_bytes(b"\xef\xbb\xbf" + p.read_bytes())
    for fmt in ("csv", "json"):
        pd.testing.assert_frame_equal(readers.read_table(files[fmt]), table)
    files["json"].unlink()
    pd.testing.assert_frame_equal(readers.read_csv_table(files["csv"]), table)
    odd = tmp_path / "odd.csv"  # an undocumented first column (read as pandas infers it)
    odd.write_bytes(b"\xef\xbb\xbfzz,J\n1,2.5\n")
    assert readers.read_csv_table(odd).to_dict("list") == {"zz": [1], "J": [2.5]}


@pytest.mark.parametrize("n_rows", ["3", 3.0, True, -1, None])
def test_a_row_count_of_the_wrong_type_is_refused(tmp_path, table, n_rows):
    files = writers.write_table(table, tmp_path, "t", ("csv", "json"), date=DATE)
    data = json.loads(files["json"].read_text())
    data["metadata"]["n_rows"] = n_rows
    files["json"].write_text(json.dumps(data))
    for fmt in ("json", "csv"):  # the CSV is checked against the JSON beside it
        with pytest.raises(readers.TableFormatError, match="'n_rows' must be a non-negative integer") as info:
            readers.read_table(files[fmt])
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
    with pytest.raises(readers.TableFormatError, match="duplicate key") as info:
        readers.read_json_table(p)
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
    with pytest.raises(readers.TableFormatError, match=token.lstrip("-")) as info:
        readers.read_json_table(p)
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
    with pytest.raises(readers.TableFormatError, match="range") as info:
        readers.read_json_table(p)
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
    with pytest.raises(readers.TableFormatError) as info:
        readers.read_csv_table(p)
    assert (info.value.row, info.value.column) == (1, column) and "expected" in str(info.value)
    assert "0" * 60 not in str(info.value)


# --------------------------------------------------------------------------------------------
# the estimator tables: the tuning as a value and its unit, and the earlier form


def test_an_estimator_table_round_trips_with_its_tuning_unit(tmp_path):
    t = estimator_sample_table()
    paths = writers.write_table(t, tmp_path, "est", ("csv", "json"), date=DATE)
    for p in paths.values():
        back = readers.read_table(p)
        assert list(back.columns) == list(t.columns)
        assert list(back["tuning_unit"]) == ["", "Hz", "rad^2/s^3"] and back["runs"].dtype == "int64"
        assert math.isnan(back["tuning"][0]) and list(back["tuning"][1:]) == [50.0, 1e-6]


def test_an_estimator_csv_of_the_earlier_form_gets_its_units(tmp_path):
    """The earlier form: tuning and tuning_name, no tuning_unit (as notebook 07 wrote it with pandas)."""
    old = estimator_sample_table().drop(columns="tuning_unit")
    path = tmp_path / "old.csv"
    path.write_text(old.to_csv(index=False))
    back = readers.read_csv_table(path)
    assert list(back.columns) == list(estimator_sample_table().columns)
    assert list(back["tuning_unit"]) == ["", "Hz", "rad^2/s^3"] and list(back["tuning"][1:]) == [50.0, 1e-6]
    # a tuning whose unit gyroblock does not know is refused by name, not read as a unit-less number
    path.write_text(old.assign(tuning_name=["", "cutoff_hz", "gain"]).to_csv(index=False))
    with pytest.raises(readers.TableFormatError, match=r"row 2, column 'tuning_name'.*'gain'"):
        readers.read_csv_table(path)
