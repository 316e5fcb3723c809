"""The table writers: CSV, JSON (with metadata), LaTeX and Markdown, rendered then committed.

* CSV: :meth:`pandas.DataFrame.to_csv` (every column, floats in round-trip precision, NaN as
  empty cells, complex lists as ``re+imj;...`` text).
* JSON: ``{"metadata": {...}, "rows": [...]}`` with :mod:`json` (pandas' ``to_json`` cannot
  write the metadata block, strict JSON without NaN, nor complex numbers as [re, im] pairs).
* LaTeX: :meth:`pandas.io.formats.style.Styler.to_latex` (booktabs rules; ``longtable`` above
  40 rows; ``p{}`` columns for text). Around it, hand-written: the font-size group of a
  longtable and the numbered notes under a table (Styler writes neither).
* Markdown: hand-written pipe tables (:meth:`pandas.DataFrame.to_markdown` needs the optional
  ``tabulate`` package, which gyroblock does not depend on).

LaTeX and Markdown carry an excerpt that fits a page (:class:`~gyroblock.reports.schema.Excerpt`,
cells formatted by :func:`~gyroblock.reports.cells.format_cell`); CSV and JSON carry every
column and row. JSON is strict: NaN is ``null`` and +-inf are the strings ``"inf"`` and
``"-inf"`` (:data:`JSON_INFINITIES`), so that every value round-trips.

:func:`render_table` gives every format's text in memory; :func:`write_table` renders first and
then writes the files as one commit (:func:`gyroblock.reports.commit.atomic_write_texts`), so a
serialization error writes nothing.
"""

from __future__ import annotations

import json
import math
import platform
import re
from collections.abc import Iterable, Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import casadi
import numpy as np
import pandas as pd
import scipy

from ..errors import InvalidParameterError
from ..version import __version__
from .cells import format_cell, format_complex_list
from .commit import atomic_write_texts
from .schema import COLUMNS, COMPLEX_COLUMNS, ESTIMATOR_COLUMNS, LATEX_LABELS, MARKDOWN_LABELS, Excerpt

__all__ = [
    "FORMATS", "JSON_INFINITIES", "JSON_SCHEMA_VERSION", "KINDS", "LATEX_PACKAGES", "LONGTABLE_ROWS",
    "MIRROR_NOTE", "NOTES_IN_FLOAT_CHARS", "QUIET_NOTES", "SOLVER_WORDS", "UNIT_CELLS", "check_formats",
    "excerpt_frames", "iso_date", "latex_cell", "latex_number", "latex_text", "markdown_text", "note_parts",
    "render_table", "table_files",
    "table_metadata", "to_csv_text", "to_json_text", "to_latex_text", "to_markdown_text", "versions", "write_table",
]

#: the file formats written by :func:`write_table`
FORMATS = ("csv", "json", "tex", "md")

#: version of the JSON layout written by :func:`to_json_text` (2: ``n_rows`` in the metadata;
#: 3: +-inf as the strings "inf" and "-inf", where version 2 wrote null)
JSON_SCHEMA_VERSION = 3

#: how JSON tables write the floats JSON has no number for (NaN is null)
JSON_INFINITIES = {"inf": math.inf, "-inf": -math.inf}

#: the column types of the JSON metadata
KINDS = ("bool", "int", "float", "str", "complex_list")

#: LaTeX packages the .tex files need
LATEX_PACKAGES = ("booktabs", "longtable", "amsmath")

#: a LaTeX excerpt longer than this many rows is a longtable (breaks across pages)
LONGTABLE_ROWS = 40

#: parts of a status that say nothing a reader needs (the solver succeeded): no note for them
QUIET_NOTES = frozenset({"", "ok", "Solve_Succeeded", "converged", "success"})

#: status words of a solver and what they say, in the notes
SOLVER_WORDS = {
    "Solved_To_Acceptable_Level": "the solver stopped at its acceptable, not its desired, tolerance "
                                  "(IPOPT: Solved_To_Acceptable_Level)",
}

