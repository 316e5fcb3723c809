"""The table readers: a CSV or JSON table read back and checked against its own metadata.

:func:`read_json_table` and :func:`read_csv_table` give the same numbers back (complex
eigenvalues included; NaN where NaN was, +-inf where +-inf was) and check the file against the
table's own metadata: the JSON against its metadata block (columns, their types, row count); the
CSV against its header, the field count of every record, the schema's column types, and, when a
JSON table of the same stem lies beside it listing the same columns, its row count. What
gyroblock does not write is refused rather than guessed: JSON with duplicate keys, ``NaN`` /
``Infinity`` tokens or numbers beyond the float range (Python's :mod:`json` accepts them all), an
``n_rows`` that is not a count, CSV numbers such as ``1_000``, `` 1.5``, ``nan`` or ``Infinity``
(Python's :func:`float` accepts them), integers beyond int64. A leading UTF-8 byte-order mark (as
spreadsheets write "CSV UTF-8") is dropped. A damaged or edited file raises
:class:`TableFormatError` naming the file, the offending row and column (or field) and what was
expected.

The formats read are those of :mod:`gyroblock.reports.writers` (:data:`~gyroblock.reports.writers.KINDS`,
:data:`~gyroblock.reports.writers.JSON_INFINITIES`).

An estimator comparison table of the earlier form — a ``tuning`` column (cutoffs in Hz and Kalman
q in rad^2/s^3 side by side) with ``tuning_name`` but no ``tuning_unit`` — is read into the
current form: its ``tuning_unit`` column is derived from ``tuning_name``
(:func:`gyroblock.robustness.estimator_comparison.tuning_unit`) and put after ``tuning``; the
numbers are unchanged.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import InvalidParameterError
from ..robustness.estimator_comparison import tuning_unit
from .cells import parse_complex_list, shown
from .schema import column_type
from .writers import JSON_INFINITIES, KINDS

__all__ = ["TableFormatError", "read_csv_table", "read_json_table", "read_table"]


class TableFormatError(InvalidParameterError):
    """A table file is damaged or is not what its metadata says (truncated, edited, wrong types).

    Attributes
    ----------
    path : str
        The file.
    row : int or None
        0-based data row (not counting the header), when one row is at fault.
    column : str or None
        The column at fault.
    """

    def __init__(self, path: Any, message: str, row: int | None = None, column: str | None = None) -> None:
        self.path = str(path)
        self.row = row
        self.column = column
        where = "".join([f", row {row}" if row is not None else "", f", column {column!r}" if column else ""])
        super().__init__(f"{self.path}{where}: {message}")


def _read_text(path: Path) -> str:
    """The file's text (UTF-8; a leading byte-order mark, as spreadsheets write it, is dropped)."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise TableFormatError(path, f"cannot be read: {exc.strerror or exc}") from exc
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        at = exc.start + (3 if raw.startswith(b"\xef\xbb\xbf") else 0)
        raise TableFormatError(path, f"is not UTF-8 text (byte {at}: {raw[at:at + 1]!r}); "
                                     "gyroblock writes UTF-8") from exc


# --------------------------------------------------------------------------------------------
# strict JSON: what Python's json accepts and gyroblock never writes is refused


