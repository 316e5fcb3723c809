"""Command-line interface: ``gyroblock <command> ...`` (also ``python -m gyroblock``).

Each subcommand is one function decorated with :func:`subcommand`, which declares its arguments;
adding a command is writing one such function. Every function takes the parsed
:class:`argparse.Namespace` and returns the exit status.

Errors on bad input (unknown command, an angle outside its domain, an unwritable folder) are
printed as one line ``gyroblock: error: ...`` on stderr with a non-zero exit status, without a
traceback: :class:`gyroblock.errors.GyroblockError` and :class:`OSError` are caught at the top.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import GyroblockError

__all__ = ["COMMANDS", "build_parser", "main", "subcommand"]

PROG = "gyroblock"

#: exit status of a usage error (argparse's convention) and of a failed command
EXIT_USAGE = 2
EXIT_FAILURE = 1


class _UsageError(Exception):
    """argparse rejected the command line (raised instead of printing usage and exiting)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(message)


@dataclass(frozen=True)
class Command:
    """A registered subcommand: its help, its arguments and the function that runs it."""

    name: str
    help: str
    arguments: tuple[tuple[tuple[Any, ...], dict[str, Any]], ...]
    run: Callable[[argparse.Namespace], int]


#: name -> Command, in the order the commands were defined
COMMANDS: dict[str, Command] = {}


def arg(*flags: Any, **kwargs: Any) -> tuple[tuple[Any, ...], dict[str, Any]]:
    """One ``add_argument`` call, for :func:`subcommand`."""
    return flags, kwargs