#: a note that only repeats what the row's other note says (the status already says why there is no design)
_REPEATS = frozenset({"not simulated: no design"})
#: "mirror image of theta21 = X deg" (direct_design's status): said once for every row where X = 360 - theta21
_MIRROR = re.compile(r"^mirror image of theta21 = ([0-9.]+) deg$")
MIRROR_NOTE = "mirror image of the design at 360 deg - theta21 (the same J, eigenvalues and conditioning)"
#: the simulation's capped span, written with a ';' inside its brackets
_CAPPED = re.compile(r"\(span capped at ([^;()]*); auto: ([^()]*)\)")
#: "ok (what) (what else)": the words in brackets say something, "ok" does not
_OK_BRACKETS = re.compile(r"^(?:ok|converged) ((?:\([^()]*\) ?)+)$")

#: a number in e-notation as :func:`~gyroblock.reports.cells.format_cell` writes it
_E_NUMBER = re.compile(r"^([+-]?\d+(?:\.\d+)?)e([+-]\d+)$")

#: plain-text symbols of captions, and their Unicode in Markdown
_MARKDOWN_SYMBOLS = (
    (re.compile(r"\btheta21\b"), "θ²₁"), (re.compile(r"\btheta3\b"), "θ³"), (re.compile(r"\bN3\b"), "N³"),
    (re.compile(r"\bN1\b"), "N¹"), (re.compile(r"\bt_end\b"), "t_end"),
)

#: plain-text symbols of captions and notes, and their LaTeX (escaped text in, LaTeX out)
_LATEX_SYMBOLS = (
    (re.compile(r"\btheta21\b"), r"$\\theta^2_1$"), (re.compile(r"\btheta3\b"), r"$\\theta^3$"),
    (re.compile(r"\bN3\b"), r"$N^3$"), (re.compile(r"\bN1 = I\b"), r"$N^1 = I$"),
    (re.compile(r"\bN1 = diag\(1, -1, -1\)"), r"$N^1 = \\mathrm{diag}(1, -1, -1)$"),
    (re.compile(r"\ba = \("), r"$a$ = ("), (re.compile(r"t\\_end\b"), r"$t_{\\mathrm{end}}$"),
    (re.compile(r"\brank W < 3\b"), r"$\\operatorname{rank} W < 3$"),
)


#: unit cells (an estimator table's ``tuning_unit``) as LaTeX and as Markdown
UNIT_CELLS = {"rad^2/s^3": (r"rad$^2$/s$^3$", "rad²/s³")}


# --------------------------------------------------------------------------------------------
# serialization: JSON and CSV


def _json_scalar(v: Any) -> Any:
    if v is None:
        return None
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        x = float(v)
        if math.isnan(x):
            return None
        return x if math.isfinite(x) else ("inf" if x > 0 else "-inf")  # JSON_INFINITIES
    if isinstance(v, (complex, np.complexfloating)):
        return [_json_scalar(v.real), _json_scalar(v.imag)]
    if isinstance(v, np.ndarray):
        return [_json_scalar(x) for x in v.tolist()]
    if isinstance(v, (list, tuple)):
        return [_json_scalar(x) for x in v]
    if isinstance(v, Mapping):
        return {str(k): _json_scalar(x) for k, x in v.items()}
    return v


def _kind(df: pd.DataFrame, col: str) -> str:
    """Type of a column for the JSON metadata: one of :data:`KINDS`."""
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


def _columns_meta(df: pd.DataFrame) -> dict[str, dict[str, str]]:
    return {c: {"description": COLUMNS.get(c, ESTIMATOR_COLUMNS.get(c, "")), "type": _kind(df, c)} for c in df.columns}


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

    Returns
    -------
    dict
        ``table, schema_version, versions, date, convention, weights, parameters, n_rows,
        columns`` (name -> description and type).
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
        "n_rows": len(df),
        "columns": _columns_meta(df),
    }


