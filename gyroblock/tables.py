"""Export tables: the optimal orientation over theta^2_1 and a summary of the named designs.

Two tables, one schema (:data:`COLUMNS`, name -> description with units):

* :func:`orientation_table` — the J-optimal orientation of gyro 3 at each theta^2_1 (1 deg steps
  by default, physical convention), from :func:`gyroblock.sweep`, each row simulated with the
  paper's step (:func:`gyroblock.simulate.simulate`) for its overshoot and settling times.
  Columns :data:`ORIENTATION_COLUMNS`.
* :func:`designs_table` — the named designs of :data:`NAMED_DESIGNS`: the paper's printed
  orientations evaluated as printed, the paper-printed-convention design that reproduces the
  printed A_ij, the J-optimal designs at the band edges, the joint optimum over theta^2_1 and
  theta^3, and the free six-angle design with its conditioning. Columns :data:`DESIGN_COLUMNS`.

Rows of failed designs have ``success`` False, a ``status`` saying why and NaN numbers; a
simulation that diverges says so in ``sim_status`` / ``sim_diverged`` with NaN metrics. Nothing
is filled in silently.

Both tables are written by :func:`write_table` / :func:`write_tables` as CSV, JSON (a metadata
block: versions, parameters, convention, weights, date), LaTeX (booktabs) and Markdown. Every
file is written atomically (:func:`atomic_write`): a temporary file in the target folder, then
:func:`os.replace`, so an error or an interrupt never leaves a half-written file.
:func:`read_json_table` and :func:`read_csv_table` read them back with the same numbers
(complex eigenvalues included; NaN where NaN was).
"""

from __future__ import annotations

import io
import json
import math
import os
import platform
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ._validate import finite_scalar, positive_scalar
from .errors import GyroblockError, InvalidParameterError

__all__ = [
    "COLUMNS",
    "COMPLEX_COLUMNS",
    "DESIGN_COLUMNS",
    "DISPLAY_COLUMNS",
    "FORMATS",
    "NAMED_DESIGNS",
    "ORIENTATION_COLUMNS",
    "SIM_COLUMNS",
    "TABLE_STEMS",
    "ExportResult",
    "NamedDesign",
    "SimulationSettings",
    "atomic_write",
    "atomic_write_text",
    "band_edges",
    "check_writable",
    "designs_table",
    "export_tables",
    "format_complex_list",
    "orientation_table",
    "overshoot_frame",
    "parse_complex_list",
    "read_csv_table",
    "read_json_table",
    "read_table",
    "schema",
    "simulate_row",
    "table_metadata",
    "theta21_grid",
    "to_csv_text",
    "to_json_text",
    "to_latex_text",
    "to_markdown_text",
    "write_table",
    "write_tables",
]

#: the file formats written by :func:`write_table`
FORMATS = ("csv", "json", "tex", "md")

#: file stems (without extension) of the two export tables
TABLE_STEMS = {"orientation": "orientation_table", "designs": "named_designs"}

#: version of the JSON layout written by :func:`to_json_text`
JSON_SCHEMA_VERSION = 1

# --------------------------------------------------------------------------------------------
# the schema