def subcommand(name: str, help: str, *arguments: tuple[tuple[Any, ...], dict[str, Any]]):
    """Register the decorated function as ``gyroblock <name>`` with the given :func:`arg` s."""

    def register(fn: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
        COMMANDS[name] = Command(name, help, tuple(arguments), fn)
        return fn

    return register


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with one sub-parser per registered command."""
    from . import __version__

    parser = _Parser(
        prog=PROG,
        description="Optimal orientation of a block of three rate gyros (after V. V. Aleshkin).",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for cmd in COMMANDS.values():
        p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.help)
        for flags, kwargs in cmd.arguments:
            p.add_argument(*flags, **kwargs)
        p.set_defaults(_run=cmd.run)
    return parser


def _one_line(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    if isinstance(exc, OSError) and exc.filename and str(exc.filename) not in text:
        text = f"{text}: {exc.filename}"
    return " ".join(text.split())


def _fail(message: str, status: int) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 on success).

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        return _fail(_one_line(exc), EXIT_USAGE)
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0)
    try:
        return int(args._run(args))
    except (GyroblockError, OSError) as exc:
        return _fail(_one_line(exc), EXIT_FAILURE)
    except KeyboardInterrupt:
        return _fail("interrupted", 130)


# --------------------------------------------------------------------------------------------
# helpers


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
    """A :class:`~gyroblock.paper_route.PaperRouteResult` as a JSON-ready dict (``--json``)."""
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


def _fmt_matrix(M: np.ndarray, indent: str = "  ") -> str:
    return "\n".join(indent + "  ".join(f"{v:12.6f}" for v in row) for row in np.atleast_2d(M))


# --------------------------------------------------------------------------------------------
# commands


@subcommand(
    "paper-route",
    "the paper's route at one theta^2_1: Riccati (9), Sylvester, closed-form branches (10)-(12)",
    arg("theta21", type=float, metavar="THETA21", help="theta^2_1 in degrees (not a multiple of 180)"),
    arg("--convention", choices=("physical", "paper-printed"), default="physical",
        help="physical (default): the block of Fig. 1 as (1), (4) give it; paper-printed: reproduces the printed A_ij"),
    arg("--weights", type=float, nargs=3, default=(1.0, 1.0, 1.0), metavar=("A1", "A2", "A3"),
        help="weights a_j of criterion (8) (default 1 1 1; a3 > 0)"),
    arg("--integrate", action="store_true", help="also integrate the Riccati ODE (9) to steady state"),
    arg("--json", action="store_true", help="print the result as JSON"),
)
def cmd_paper_route(args: argparse.Namespace) -> int:
    """``gyroblock paper-route THETA21 [--convention C] [--weights a1 a2 a3] [--integrate] [--json]``."""
    from .paper_route import paper_route

    r = paper_route(args.theta21, args.convention, tuple(args.weights), integrate=args.integrate)
    if args.json:
        print(json.dumps(paper_route_record(r), indent=2, allow_nan=False))
        return 0
    print(f"theta21 = {r.theta21_deg:g} deg, convention = {r.convention}, weights = {r.weights}")
    print("A (stabilizing ARE solution of (9)):")
    print(_fmt_matrix(r.A))
    if r.A_ode is not None:
        print(f"Riccati ODE (9) steady state: max |A_ode - A| = {np.max(np.abs(r.A_ode - r.A)):.2e}")
    print(f"J_lqr = trace(A) = {r.J_lqr:.6f}   Sylvester: {'pass' if r.sylvester else 'FAIL'}")
    print("LQR gain K (U = -K y): " + "  ".join(f"{v:.6f}" for v in r.K))
    print("closed-loop eigenvalues (tau units): " + "  ".join(f"{v:.6f}" for v in r.eigenvalues))
    n_adm = len(r.admissible_branches)
    print(f"closed-form branches: {len(r.branches)}, admissible: {n_adm}, realizable: {r.realizable}")
    for i, b in enumerate(r.branches):
        angles = "(none)".center(28) if not b.proper else "  ".join(f"{v:8.3f}" for v in b.theta3_deg)
        status = "admissible" if b.admissible else b.reason
        print(f"  [{i:2d}] theta3 = {angles}  residual {b.residual:.1e}  {status}")
    return 0


@subcommand(
    "run",
    "execute every available notebook into OUT/notebooks (figures and tables under OUT)",
    arg("--out", required=True, metavar="DIR", help="results folder (created if absent)"),
    arg("--small", action="store_true", help="use each notebook's small (test) parameters"),
    arg("--only", nargs="+", metavar="NAME", help="run only these registered notebooks"),
    arg("--kernel", default="python3", help="Jupyter kernel name (default python3)"),
    arg("--no-progress", action="store_true", help="no per-cell progress bar"),
)
def cmd_run(args: argparse.Namespace) -> int:
    """``gyroblock run --out DIR [--small] [--only NAME ...] [--kernel K] [--no-progress]``."""
    from . import notebooks as nbs
    from .errors import InvalidParameterError

    if args.only:
        unknown = [n for n in args.only if n not in nbs.NOTEBOOKS]
        if unknown:
            raise InvalidParameterError(f"--only: unknown notebooks {unknown}; expected names from {tuple(nbs.NOTEBOOKS)}")
    out = Path(args.out).expanduser().resolve()
    folders = {k: out / k for k in ("notebooks", "tables", "figures")}
    for folder in folders.values():
        folder.mkdir(parents=True, exist_ok=True)
    probe = out / ".gyroblock-write-test"
    probe.write_text("ok")  # fails early (OSError) if the folder is not writable
    probe.unlink()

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
    done, t_all = [], time.perf_counter()
    for i, name in enumerate(names, 1):
        print(f"[{i}/{len(names)}] {name} ({size} parameters): {available[name].description}", flush=True)
        t0 = time.perf_counter()
        path = nbs.run_notebook(name, out, kernel_name=args.kernel, progress=not args.no_progress, size=size)
        print(f"[{i}/{len(names)}] {name} done in {time.perf_counter() - t0:.1f} s -> {path}", flush=True)
        done.append(path)
    print(f"ran {len(done)} notebook(s) in {time.perf_counter() - t_all:.1f} s")
    print(f"  executed notebooks: {folders['notebooks']}")
    print(f"  figures:            {folders['figures']}")
    print(f"  tables:             {folders['tables']}")
    print(f"  other outputs (e.g. summary.json): {out}")
    return 0