def to_json_text(df: pd.DataFrame, metadata: Mapping[str, Any] | None = None) -> str:
    """The table as JSON: ``{"metadata": {...}, "rows": [{column: value}, ...]}``.

    Strict JSON (no NaN or Infinity tokens): NaN becomes null, +-inf the strings ``"inf"`` and
    ``"-inf"`` (:data:`JSON_INFINITIES`, in the metadata too), complex numbers [re, im] pairs, a
    complex list a list of pairs; the metadata's ``columns`` and ``n_rows`` always describe ``df``.
    """
    meta = dict(metadata) if metadata is not None else table_metadata(df)
    meta["columns"] = _columns_meta(df)
    meta["n_rows"] = len(df)
    rows = [{c: _json_scalar(v) for c, v in zip(df.columns, rec)} for rec in df.itertuples(index=False, name=None)]
    return json.dumps({"metadata": _json_scalar(meta), "rows": rows}, indent=1, allow_nan=False) + "\n"


def to_csv_text(df: pd.DataFrame) -> str:
    """The table as CSV: every column, floats in round-trip precision, NaN as empty cells."""
    out = df.copy()
    for c in out.columns:
        if c in COMPLEX_COLUMNS or _kind(df, c) == "complex_list":
            out[c] = [format_complex_list(v) for v in out[c]]
    return out.to_csv(index=False, lineterminator="\n")


# --------------------------------------------------------------------------------------------
# excerpts: LaTeX and Markdown


def _numeric(s: pd.Series) -> bool:
    """Right-aligned in LaTeX / Markdown: numeric, not boolean."""
    return bool(pd.api.types.is_numeric_dtype(s) and not pd.api.types.is_bool_dtype(s))


def _integral(s: pd.Series) -> bool:
    """An angle column whose values are all whole numbers (a grid of whole degrees)."""
    if not _numeric(s) or not s.name or not str(s.name).endswith("_deg"):
        return False
    v = s.to_numpy(float)
    v = v[np.isfinite(v)]
    return bool(v.size) and bool(np.all(v == np.round(v)))


def _is_nan(v: Any) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))



def excerpt_frames(df: pd.DataFrame, excerpt: Excerpt) -> tuple[list[tuple[str, pd.DataFrame]], list[str]]:
    """The parts of an excerpt as DataFrames of formatted cells, and the numbered notes.

    Rows: every ``excerpt.every_deg`` of theta^2_1 (when set and at least one row matches).
    Columns of a part that ``df`` lacks are left out. The note column's distinct texts become
    notes 1, 2, ... (in order of first appearance) and the last part gets a column ``note`` with
    each row's number.

    Returns
    -------
    (list of (str, DataFrame), list of str)
        (title, cells) per part; the notes.
    """
    rows = df
    if excerpt.every_deg and "theta21_deg" in df.columns:
        th = df["theta21_deg"].to_numpy(float)
        keep = np.isclose(np.mod(th + 0.5 * excerpt.every_deg, excerpt.every_deg), 0.5 * excerpt.every_deg,
                          rtol=0, atol=1e-9)
        if keep.any():
            rows = df[keep]
    notes: list[str] = []
    numbers: list[str] = []
    nc = excerpt.note_column
    note_cols = [c for c in ((nc,) if isinstance(nc, str) else (nc or ())) if c in rows.columns]
    if note_cols:
        th = rows["theta21_deg"].to_numpy(float) if "theta21_deg" in rows.columns else np.full(len(rows), np.nan)
        for k, rec in enumerate(rows[note_cols].itertuples(index=False, name=None)):
            text = "; ".join(note_parts(rec, float(th[k])))
            if text and text not in notes:
                notes.append(text)
            numbers.append(str(notes.index(text) + 1) if text else "")
    parts = []
    for k, (title, cols) in enumerate(excerpt.parts):
        cells = {}
        for c in cols:
            if c == "row":
                cells[c] = [str(i + 1) for i in range(len(rows))]
                continue
            if c not in rows.columns:
                continue
            integer = _integral(rows[c])
            cells[c] = [format_cell(c, v, integer) for v in rows[c]]
        frame = pd.DataFrame(cells, index=range(len(rows)))
        if k == len(excerpt.parts) - 1 and numbers:
            frame["note"] = numbers
        frame.attrs["numeric"] = {c: c in ("note", "row") or _numeric(rows[c]) for c in frame.columns}
        parts.append((title, frame))
    return parts, notes