class _Token:
    """A number token standard JSON has no value for (NaN, Infinity, 1e400): kept to be refused with its place."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text if len(self.text) <= 40 else f"{self.text[:20]}... ({len(self.text)} characters)"


class _Object(dict):
    """A parsed JSON object that remembers the keys it was given more than once."""

    duplicates: tuple[str, ...] = ()


def _pairs(items: list[tuple[str, Any]]) -> _Object:
    obj = _Object(items)
    if len(obj) != len(items):
        keys = [k for k, _ in items]
        obj.duplicates = tuple(dict.fromkeys(k for k in keys if keys.count(k) > 1))
    return obj


def _float_token(text: str) -> float | _Token:
    x = float(text)
    return x if math.isfinite(x) else _Token(text)


def _int_token(text: str) -> int | _Token:
    try:
        return int(text)
    except ValueError:  # more digits than int() converts
        return _Token(text)


def _label(where: Sequence[Any]) -> str:
    parts = [f"[{w}]" if isinstance(w, int) else (f".{w}" if k else str(w)) for k, w in enumerate(where)]
    return "".join(parts) or "the top level"


def _nonstandard(value: Any, where: list[Any]) -> tuple[list[Any], str] | None:
    """The first duplicate key or non-standard number in ``value`` (document order): (place, message)."""
    if isinstance(value, _Token):
        return where, (f"the non-standard JSON number {value!r} in {_label(where)}; expected a finite number "
                       "(gyroblock writes NaN as null and +-inf as the strings \"inf\" and \"-inf\")")
    if isinstance(value, dict):
        dups = getattr(value, "duplicates", ())
        if dups:
            return where + [dups[0]], (f"duplicate key {dups[0]!r} in {_label(where)} (a reader would silently take "
                                       "one of the values); expected each key once")
        for k, v in value.items():
            found = _nonstandard(v, where + [k])
            if found:
                return found
    elif isinstance(value, list):
        for i, v in enumerate(value):
            found = _nonstandard(v, where + [i])
            if found:
                return found
    return None


def _load_json(path: Path, text: str) -> Any:
    """Strict JSON: refuses duplicate keys and the tokens NaN, Infinity, -Infinity and numbers beyond float.

    Raises :class:`TableFormatError` naming the place: the row and column for a cell, the dotted
    field (``metadata.parameters.step``) elsewhere.
    """
    try:
        data = json.loads(text, object_pairs_hook=_pairs, parse_float=_float_token, parse_int=_int_token,
                          parse_constant=_Token)
        found = _nonstandard(data, [])
    except json.JSONDecodeError as exc:
        raise TableFormatError(path, f"is not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg}); "
                                     "truncated or edited?") from exc
    except RecursionError:
        raise TableFormatError(path, "nests arrays or objects too deeply to be a gyroblock table") from None
    if found:
        where, message = found
        in_rows = len(where) >= 2 and where[0] == "rows" and isinstance(where[1], int)
        raise TableFormatError(path, message, where[1] if in_rows else None,
                               str(where[2]) if in_rows and len(where) >= 3 else None)
    return data


# --------------------------------------------------------------------------------------------
# JSON tables


def _n_rows(path: Path, meta: Mapping[str, Any]) -> int | None:
    """The metadata's row count (None when the field is absent, as in files of schema version 1)."""
    if "n_rows" not in meta:
        return None
    n = meta["n_rows"]
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise TableFormatError(path, f"metadata field 'n_rows' must be a non-negative integer (the number of rows), "
                                     f"got {shown(n)} of type {type(n).__name__}")
    return n


#: the int64 range of an int column
_INT64 = (-(2**63), 2**63 - 1)


def _json_number(v: Any) -> float | None:
    """A float cell or part of a JSON table as a float: null -> NaN, "inf"/"-inf" -> +-inf; None if not a number."""
    if v is None:
        return math.nan
    if isinstance(v, str):
        return JSON_INFINITIES.get(v)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        return float(v)
    except OverflowError:  # an integer token beyond the float range
        return None


def _json_cell(path: Path, k: int, c: str, kind: str, v: Any) -> Any:
    """One JSON cell checked against its column type and converted."""
    def bad(expected: str) -> TableFormatError:
        return TableFormatError(path, f"expected {expected} for a {kind} column, got {shown(v)}", k, c)

    if kind == "bool":
        if not isinstance(v, bool):
            raise bad("true or false")
        return v
    if kind == "int":
        if isinstance(v, bool) or not isinstance(v, int):
            raise bad("an integer")
        if not _INT64[0] <= v <= _INT64[1]:
            raise bad("an integer within the int64 range")
        return v
    if kind == "float":
        x = _json_number(v)
        if x is None:
            big = isinstance(v, int) and not isinstance(v, bool)
            raise bad("a number within the float range (|x| < 1.8e308)" if big else
                      'a number or null (or "inf", "-inf")')
        return x
    if kind == "str":
        if v is None:
            return ""
        if not isinstance(v, str):
            raise bad("text or null")
        return v
    # complex_list
    if v is None:
        return None
    if not isinstance(v, list) or not all(isinstance(z, list) and len(z) == 2 for z in v):
        raise bad("null or a list of [re, im] pairs")
    parts = [[_json_number(p) for p in z] for z in v]
    if any(p is None for z in parts for p in z):
        raise bad('null or a list of [re, im] pairs of numbers within the float range, null or "inf", "-inf"')
    return tuple(complex(re_, im) for re_, im in parts)


def _check_documented_type(path: Path, c: str, kind: str) -> None:
    """A documented column must keep its type (int and float may stand for each other)."""
    want = column_type(c)
    if want is None or want == kind or {want, kind} <= {"int", "float"}:
        return
    raise TableFormatError(path, f"metadata gives type {kind!r}, the schema documents {want!r}", None, c)


def _frame(columns: Sequence[str], kinds: Mapping[str, str], data: dict[str, list[Any]]) -> pd.DataFrame:
    series = {}
    for c in columns:
        k = kinds[c]
        dtype = {"bool": bool, "int": "int64", "float": float}.get(k, object)
        series[c] = pd.Series(data[c], dtype=dtype)
    return pd.DataFrame(series, columns=list(columns))