#: Every column of the export tables: name -> description (units in brackets).
COLUMNS: dict[str, str] = {
    "name": "identifier of the named design (designs table only)",
    "description": "what the named design is and how it was obtained (designs table only)",
    "convention": "'physical' (gyro 1 N^1 = I, full criterion (8)) or 'paper-printed' (gyro 1 at (180, 0, 0) deg, a_1 = 0)",
    "free": "angles optimized: 'theta3', 'theta21+theta3', 'gyro2+gyro3', or 'none' for an orientation evaluated as given",
    "a1": "weight a_1 of criterion (8) actually used [-]",
    "a2": "weight a_2 of criterion (8) [-]",
    "a3": "weight a_3 of criterion (8) [-]",
    "theta1_1_deg": "gyro 1 Euler angle theta^1_1 [deg] (designs table only)",
    "theta21_deg": "theta^2_1, the swept angle of gyro 2 [deg]",
    "theta2_2_deg": "theta^2_2 [deg] (0 for the paper's placement; free for 'gyro2+gyro3')",
    "theta2_3_deg": "theta^2_3 [deg] (90 for the paper's placement; free for 'gyro2+gyro3')",
    "theta3_1_deg": "gyro 3 Euler angle theta^3_1 (12) [deg]; NaN without a design",
    "theta3_2_deg": "gyro 3 Euler angle theta^3_2 [deg]",
    "theta3_3_deg": "gyro 3 Euler angle theta^3_3 [deg]",
    **{f"n3_{i}{j}": f"element ({i}, {j}) of N^3 (row {i}: {ax} axis of gyro 3 in the body frame U) [-]"
       for i, ax in zip((1, 2, 3), ("output", "input", "spin")) for j in (1, 2, 3)},
    "J": "transient cost J = trace(P), F^T P + P F + I + F^T diag(a) F = 0 (tau units) [-]; NaN if F is not Hurwitz",
    "J_lqr": "LQR lower bound trace(A) of the reduced problem (7) at theta^2_1 [-]; NaN where undefined (rank W < 3, free gyro 2)",
    "closed_form_gap": "J / J_lqr - 1 [-]: 0 where the closed form (10)-(12) realizes the LQR optimum",
    "realizable": "an admissible closed-form branch (10)-(12) exists at theta^2_1 (LQR gain exactly realizable)",
    "eigenvalues": "eigenvalues of the linearized inverse problem F (tau = (H/A) t units) [-]; "
                   "CSV: 're+imj;re+imj;re+imj', JSON: [[re, im], ...]; empty/null without a design",
    "max_real_eig": "largest real part of the eigenvalues of F (tau units) [-]; < 0 means stable",
    "sigma_min_output": "smallest singular value of M, the output-axis matrix (rows: output axes of the 3 gyros) [-]",
    "sigma_min_input": "smallest singular value of N_in, the input-axis matrix (rows: input axes) [-]",
    "min_singular_value": "conditioning bound imposed on sigma_min_output and sigma_min_input [-] (0: none)",
    "overshoot_1_pct": "overshoot sigma_1 of x_1 for the paper's step (0.10472 rad/s on each axis) [%]",
    "overshoot_2_pct": "overshoot sigma_2 of x_2 [%]",
    "overshoot_3_pct": "overshoot sigma_3 of x_3 [%]",
    "overshoot_mean_pct": "mean of sigma_1..3 [%] (the paper's Fig. 2)",
    "settling_time_s": "max_j settling time of x_j into the 5 % band [s]; NaN if not settled by sim_t_end_s",
    "settling_time_2pct_s": "max_j settling time of x_j into the 2 % band [s]",
    "gyro_settling_time_s": "max_i settling time of the classic readings -Q_i/H into 5 % of their steady state [s]",
    "settling_ratio": "gyro_settling_time_s / settling_time_s: how much faster x settles than the gyros [-]",
    "static_error_max_pct": "max_j |x_j(t_end) - w_j| / |w_j| [%] (integration error only)",
    "classic_error_max_pct": "max_i |classic reading error| of the gyros at steady state [%]",
    "sim_t_end_s": "simulated span [s] (auto: 12 time constants of the slowest eigenvalue, at least 0.1 s)",
    "sim_diverged": "the simulation diverged (unstable inverse problem, failed integration or growing error)",
    "sim_status": "'ok', or why simulation metrics are missing ('diverged: ...', 'not simulated: ...')",
    "success": "a verified optimal (or, for 'none', a stable) orientation exists for this row",
    "status": "solver status (IPOPT return status) or why there is no design",
}

