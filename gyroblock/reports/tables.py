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

The orientation table is built here, the named designs in :mod:`gyroblock.reports.named_designs`,
the columns a row of either table shares (its simulation, N^3, eigenvalues) in
:mod:`gyroblock.reports.table_rows`; their public names are importable from here too.

Both tables are written by :func:`write_tables` / :func:`export_tables` through
:mod:`gyroblock.reports.writers` as CSV, JSON (a metadata block: versions, parameters,
convention, weights, date), LaTeX (booktabs) and Markdown, all files of one export as one atomic
commit.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..block import Block
from ..direct_design import DesignOptions, sweep
from ..errors import InvalidParameterError
from ..execution import progress_bar
from ..params import as_weights
from ..validation import finite_scalar, flag, positive_scalar
from .commit import atomic_write_texts, check_writable
from .named_designs import NAMED_DESIGNS, NamedDesign, designs_table
from .schema import EXCERPTS, ORIENTATION_COLUMNS, SWEEP_COLUMNS, TABLE_STEMS
from .table_rows import SimulationSettings, eigenvalue_columns, fix_dtypes, n3_columns, simulate_row, unsimulated_row
from .writers import FORMATS, check_formats, iso_date, render_table, table_files, table_metadata

__all__ = [
    "MAX_GRID_POINTS", "NAMED_DESIGNS", "ExportResult", "NamedDesign", "SimulationSettings", "designs_table",
    "export_tables", "orientation_table", "overshoot_frame", "simulate_row", "table_caption", "theta21_grid", "write_tables",
]

#: the most points of a theta^2_1 grid (:func:`theta21_grid`; the CLI's sweeps and tables)
MAX_GRID_POINTS = 100_000


# --------------------------------------------------------------------------------------------
# the orientation table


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
    options: DesignOptions | None = None,
    simulate: bool = True,
    sim: SimulationSettings = SimulationSettings(),
    progress: bool | None = None,
    executor: Any = None,
    block: Block | None = None,
) -> pd.DataFrame:
    """The optimal orientation of gyro 3 over theta^2_1 (physical convention), one row per angle.

    Parameters
    ----------
    theta21_deg : array_like, optional
        The angles, degrees (default ``np.arange(0, 360, 1.0)``).
    weights : sequence of 3 float
        a_j of criterion (8).
    options : DesignOptions, optional
        The search of :func:`gyroblock.sweep` (default ``DesignOptions()``).
    simulate : bool
        Simulate each row with the paper's step (about 20 ms a row), on the row's block (the
        block's gyro 1 and gyros).
    block : Block, optional
        The block swept, as in :func:`gyroblock.sweep` (default the physical convention's
        ``gb.Block.paper(0.0)``; ``convention="paper-printed"`` for the printed one).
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
    opts = DesignOptions() if options is None else options
    sw = sweep(grid, weights=w, options=opts, progress=show, executor=executor, block=block)
    template = Block.from_dict(sw.attrs["block"])
    present = [c for c in SWEEP_COLUMNS if c in sw.columns]
    rows = []
    bar = progress_bar(len(sw), "simulate rows", show if simulate else False)
    for r in sw.itertuples(index=False):
        ok = bool(r.success)
        th3 = np.array([r.theta3_1_deg, r.theta3_2_deg, r.theta3_3_deg], float) if ok else np.full(3, np.nan)
        row: dict[str, Any] = {"theta21_deg": float(r.theta21_deg), "theta3_1_deg": th3[0], "theta3_2_deg": th3[1],
                               "theta3_3_deg": th3[2], **n3_columns(th3),
                               "J": float(r.J) if ok else math.nan, "J_lqr": float(r.J_lqr),
                               "closed_form_gap": float(r.closed_form_gap) if ok else math.nan,
                               "realizable": bool(r.realizable), **eigenvalue_columns(r.eigenvalues, ok),
                               "sigma_min_output": float(r.sigma_min_output) if ok else math.nan,
                               "sigma_min_input": float(r.sigma_min_input) if ok else math.nan}
        for c in present:
            row[c] = getattr(r, c)
        if not ok:
            row.update(unsimulated_row("not simulated: no design"))
        elif simulate:
            row.update(simulate_row(Block.paper(float(r.theta21_deg), th3, convention=template.convention,
                                                params=template.params), sim))
        else:
            row.update(unsimulated_row("not simulated: simulate=False"))
        row["success"] = ok
        row["status"] = str(r.status) if r.status is not None else ""
        rows.append(row)
        bar.update()
    bar.close()
    cols = [c for c in ORIENTATION_COLUMNS if c not in SWEEP_COLUMNS or c in present]
    df = pd.DataFrame(rows, columns=cols)
    fix_dtypes(df)
    df.attrs["parameters"] = {
        "theta21_deg": _grid_description(grid), **{k: v for k, v in sw.attrs.get("parameters", {}).items()
                                                   if k in ("ill_conditioned_threshold", "equal_J_rtol")}, "weights": list(w), "n_starts": int(opts.n_starts),
        "block": sw.attrs["block"],
        "design": "gyroblock.sweep (free='theta3', continuation in theta21)", "simulate": bool(simulate),
        "simulation": sim.as_dict() if simulate else None, "wall_time_s": round(time.perf_counter() - tic, 3),
    }
    return df


def _grid_description(grid: np.ndarray) -> dict[str, Any]:
    d = np.diff(grid)
    if grid.size > 2 and np.allclose(d, d[0], rtol=0, atol=1e-9) and d[0] > 0:
        return {"start": float(grid[0]), "stop": float(grid[-1] + d[0]), "step": float(d[0]), "n": int(grid.size)}
    return {"values": [float(v) for v in grid]}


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
        conv = (p.get("block") or {}).get("convention", "physical")
        gyro1 = "gyro 1 N1 = I" if conv == "physical" else "gyro 1 N1 = diag(1, -1, -1)"
        return (f"J-optimal orientation of gyro 3 against theta21 ({conv} convention, {gyro1}, a = ({a}); "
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
    block: Block | None = None,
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
    block : Block, optional
        The block of the orientation table (:func:`orientation_table`).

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
            computed[t] = orientation_table(grid, weights=w, simulate=simulate, sim=sim, progress=progress, block=block)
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
    (:func:`~gyroblock.reports.commit.atomic_write_texts`): after an error or an interrupt the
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
