"""Writing and reading the export tables: CSV, JSON (with metadata), LaTeX and Markdown.

Every file is written atomically (:func:`atomic_write`): a temporary file in the target folder,
then :func:`os.replace`, so an error or an interrupt never leaves a half-written file.
:func:`read_json_table` and :func:`read_csv_table` read them back with the same numbers (complex
eigenvalues included; NaN where NaN was).
"""

from __future__ import annotations

import io
import json
import math
import os
import platform
import tempfile
from collections.abc import Callable, Iterable, Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import casadi
import numpy as np
import pandas as pd
import scipy

from ..errors import InvalidParameterError
from ..version import __version__
from .schema import BOOL_COLUMNS, COLUMNS, COMPLEX_COLUMNS, LATEX_LABELS, MARKDOWN_LABELS, STR_COLUMNS

__all__ = [
    "FORMATS", "JSON_SCHEMA_VERSION", "atomic_write", "atomic_write_text", "check_formats", "check_writable",
    "format_cell", "format_complex_list", "iso_date", "parse_complex_list", "read_csv_table", "read_json_table",
    "read_table", "table_metadata", "to_csv_text", "to_json_text", "to_latex_text", "to_markdown_text", "versions",
    "write_table",
]

#: the file formats written by :func:`write_table`
FORMATS = ("csv", "json", "tex", "md")

#: version of the JSON layout written by :func:`to_json_text`
JSON_SCHEMA_VERSION = 1


def format_cell(col: str, v: Any) -> str:
    """Human formatting of one cell for LaTeX / Markdown (NaN -> '')."""
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating, int, np.integer)):
        x = float(v)
        if not math.isfinite(x):
            return ""
        if col.endswith("_deg"):
            return f"{x:.3f}"
        if col == "closed_form_gap":
            return "0" if abs(x) < 1e-9 else f"{x:.2e}"
        if col in ("settling_time_s", "settling_time_2pct_s", "gyro_settling_time_s"):
            return f"{x * 1e3:.2f}"
        if col.endswith("_pct"):
            return f"{x:.1f}" if abs(x) >= 0.1 else f"{x:.2g}"
        if col in ("J", "J_lqr"):
            return f"{x:.4f}" if abs(x) < 1e4 else f"{x:.4e}"
        if col == "settling_ratio":
            return f"{x:.2f}"
        if col in ("sigma_min_output", "sigma_min_input", "max_real_eig"):
            return f"{x:.4f}" if abs(x) >= 1e-3 else f"{x:.3e}"
        return f"{x:.6g}"
    if isinstance(v, (tuple, list)):
        return format_complex_list(v)
    return str(v)


# --------------------------------------------------------------------------------------------
# complex lists


def format_complex_list(values: Any) -> str:
    """``(z1, z2, ...)`` as ``'re+imj;re+imj;...'`` with shortest round-trip floats; None -> ''."""
    if values is None or (isinstance(values, float) and math.isnan(values)):
        return ""
    parts = []
    for z in values:
        z = complex(z)
        parts.append(f"{z.real!r}{z.imag:+}j")
    return ";".join(parts)


def parse_complex_list(text: Any) -> tuple[complex, ...] | None:
    """Inverse of :func:`format_complex_list`: '' or NaN -> None."""
    if text is None or (isinstance(text, float) and math.isnan(text)) or str(text).strip() == "":
        return None
    try:
        return tuple(complex(p.strip()) for p in str(text).split(";"))
    except ValueError as exc:
        raise InvalidParameterError(f"eigenvalues must be 're+imj;...' text, got {text!r}") from exc


# --------------------------------------------------------------------------------------------
# atomic writes


def atomic_write(path: str | Path, write: Callable[[io.TextIOBase], Any], encoding: str = "utf-8") -> Path:
    """Write a text file atomically: ``write(fh)`` into a temporary file beside it, then rename.

    The temporary file (``.<name>.<random>.tmp`` in the same folder, so the rename stays on one
    file system) is removed if ``write`` raises or the process is interrupted
    (``KeyboardInterrupt``): ``path`` then either keeps its previous content or does not exist.

    Parameters
    ----------
    path : str or Path
        The target file; its folder must exist.
    write : callable
        Called with the open text file.

    Returns
    -------
    Path
        ``path``.
    """
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "w", encoding=encoding, newline="") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _file_mode())  # mkstemp creates 0600; give the file the usual permissions
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return target


def _file_mode() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write_text(path: str | Path, text: str) -> Path:
    """:func:`atomic_write` of a string."""
    return atomic_write(path, lambda fh: fh.write(text))


