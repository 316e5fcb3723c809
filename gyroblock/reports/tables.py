"""The export tables: the optimal orientation over theta^2_1 and a summary of the named designs.

Two tables, one schema (:data:`gyroblock.reports.schema.COLUMNS`, name -> description with units):

* :func:`orientation_table` — the J-optimal orientation of gyro 3 at each theta^2_1 (1 deg steps
  by default, physical convention), from :func:`gyroblock.sweep`, each row simulated with the
  paper's step (:func:`gyroblock.simulate`) for its overshoot and settling times.
  Columns :data:`ORIENTATION_COLUMNS`.
* :func:`designs_table` — the named designs of :data:`NAMED_DESIGNS`: the paper's printed
  orientations evaluated as printed, the paper-printed-convention design that reproduces the
  printed A_ij, the J-optimal designs at the band edges, the joint optimum over theta^2_1 and
  theta^3, and the free six-angle design with its conditioning. Columns :data:`DESIGN_COLUMNS`.

Rows of failed designs have ``success`` False, a ``status`` saying why and NaN numbers; a
simulation that diverges says so in ``sim_status`` / ``sim_diverged`` with NaN metrics. Nothing
is filled in silently.

Both tables are written by :func:`write_tables` / :func:`export_tables` through
:mod:`gyroblock.reports.table_io` as CSV, JSON (a metadata block: versions, parameters,
convention, weights, date), LaTeX (booktabs) and Markdown, all files of one export as one atomic
commit.
"""


from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import paper_data as pdat
from ..direct_design import design, sweep
from ..errors import GyroblockError, InvalidParameterError, UncontrollableError
from ..execution import progress_bar
from ..mounting import mounting_margin, verdict_words
from ..orientation import PAPER_PRINTED_GYRO1_DEG, BlockOrientation, dcm
from ..paper_method import evaluate_orientation, paper_route, realizable_bands
from ..params import as_weights
from ..experiments import direction_columns
from ..simulation import auto_t_end, simulate, step_profile
from ..validation import finite_scalar, flag, positive_scalar
from .schema import (
    BOOL_COLUMNS,
    COMPLEX_COLUMNS,
    DESIGN_COLUMNS,
    EXCERPTS,
    INT_COLUMNS,
    ORIENTATION_COLUMNS,
    SIM_COLUMNS,
    STR_COLUMNS,
    SWEEP_COLUMNS,
    TABLE_STEMS,
)
from .table_io import (
    FORMATS, atomic_write_texts, check_formats, check_writable, iso_date, render_table, table_files, table_metadata,
)

__all__ = [
    "MAX_GRID_POINTS", "NAMED_DESIGNS", "ExportResult", "NamedDesign", "SimulationSettings", "designs_table",
    "export_tables", "orientation_table", "overshoot_frame", "simulate_row", "table_caption", "theta21_grid", "write_tables",
]

#: the most points of a theta^2_1 grid (:func:`theta21_grid`; the CLI's sweeps and tables)
MAX_GRID_POINTS = 100_000