#: columns of :func:`orientation_table`
ORIENTATION_COLUMNS = [
    "theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg",
    *[f"n3_{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)],
    "J", "J_lqr", "closed_form_gap", "realizable", "eigenvalues", "max_real_eig", "sigma_min_output",
    "sigma_min_input", "overshoot_1_pct", "overshoot_2_pct", "overshoot_3_pct", "overshoot_mean_pct",
    "settling_time_s", "settling_time_2pct_s", "gyro_settling_time_s", "settling_ratio", "static_error_max_pct",
    "classic_error_max_pct", "sim_t_end_s", "sim_diverged", "sim_status", "success", "status",
]

#: columns of :func:`designs_table`
DESIGN_COLUMNS = [
    "name", "description", "convention", "free", "a1", "a2", "a3", "theta1_1_deg", "theta21_deg", "theta2_2_deg",
    "theta2_3_deg", *[c for c in ORIENTATION_COLUMNS if c != "theta21_deg" and c not in ("success", "status")],
    "min_singular_value", "success", "status",
]

#: columns of the simulation part of a row
SIM_COLUMNS = [
    "overshoot_1_pct", "overshoot_2_pct", "overshoot_3_pct", "overshoot_mean_pct", "settling_time_s",
    "settling_time_2pct_s", "gyro_settling_time_s", "settling_ratio", "static_error_max_pct", "classic_error_max_pct",
    "sim_t_end_s", "sim_diverged", "sim_status",
]

#: columns holding a sequence of complex numbers
COMPLEX_COLUMNS = frozenset({"eigenvalues"})

_BOOL_COLUMNS = frozenset({"realizable", "sim_diverged", "success", "stable", "controllable"})
_STR_COLUMNS = frozenset({"name", "description", "convention", "free", "sim_status", "status"})

#: columns shown in the LaTeX and Markdown versions (CSV and JSON carry every column)
DISPLAY_COLUMNS = {
    "orientation": ["theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "J", "J_lqr", "closed_form_gap",
                    "max_real_eig", "sigma_min_output", "overshoot_mean_pct", "settling_time_s", "settling_ratio",
                    "success"],
    "designs": ["name", "convention", "free", "theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "J",
                "J_lqr", "closed_form_gap", "max_real_eig", "sigma_min_output", "sigma_min_input",
                "overshoot_mean_pct", "settling_ratio", "success", "status"],
}

_LATEX_LABELS = {
    "theta21_deg": r"$\theta^2_1$ (deg)", "theta2_2_deg": r"$\theta^2_2$ (deg)", "theta2_3_deg": r"$\theta^2_3$ (deg)",
    "theta3_1_deg": r"$\theta^3_1$ (deg)", "theta3_2_deg": r"$\theta^3_2$ (deg)", "theta3_3_deg": r"$\theta^3_3$ (deg)",
    "J": r"$J$", "J_lqr": r"$J_{\mathrm{lqr}}$", "closed_form_gap": r"$J/J_{\mathrm{lqr}} - 1$",
    "max_real_eig": r"$\max \operatorname{Re}\lambda$", "sigma_min_output": r"$\sigma_{\min}(M)$",
    "sigma_min_input": r"$\sigma_{\min}(N_{\mathrm{in}})$", "overshoot_mean_pct": r"$\bar\sigma$ (\%)",
    "settling_time_s": r"$t_{5\%}$ (ms)", "settling_ratio": r"gyro/$x$", "success": "ok",
}

_MD_LABELS = {
    "theta21_deg": "θ²₁ (deg)", "theta3_1_deg": "θ³₁ (deg)", "theta3_2_deg": "θ³₂ (deg)", "theta3_3_deg": "θ³₃ (deg)",
    "closed_form_gap": "J/J_lqr − 1", "max_real_eig": "max Re λ", "sigma_min_output": "σ_min(M)",
    "sigma_min_input": "σ_min(N_in)", "overshoot_mean_pct": "mean σ (%)", "settling_time_s": "t_5% (ms)",
    "settling_ratio": "gyro / x", "success": "ok",
}


def _fmt_cell(col: str, v: Any) -> str:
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
    import casadi
    import scipy

    from . import __version__

    return {"gyroblock": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "casadi": casadi.__version__, "pandas": pd.__version__}


def _iso_date(date: Any = None) -> str:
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
        "date": _iso_date(date),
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
    head = " & ".join(_LATEX_LABELS.get(c, _latex_escape(c)) for c in cols) + r" \\"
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
        lines.append(" & ".join(_latex_escape(_fmt_cell(c, v)) for c, v in zip(cols, rec)) + r" \\")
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
    lines.append("| " + " | ".join(cell(_MD_LABELS.get(c, c)) for c in cols) + " |")
    lines.append("|" + "|".join("---:" if _numeric(df, c) else "---" for c in cols) + "|")
    for rec in df[cols].itertuples(index=False, name=None):
        lines.append("| " + " | ".join(cell(_fmt_cell(c, v)) for c, v in zip(cols, rec)) + " |")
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


def _check_formats(formats: Iterable[str]) -> tuple[str, ...]:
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
    fs = _check_formats(formats)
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
        elif c in _STR_COLUMNS:
            kinds[c] = "str"
        elif c in _BOOL_COLUMNS:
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


# --------------------------------------------------------------------------------------------
# rows


@dataclass(frozen=True)
class SimulationSettings:
    """How each row is simulated (the paper's step on the three axes).

    Attributes
    ----------
    t_end : float or "auto"
        Span, s; "auto": :func:`gyroblock.simulate.auto_t_end` (x settles slowly near rank W < 3).
    n_points : int
        Output points.
    rtol, atol : float
        CVODES tolerances (those of :func:`gyroblock.simulate.overshoot_sweep`).
    amplitude : float
        Step of w on each axis, rad/s.
    """

    t_end: float | str = "auto"
    n_points: int = 4001
    rtol: float = 1e-8
    atol: float = 1e-11
    amplitude: float = 0.10472

    def __post_init__(self) -> None:
        if not (isinstance(self.t_end, str) and self.t_end == "auto"):
            object.__setattr__(self, "t_end", positive_scalar(self.t_end, "t_end"))
        if isinstance(self.n_points, bool) or not isinstance(self.n_points, (int, np.integer)) or self.n_points < 3:
            raise InvalidParameterError(f"n_points must be an integer >= 3, got {self.n_points!r}")
        object.__setattr__(self, "amplitude", positive_scalar(self.amplitude, "amplitude"))

    def as_dict(self) -> dict[str, Any]:
        return {"t_end": self.t_end, "n_points": int(self.n_points), "rtol": float(self.rtol),
                "atol": float(self.atol), "amplitude_rad_s": float(self.amplitude)}


def _nan_sim(status: str) -> dict[str, Any]:
    row: dict[str, Any] = {c: math.nan for c in SIM_COLUMNS}
    row["sim_diverged"] = False
    row["sim_status"] = status
    return row


def _maxf(v: Any) -> float:
    a = np.asarray(v, float)
    return float(np.max(a)) if a.size and np.all(np.isfinite(a)) else math.nan


def simulate_row(orientation: Any, settings: SimulationSettings = SimulationSettings()) -> dict[str, Any]:
    """The simulation columns (:data:`SIM_COLUMNS`) of one orientation: the paper's step response.

    Uses :func:`gyroblock.simulate.simulate`; a diverged simulation gives ``sim_diverged`` True,
    its status and NaN metrics.
    """
    from .simulate import auto_t_end, simulate, step_profile

    T = auto_t_end(orientation) if settings.t_end == "auto" else float(settings.t_end)
    try:
        s = simulate(orientation, None, step_profile(settings.amplitude), T, n_points=int(settings.n_points),
                     rtol=settings.rtol, atol=settings.atol)
    except GyroblockError as exc:
        return _nan_sim(f"not simulated: {type(exc).__name__}: {exc}") | {"sim_t_end_s": T}
    ce = np.abs(np.asarray(s.classic_error_pct, float))
    return {
        "overshoot_1_pct": float(s.overshoot_pct[0]), "overshoot_2_pct": float(s.overshoot_pct[1]),
        "overshoot_3_pct": float(s.overshoot_pct[2]), "overshoot_mean_pct": float(s.overshoot_mean_pct),
        "settling_time_s": _maxf(s.settling_time_s), "settling_time_2pct_s": _maxf(s.settling_time_2pct_s),
        "gyro_settling_time_s": float(np.nanmax(s.gyro_settling_time_s)) if np.any(np.isfinite(s.gyro_settling_time_s)) else math.nan,
        "settling_ratio": float(s.settling_ratio),
        "static_error_max_pct": _maxf(np.abs(s.static_error_pct)),
        "classic_error_max_pct": float(np.nanmax(ce)) if np.any(np.isfinite(ce)) else math.nan,
        "sim_t_end_s": float(T), "sim_diverged": bool(s.diverged), "sim_status": str(s.status),
    }


def _n3_columns(theta3_deg: Any) -> dict[str, float]:
    from .orientation import dcm

    th = np.asarray(theta3_deg, float)
    N = dcm(th) if np.all(np.isfinite(th)) else np.full((3, 3), np.nan)
    return {f"n3_{i + 1}{j + 1}": float(N[i, j]) for i in range(3) for j in range(3)}


def _eig_columns(ev: Any, ok: bool) -> dict[str, Any]:
    if ev is None:
        return {"eigenvalues": None, "max_real_eig": math.nan}
    e = np.asarray(ev, complex)
    if not ok or not np.all(np.isfinite(e)):
        return {"eigenvalues": None, "max_real_eig": math.nan}
    e = e[np.lexsort((e.imag, e.real))]
    return {"eigenvalues": tuple(complex(z) for z in e), "max_real_eig": float(np.max(e.real))}


def theta21_grid(start: float = 0.0, stop: float = 360.0, step: float = 1.0) -> np.ndarray:
    """``np.arange(start, stop, step)`` (stop excluded), validated: step > 0, start < stop, <= 100000 points."""
    a = finite_scalar(start, "start")
    b = finite_scalar(stop, "stop")
    h = positive_scalar(step, "step")
    if not a < b:
        raise InvalidParameterError(f"stop must be > start={a!r}, got {b!r}")
    n = math.ceil((b - a) / h - 1e-9)
    if n > 100_000:
        raise InvalidParameterError(f"step={h!r} gives {n} points on [{a!r}, {b!r}); expected at most 100000")
    return a + h * np.arange(n)


def orientation_table(
    theta21_deg: Any = None,
    *,
    weights: Any = (1.0, 1.0, 1.0),
    n_starts: int = 4,
    simulate: bool = True,
    sim: SimulationSettings = SimulationSettings(),
    progress: bool | None = None,
    executor: Any = None,
) -> pd.DataFrame:
    """The optimal orientation of gyro 3 over theta^2_1 (physical convention), one row per angle.

    Parameters
    ----------
    theta21_deg : array_like, optional
        The angles, degrees (default ``np.arange(0, 360, 1.0)``).
    weights : sequence of 3 float
        a_j of criterion (8).
    n_starts : int
        Starts of :func:`gyroblock.sweep`.
    simulate : bool
        Simulate each row with the paper's step (about 20 ms a row).
    sim : SimulationSettings
    progress : bool, optional
        tqdm progress bars (default: more than 50 points).
    executor : concurrent.futures.Executor, optional
        Passed to :func:`gyroblock.sweep`.

    Returns
    -------
    DataFrame
        Columns :data:`ORIENTATION_COLUMNS`; ``attrs["parameters"]`` records how it was made.
        Angles where rank W < 3 or no stable orientation exists have success False, the reason
        in ``status`` and NaN numbers (``J_lqr`` stays where it is defined).
    """
    from .design import sweep
    from .orientation import BlockOrientation
    from .params import as_weights

    w = as_weights(weights).a
    grid = np.arange(0.0, 360.0, 1.0) if theta21_deg is None else np.atleast_1d(np.asarray(theta21_deg, float))
    show = (grid.size > 50) if progress is None else bool(progress)
    tic = time.perf_counter()
    sw = sweep(grid, weights=w, n_starts=n_starts, progress=show, executor=executor)
    rows = []
    it: Any = sw.itertuples(index=False)
    if show and simulate:
        from tqdm.auto import tqdm

        it = tqdm(it, total=len(sw), desc="simulate rows")
    for r in it:
        ok = bool(r.success)
        th3 = np.array([r.theta3_1_deg, r.theta3_2_deg, r.theta3_3_deg], float) if ok else np.full(3, np.nan)
        row: dict[str, Any] = {"theta21_deg": float(r.theta21_deg), "theta3_1_deg": th3[0], "theta3_2_deg": th3[1],
                               "theta3_3_deg": th3[2], **_n3_columns(th3),
                               "J": float(r.J) if ok else math.nan, "J_lqr": float(r.J_lqr),
                               "closed_form_gap": float(r.closed_form_gap) if ok else math.nan,
                               "realizable": bool(r.realizable), **_eig_columns(r.eigenvalues, ok),
                               "sigma_min_output": float(r.sigma_min_output) if ok else math.nan,
                               "sigma_min_input": float(r.sigma_min_input) if ok else math.nan}
        if not ok:
            row.update(_nan_sim("not simulated: no design"))
        elif simulate:
            row.update(simulate_row(BlockOrientation.paper(float(r.theta21_deg), th3), sim))
        else:
            row.update(_nan_sim("not simulated: simulate=False"))
        row["success"] = ok
        row["status"] = str(r.status) if r.status is not None else ""
        rows.append(row)
    df = pd.DataFrame(rows, columns=ORIENTATION_COLUMNS)
    _fix_dtypes(df)
    df.attrs["parameters"] = {
        "theta21_deg": _grid_description(grid), "weights": list(w), "n_starts": int(n_starts),
        "design": "gyroblock.sweep (free='theta3', continuation in theta21)", "simulate": bool(simulate),
        "simulation": sim.as_dict() if simulate else None, "wall_time_s": round(time.perf_counter() - tic, 3),
    }
    return df


def _grid_description(grid: np.ndarray) -> dict[str, Any]:
    d = np.diff(grid)
    if grid.size > 2 and np.allclose(d, d[0], rtol=0, atol=1e-9) and d[0] > 0:
        return {"start": float(grid[0]), "stop": float(grid[-1] + d[0]), "step": float(d[0]), "n": int(grid.size)}
    return {"values": [float(v) for v in grid]}


def _fix_dtypes(df: pd.DataFrame) -> None:
    for c in df.columns:
        if c in COMPLEX_COLUMNS:
            df[c] = df[c].astype(object)
        elif c in _BOOL_COLUMNS:
            df[c] = df[c].astype(bool)
        elif c in _STR_COLUMNS:
            df[c] = df[c].astype(object)
        else:
            df[c] = df[c].astype(float)


# --------------------------------------------------------------------------------------------
# named designs


@dataclass(frozen=True)
class NamedDesign:
    """A design of the summary table.

    Attributes
    ----------
    description : str
    build : callable
        ``build(context) -> dict`` of the design columns (without the simulation ones).
    slow : bool
        Takes more than a few seconds (the joint optimum searches all of theta^2_1).
    """

    description: str
    build: Callable[[dict[str, Any]], dict[str, Any]]
    slow: bool = False


def _angles_cols(theta1: Any, theta2: Any, theta3: Any, ok: bool) -> dict[str, Any]:
    th3 = np.asarray(theta3, float) if ok else np.full(3, np.nan)
    return {"theta1_1_deg": float(theta1[0]), "theta21_deg": float(theta2[0]), "theta2_2_deg": float(theta2[1]),
            "theta2_3_deg": float(theta2[2]), "theta3_1_deg": th3[0], "theta3_2_deg": th3[1], "theta3_3_deg": th3[2],
            **_n3_columns(th3)}


def _from_design(d: Any, convention: str, realizable: bool) -> dict[str, Any]:
    ok = bool(d.success)
    return {
        "convention": convention, "free": d.free, "a1": d.weights[0], "a2": d.weights[1], "a3": d.weights[2],
        **_angles_cols(d.theta1_deg, d.theta2_deg, d.theta3_deg, ok),
        "J": float(d.J) if ok else math.nan, "J_lqr": float(d.J_lqr),
        "closed_form_gap": float(d.closed_form_gap) if ok else math.nan, "realizable": bool(realizable),
        **_eig_columns(d.eigenvalues, ok),
        "sigma_min_output": float(d.sigma_min_output) if ok else math.nan,
        "sigma_min_input": float(d.sigma_min_input) if ok else math.nan,
        "min_singular_value": float(d.min_singular_value), "success": ok, "status": str(d.status),
        "_orientation": d.orientation if ok else None,
    }


def _realizable(theta21: float, convention: str, weights: Any = (1.0, 1.0, 1.0)) -> bool:
    from .errors import UncontrollableError
    from .paper_route import paper_route

    try:
        return bool(paper_route(theta21, convention, weights).realizable)
    except UncontrollableError:
        return False


def _printed(theta21: float, *, N3: Any = None, theta3_deg: Any = None) -> dict[str, Any]:
    """A printed orientation evaluated as printed, physical convention."""
    from .orientation import BlockOrientation
    from .paper_route import evaluate_orientation, paper_route

    chk = evaluate_orientation(theta21, theta3_deg=theta3_deg, N3=N3, convention="physical")
    o = BlockOrientation.paper(theta21, chk.theta3_deg)
    r = paper_route(theta21, "physical")
    ev = np.asarray(chk.eigenvalues, complex)
    mr = float(np.max(ev.real))
    status = ("stable as printed" if chk.stable else
              f"unstable as printed: max Re(eig F) = {mr:+.4g} (evaluate_orientation, physical convention); "
              f"residual of (10) {chk.residual_10:.3g}")
    e = ev[np.lexsort((ev.imag, ev.real))]
    return {
        "convention": "physical", "free": "none", "a1": 1.0, "a2": 1.0, "a3": 1.0,
        **_angles_cols((0.0, 0.0, 0.0), (theta21, 0.0, 90.0), chk.theta3_deg, True),
        "J": float(chk.J) if chk.stable else math.nan, "J_lqr": float(r.J_lqr),
        "closed_form_gap": float(chk.J / r.J_lqr - 1.0) if chk.stable else math.nan, "realizable": bool(r.realizable),
        "eigenvalues": tuple(complex(z) for z in e), "max_real_eig": mr,
        "sigma_min_output": float(np.linalg.svd(o.output_axes, compute_uv=False)[-1]),
        "sigma_min_input": float(np.linalg.svd(o.input_axes, compute_uv=False)[-1]),
        "min_singular_value": 0.0, "success": bool(chk.stable), "status": status, "_orientation": o,
    }


def _build_printed_N3(ctx: dict[str, Any]) -> dict[str, Any]:
    from . import paper_data as pdat

    return _printed(pdat.EXAMPLE_THETA21_DEG, N3=pdat.EXAMPLE_N3)


def _build_printed_220(ctx: dict[str, Any]) -> dict[str, Any]:
    from . import paper_data as pdat

    return _printed(pdat.BEST_THETA21_DEG, theta3_deg=pdat.BEST_THETA3_DEG)


def _build_paper_printed_140(ctx: dict[str, Any]) -> dict[str, Any]:
    from . import paper_data as pdat
    from .design import design
    from .orientation import PAPER_PRINTED_GYRO1_DEG

    t = pdat.EXAMPLE_THETA21_DEG
    d = design(t, weights=(0.0, 1.0, 1.0), gyro1_deg=PAPER_PRINTED_GYRO1_DEG)
    row = _from_design(d, "paper-printed", _realizable(t, "paper-printed"))
    if d.success:
        dev = float(np.max(np.abs(d.P - pdat.EXAMPLE_A)))
        row["status"] = f"{d.status}; max |P - printed A| = {dev:.2e}"
    return row


def band_edges(convention: str = "physical", step_deg: float = 1.0, weights: Any = (1.0, 1.0, 1.0)
               ) -> list[tuple[float, float]]:
    """The realizable bands of theta^2_1 on a grid of ``step_deg`` (first, last realizable angle)."""
    from .notebooks import band_scan, realizable_intervals

    return realizable_intervals(band_scan(np.arange(0.0, 360.0, step_deg), convention, weights))


def _physical_band(ctx: dict[str, Any]) -> tuple[float, float]:
    if "band" not in ctx:
        bands = band_edges("physical", ctx.get("band_step_deg", 1.0))
        if not bands:
            raise InvalidParameterError("no realizable band found in the physical convention; expected one around 0 deg")
        ctx["band"] = max(bands, key=lambda b: (b[1] - b[0]) % 360.0)
    return ctx["band"]


def _edge_builder(which: int) -> Callable[[dict[str, Any]], dict[str, Any]]:
    def build(ctx: dict[str, Any]) -> dict[str, Any]:
        from .design import design

        t = _physical_band(ctx)[which]
        d = design(t)
        return _from_design(d, "physical", _realizable(t, "physical"))

    return build


def _build_physical_220(ctx: dict[str, Any]) -> dict[str, Any]:
    from . import paper_data as pdat
    from .design import design

    t = pdat.BEST_THETA21_DEG
    d = design(t)
    row = _from_design(d, "physical", _realizable(t, "physical"))
    if d.success and not row["realizable"]:
        row["status"] = (f"{d.status}; outside the realizable band: J = {d.J:.4g} vs J_lqr = {d.J_lqr:.4g}, "
                         f"sigma_min(M) = {d.sigma_min_output:.3g}")
    return row


def _build_joint(ctx: dict[str, Any]) -> dict[str, Any]:
    from .design import design

    d = design(free="theta21+theta3")
    return _from_design(d, "physical", _realizable(float(d.theta21_deg), "physical") if d.success else False)


def _build_free(ctx: dict[str, Any]) -> dict[str, Any]:
    from .design import design

    d = design(free="gyro2+gyro3", min_singular_value=ctx.get("min_singular_value", 0.3))
    return _from_design(d, "physical", False)


#: name -> NamedDesign, in table order
NAMED_DESIGNS: dict[str, NamedDesign] = {
    "printed_N3_140": NamedDesign(
        "the paper's printed N^3 at theta21 = 140 deg, rows taken as (output, input, spin) axes, evaluated as printed",
        _build_printed_N3),
    "printed_theta3_220": NamedDesign(
        "the paper's printed 'best' theta^3 = (43.234, 57.565, 35.823) deg at theta21 = 220 deg, evaluated as printed",
        _build_printed_220),
    "paper_printed_140": NamedDesign(
        "J-optimal gyro 3 at 140 deg in the paper-printed convention (gyro 1 at (180, 0, 0) deg, a = (0, 1, 1)): "
        "its cost matrix P reproduces the printed A_ij", _build_paper_printed_140),
    "band_edge_upper": NamedDesign(
        "J-optimal gyro 3 at the upper edge of the physical realizable band (last realizable grid angle)",
        _edge_builder(1)),
    "band_edge_lower": NamedDesign(
        "J-optimal gyro 3 at the lower edge of the physical realizable band (first realizable grid angle)",
        _edge_builder(0)),
    "physical_220": NamedDesign(
        "J-optimal gyro 3 at the paper's band edge 220 deg in the physical convention (outside its realizable band)",
        _build_physical_220),
    "joint_optimum": NamedDesign(
        "joint optimum over theta21 and theta^3 (gb.design(free='theta21+theta3'))", _build_joint, slow=True),
    "free_six_angle": NamedDesign(
        "all six angles of gyros 2 and 3 free, sigma_min of M and N_in >= 0.3 "
        "(gb.design(free='gyro2+gyro3', min_singular_value=0.3))", _build_free),
}


def designs_table(
    names: Sequence[str] | None = None,
    *,
    simulate: bool = True,
    sim: SimulationSettings = SimulationSettings(),
    band_step_deg: float = 1.0,
    min_singular_value: float = 0.3,
    progress: bool = False,
) -> pd.DataFrame:
    """The summary table of the named designs (:data:`NAMED_DESIGNS`).

    Parameters
    ----------
    names : sequence of str, optional
        Which designs (default: all, in registry order).
    simulate : bool
        Simulate each design with the paper's step (a design unstable as printed is simulated too
        and reported as diverged).
    sim : SimulationSettings
    band_step_deg : float
        Grid step of the scan that locates the physical realizable band's edges.
    min_singular_value : float
        Conditioning bound of the free six-angle design.
    progress : bool
        tqdm progress bar over the designs.

    Returns
    -------
    DataFrame
        Columns :data:`DESIGN_COLUMNS`, one row per design.
    """
    chosen = list(NAMED_DESIGNS) if names is None else list(names)
    bad = [n for n in chosen if n not in NAMED_DESIGNS]
    if bad or not chosen:
        raise InvalidParameterError(f"names must be a non-empty subset of {tuple(NAMED_DESIGNS)}, got {names!r}")
    step = positive_scalar(band_step_deg, "band_step_deg")
    ctx: dict[str, Any] = {"band_step_deg": step, "min_singular_value": min_singular_value}
    tic = time.perf_counter()
    it: Any = chosen
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(chosen, desc="named designs")
    rows = []
    for n in it:
        spec = NAMED_DESIGNS[n]
        row = spec.build(ctx)
        o = row.pop("_orientation", None)
        if not simulate:
            row.update(_nan_sim("not simulated: simulate=False"))
        elif o is None:
            row.update(_nan_sim("not simulated: no design"))
        else:
            row.update(simulate_row(o, sim))
        row["name"] = n
        row["description"] = spec.description
        rows.append(row)
    df = pd.DataFrame(rows, columns=DESIGN_COLUMNS)
    _fix_dtypes(df)
    df.attrs["parameters"] = {
        "names": chosen, "band_step_deg": step, "physical_band_deg": list(ctx["band"]) if "band" in ctx else None,
        "min_singular_value_free": float(min_singular_value), "simulate": bool(simulate),
        "simulation": sim.as_dict() if simulate else None, "wall_time_s": round(time.perf_counter() - tic, 3),
    }
    return df


# --------------------------------------------------------------------------------------------
# export


@dataclass(frozen=True)
class ExportResult:
    """What :func:`write_tables` wrote.

    Attributes
    ----------
    folder : Path
    files : dict
        table name ("orientation", "designs") -> {format: path}.
    tables : dict
        table name -> DataFrame.
    """

    folder: Path
    files: dict[str, dict[str, Path]] = field(default_factory=dict)
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)

    @property
    def paths(self) -> list[Path]:
        return [p for d in self.files.values() for p in d.values()]