def check_writable(folder: str | Path) -> Path:
    """Create ``folder`` (and parents) if needed and check that a file can be written in it.

    Writes and removes a probe file; raises :class:`OSError` (not writable, a file in the way)
    before any work is done, so that commands fail fast and leave nothing behind.
    """
    out = Path(folder).expanduser()
    anc = out
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise NotADirectoryError(f"cannot use output folder {str(out)!r}: {str(anc)!r} is a file, not a folder")
    out.mkdir(parents=True, exist_ok=True)
    fd, probe = tempfile.mkstemp(prefix=".gyroblock-write-test.", dir=out)
    os.close(fd)
    os.unlink(probe)
    return out


# --------------------------------------------------------------------------------------------
# serialization


def _json_scalar(v: Any) -> Any:
    if v is None:
        return None
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        x = float(v)
        return x if math.isfinite(x) else None
    if isinstance(v, (complex, np.complexfloating)):
        return [_json_scalar(v.real), _json_scalar(v.imag)]
    if isinstance(v, np.ndarray):
        return [_json_scalar(x) for x in v.tolist()]
    if isinstance(v, (list, tuple)):
        return [_json_scalar(x) for x in v]
    if isinstance(v, Mapping):
        return {str(k): _json_scalar(x) for k, x in v.items()}
    if isinstance(v, float) and math.isnan(v):
        return None
    return v


