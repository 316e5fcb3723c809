"""The commands that write the project's outputs: ``tables`` (the export tables) and ``run`` (the notebooks).

Both check their output folder before computing anything and write every file atomically
(:func:`gyroblock.reports.table_io.atomic_write`), so a failure leaves no partial file. ``run``
executes the notebooks on their own kernels (a process pool for ``--jobs`` > 1) and does not defer
interrupts (papermill reaches no checkpoint): nothing it started outlives it, the workers of its
pool and the notebooks' kernels (and their children) are stopped on the way out. Progress bars are
drawn on a terminal only; elsewhere long commands report one line per step.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

from .. import notebooks as nbs
from ..errors import InvalidParameterError
from ..execution import run_chunks
from ..reports.table_io import check_folder_path, check_writable
from ..reports.tables import write_tables
from ..validation import integer
from .app import arg, subcommand

__all__ = ["TABLES_NOTEBOOK", "cmd_run", "cmd_tables"]


@subcommand(
    "tables",
    "compute the export tables (orientation over theta^2_1, named designs) and write them to DIR",
    arg("--out", default="results/tables", metavar="DIR", help="output folder (default results/tables)"),
    arg("--step", type=float, default=1.0, help="theta^2_1 step of the orientation table, degrees (default 1)"),
    arg("--formats", nargs="+", choices=("csv", "json", "tex", "md"), default=["csv", "json", "tex", "md"],
        help="file formats (default: all four)"),
    arg("--designs", nargs="+", metavar="NAME", help="named designs to include (default: all)"),
    arg("--only", choices=("orientation", "designs"), help="write only one of the two tables"),
    arg("--no-simulation", action="store_true", help="skip the step-response columns (faster)"),
    arg("--no-progress", action="store_true", help="no progress bars"),
)
def cmd_tables(args: argparse.Namespace) -> int:
    """``gyroblock tables [--out DIR] [--step H] [--formats csv json tex md] [--designs NAME ...]``."""
    check_folder_path(args.out, argument="--out")  # a file or a symlink loop in the way, named (creates nothing)
    res = write_tables(
        args.out, step=args.step, formats=args.formats, designs=args.designs, simulate=not args.no_simulation,
        progress=False if args.no_progress else None, tables=(args.only,) if args.only else ("orientation", "designs"),
    )
    _print_tables(res)
    return 0


def _print_tables(res: Any) -> None:
    for name, files in res.files.items():
        df = res.tables[name]
        print(f"{name} table: {len(df)} rows, {int(df['success'].sum())} with a design -> "
              + ", ".join(p.name for p in files.values()))
    print(f"tables written to {Path(res.folder).resolve()}")


def _is_terminal() -> bool:
    """Whether stderr (where progress bars go) is a terminal."""
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


TABLES_NOTEBOOK = "04_tables"


def _export_parameters(size: str) -> dict[str, Any]:
    """write_tables arguments equivalent to notebook 04's registered parameters."""
    p = nbs.NOTEBOOKS[TABLES_NOTEBOOK].parameters(size) if TABLES_NOTEBOOK in nbs.NOTEBOOKS else {}
    designs = p.get("designs", "all")
    return {"step": float(p.get("theta21_step", 1.0)), "designs": None if designs == "all" else list(designs)}


def _run_one_notebook(chunk: list[tuple]) -> list[Path]:
    """Execute one notebook of ``gyroblock run`` (top-level: the process pool pickles it)."""
    (name, out, kernel, size, i, n, description, bars), = chunk
    print(f"[{i}/{n}] {name} ({size} parameters): {description}", flush=True)
    t0 = time.perf_counter()
    path = nbs.run_notebook(name, out, kernel_name=kernel, progress=bars, size=size)
    print(f"[{i}/{n}] {name} done in {time.perf_counter() - t0:.1f} s -> {path}", flush=True)
    return [path]


