"""How the audit compares a project value with a printed one: the checks, their tolerances, one row.

A :class:`Check` is a stated test (absolute or relative tolerance, a bound, a sign); the
tolerances (module constants) follow the printed precision: four decimals for A_ij and N^3,
three for the Euler angles, the paper's 10 deg steps for the band, "about" (25 %) for the
Section 3 claims, half a unit of the last printed digit for the 3.3 % candidates, and an
order-of-magnitude bound for the static error, which the paper calls "only computational".

:func:`audit_row` makes one row of the audit table (columns :data:`AUDIT_COLUMNS`): the printed
value beside the project's in both conventions, each status *computed* by the check —
``"reproduced"`` or ``"differs"`` — never typed in, and the verdict saying in which convention
the number is reproduced.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..errors import InvalidParameterError

__all__ = [
    "AUDIT_COLUMNS", "CONVENTION_LABELS", "STATIC_ERROR_FACTOR", "TOL_4_DECIMALS", "TOL_ANGLE_DEG", "TOL_BAND_DEG",
    "TOL_CLAIM_REL", "TOL_CLASSIC_PRINTED", "TOL_EXACT_REL", "Check", "audit_row",
]

#: the two project columns
CONVENTION_LABELS = {"physical": "physical", "paper-printed": "paper_printed"}

#: columns of :attr:`gyroblock.reports.audit.Audit.table` (the keys of :func:`audit_row`)
AUDIT_COLUMNS = [
    "section", "quantity", "printed", "physical", "paper_printed", "check", "physical_status",
    "paper_printed_status", "status", "verdict", "reason",
]

#: entries of A_ij and N^3 are printed with four decimals
TOL_4_DECIMALS = 5e-4
#: Euler angles printed with three decimals; 0.05 deg also covers the 4-digit rounding of N^3
TOL_ANGLE_DEG = 0.05
#: the paper solved (10)-(12) at 10 deg steps of theta^2_1
TOL_BAND_DEG = 10.0
#: "about 4 times", "after 1.31e-2 s", "3.3 %": relative tolerance of the Section 3 claims
TOL_CLAIM_REL = 0.25
#: static error "of order 1e-7 %": reproduced when the project's is at most 10 times that
STATIC_ERROR_FACTOR = 10.0
#: simulation parameters must be the same numbers
TOL_EXACT_REL = 1e-12
#: the printed 3.3 % has two significant digits: a candidate reading matches within half a unit of the last
TOL_CLASSIC_PRINTED = 0.05



@dataclass(frozen=True)
class Check:
    """How a project value is compared with the printed one.

    Attributes
    ----------
    kind : {"abs", "rel", "angle", "le_factor", "lt"}
        ``abs``: |v - p| <= tol; ``rel``: |v - p| <= tol |p|; ``angle``: |wrap(v - p)| <= tol
        (degrees, modulo 360); ``le_factor``: |v| <= tol |p| (an upper bound); ``lt``: v < p.
    tol : float
    """

    kind: str
    tol: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("abs", "rel", "angle", "le_factor", "lt"):
            raise InvalidParameterError(f"kind must be one of abs, rel, angle, le_factor, lt, got {self.kind!r}")

    def passes(self, printed: float, value: float) -> bool:
        """True when ``value`` reproduces ``printed``; False for NaN (no project value)."""
        if not (math.isfinite(printed) and math.isfinite(value)):
            return False
        if self.kind == "abs":
            return abs(value - printed) <= self.tol
        if self.kind == "rel":
            return abs(value - printed) <= self.tol * abs(printed)
        if self.kind == "angle":
            return abs((value - printed + 180.0) % 360.0 - 180.0) <= self.tol
        if self.kind == "le_factor":
            return abs(value) <= self.tol * abs(printed)
        return value < printed

    def describe(self) -> str:
        return {
            "abs": f"|project - printed| <= {self.tol:g}",
            "rel": f"|project - printed| <= {self.tol:g} |printed|",
            "angle": f"|project - printed| <= {self.tol:g} deg (mod 360)",
            "le_factor": f"|project| <= {self.tol:g} x printed",
            "lt": "project < printed",
        }[self.kind]


def _status(ok: bool) -> str:
    return "reproduced" if ok else "differs"


def _verdict(ok_ph: bool, ok_pp: bool) -> str:
    if ok_ph and ok_pp:
        return "reproduced (both)"
    if ok_ph:
        return "reproduced (physical)"
    if ok_pp:
        return "reproduced (paper-printed)"
    return "differs"


def audit_row(section: str, quantity: str, printed: float, physical: float, paper_printed: float, check: Check,
              reason: str) -> dict[str, Any]:
    """One audit row: ``printed`` beside the project's value in each convention, the statuses computed by ``check``."""
    ok_ph = check.passes(printed, physical)
    ok_pp = check.passes(printed, paper_printed)
    return {
        "section": section, "quantity": quantity, "printed": float(printed), "physical": float(physical),
        "paper_printed": float(paper_printed), "check": check.describe(), "physical_status": _status(ok_ph),
        "paper_printed_status": _status(ok_pp), "status": _status(ok_ph or ok_pp), "verdict": _verdict(ok_ph, ok_pp),
        "reason": reason,
    }