def _kind(df: pd.DataFrame, col: str) -> str:
    """Type of a column for the JSON metadata: complex_list, bool, int, float or str."""
    if col in COMPLEX_COLUMNS:
        return "complex_list"
    s = df[col]
    if pd.api.types.is_bool_dtype(s):
        return "bool"
    if pd.api.types.is_integer_dtype(s):
        return "int"
    if pd.api.types.is_float_dtype(s):
        return "float"
    vals = [v for v in s if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if vals and all(isinstance(v, (tuple, list)) for v in vals):
        return "complex_list"
    if vals and all(isinstance(v, (bool, np.bool_)) for v in vals):
        return "bool"
    return "str"


def versions() -> dict[str, str]:
    """Versions of gyroblock, Python and the numerical dependencies."""
    return {"gyroblock": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "casadi": casadi.__version__, "pandas": pd.__version__}


def iso_date(date: Any = None) -> str:
    """``date`` (default now) as ISO 8601 UTC, seconds precision, e.g. ``2026-12-13T09:00:00Z``."""
    if date is None:
        return datetime.now(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    if isinstance(date, datetime):
        d = date if date.tzinfo else date.replace(tzinfo=UTC)
        return d.astimezone(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    return str(date)


def table_metadata(
    df: pd.DataFrame,
    table: str = "",
    parameters: Mapping[str, Any] | None = None,
    convention: str = "physical",
    weights: Any = (1.0, 1.0, 1.0),
    date: Any = None,
) -> dict[str, Any]:
    """The metadata block of a JSON table.

    Parameters
    ----------
    df : DataFrame
        The table (its ``attrs["parameters"]`` are used when ``parameters`` is None).
    table : str
        Table name ("orientation", "designs", "sweep", ...).
    parameters : mapping, optional
        How the table was computed.
    convention : str
        Convention of the rows ("physical"; the designs table also has a per-row column).
    weights : sequence of 3 float
    date : datetime or str, optional
        Date of the computation (default: now, ISO 8601 UTC); injectable for reproducible files.
    """
    params = dict(df.attrs.get("parameters", {})) if parameters is None else dict(parameters)
    return {
        "table": table,
        "schema_version": JSON_SCHEMA_VERSION,
        "versions": versions(),
        "date": iso_date(date),
        "convention": convention,
        "weights": [float(a) for a in weights],
        "parameters": _json_scalar(params),
        "columns": {c: {"description": COLUMNS.get(c, ""), "type": _kind(df, c)} for c in df.columns},
    }


def to_json_text(df: pd.DataFrame, metadata: Mapping[str, Any] | None = None) -> str:
    """The table as JSON: ``{"metadata": {...}, "rows": [{column: value}, ...]}``.

    NaN and inf become null, complex numbers [re, im] pairs, a complex list a list of pairs.
    """
    meta = dict(metadata) if metadata is not None else table_metadata(df)
    meta.setdefault("columns", {c: {"description": COLUMNS.get(c, ""), "type": _kind(df, c)} for c in df.columns})
    rows = [{c: _json_scalar(v) for c, v in zip(df.columns, rec)} for rec in df.itertuples(index=False, name=None)]
    return json.dumps({"metadata": _json_scalar(meta), "rows": rows}, indent=1, allow_nan=False) + "\n"


def to_csv_text(df: pd.DataFrame) -> str:
    """The table as CSV: every column, floats in round-trip precision, NaN as empty cells."""
    out = df.copy()
    for c in out.columns:
        if c in COMPLEX_COLUMNS or _kind(df, c) == "complex_list":
            out[c] = [format_complex_list(v) for v in out[c]]
    return out.to_csv(index=False, lineterminator="\n")


def _numeric(df: pd.DataFrame, col: str) -> bool:
    """Right-aligned in LaTeX / Markdown: numeric, not boolean."""
    s = df[col]
    return bool(pd.api.types.is_numeric_dtype(s) and not pd.api.types.is_bool_dtype(s))


def _latex_escape(text: str) -> str:
    repl = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{",
            "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}
    return "".join(repl.get(ch, ch) for ch in text)


def to_latex_text(df: pd.DataFrame, columns: Sequence[str] | None = None, caption: str | None = None,
                  longtable: bool | None = None) -> str:
    """The table as LaTeX with booktabs rules (``\\toprule``, ``\\midrule``, ``\\bottomrule``).

    Needs ``\\usepackage{booktabs}`` (and ``longtable`` for long tables: by default used above
    40 rows). Angles with 3 decimals, J with 5 significant digits, settling times in ms; text
    escaped (underscores, percent signs...); NaN cells empty.
    """
    cols = [c for c in (columns or list(df.columns)) if c in df.columns]
    long = len(df) > 40 if longtable is None else bool(longtable)
    align = "".join("r" if _numeric(df, c) else "l" for c in cols)
    head = " & ".join(LATEX_LABELS.get(c, _latex_escape(c)) for c in cols) + r" \\"
    lines = []
    if long:
        lines += [rf"\begin{{longtable}}{{{align}}}"]
        if caption:
            lines += [rf"\caption{{{_latex_escape(caption)}}}\\"]
        lines += [r"\toprule", head, r"\midrule", r"\endfirsthead", r"\toprule", head, r"\midrule", r"\endhead",
                  r"\bottomrule", r"\endfoot"]
    else:
        lines += [r"\begin{table}[htbp]", r"\centering"]
        if caption:
            lines += [rf"\caption{{{_latex_escape(caption)}}}"]
        lines += [rf"\begin{{tabular}}{{{align}}}", r"\toprule", head, r"\midrule"]
    for rec in df[cols].itertuples(index=False, name=None):
        lines.append(" & ".join(_latex_escape(format_cell(c, v)) for c, v in zip(cols, rec)) + r" \\")
    if long:
        lines += [r"\end{longtable}"]
    else:
        lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines) + "\n"


def to_markdown_text(df: pd.DataFrame, columns: Sequence[str] | None = None, caption: str | None = None) -> str:
    """The table as a Markdown pipe table (formatted like :func:`to_latex_text`; '|' escaped)."""
    cols = [c for c in (columns or list(df.columns)) if c in df.columns]

    def cell(s: str) -> str:
        return s.replace("|", r"\|").replace("\n", " ")

    lines = [f"{caption}", ""] if caption else []
    lines.append("| " + " | ".join(cell(MARKDOWN_LABELS.get(c, c)) for c in cols) + " |")
    lines.append("|" + "|".join("---:" if _numeric(df, c) else "---" for c in cols) + "|")
    for rec in df[cols].itertuples(index=False, name=None):
        lines.append("| " + " | ".join(cell(format_cell(c, v)) for c, v in zip(cols, rec)) + " |")
    return "\n".join(lines) + "\n"


def _render(df: pd.DataFrame, fmt: str, metadata: Mapping[str, Any], display: Sequence[str] | None,
            caption: str | None) -> str:
    if fmt == "csv":
        return to_csv_text(df)
    if fmt == "json":
        return to_json_text(df, metadata)
    if fmt == "tex":
        return to_latex_text(df, display, caption)
    return to_markdown_text(df, display, caption)


def check_formats(formats: Iterable[str]) -> tuple[str, ...]:
    """``formats`` without duplicates, checked to be a non-empty subset of :data:`FORMATS`."""
    fs = tuple(dict.fromkeys(formats))
    bad = [f for f in fs if f not in FORMATS]
    if not fs or bad:
        raise InvalidParameterError(f"formats must be a non-empty subset of {FORMATS}, got {list(formats)!r}")
    return fs


def write_table(
    df: pd.DataFrame,
    folder: str | Path,
    stem: str,
    formats: Iterable[str] = FORMATS,
    *,
    metadata: Mapping[str, Any] | None = None,
    display_columns: Sequence[str] | None = None,
    caption: str | None = None,
    date: Any = None,
) -> dict[str, Path]:
    """Write ``df`` as ``folder/stem.<fmt>`` for each format, each file atomically.

    All formats are rendered in memory first, so a serialization error writes nothing; then each
    file is written with :func:`atomic_write`.

    Parameters
    ----------
    df : DataFrame
    folder : str or Path
        Created if absent.
    stem : str
        File name without extension.
    formats : iterable of {"csv", "json", "tex", "md"}
    metadata : mapping, optional
        JSON metadata block (default :func:`table_metadata` of ``df`` with ``date``).
    display_columns : sequence of str, optional
        Columns of the LaTeX and Markdown versions (default: all).
    caption : str, optional
        Caption of the LaTeX table and heading line of the Markdown one.

    Returns
    -------
    dict
        format -> written path.
    """
    fs = check_formats(formats)
    if not stem or Path(stem).name != stem:
        raise InvalidParameterError(f"stem must be a bare file name without folder, got {stem!r}")
    meta = table_metadata(df, stem, date=date) if metadata is None else metadata
    texts = {f: _render(df, f, meta, display_columns, caption) for f in fs}
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    return {f: atomic_write_text(out / f"{stem}.{f}", texts[f]) for f in fs}


# --------------------------------------------------------------------------------------------
# reading back


def _restore_types(df: pd.DataFrame, kinds: Mapping[str, str]) -> pd.DataFrame:
    for c in df.columns:
        k = kinds.get(c)
        if k is None:
            k = "complex_list" if c in COMPLEX_COLUMNS else None
        if k == "complex_list":
            df[c] = pd.Series([_to_complex_tuple(v) for v in df[c]], index=df.index, dtype=object)
        elif k == "float":
            df[c] = pd.Series([math.nan if v is None else float(v) for v in df[c]], index=df.index, dtype=float)
        elif k == "int":
            df[c] = df[c].astype("int64")
        elif k == "bool":
            df[c] = df[c].map(lambda v: v if isinstance(v, (bool, np.bool_)) else str(v) == "True").astype(bool)
        elif k == "str":
            df[c] = df[c].map(lambda v: "" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v))
            df[c] = df[c].astype(object)
    return df


def _to_complex_tuple(v: Any) -> tuple[complex, ...] | None:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return None
    if isinstance(v, str):
        return parse_complex_list(v)
    out = []
    for z in v:
        if isinstance(z, (list, tuple)):
            re_, im_ = (math.nan if p is None else float(p) for p in z)
            out.append(complex(re_, im_))
        else:
            out.append(complex(z))
    return tuple(out)


def read_json_table(path: str | Path) -> pd.DataFrame:
    """Read a table written by :func:`write_table` (JSON) back into a DataFrame.

    Column order and types come from the metadata block (null -> NaN in float columns, [re, im]
    pairs -> complex); the metadata is in ``df.attrs["metadata"]``.
    """
    data = json.loads(Path(path).read_text(encoding="utf-8"))
    if not isinstance(data, dict) or "rows" not in data or "metadata" not in data:
        raise InvalidParameterError(f"path {str(path)!r} is not a gyroblock JSON table (expected 'metadata' and 'rows')")
    meta = data["metadata"]
    cols = list(meta.get("columns", {}))
    kinds = {c: v.get("type", "str") for c, v in meta.get("columns", {}).items()}
    df = pd.DataFrame(data["rows"], columns=cols or None)
    df = _restore_types(df, kinds)
    df.attrs["metadata"] = meta
    return df


def read_csv_table(path: str | Path) -> pd.DataFrame:
    """Read a CSV table written by :func:`write_table` back (eigenvalues parsed to complex tuples).

    Empty cells are NaN in numeric columns and '' in text columns.
    """
    df = pd.read_csv(path, keep_default_na=False, na_values=[""])
    kinds = {}
    for c in df.columns:
        if c in COMPLEX_COLUMNS:
            kinds[c] = "complex_list"
        elif c in STR_COLUMNS:
            kinds[c] = "str"
        elif c in BOOL_COLUMNS:
            kinds[c] = "bool"
        elif c in COLUMNS:
            kinds[c] = "float"
    return _restore_types(df, kinds)


def read_table(path: str | Path) -> pd.DataFrame:
    """:func:`read_json_table` or :func:`read_csv_table` by the file's extension."""
    p = Path(path)
    if p.suffix == ".json":
        return read_json_table(p)
    if p.suffix == ".csv":
        return read_csv_table(p)
    raise InvalidParameterError(f"path must end in .json or .csv, got {str(path)!r}")