@dataclass(frozen=True)
class SimulationSettings:
    """How each row is simulated (the paper's step on the three axes).

    Attributes
    ----------
    t_end : float or "auto"
        Span, s; "auto": :func:`gyroblock.simulation.auto_t_end` (12 time constants of the slowest mode of
        F or of the block at its steady state, at least 0.1 s).
    n_points : int
        Output points.
    rtol, atol : float
        CVODES tolerances (those of :func:`gyroblock.simulation.overshoot_sweep`).
    amplitude : float
        Step of w on each axis, rad/s.
    max_auto_t_end : float
        Longest "auto" span, s. A nearly singular block (the ill-conditioned rows near 180 deg)
        has modes of seconds to minutes that are also stiff; its full span costs seconds of
        integration per row. Capped, such a row reports what happened within the cap (e.g.
        "not settled") and its status says that the span was capped and what auto would have been.
    """

    t_end: float | str = "auto"
    n_points: int = 4001
    rtol: float = 1e-8
    atol: float = 1e-11
    amplitude: float = 0.10472
    max_auto_t_end: float = 2.0

    def __post_init__(self) -> None:
        if not (isinstance(self.t_end, str) and self.t_end == "auto"):
            object.__setattr__(self, "t_end", positive_scalar(self.t_end, "t_end"))
        object.__setattr__(self, "max_auto_t_end", positive_scalar(self.max_auto_t_end, "max_auto_t_end"))
        if isinstance(self.n_points, bool) or not isinstance(self.n_points, (int, np.integer)) or self.n_points < 3:
            raise InvalidParameterError(f"n_points must be an integer >= 3, got {self.n_points!r}")
        object.__setattr__(self, "amplitude", positive_scalar(self.amplitude, "amplitude"))

    def as_dict(self) -> dict[str, Any]:
        return {"t_end": self.t_end, "n_points": int(self.n_points), "rtol": float(self.rtol),
                "atol": float(self.atol), "amplitude_rad_s": float(self.amplitude),
                "max_auto_t_end_s": float(self.max_auto_t_end)}


def _nan_sim(status: str) -> dict[str, Any]:
    row: dict[str, Any] = {c: math.nan for c in SIM_COLUMNS}
    row["sim_diverged"] = False
    row["sim_outcome"] = "not simulated"
    row["sim_status"] = status
    return row


def _maxf(v: Any) -> float:
    a = np.asarray(v, float)
    return float(np.max(a)) if a.size and np.all(np.isfinite(a)) else math.nan


def simulate_row(orientation: Any, settings: SimulationSettings = SimulationSettings()) -> dict[str, Any]:
    """The simulation columns (:data:`SIM_COLUMNS`) of one orientation: the paper's step response.

    Uses :func:`gyroblock.simulation.simulate` (the paper's step along (1, 1, 1)) and
    :func:`gyroblock.simulation.direction_columns` (linearized overshoot over the 26 step
    directions); a simulation without metrics gives its outcome and status and NaN metrics.
    """
    capped = ""
    if settings.t_end == "auto":
        T = auto_t_end(orientation, amplitude=settings.amplitude)
        if T > settings.max_auto_t_end:
            capped = f" (span capped at {settings.max_auto_t_end:g} s; auto: {T:.3g} s)"
            T = settings.max_auto_t_end
    else:
        T = float(settings.t_end)
    try:
        s = simulate(orientation, None, step_profile(settings.amplitude), T, n_points=int(settings.n_points),
                     rtol=settings.rtol, atol=settings.atol)
    except GyroblockError as exc:
        return _nan_sim(f"not simulated: {type(exc).__name__}: {exc}") | {"sim_t_end_s": T}
    ce = np.abs(np.asarray(s.classic_error_pct, float))
    return direction_columns(orientation) | {
        "overshoot_1_pct": float(s.overshoot_pct[0]), "overshoot_2_pct": float(s.overshoot_pct[1]),
        "overshoot_3_pct": float(s.overshoot_pct[2]), "overshoot_mean_pct": float(s.overshoot_mean_pct),
        "settling_time_s": _maxf(s.settling_time_s), "settling_time_2pct_s": _maxf(s.settling_time_2pct_s),
        "gyro_settling_time_s": float(np.nanmax(s.gyro_settling_time_s)) if np.any(np.isfinite(s.gyro_settling_time_s)) else math.nan,
        "settling_ratio": float(s.settling_ratio),
        "static_error_max_pct": _maxf(np.abs(s.static_error_pct)),
        "classic_error_max_pct": float(np.nanmax(ce)) if np.any(np.isfinite(ce)) else math.nan,
        "sim_t_end_s": float(T), "sim_outcome": s.outcome, "sim_diverged": bool(s.diverged),
        "sim_status": str(s.status) + capped,
    }


