"""The named designs of the summary table: the paper's printed orientations and the project's designs.

:data:`NAMED_DESIGNS` lists them (name -> :class:`NamedDesign`, in table order): the paper's
printed orientations evaluated as printed, the paper-printed-convention design that reproduces
the printed A_ij, the J-optimal designs at the band edges, the joint optimum over theta^2_1 and
theta^3, and the free six-angle design with its conditioning. :func:`designs_table` builds the
table (columns :data:`~gyroblock.reports.schema.DESIGN_COLUMNS`), each design with its mounting
margin and, unless asked not to, simulated with the paper's step. Written with the orientation
table by :func:`gyroblock.reports.tables.write_tables`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from .. import paper_data as pdat
from ..block import Block
from ..direct_design import design
from ..errors import InvalidParameterError, UncontrollableError
from ..execution import progress_bar
from ..mounting import mounting_margin, verdict_words
from ..orientation import BlockOrientation
from ..paper_method import evaluate_orientation, paper_route, realizable_bands
from ..validation import flag, positive_scalar
from .schema import DESIGN_COLUMNS
from .table_rows import SimulationSettings, eigenvalue_columns, fix_dtypes, n3_columns, simulate_row, unsimulated_row

__all__ = ["NAMED_DESIGNS", "NamedDesign", "designs_table"]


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
            **n3_columns(th3)}


def _from_design(d: Any, convention: str, realizable: bool) -> dict[str, Any]:
    ok = bool(d.success)
    return {
        "convention": convention, "free": d.free, "a1": d.weights[0], "a2": d.weights[1], "a3": d.weights[2],
        **_angles_cols(d.theta1_deg, d.theta2_deg, d.theta3_deg, ok),
        "J": float(d.J) if ok else math.nan, "J_lqr": float(d.J_lqr),
        "closed_form_gap": float(d.closed_form_gap) if ok else math.nan, "realizable": bool(realizable),
        **eigenvalue_columns(d.eigenvalues, ok),
        "sigma_min_output": float(d.sigma_min_output) if ok else math.nan,
        "sigma_min_input": float(d.sigma_min_input) if ok else math.nan,
        "min_singular_value": float(d.min_singular_value), "success": ok, "status": str(d.status),
        "_orientation": d.orientation if ok else None,
    }


def _mounting_columns(o: Any) -> dict[str, Any]:
    """ill_conditioned, the mounting margin and the verdict of a stable orientation ``o`` (None: none)."""
    if o is None:
        return {"ill_conditioned": False, "mounting_margin_deg": math.nan, "mountable": False, "mounting": "no design"}
    m = mounting_margin(o)
    return {"ill_conditioned": m.ill_conditioned, "mounting_margin_deg": m.margin_deg, "mountable": m.mountable,
            "mounting": verdict_words(m)}


def _realizable(theta21: float, convention: str, weights: Any = (1.0, 1.0, 1.0)) -> bool:
    try:
        return bool(paper_route(theta21, convention, weights).realizable)
    except UncontrollableError:
        return False


def _printed(theta21: float, *, N3: Any = None, theta3_deg: Any = None) -> dict[str, Any]:
    """A printed orientation evaluated as printed, physical convention."""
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
    return _printed(pdat.EXAMPLE_THETA21_DEG, N3=pdat.EXAMPLE_N3)


def _build_printed_220(ctx: dict[str, Any]) -> dict[str, Any]:
    return _printed(pdat.BEST_THETA21_DEG, theta3_deg=pdat.BEST_THETA3_DEG)


def _build_paper_printed_140(ctx: dict[str, Any]) -> dict[str, Any]:
    t = pdat.EXAMPLE_THETA21_DEG
    d = design(Block.paper(t, convention="paper-printed"), weights=(0.0, 1.0, 1.0))
    row = _from_design(d, "paper-printed", _realizable(t, "paper-printed"))
    if d.success:
        dev = float(np.max(np.abs(d.P - pdat.EXAMPLE_A)))
        row["status"] = f"{d.status}; max |P - printed A| = {dev:.2e}"
    return row


def _physical_band(ctx: dict[str, Any]) -> tuple[float, float]:
    if "band" not in ctx:
        bands = realizable_bands("physical", ctx.get("band_step_deg", 1.0))
        if not bands:
            raise InvalidParameterError("no realizable band found in the physical convention; expected one around 0 deg")
        ctx["band"] = max(bands, key=lambda b: (b[1] - b[0]) % 360.0)
    return ctx["band"]


def _edge_builder(which: int) -> Callable[[dict[str, Any]], dict[str, Any]]:
    def build(ctx: dict[str, Any]) -> dict[str, Any]:
        t = _physical_band(ctx)[which]
        d = design(t)
        return _from_design(d, "physical", _realizable(t, "physical"))

    return build


def _build_physical_220(ctx: dict[str, Any]) -> dict[str, Any]:
    t = pdat.BEST_THETA21_DEG
    d = design(t)
    row = _from_design(d, "physical", _realizable(t, "physical"))
    if d.success and not row["realizable"]:
        row["status"] = (f"{d.status}; outside the realizable band: J = {d.J:.4g} vs J_lqr = {d.J_lqr:.4g}, "
                         f"sigma_min(M) = {d.sigma_min_output:.3g}")
    return row


def _build_joint(ctx: dict[str, Any]) -> dict[str, Any]:
    d = design(free="theta21+theta3")
    return _from_design(d, "physical", _realizable(float(d.theta21_deg), "physical") if d.success else False)


def _build_free(ctx: dict[str, Any]) -> dict[str, Any]:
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
    bar = progress_bar(len(chosen), "named designs", flag(progress, "progress"))
    rows = []
    for n in chosen:
        spec = NAMED_DESIGNS[n]
        row = spec.build(ctx)
        o = row.pop("_orientation", None)
        row.update(_mounting_columns(o if row["success"] else None))
        if not simulate:
            row.update(unsimulated_row("not simulated: simulate=False"))
        elif o is None:
            row.update(unsimulated_row("not simulated: no design"))
        else:
            row.update(simulate_row(o, sim))
        row["name"] = n
        row["description"] = spec.description
        rows.append(row)
        bar.update()
    bar.close()
    df = pd.DataFrame(rows, columns=DESIGN_COLUMNS)
    fix_dtypes(df)
    df.attrs["parameters"] = {
        "names": chosen, "band_step_deg": step, "physical_band_deg": list(ctx["band"]) if "band" in ctx else None,
        "min_singular_value_free": float(min_singular_value), "simulate": bool(simulate),
        "simulation": sim.as_dict() if simulate else None, "wall_time_s": round(time.perf_counter() - tic, 3),
    }
    return df