def read_json_table(path: str | Path) -> pd.DataFrame:
    """Read a table written by :func:`write_table` (JSON) back into a DataFrame.

    Column order and types come from the metadata block (null -> NaN and ``"inf"``/``"-inf"`` ->
    +-inf in float columns, [re, im] pairs -> complex tuples); the metadata is in
    ``df.attrs["metadata"]``. The JSON must be standard: no duplicate keys, no ``NaN``,
    ``Infinity`` or numbers beyond the float range (Python's :mod:`json` accepts all of them).

    Raises
    ------
    TableFormatError
        Not UTF-8, not JSON (e.g. truncated), not standard JSON, not a gyroblock table, an
        ``n_rows`` that is not a count or differs from the number of rows, a row with a missing
        or an extra column, a cell of the wrong type (a non-bool in a bool column, a bool in a
        number column, an integer beyond int64, ...), or a documented column whose metadata type
        contradicts the schema.
    """
    p = Path(path)
    data = _load_json(p, _read_text(p))
    if not isinstance(data, dict) or not isinstance(data.get("rows"), list) or not isinstance(data.get("metadata"), dict):
        raise TableFormatError(p, "is not a gyroblock JSON table (expected 'metadata' and 'rows')")
    meta = data["metadata"]
    colmeta = meta.get("columns")
    if not isinstance(colmeta, dict) or not all(isinstance(v, dict) for v in colmeta.values()):
        raise TableFormatError(p, "metadata has no 'columns' block (name -> description and type)")
    cols = list(colmeta)
    kinds = {c: colmeta[c].get("type", "str") for c in cols}
    for c, k in kinds.items():
        if not isinstance(k, str) or k not in KINDS:
            raise TableFormatError(p, f"metadata gives the unknown type {shown(k)} (expected one of {KINDS})", None, c)
        _check_documented_type(p, c, k)
    rows = data["rows"]
    n = _n_rows(p, meta)
    if n is not None and n != len(rows):
        raise TableFormatError(p, f"has {len(rows)} rows, its metadata says {n} (truncated or edited?)")
    out: dict[str, list[Any]] = {c: [] for c in cols}
    want = set(cols)
    for k, r in enumerate(rows):
        if not isinstance(r, dict):
            raise TableFormatError(p, f"a row must be an object {{column: value}}, got {type(r).__name__}", k)
        if set(r) != want:
            missing = [c for c in cols if c not in r]
            extra = [c for c in r if c not in want]
            what = f"missing {missing}" if missing else f"columns not in the metadata {extra}"
            raise TableFormatError(p, what, k, (missing or extra)[0])
        for c in cols:
            out[c].append(_json_cell(p, k, c, kinds[c], r[c]))
    df = _with_tuning_unit(p, _frame(cols, kinds, out))
    df.attrs["metadata"] = dict(meta)
    return df


# --------------------------------------------------------------------------------------------
# CSV tables


#: a number as a CSV table writes it (Python's repr of a float, an int); also inf, -inf
_CSV_FLOAT = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][+-]?\d+)?")
_CSV_INT = re.compile(r"-?\d{1,19}")


def _csv_cell(path: Path, k: int, c: str, kind: str, v: str) -> Any:
    def bad(expected: str) -> TableFormatError:
        return TableFormatError(path, f"expected {expected} for a {kind} column, got {shown(v)}", k, c)

    if kind == "bool":
        if v not in ("True", "False"):
            raise bad("True or False")
        return v == "True"
    if kind == "int":
        if not _CSV_INT.fullmatch(v) or not _INT64[0] <= int(v) <= _INT64[1]:
            long = bool(re.fullmatch(r"-?\d+", v))
            raise bad("an integer within the int64 range" if long else "an integer (digits, an optional '-')")
        return int(v)
    if kind == "float":
        if v == "":
            return math.nan
        if v in ("inf", "-inf"):
            return float(v)
        if not _CSV_FLOAT.fullmatch(v):
            raise bad("a decimal number, inf, -inf or an empty cell (NaN)")
        x = float(v)
        if not math.isfinite(x):
            raise bad("a number within the float range (|x| < 1.8e308)")
        return x
    if kind == "complex_list":
        try:
            return parse_complex_list(v)
        except InvalidParameterError:
            raise bad("'re+imj;...' or an empty cell") from None
    return v


def _companion_metadata(p: Path, header: list[str]) -> dict[str, Any] | None:
    """The metadata of ``<stem>.json`` beside the CSV when it describes this table (same columns)."""
    j = p.with_suffix(".json")
    if not j.is_file():
        return None
    try:
        meta = _load_json(j, _read_text(j)).get("metadata", {})
        cols = list(meta.get("columns", {}))
    except (TableFormatError, AttributeError, TypeError):  # not a table: the CSV is read on its own
        return None
    if cols == header:
        _n_rows(j, meta)
        return meta
    if set(header) < set(cols):  # the CSV lost columns that its table has
        missing = [c for c in cols if c not in header]
        raise TableFormatError(p, f"lacks the columns {missing} that its table has (metadata of {j.name})", None,
                               missing[0])
    return None