def note_parts(texts: Sequence[Any], theta21_deg: float = math.nan) -> list[str]:
    """What a row's note says: its status texts ``texts`` (NaN/None skipped) split at "; ", each part once,
    without the parts that say nothing.

    Dropped: a bare success (:data:`QUIET_NOTES`: "ok", "Solve_Succeeded", ...) and a part that repeats
    another (:data:`_REPEATS`: "not simulated: no design" beside the reason there is no design).
    Reworded: "ok (what)" -> "what"; a solver's words -> what they mean (:data:`SOLVER_WORDS`);
    "mirror image of theta21 = X deg" at theta21 = 360 - X -> :data:`MIRROR_NOTE` (one note for every
    mirrored row, not one per angle); the simulation's "(span capped at 2 s; auto: 5 s)" -> "(simulated
    span capped at 2 s, the automatic span being 5 s)".
    """
    parts: list[str] = []
    for v in texts:
        if _is_nan(v):
            continue
        text = _CAPPED.sub(r"(simulated span capped at \1, the automatic span being \2)", str(v).strip())
        m = _OK_BRACKETS.match(text)
        if m:
            text = "; ".join(re.findall(r"\(([^()]*)\)", m[1]))
        for part in text.split("; "):
            part = part.strip()
            mirror = _MIRROR.match(part)
            if mirror and abs((float(mirror[1]) + theta21_deg + 180.0) % 360.0 - 180.0) < 1e-6:
                part = MIRROR_NOTE
            if part not in QUIET_NOTES:
                parts.append(SOLVER_WORDS.get(part, part))
    parts = list(dict.fromkeys(parts))
    return [p for p in parts if p not in _REPEATS] if len(parts) > 1 else parts