def _n3_columns(theta3_deg: Any) -> dict[str, float]:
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
    """``np.arange(start, stop, step)`` (stop excluded), validated: step > 0, start < stop, at most
    :data:`MAX_GRID_POINTS` points (the message prints the count compactly, also when it overflows)."""
    a = finite_scalar(start, "start")
    b = finite_scalar(stop, "stop")
    h = positive_scalar(step, "step")
    if not a < b:
        raise InvalidParameterError(f"stop must be > start={a!r}, got {b!r}")
    x = (b - a) / h  # inf when it overflows (a subnormal step, a huge span)
    if not x - 1e-9 <= MAX_GRID_POINTS:
        count = f"about {x:.3g}" if math.isfinite(x) else "more than 1e308"
        least = (b - a) / MAX_GRID_POINTS
        hint = f" (a step of at least {least:.3g})" if math.isfinite(least) else ""
        raise InvalidParameterError(f"step={h!r} gives {count} points on [{a!r}, {b!r}); expected at most "
                                    f"{MAX_GRID_POINTS}{hint}")
    n = math.ceil(x - 1e-9)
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
    w = as_weights(weights).a
    grid = np.arange(0.0, 360.0, 1.0) if theta21_deg is None else np.atleast_1d(np.asarray(theta21_deg, float))
    show = (None if grid.size > 50 else False) if progress is None else flag(progress, "progress")
    tic = time.perf_counter()
    sw = sweep(grid, weights=w, n_starts=n_starts, progress=show, executor=executor)
    present = [c for c in SWEEP_COLUMNS if c in sw.columns]
    rows = []
    bar = progress_bar(len(sw), "simulate rows", show if simulate else False)
    for r in sw.itertuples(index=False):
        ok = bool(r.success)
        th3 = np.array([r.theta3_1_deg, r.theta3_2_deg, r.theta3_3_deg], float) if ok else np.full(3, np.nan)
        row: dict[str, Any] = {"theta21_deg": float(r.theta21_deg), "theta3_1_deg": th3[0], "theta3_2_deg": th3[1],
                               "theta3_3_deg": th3[2], **_n3_columns(th3),
                               "J": float(r.J) if ok else math.nan, "J_lqr": float(r.J_lqr),
                               "closed_form_gap": float(r.closed_form_gap) if ok else math.nan,
                               "realizable": bool(r.realizable), **_eig_columns(r.eigenvalues, ok),
                               "sigma_min_output": float(r.sigma_min_output) if ok else math.nan,
                               "sigma_min_input": float(r.sigma_min_input) if ok else math.nan}
        for c in present:
            row[c] = getattr(r, c)
        if not ok:
            row.update(_nan_sim("not simulated: no design"))
        elif simulate:
            row.update(simulate_row(BlockOrientation.paper(float(r.theta21_deg), th3), sim))
        else:
            row.update(_nan_sim("not simulated: simulate=False"))
        row["success"] = ok
        row["status"] = str(r.status) if r.status is not None else ""
        rows.append(row)
        bar.update()
    bar.close()
    cols = [c for c in ORIENTATION_COLUMNS if c not in SWEEP_COLUMNS or c in present]
    df = pd.DataFrame(rows, columns=cols)
    _fix_dtypes(df)
    df.attrs["parameters"] = {
        "theta21_deg": _grid_description(grid), **{k: v for k, v in sw.attrs.get("parameters", {}).items()
                                                   if k in ("ill_conditioned_threshold", "equal_J_rtol")}, "weights": list(w), "n_starts": int(n_starts),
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
        elif c in BOOL_COLUMNS:
            df[c] = df[c].astype(bool)
        elif c in INT_COLUMNS and not df[c].isna().any():
            df[c] = df[c].astype("int64")
        elif c in STR_COLUMNS:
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
    d = design(t, weights=(0.0, 1.0, 1.0), gyro1_deg=PAPER_PRINTED_GYRO1_DEG)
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
            row.update(_nan_sim("not simulated: simulate=False"))
        elif o is None:
            row.update(_nan_sim("not simulated: no design"))
        else:
            row.update(simulate_row(o, sim))
        row["name"] = n
        row["description"] = spec.description
        rows.append(row)
        bar.update()
    bar.close()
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


def table_caption(table: str, df: pd.DataFrame, weights: Any = (1.0, 1.0, 1.0)) -> str:
    """The caption of an export table: what it shows and how it was computed (from ``df.attrs``)."""
    p = df.attrs.get("parameters", {})
    simp = p.get("simulation") or {}
    how = (f"step {simp.get('amplitude_rad_s', 0.10472):g} rad/s on each axis, t_end {simp.get('t_end', 'auto')}, "
           f"rtol {simp.get('rtol', 1e-8):g}" if simp else "not simulated")
    if table == "orientation":
        a = ", ".join(f"{float(v):g}" for v in as_weights(weights).a)
        return (f"J-optimal orientation of gyro 3 against theta21 (physical convention, gyro 1 N1 = I, a = ({a}); "
                f"gyroblock.sweep; {how}); every 10 deg shown, the full table in CSV and JSON")
    return f"Named designs (convention per row; {how})"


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
    fs = check_formats(formats)
    which = tuple(dict.fromkeys(tables))
    if not which or any(t not in TABLE_STEMS for t in which):
        raise InvalidParameterError(f"tables must be a non-empty subset of {tuple(TABLE_STEMS)}, got {tables!r}")
    if designs is not None:
        bad = [n for n in designs if n not in NAMED_DESIGNS]
        if bad or not designs:
            raise InvalidParameterError(f"designs must be names from {tuple(NAMED_DESIGNS)}, got {list(designs)!r}")
    grid = theta21_grid(0.0, 360.0, step) if theta21_deg is None else theta21_deg
    out = check_writable(folder)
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
    DataFrame's ``attrs``), LaTeX/Markdown showing the excerpts :data:`~gyroblock.reports.schema.EXCERPTS`.
    Everything is rendered first and written as one commit
    (:func:`~gyroblock.reports.table_io.atomic_write_texts`): after an error or an interrupt the
    folder holds either every new file or the files it held before.
    """
    fs = check_formats(formats)
    bad = [t for t in tables if t not in TABLE_STEMS]
    if bad:
        raise InvalidParameterError(f"tables must be named from {tuple(TABLE_STEMS)}, got {bad!r}")
    out = check_writable(folder)
    date_s = iso_date(date)
    res = ExportResult(out)
    texts: dict[Path, str] = {}
    for t, df in tables.items():
        if t == "orientation":
            meta = table_metadata(df, t, convention="physical", weights=weights, date=date_s)
        else:
            meta = table_metadata(df, t, convention="physical", weights=(1.0, 1.0, 1.0), date=date_s)
            meta["convention_note"] = "per row: see the columns 'convention' and a1, a2, a3"
        rendered = render_table(df, TABLE_STEMS[t], fs, metadata=meta, display_columns=EXCERPTS[t],
                                caption=table_caption(t, df, weights if t == "orientation" else (1.0, 1.0, 1.0)))
        res.tables[t] = df
        res.files[t] = table_files(out, TABLE_STEMS[t], rendered)
        texts.update({res.files[t][f]: text for f, text in rendered.items()})
    atomic_write_texts(texts)  # one commit: every file new, or (error, Ctrl-C) every file as it was
    return res


def overshoot_frame(table: pd.DataFrame) -> pd.DataFrame:
    """An orientation table for :func:`gyroblock.reports.figures.plot_fig2`: every row, sorted by
    theta^2_1, with NaN overshoots where no design or no converged simulation exists (the
    figure breaks its lines there)."""
    df = table.sort_values("theta21_deg").reset_index(drop=True).copy()
    bad = ~df["success"].astype(bool) | df["overshoot_mean_pct"].isna()
    cols = [c for c in df.columns if c.startswith("overshoot_")]
    df.loc[bad, cols] = math.nan
    return df
