"""Reproduction audit: every number printed in the paper beside the project's, in both conventions.

:func:`audit` computes, for each printed number (:mod:`gyroblock.paper_data`), the project's
value in the physical and in the paper-printed convention (where the convention matters), compares
each with the printed value by a stated test (:class:`Check`: absolute or relative tolerance, a
bound, a sign) and derives the status from that test — ``"reproduced"`` or ``"differs"`` — never
typed in. The reason column says why, with the numbers that explain it; ``verdict`` says in
which convention a number is reproduced (the one status column of the LaTeX/Markdown excerpt,
where each reason is printed once as a numbered note).

The paper: V. V. Aleshkin, "Optimization of the orientation of rate gyroscopes in a block with
algorithmic compensation of their errors" (Saratov State Technical University; Russian
original). Its printed numbers are :mod:`gyroblock.paper_data`.

One function per section of the paper builds that section's rows, in two modules:
:mod:`gyroblock.reports.audit_orientation` — :func:`riccati_rows` (A_ij at 140 deg),
:func:`n3_rows` (the printed N^3), :func:`euler_rows` (its Euler angles (12)),
:func:`best_orientation_rows` (theta^3 at 220 deg), :func:`band_rows` (the existence band) — and
:mod:`gyroblock.reports.audit_simulation` — :func:`claim_rows` (the Section 3 claims, one
definition per claim in :data:`CLAIMS`, also behind :func:`claims_table`),
:func:`classic_error_rows` (which reading of a gyro gives the printed 3.3 %, from
:func:`classic_error_candidates`) and :func:`parameter_rows` (the simulation parameters). The
checks and their tolerances, which follow the printed precision, are
:mod:`gyroblock.reports.audit_checks`. This module assembles the rows (:func:`audit`) and writes
the table (:func:`write_audit`); every public name of the three modules that was defined here
before they were split is importable from here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import paper_data as pdat
from ..conventions import CONVENTIONS
from ..errors import InvalidParameterError
from ..paper_method import paper_route, realizable_bands
from ..simulation import describe_orientation
from ..validation import positive_scalar
from .audit_checks import AUDIT_COLUMNS, CONVENTION_LABELS, Check
from .audit_checks import STATIC_ERROR_FACTOR as STATIC_ERROR_FACTOR
from .audit_checks import TOL_4_DECIMALS as TOL_4_DECIMALS
from .audit_checks import TOL_ANGLE_DEG as TOL_ANGLE_DEG
from .audit_checks import TOL_BAND_DEG as TOL_BAND_DEG
from .audit_checks import TOL_CLAIM_REL as TOL_CLAIM_REL
from .audit_checks import TOL_CLASSIC_PRINTED as TOL_CLASSIC_PRINTED
from .audit_checks import TOL_EXACT_REL as TOL_EXACT_REL
from .audit_orientation import (
    Relabelling,
    band_limits,
    band_rows,
    best_orientation_rows,
    best_relabelling,
    euler_rows,
    n3_rows,
    riccati_rows,
)
from .audit_simulation import (
    CLAIMS,
    FIG3_GYRO_WINDOW_S,
    Claim,
    claim_rows,
    claims_table,
    classic_error_candidates,
    classic_error_rows,
    classic_simulations,
    design_simulations,
    parameter_rows,
)
from .audit_simulation import FIG3_X_WINDOW_S as FIG3_X_WINDOW_S
from .audit_simulation import SEC3 as SEC3
from .schema import Excerpt
from .writers import FORMATS, table_metadata, write_table

__all__ = [
    "AUDIT_COLUMNS", "AUDIT_EXCERPT", "CLAIMS", "CONVENTION_LABELS", "Audit", "Check", "Claim", "Relabelling",
    "audit", "band_rows", "best_orientation_rows", "best_relabelling", "claim_rows", "claims_table",
    "classic_error_candidates", "classic_error_rows", "euler_rows", "n3_rows", "parameter_rows", "riccati_rows",
    "status_counts", "write_audit",
]


@dataclass(frozen=True, eq=False)
class Audit:
    """Result of :func:`audit`.

    Attributes
    ----------
    table : DataFrame
        Columns :data:`AUDIT_COLUMNS`, one row per printed number.
    simulations : dict
        convention -> the step response (:class:`gyroblock.simulation.Simulation`) behind the Sec. 3 rows.
    designs : dict
        convention -> (theta21_deg, theta3_deg) simulated.
    relabelling : Relabelling
        Of the printed N^3 at 140 deg in the paper-printed convention.
    bands : dict
        convention -> realizable bands of theta^2_1 (first, last), on the scan grid.
    classic_candidates : DataFrame
        Every candidate reading of the classic error (:func:`classic_error_candidates`).
    parameters : dict
    """

    table: pd.DataFrame
    simulations: dict[str, Any] = field(default_factory=dict)
    designs: dict[str, tuple[float, np.ndarray]] = field(default_factory=dict)
    relabelling: Relabelling | None = None
    bands: dict[str, list[tuple[float, float]]] = field(default_factory=dict)
    classic_candidates: pd.DataFrame = field(default_factory=pd.DataFrame)
    parameters: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """Counts of statuses, the quantity -> status map and the 3.3 % finding (JSON-ready)."""
        c = self.classic_candidates
        match = c[c.matches_printed] if len(c) else c
        return {"counts": status_counts(self.table),
                "status": dict(zip(self.table["quantity"], self.table["status"])),
                "classic_error_matches": [] if not len(match) else
                [{k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in r.items()}
                 for r in match[["convention", "orientation", "gyro", "reading", "value_pct"]].to_dict("records")]}


def status_counts(table: pd.DataFrame) -> dict[str, int]:
    """Number of rows per overall status."""
    return {k: int(v) for k, v in table["status"].value_counts().sort_index().items()}


# --------------------------------------------------------------------------------------------
# the audit


def audit(
    *,
    band_step_deg: float = 1.0,
    physical_theta21_deg: float = 40.0,
    t_end: float = 0.1,
    n_points: int = 4001,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> Audit:
    """Every printed number of the paper beside the project's, with computed statuses.

    Parameters
    ----------
    band_step_deg : float
        Grid step of the theta^2_1 scan that locates the realizable bands.
    physical_theta21_deg : float
        theta^2_1 of the physical-convention design simulated for the Section 3 claims (default
        40 deg: the paper's best point 220 deg moved by 180 deg, the shift that maps the
        paper-printed convention onto the physical one). The paper-printed design is simulated
        at the printed 220 deg.
    t_end, n_points, rtol, atol :
        Of the step responses (:func:`gyroblock.simulate_step`); t_end must cover Fig. 3's
        60 ms window.

    Returns
    -------
    Audit
    """
    step = positive_scalar(band_step_deg, "band_step_deg")
    T = positive_scalar(t_end, "t_end")
    if T < FIG3_GYRO_WINDOW_S:
        raise InvalidParameterError(f"t_end must cover Fig. 3's window of {FIG3_GYRO_WINDOW_S:g} s, got {T!r}")
    routes = {c: paper_route(pdat.EXAMPLE_THETA21_DEG, c) for c in CONVENTIONS}
    bands = {c: realizable_bands(c, step) for c in CONVENTIONS}
    rows = riccati_rows(routes)
    rows_n3, rl = n3_rows(band_limits(bands["physical"]))
    rows += rows_n3 + euler_rows(rl) + best_orientation_rows() + band_rows(bands, step)

    sims, designs, orients = design_simulations(physical_theta21_deg, T, n_points, rtol, atol)
    where = (f"physical: J-optimal design at {physical_theta21_deg:g} deg; paper-printed: J-optimal design at 220 deg "
             "(gyro 1 at (180, 0, 0) deg); the paper's printed orientations are unstable as printed, so the paper's own "
             "orientation cannot be simulated")
    rows += claim_rows(sims, where)
    candidates = classic_error_candidates(
        {**{(c, "design"): s for c, s in sims.items()},
         **{k: v for k, v in classic_simulations(orients, T, n_points, rtol, atol).items() if k[1] != "design"}})
    rows += classic_error_rows(candidates) + parameter_rows(sims["physical"])

    table = pd.DataFrame(rows, columns=AUDIT_COLUMNS)
    for c in ("section", "quantity", "check", "physical_status", "paper_printed_status", "status", "verdict", "reason"):
        table[c] = table[c].astype(object)  # text as Python str, as the table readers give it back
    params = {"band_step_deg": step, "physical_theta21_deg": float(physical_theta21_deg), "t_end": float(T),
              "n_points": int(n_points), "rtol": float(rtol), "atol": float(atol)}
    table.attrs["parameters"] = params
    return Audit(table=table, simulations=sims, designs=designs, relabelling=rl, bands=bands,
                 classic_candidates=candidates, parameters=params)


#: what the LaTeX and Markdown versions of the audit show: one status column, each reason once as a note
AUDIT_EXCERPT = Excerpt(
    parts=(("", ("quantity", "printed", "physical", "paper_printed", "verdict")),),
    note_column=("section", "reason"),
    text_width_cm=(("quantity", 3.6), ("verdict", 2.4)),
)


def write_audit(result: Audit, folder: str | Path, stem: str = "audit", formats: Any = FORMATS,
                date: Any = None) -> dict[str, Path]:
    """Write the audit table (CSV and JSON: every column; LaTeX and Markdown: :data:`AUDIT_EXCERPT`).

    Returns format -> path (:func:`gyroblock.reports.writers.write_table`).
    """
    meta = table_metadata(result.table, "audit", result.parameters, convention="both", date=date)
    sims = "; ".join(f"{c}: {describe_orientation(s.orientation)}" for c, s in result.simulations.items())
    caption = (f"Reproduction audit: the paper's printed numbers beside the project's in both conventions "
               f"(Section 3 from {sims}; t_end {result.parameters.get('t_end', 0.1):g} s, rtol "
               f"{result.parameters.get('rtol', 1e-10):g})")
    return write_table(result.table, folder, stem, formats, metadata=meta, display_columns=AUDIT_EXCERPT, caption=caption)
