"""One value as text: a report cell (LaTeX, Markdown), a complex list (CSV), a value in a message.

* :func:`format_cell` — the human formatting of one cell of a LaTeX or Markdown excerpt (angles
  with 3 decimals, N^3 entries with 4, settling times in ms, ...).
* :func:`format_complex_list` / :func:`parse_complex_list` — a tuple of complex numbers (the
  eigenvalues column) as ``re+imj;re+imj;...`` text with round-trip floats, and back; the CSV
  tables write and read them so.
* :func:`shown` — a value as an error message shows it (``repr``, abridged when long: a hostile
  cell may hold thousands of characters).

Used by the writers (:mod:`gyroblock.reports.writers`), the readers
(:mod:`gyroblock.reports.readers`) and the commit protocol's messages
(:mod:`gyroblock.reports.commit`).
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from ..errors import InvalidParameterError

__all__ = ["format_cell", "format_complex_list", "parse_complex_list", "shown"]


# --------------------------------------------------------------------------------------------
# cells of a report


def format_cell(col: str, v: Any, integer: bool = False) -> str:
    """Human formatting of one cell for LaTeX / Markdown (NaN -> '').

    Angles with 3 decimals (as integers when ``integer``: a grid of whole degrees), N^3 entries
    with 4 (the paper's precision), J with 5 significant digits, settling times in ms,
    percentages with 3 significant digits, singular values and eigenvalues with 4; an estimator's
    tuning (in the unit of its ``tuning_unit`` cell), noise (rad/s), bandwidth (Hz) and fractions
    with 3 significant digits.
    """
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating, int, np.integer)):
        x = float(v)
        if not math.isfinite(x):
            return ""
        if integer or col in ("branch", "n_equal_optima"):
            return f"{round(x)}"
        if col.endswith("_deg"):
            return f"{x:.3f}"
        if col.startswith("n3_"):
            return f"{x:.4f}"
        if col == "closed_form_gap":
            return "0" if abs(x) < 1e-9 else (f"{x:.3g}" if 1e-3 <= abs(x) < 1e4 else f"{x:.2e}")
        if col in ("settling_time_s", "settling_time_2pct_s", "gyro_settling_time_s", "settling_target_s"):
            return f"{x * 1e3:.2f}"
        if col.endswith("_pct"):
            return f"{x:.3g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.1e}"
        if col in ("J", "J_lqr"):
            return f"{x:.5g}" if abs(x) < 1e5 else f"{x:.4e}"
        if col == "x_floor":  # the recommendation table: a ratio of two p95s
            return f"{x:.3g}"
        if col == "settling_ratio":
            return f"{x:.2f}"
        if col in ("sigma_min_output", "sigma_min_input", "max_real_eig"):
            return f"{x:.4f}" if abs(x) >= 1e-3 else f"{x:.3e}"
        if col == "tuning" or col.endswith(("_rad_s", "_hz", "_frac")):  # 50 (Hz), 1e-06, 3.45e-07 (rad^2/s^3)
            return _three_digits(x)
        return f"{x:.6g}"
    if isinstance(v, (tuple, list)):
        return format_complex_list(v)
    return str(v)


def _three_digits(x: float) -> str:
    """3 significant digits: plain from 1e-3 to 1e4 (``0.00425``, ``500``), else e-notation without
    trailing zeros (``1e-06``, ``3.45e-07``), as an estimator's label writes its tuning."""
    if x == 0 or 1e-3 <= abs(x) < 1e4:
        return f"{x:.3g}"
    mantissa, exponent = f"{x:.2e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{exponent}"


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


#: one number of a complex list: what ``repr`` / ``format(x, "+")`` write for a float
_COMPLEX_NUMBER = r"(?:\d+(?:\.\d+)?(?:[eE][+-]?\d+)?|inf|nan)"
_COMPLEX = re.compile(rf"(-?{_COMPLEX_NUMBER})([+-]{_COMPLEX_NUMBER})j")


def parse_complex_list(text: Any) -> tuple[complex, ...] | None:
    """Inverse of :func:`format_complex_list`: '' or NaN -> None.

    Each entry must be ``<re><+-im>j`` with both parts as :func:`format_complex_list` writes
    them (decimal, ``inf``, ``nan``; not ``1_0``, spaces, or parts beyond the float range).
    """
    if text is None or (isinstance(text, float) and math.isnan(text)) or str(text) == "":
        return None
    out = []
    for part in str(text).split(";"):
        m = _COMPLEX.fullmatch(part)
        z = complex(float(m[1]), float(m[2])) if m else None
        finite = m is not None and all(math.isfinite(float(g)) or g.lstrip("+-") in ("inf", "nan") for g in m.groups())
        if z is None or not finite:
            raise InvalidParameterError(f"eigenvalues must be 're+imj;...' text (decimal parts, inf or nan, within "
                                        f"the float range), got {shown(part)} in {shown(text)}")
        out.append(z)
    return tuple(out)


# --------------------------------------------------------------------------------------------
# values in messages


def shown(v: Any, limit: int = 40) -> str:
    """``repr(v)``, abridged when long (a hostile cell may hold thousands of characters)."""
    try:
        text = repr(v)
    except ValueError:  # an int too long for str (sys.get_int_max_str_digits)
        return "<an integer too long to show>"
    return text if len(text) <= limit else f"{text[:limit // 2]}...{text[-8:]} ({len(text)} characters)"
