"""The results of the commands as JSON records (``--json``) and as text.

A record is a JSON-ready dict: numpy values become Python ones, NaN and inf become null (strict
JSON, ``json.dumps(..., allow_nan=False)``). :func:`design_record` has every field of
:data:`DESIGN_FIELDS` even for a failed design; :func:`design_text` is the text report made from
it, "n/a" and "(none)" where a failed design has no value.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import GyroblockError
from ..mounting import verdict_text

__all__ = ["DESIGN_FIELDS", "angles_text", "design_record", "design_text", "matrix_text", "paper_route_record",
           "simulation_record"]


def _json_value(x: Any) -> Any:
    """numpy -> JSON-ready Python; NaN and inf become None (strict JSON)."""
    if isinstance(x, np.ndarray):
        if np.iscomplexobj(x):
            return [_json_value(v) for v in x.tolist()]
        return _json_value(x.tolist())
    if isinstance(x, (list, tuple)):
        return [_json_value(v) for v in x]
    if isinstance(x, dict):
        return {k: _json_value(v) for k, v in x.items()}
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (complex, np.complexfloating)):
        return {"re": _json_value(float(x.real)), "im": _json_value(float(x.imag))}
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def paper_route_record(result: Any) -> dict[str, Any]:
    """A :class:`~gyroblock.paper_method.PaperRouteResult` as a JSON-ready dict (``--json``)."""
    return _json_value(
        {
            "theta21_deg": result.theta21_deg,
            "convention": result.convention,
            "weights": list(result.weights),
            "A": result.A,
            "A_ode": result.A_ode,
            "K": result.K,
            "F_lqr": result.F_lqr,
            "eigenvalues": list(result.eigenvalues),
            "J_lqr": result.J_lqr,
            "sylvester": result.sylvester,
            "realizable": result.realizable,
            "n_admissible": len(result.admissible_branches),
            "branches": [
                {
                    "theta3_deg": b.theta3_deg,
                    "N3": b.N3,
                    "residual": b.residual,
                    "residual_10": b.residual_10,
                    "residual_6": b.residual_6,
                    "proper": b.proper,
                    "F_gap": b.F_gap,
                    "admissible": b.admissible,
                    "reason": b.reason,
                }
                for b in result.branches
            ],
        }
    )


def matrix_text(M: np.ndarray, indent: str = "  ") -> str:
    """The rows of ``M``, one line each, 6 decimals."""
    return "\n".join(indent + "  ".join(f"{v:12.6f}" for v in row) for row in np.atleast_2d(M))


#: the fields of ``gyroblock design --json``, in order
DESIGN_FIELDS = (
    "theta21_deg", "theta1_deg", "theta2_deg", "theta3_deg", "N3", "free", "weights", "J", "J_lqr",
    "closed_form_gap", "P", "F", "eigenvalues", "success", "status", "sigma_min_output", "sigma_min_input",
    "min_singular_value", "mounting_margin_deg", "mountable", "verdict", "mounting_text", "n_starts", "n_distinct",
    "iterations", "solve_time_s", "block",
)


def _field(d: Any, name: str) -> Any:
    """``d.<name>``, or None where a failed design has no such value (an error or NaN entries)."""
    try:
        v = getattr(d, name)
    except (GyroblockError, ValueError, TypeError, AttributeError):
        return None
    if name == "eigenvalues":
        try:
            return [[float(z.real), float(z.imag)] for z in np.asarray(v, complex).ravel()]
        except (TypeError, ValueError):
            return None
    if name == "weights" and v is not None:
        return list(v)
    if name == "block" and v is not None:
        return v.to_dict()  # the JSON of gb.Block: `gyroblock simulate --block` reads it back
    return v


def _mounting_text(d: Any) -> str | None:
    m = _field(d, "mounting")
    return None if m is None else verdict_text(m)


def design_record(d: Any) -> dict[str, Any]:
    """A :class:`~gyroblock.DesignResult` as a JSON-ready dict (``--json``).

    Every field of :data:`DESIGN_FIELDS` is present; for a failed design (``success`` false) the
    values that do not exist are null (JSON has no NaN), whether the result reports them as NaN
    or raises for them.
    """
    rec = {name: _field(d, name) for name in DESIGN_FIELDS if name != "mounting_text"}
    rec["mounting_text"] = _mounting_text(d)
    return _json_value({name: rec[name] for name in DESIGN_FIELDS})


def _missing(v: Any) -> bool:
    """A record value a failed design does not have: null, or nulls only."""
    if v is None:
        return True
    if isinstance(v, (list, tuple)):
        return all(_missing(x) for x in v)
    return isinstance(v, float) and not math.isfinite(v)


def angles_text(v: Any) -> str:
    """Euler angles in degrees as ``(a, b, c) deg`` (4 decimals), or "(none)" for a missing value."""
    if _missing(v):
        return "(none)"
    return "(" + ", ".join(f"{x:.4f}" for x in np.asarray(v, float)) + ") deg"


def _num(v: Any, fmt: str) -> str:
    """``format(v, fmt)``, or "n/a" for a value a failed design does not have (None)."""
    return "n/a" if v is None else format(v, fmt)


def design_text(r: dict[str, Any]) -> str:
    """The text report of ``gyroblock design`` from its :func:`design_record`."""
    lines = [
        f"free = {r['free']}, weights = {tuple(r['weights'] or ())}, theta21 = {_num(r['theta21_deg'], '.4f')} deg",
        f"gyro 2: {angles_text(r['theta2_deg'])}   gyro 3: {angles_text(r['theta3_deg'])}",
    ]
    if not _missing(r["N3"]):
        # what a mechanic needs to mount gyro 3: its axes in the body frame U
        lines.append("N^3 (rows: output, input, spin axis of gyro 3 in the body frame U):")
        lines.append(matrix_text(np.asarray(r["N3"], float), "  "))
    lines.append(f"J = {_num(r['J'], '.6f')}   J_lqr = {_num(r['J_lqr'], '.6f')}   "
                 f"J/J_lqr - 1 = {_num(r['closed_form_gap'], '.3g')}")
    if r["eigenvalues"] is not None and not any(_missing(v) for z in r["eigenvalues"] for v in z):
        lines.append("eigenvalues of F (tau units): " + "  ".join(f"{complex(a, b):.5f}" for a, b in r["eigenvalues"]))
    lines.append(f"sigma_min(M) = {_num(r['sigma_min_output'], '.4f')}   sigma_min(N_in) = "
                 f"{_num(r['sigma_min_input'], '.4f')}   (bound {_num(r['min_singular_value'], 'g')})")
    if r["mounting_text"] is not None:
        lines.append(f"mounting: {r['mounting_text']}")
    lines.append(f"status: {r['status']}; {r['n_starts']} starts, {r['n_distinct']} distinct optima, "
                 f"{_num(r['solve_time_s'], '.2f')} s")
    return "\n".join(lines)


def simulation_record(s: Any) -> dict[str, Any]:
    """A :class:`~gyroblock.Simulation` summary as a JSON-ready dict (``--json``)."""
    o = s.orientation
    return _json_value({
        "gyro_angles_deg": {"gyro1": list(o.theta1_deg), "gyro2": list(o.theta2_deg), "gyro3": list(o.theta3_deg)},
        "t_end_s": s.t_end, "n_points": int(s.t.size), "rtol": s.rtol, "atol": s.atol,
        "step_rad_s": s.omega[-1], "eigenvalues_1_s": [[float(z.real), float(z.imag)] for z in s.eigenvalues],
        "stable": s.stable, "diverged": s.diverged, "status": s.status, "metrics": s.metrics(),
        "x_classic_steady_rad_s": s.x_classic_steady, "wall_time_s": s.wall_time_s,
    })