_CAPTIONS = {
    "orientation": "Optimal orientation of gyro 3 over theta21 (physical convention, a = (1, 1, 1))",
    "designs": "Named designs (conventions per row)",
}


def write_tables(
    folder: str | Path,
    *,
    theta21_deg: Any = None,
    step: float = 1.0,
    formats: Iterable[str] = FORMATS,
    designs: Sequence[str] | None = None,
    simulate: bool = True,
    sim: SimulationSettings = SimulationSettings(),
    weights: Any = (1.0, 1.0, 1.0),
    date: Any = None,
    progress: bool | None = None,
    tables: Iterable[str] = ("orientation", "designs"),
) -> ExportResult:
    """Compute the export tables and write them to ``folder`` (``orientation_table.*``, ``named_designs.*``).

    The folder is checked writable before anything is computed.

    Parameters
    ----------
    folder : str or Path
        Created if absent.
    theta21_deg : array_like, optional
        Angles of the orientation table (default ``np.arange(0, 360, step)``).
    step : float
        Step of the default grid, degrees.
    formats : iterable of str
        Subset of :data:`FORMATS`.
    designs : sequence of str, optional
        Named designs (default: all).
    simulate : bool
    sim : SimulationSettings
    weights : sequence of 3 float
        Weights of the orientation table.
    date : datetime or str, optional
        Date recorded in the JSON metadata (default now, UTC).
    progress : bool, optional
    tables : iterable of {"orientation", "designs"}

    Returns
    -------
    ExportResult
    """
    fs = _check_formats(formats)
    which = tuple(dict.fromkeys(tables))
    if not which or any(t not in TABLE_STEMS for t in which):
        raise InvalidParameterError(f"tables must be a non-empty subset of {tuple(TABLE_STEMS)}, got {tables!r}")
    if designs is not None:
        bad = [n for n in designs if n not in NAMED_DESIGNS]
        if bad or not designs:
            raise InvalidParameterError(f"designs must be names from {tuple(NAMED_DESIGNS)}, got {list(designs)!r}")
    grid = theta21_grid(0.0, 360.0, step) if theta21_deg is None else theta21_deg
    out = check_writable(folder)
    from .params import as_weights

    w = as_weights(weights).a
    computed: dict[str, pd.DataFrame] = {}
    for t in which:
        if t == "orientation":
            computed[t] = orientation_table(grid, weights=w, simulate=simulate, sim=sim, progress=progress)
        else:
            computed[t] = designs_table(designs, simulate=simulate, sim=sim, progress=bool(progress))
    return export_tables(computed, out, fs, date=date, weights=w)