def read_csv_table(path: str | Path) -> pd.DataFrame:
    """Read a CSV table written by :func:`write_table` back (eigenvalues parsed to complex tuples).

    Empty cells are NaN in numeric columns and '' in text columns. Column types come from the
    metadata of a JSON table of the same stem beside the file when it lists the same columns,
    else from the schema (:func:`~gyroblock.reports.schema.column_type`); undocumented columns
    are read as pandas infers them. Numbers must be as gyroblock writes them: decimal (Python's
    ``repr``), ``inf``, ``-inf``; not ``1_000``, `` 1.5``, ``nan``, ``Infinity`` nor beyond the
    float (int64 for int columns) range. A leading UTF-8 byte-order mark is dropped. An estimator
    table of the earlier form gets its ``tuning_unit`` column (module docstring).

    Raises
    ------
    TableFormatError
        Not UTF-8, no trailing newline (truncated), a record with another number of fields than
        the header, duplicate column names, a cell of the wrong type (e.g. ``1`` in a bool
        column, ``True`` in a number column), a number written otherwise, fewer columns or rows
        than the companion JSON's metadata says, or a companion whose ``n_rows`` is not a count.
    """
    p = Path(path)
    text = _read_text(p)
    if not text:
        raise TableFormatError(p, "is empty")
    if not text.endswith("\n"):
        raise TableFormatError(p, "does not end with a newline: truncated?")
    records = list(csv.reader(io.StringIO(text, newline="")))
    header = records[0]
    if len(set(header)) != len(header):
        dup = next(c for c in header if header.count(c) > 1)
        raise TableFormatError(p, "has a duplicate column name", None, dup)
    for k, rec in enumerate(records[1:]):
        if len(rec) != len(header):
            raise TableFormatError(p, f"has {len(rec)} fields, the header {len(header)} (truncated or edited?)", k)
    meta = _companion_metadata(p, header)
    body = records[1:]
    n = _n_rows(p.with_suffix(".json"), meta) if meta is not None else None
    if n is not None and n != len(body):
        raise TableFormatError(p, f"has {len(body)} rows, the metadata of {p.with_suffix('.json').name} says "
                                  f"{n} (truncated or edited?)")
    kinds: dict[str, str] = {}
    for c in header:
        k = (meta["columns"][c].get("type") if meta is not None else None) or column_type(c)
        kinds[c] = k if isinstance(k, str) and k in KINDS else "infer"
    data: dict[str, list[Any]] = {c: [] for c in header}
    for k, rec in enumerate(body):
        for c, v in zip(header, rec):
            data[c].append(v if kinds[c] == "infer" else _csv_cell(p, k, c, kinds[c], v))
    infer = [i for i, c in enumerate(header) if kinds[c] == "infer"]
    # by position, not by name: pandas renames some headers (empty ones to "Unnamed: 0")
    inferred = pd.read_csv(io.StringIO(text), header=None, skiprows=1, names=range(len(header)), usecols=infer,
                           keep_default_na=False, na_values=[""]) if infer else None
    series = {}
    for i, c in enumerate(header):
        if kinds[c] == "infer":
            series[c] = inferred[i] if inferred is not None else pd.Series([], dtype=object)
        else:
            dtype = {"bool": bool, "int": "int64", "float": float}.get(kinds[c], object)
            series[c] = pd.Series(data[c], dtype=dtype)
    return _with_tuning_unit(p, pd.DataFrame(series, columns=header))


# --------------------------------------------------------------------------------------------
# the earlier form of the estimator tables


def _with_tuning_unit(path: Path, df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with the ``tuning_unit`` column of an estimator table in the earlier form (module docstring)."""
    if "tuning" not in df.columns or "tuning_name" not in df.columns or "tuning_unit" in df.columns:
        return df
    units = []
    for k, name in enumerate(df["tuning_name"]):
        text = "" if name is None or (isinstance(name, float) and math.isnan(name)) else str(name)
        try:
            units.append(tuning_unit(text))
        except InvalidParameterError as exc:
            raise TableFormatError(path, f"has no known unit for its tuning: {exc}", k, "tuning_name") from None
    out = df.copy()
    out.insert(list(out.columns).index("tuning") + 1, "tuning_unit", pd.Series(units, index=out.index, dtype=object))
    return out


# --------------------------------------------------------------------------------------------
# either, by the file's extension


def read_table(path: str | Path) -> pd.DataFrame:
    """:func:`read_json_table` or :func:`read_csv_table` by the file's extension."""
    p = Path(path)
    if p.suffix == ".json":
        return read_json_table(p)
    if p.suffix == ".csv":
        return read_csv_table(p)
    raise InvalidParameterError(f"path must end in .json or .csv, got {str(path)!r}")