def _latex_escape(text: str) -> str:
    repl = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{",
            "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}
    return "".join(repl.get(ch, ch) for ch in text)


def latex_number(text: str) -> str:
    """A number cell in LaTeX: e-notation as ``$1.4449 \\times 10^{5}$``, a plain number in math
    mode (a true minus sign), any other text unchanged."""
    m = _E_NUMBER.match(text)
    if m:
        return rf"${m[1]} \times 10^{{{int(m[2])}}}$"
    if re.fullmatch(r"[+-]?\d+(?:\.\d+)?", text) and text.startswith("-"):
        return f"${text}$"
    return text


def latex_text(text: str) -> str:
    """Plain text (a caption, a note) as LaTeX: escaped, with its symbols typeset
    (``theta21`` -> $\\theta^2_1$, ``N1 = I``, ``t_end``, ``rank W < 3``)."""
    out = _latex_escape(text)
    for pat, rep in _LATEX_SYMBOLS:
        out = pat.sub(rep, out)
    return out


def markdown_text(text: str) -> str:
    """Plain text (a caption) for Markdown, with its symbols as Unicode (``theta21`` -> θ²₁, ``N3`` -> N³)."""
    for plain, uni in _MARKDOWN_SYMBOLS:
        text = plain.sub(uni, text)
    return text


def latex_cell(text: str) -> str:
    """One formatted cell as LaTeX: a number typeset (:func:`latex_number`), a unit typeset
    (:data:`UNIT_CELLS`: ``rad^2/s^3`` -> rad$^2$/s$^3$), text escaped."""
    if text in UNIT_CELLS:
        return UNIT_CELLS[text][0]
    t = latex_number(text)
    return t if t != text or not text else _latex_escape(text)


def _excerpt_of(df: pd.DataFrame, columns: Sequence[str] | Excerpt | None) -> Excerpt:
    if isinstance(columns, Excerpt):
        return columns
    cols = tuple(c for c in (columns or list(df.columns)) if c in df.columns)
    return Excerpt(parts=(("", cols),))


def _caption(caption: str | None, title: str, k: int, n: int) -> str:
    parts = [p for p in (caption, title if n > 1 else "") if p]
    text = " - ".join(parts)
    if n > 1:
        text += f" ({k + 1}/{n})"
    return text


def to_latex_text(df: pd.DataFrame, columns: Sequence[str] | Excerpt | None = None, caption: str | None = None,
                  longtable: bool | None = None) -> str:
    """The table (or its excerpt) as LaTeX: booktabs rules, one table per part, numbered notes.

    Needs ``\\usepackage{booktabs, longtable, amsmath}`` (:data:`LATEX_PACKAGES`). Written by
    :meth:`pandas.io.formats.style.Styler.to_latex` (``p{}`` columns for text, cells escaped);
    a part longer than :data:`LONGTABLE_ROWS` rows is a ``longtable`` (``longtable=True/False``
    forces it). Numbers formatted by :func:`format_cell`; NaN cells empty.

    Parameters
    ----------
    df : DataFrame
    columns : sequence of str or Excerpt, optional
        Columns (one part) or an :class:`~gyroblock.reports.schema.Excerpt`; default all columns.
    caption : str, optional
    longtable : bool, optional
    """
    ex = _excerpt_of(df, columns)
    parts, notes = excerpt_frames(df, ex)
    widths = dict(ex.text_width_cm)
    out = [f"% gyroblock table: needs \\usepackage{{{','.join(LATEX_PACKAGES)}}}"]
    for k, (title, frame) in enumerate(parts):
        numeric = frame.attrs["numeric"]
        long = len(frame) > LONGTABLE_ROWS if longtable is None else bool(longtable)
        fmt = "".join("r" if numeric[c] else f"p{{{widths.get(c, 5.0):g}cm}}" for c in frame.columns)
        shown = frame.map(latex_cell).rename(columns={c: LATEX_LABELS.get(c, _latex_escape(c)) for c in frame.columns})
        sty = shown.style.hide(axis="index")
        cap = latex_text(_caption(caption, title, k, len(parts))) or None
        last = k == len(parts) - 1
        note_tex = _latex_notes(notes) if last and notes else ""
        if long:
            tex = sty.to_latex(column_format=fmt, hrules=True, environment="longtable", caption=cap)
            # Styler puts table styles inside the longtable (the first row); the font size must
            # be set around it: written here by hand, and the notes after it (they may break
            # across pages)
            out.append("{\\footnotesize\\setlength{\\tabcolsep}{3pt}\n" + tex.rstrip("\n") + "\n}\n" + note_tex)
        else:
            sty.set_table_styles([{"selector": "footnotesize", "props": ":;"},
                                  {"selector": "setlength", "props": ":{\\tabcolsep}{3pt};"}], overwrite=False)
            tex = sty.to_latex(column_format=fmt, hrules=True, caption=cap, position="!htbp",
                               position_float="centering")
            # pandas writes no table notes: short ones inside the float, long ones after it
            if note_tex and sum(map(len, notes)) <= NOTES_IN_FLOAT_CHARS:
                tex = tex.replace("\\end{table}", "\\par\\smallskip\n" + note_tex + "\\end{table}")
            elif note_tex:
                tex = tex.rstrip("\n") + "\n" + note_tex
            out.append(tex.rstrip("\n"))
    return "\n\n".join(out) + "\n"


#: notes longer than this (characters) are printed after the table, where they can break across pages
NOTES_IN_FLOAT_CHARS = 1200


def _latex_notes(notes: list[str]) -> str:
    """The numbered notes as an enumerate list (numbers 1, 2, ... as referenced from the rows)."""
    items = "\n".join(f"\\item {latex_text(n)}" for n in notes)
    return ("{\\footnotesize\\noindent Notes:\n"
            f"\\begin{{enumerate}}\\setlength{{\\itemsep}}{{0pt}}\n{items}\n\\end{{enumerate}}}}\n")


def to_markdown_text(df: pd.DataFrame, columns: Sequence[str] | Excerpt | None = None, caption: str | None = None) -> str:
    """The table (or its excerpt) as Markdown pipe tables, one per part, and the numbered notes.

    Hand-written: :meth:`pandas.DataFrame.to_markdown` needs the optional ``tabulate`` package.
    Cells formatted like :func:`to_latex_text` (the same columns and rows; a unit cell in Unicode,
    :data:`UNIT_CELLS`); '|' escaped.
    """
    ex = _excerpt_of(df, columns)
    parts, notes = excerpt_frames(df, ex)

    def cell(s: str) -> str:
        s = UNIT_CELLS[s][1] if s in UNIT_CELLS else s
        return s.replace("|", r"\|").replace("\n", " ")

    lines: list[str] = []
    for k, (title, frame) in enumerate(parts):
        head = markdown_text(_caption(caption, title, k, len(parts)))
        if head:
            lines += [head, ""]
        numeric = frame.attrs["numeric"]
        lines.append("| " + " | ".join(cell(MARKDOWN_LABELS.get(c, c)) for c in frame.columns) + " |")
        lines.append("|" + "|".join("---:" if numeric[c] else "---" for c in frame.columns) + "|")
        for rec in frame.itertuples(index=False, name=None):
            lines.append("| " + " | ".join(cell(v) for v in rec) + " |")
        lines.append("")
    if notes:
        lines += ["Notes:", ""] + [f"{k + 1}. {cell(markdown_text(n))}" for k, n in enumerate(notes)] + [""]
    return "\n".join(lines).rstrip("\n") + "\n"


# --------------------------------------------------------------------------------------------
# the files of a table: every format rendered, then one commit


def _render(df: pd.DataFrame, fmt: str, metadata: Mapping[str, Any], display: Sequence[str] | Excerpt | None,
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
    display_columns: Sequence[str] | Excerpt | None = None,
    caption: str | None = None,
    date: Any = None,
) -> dict[str, Path]:
    """Write ``df`` as ``folder/stem.<fmt>`` for each format, each file atomically.

    All formats are rendered in memory first, so a serialization error writes nothing; then the
    files are written as one commit with :func:`atomic_write_texts` (all new or all as before).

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
    display_columns : sequence of str or Excerpt, optional
        What the LaTeX and Markdown versions show (default: every column, every row).
    caption : str, optional
        Caption of the LaTeX table and heading line of the Markdown one.

    Returns
    -------
    dict
        format -> written path.
    """
    texts = render_table(df, stem, formats, metadata=metadata, display_columns=display_columns, caption=caption,
                         date=date)
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    paths = table_files(out, stem, texts)
    atomic_write_texts({paths[f]: texts[f] for f in texts})
    return paths


def table_files(folder: str | Path, stem: str, formats: Iterable[str]) -> dict[str, Path]:
    """format -> ``folder/stem.<format>``: where :func:`write_table` writes each format."""
    return {f: Path(folder) / f"{stem}.{f}" for f in formats}


def render_table(
    df: pd.DataFrame,
    stem: str,
    formats: Iterable[str] = FORMATS,
    *,
    metadata: Mapping[str, Any] | None = None,
    display_columns: Sequence[str] | Excerpt | None = None,
    caption: str | None = None,
    date: Any = None,
) -> dict[str, str]:
    """The texts :func:`write_table` writes: format -> file content (same arguments, no folder)."""
    fs = check_formats(formats)
    if not stem or Path(stem).name != stem:
        raise InvalidParameterError(f"stem must be a bare file name without folder, got {stem!r}")
    meta = table_metadata(df, stem, date=date) if metadata is None else metadata
    return {f: _render(df, f, meta, display_columns, caption) for f in fs}