def export_tables(
    tables: Mapping[str, pd.DataFrame],
    folder: str | Path,
    formats: Iterable[str] = FORMATS,
    *,
    date: Any = None,
    weights: Any = (1.0, 1.0, 1.0),
) -> ExportResult:
    """Write already computed export tables (name -> DataFrame, names from :data:`TABLE_STEMS`).

    Each table goes to ``folder/<stem>.<fmt>`` with its metadata block (parameters from the
    DataFrame's ``attrs``), LaTeX/Markdown showing :data:`DISPLAY_COLUMNS`.
    """
    fs = _check_formats(formats)
    bad = [t for t in tables if t not in TABLE_STEMS]
    if bad:
        raise InvalidParameterError(f"tables must be named from {tuple(TABLE_STEMS)}, got {bad!r}")
    out = check_writable(folder)
    date_s = _iso_date(date)
    res = ExportResult(out)
    for t, df in tables.items():
        if t == "orientation":
            meta = table_metadata(df, t, convention="physical", weights=weights, date=date_s)
        else:
            meta = table_metadata(df, t, convention="physical", weights=(1.0, 1.0, 1.0), date=date_s)
            meta["convention_note"] = "per row: see the columns 'convention' and a1, a2, a3"
        res.tables[t] = df
        res.files[t] = write_table(df, out, TABLE_STEMS[t], fs, metadata=meta, display_columns=DISPLAY_COLUMNS[t],
                                   caption=_CAPTIONS[t])
    return res


def overshoot_frame(table: pd.DataFrame) -> pd.DataFrame:
    """The rows of an orientation table with a simulated design, columns as
    :func:`gyroblock.plots.plot_fig2` expects them (``sigma_j_pct``, ``sigma_mean_pct``)."""
    ok = table[table["success"].astype(bool) & ~table["sim_diverged"].astype(bool)
               & table["overshoot_mean_pct"].notna()]
    ren = {f"overshoot_{j}_pct": f"sigma_{j}_pct" for j in (1, 2, 3)} | {"overshoot_mean_pct": "sigma_mean_pct"}
    return ok.rename(columns=ren).reset_index(drop=True)


def schema(columns: Sequence[str] | None = None) -> pd.DataFrame:
    """The documented columns (:data:`COLUMNS`) as a DataFrame: column, description, tables."""
    names = list(COLUMNS) if columns is None else list(columns)
    rows = []
    for c in names:
        where = [t for t, cols in (("orientation", ORIENTATION_COLUMNS), ("designs", DESIGN_COLUMNS)) if c in cols]
        rows.append({"column": c, "description": COLUMNS[c], "tables": ", ".join(where)})
    return pd.DataFrame(rows)