@subcommand(
    "run",
    "the main job: execute every available notebook into OUT/notebooks, tables into OUT/tables, figures into OUT/figures",
    arg("--out", default="results", metavar="DIR", help="results folder (created if absent; default results)"),
    arg("--small", action="store_true", help="use each notebook's small (test) parameters"),
    arg("--only", nargs="+", metavar="NAME", help="run only these registered notebooks"),
    arg("--kernel", default="python3", help="Jupyter kernel name (default python3)"),
    arg("--no-tables", action="store_true",
        help=f"do not write the export tables when notebook {TABLES_NOTEBOOK} (which writes them) is not run"),
    arg("--no-progress", action="store_true", help="no per-cell progress bar"),
    arg("--jobs", type=int, default=None, metavar="N",
        help="notebooks executed at the same time, each on its own kernel (default: the machine's cores)"),
    defer_interrupts=False,
)
def cmd_run(args: argparse.Namespace) -> int:
    """``gyroblock run [--out DIR] [--small] [--only NAME ...] [--kernel K] [--no-tables] [--no-progress]``."""
    if args.only:
        unknown = [n for n in args.only if n not in nbs.NOTEBOOKS]
        if unknown:
            raise InvalidParameterError(f"--only: unknown notebooks {unknown}; expected names from {tuple(nbs.NOTEBOOKS)}")
    out = check_writable(args.out, argument="--out").resolve()  # fails early if it cannot be created or written
    folders = {k: out / k for k in ("notebooks", "tables", "figures")}
    for folder in folders.values():
        folder.mkdir(parents=True, exist_ok=True)

    available = nbs.available_notebooks()
    for name, path in nbs.missing_notebooks().items():
        if not args.only or name in args.only:
            print(f"skipping {name}: {path} does not exist yet", file=sys.stderr)
    for path in nbs.unregistered_notebooks():
        print(f"not running {path.name}: it has no entry in gyroblock.notebooks.NOTEBOOKS", file=sys.stderr)
    names = [n for n in available if not args.only or n in args.only]
    if not names:
        raise nbs.NotebookError("no notebook to run: none of the selected registered notebooks exists")
    size = "small" if args.small else "full"
    jobs = integer((os.cpu_count() or 1) if args.jobs is None else args.jobs, "--jobs", minimum=1, maximum=64)
    jobs = min(jobs, len(names))
    # the notebooks are independent: longest first on `jobs` kernels at once; each kernel does
    # small-matrix linear algebra, where BLAS threads only compete with the other kernels
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    order = sorted(names, key=lambda n: -available[n].cost_s)
    # papermill's per-cell bar is a tqdm bar of its own: one notebook at a time on a terminal only (a
    # pipe or a log file would get one endless line of carriage returns; the [i/n] lines report there)
    bars = jobs == 1 and not args.no_progress and _is_terminal()
    t_all = time.perf_counter()
    jobs_list = [(name, str(out), args.kernel, size, i, len(order), available[name].description, bars)
                 for i, name in enumerate(order, 1)]
    done = run_chunks(_run_one_notebook, [[j] for j in jobs_list], executor=None if jobs == 1 else "process",
                      n_workers=jobs, progress=False, defer_interrupts=False)  # papermill: no checkpoints
    if TABLES_NOTEBOOK not in names and not args.no_tables:
        print(f"export tables ({size} parameters; notebook {TABLES_NOTEBOOK} was not run) ...", flush=True)
        t0 = time.perf_counter()
        res = write_tables(folders["tables"], **_export_parameters(size), progress=not args.no_progress)
        print(f"export tables done in {time.perf_counter() - t0:.1f} s", flush=True)
        _print_tables(res)
    n_tables = len([p for p in folders["tables"].iterdir() if p.is_file()])
    n_figures = len([p for p in folders["figures"].iterdir() if p.is_file()])
    print(f"ran {len(done)} notebook(s) in {time.perf_counter() - t_all:.1f} s")
    print(f"  executed notebooks: {folders['notebooks']}")
    print(f"  figures:            {folders['figures']} ({n_figures} files)")
    print(f"  tables:             {folders['tables']} ({n_tables} files)")
    print(f"  other outputs (e.g. summary.json): {out}")
    return 0
