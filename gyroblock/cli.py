"""Command-line interface: ``gyroblock <command> ...`` (also ``python -m gyroblock``).

Each subcommand is one function decorated with :func:`subcommand`, which declares its arguments;
adding a command is writing one such function. Every function takes the parsed
:class:`argparse.Namespace` and returns the exit status.

Errors on bad input (unknown command, an angle outside its domain, an unwritable folder) are
printed as one line ``gyroblock: error: ...`` on stderr with a non-zero exit status, without a
traceback: :class:`gyroblock.errors.GyroblockError`, :class:`OSError` and :class:`ValueError` are
caught at the top. Commands that write files check the output folder before computing anything
and write every file atomically (:func:`gyroblock.reports.table_io.atomic_write`), so a failure leaves no
partial file. Ctrl-C stops a command every time with exit status 130 (``gyroblock: error:
interrupted``), SIGTERM with exit status 143 (``gyroblock: error: terminated``): a computing
command runs under :func:`gyroblock.interrupts.deferred_interrupt`, so the signal is never
raised inside CasADi (where it would be lost or turned into another error) but at the next
checkpoint (each solver call's end, each chunk, before output is committed); nothing computed
under an interrupt is written and an existing output file keeps its content. Nothing the
command started outlives it: the workers of its process pools and the notebooks' kernels (and
their children) are stopped on the way out.
A design that fails still prints its record (``--json``: ``"success": false`` and nulls), then
exits with status 1. Progress bars are drawn on a terminal only; elsewhere long commands report
one line per step.

Commands: ``paper-route``, ``design``, ``sweep``, ``simulate``, ``tables``, ``run``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import notebooks as nbs
from .direct_design import DesignOptions, design, sweep
from .errors import EXIT_TERMINATED, GyroblockError, InvalidParameterError, Terminated, one_line
from .mounting import verdict_text
from .execution import run_chunks
from .interrupts import deferred_interrupt, raising_signals
from .orientation import BlockOrientation
from .paper_method import paper_route
from .reports.table_io import check_folder_path, check_writable, table_metadata, to_json_text, write_table
from .reports.tables import theta21_grid, write_tables
from .experiments import simulate_step
from .simulation import auto_t_end
from .validation import integer
from .version import __version__

__all__ = ["COMMANDS", "build_parser", "main", "subcommand"]

PROG = "gyroblock"

#: exit status of a usage error (argparse's convention) and of a failed command
EXIT_USAGE = 2
EXIT_FAILURE = 1
#: exit status after Ctrl-C (128 + SIGINT, the shell's convention); nothing is written
EXIT_INTERRUPTED = 130
# EXIT_TERMINATED (imported): exit status after SIGTERM (128 + SIGTERM); nothing is written
#: exit status when stdout was closed by its reader (128 + SIGPIPE)
EXIT_BROKEN_PIPE = 141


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
    #: run the whole command under :func:`gyroblock.interrupts.deferred_interrupt` (no Ctrl-C is
    #: ever raised inside CasADi; it stops the command at the next checkpoint). Off for commands
    #: that only wait for other processes (``run``: papermill reaches no checkpoint; a signal raises
    #: where it arrives, and the notebooks' kernels are shut down on the way out).
    defer_interrupts: bool = True


#: name -> Command, in the order the commands were defined
COMMANDS: dict[str, Command] = {}


def arg(*flags: Any, **kwargs: Any) -> tuple[tuple[Any, ...], dict[str, Any]]:
    """One ``add_argument`` call, for :func:`subcommand`."""
    return flags, kwargs


def subcommand(name: str, help: str, *arguments: tuple[tuple[Any, ...], dict[str, Any]],
               defer_interrupts: bool = True):
    """Register the decorated function as ``gyroblock <name>`` with the given :func:`arg` s."""

    def register(fn: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
        COMMANDS[name] = Command(name, help, tuple(arguments), fn, defer_interrupts)
        return fn

    return register


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with one sub-parser per registered command."""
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
        p.set_defaults(_run=cmd.run, _defer_interrupts=cmd.defer_interrupts)
    return parser


def _is_terminal() -> bool:
    """Whether stderr (where progress bars go) is a terminal."""
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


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
    try:
        with raising_signals():  # SIGTERM raises Terminated, as SIGINT raises KeyboardInterrupt
            return _main(argv)
    except KeyboardInterrupt:  # wherever it arrives: parsing, the command, printing an error
        return _fail("interrupted", EXIT_INTERRUPTED)
    except Terminated:
        return _fail("terminated", EXIT_TERMINATED)


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        return _fail(one_line(exc), EXIT_USAGE)
    except Terminated:
        raise
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0)
    try:
        with deferred_interrupt() if args._defer_interrupts else contextlib.nullcontext():
            status = int(args._run(args))
        return status  # (a Ctrl-C after the last checkpoint is delivered as the block ends: 130)
    except BrokenPipeError:  # the reader went away (| head): stop quietly
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except Exception as exc:
        stop = _interrupt_in_chain(exc)
        if stop is not None:
            raise (Terminated() if isinstance(stop, Terminated) else KeyboardInterrupt()) from exc
        if isinstance(exc, (GyroblockError, OSError, ValueError)):
            return _fail(one_line(exc), EXIT_FAILURE)
        raise


def _interrupt_in_chain(exc: BaseException) -> BaseException | None:
    """The ``KeyboardInterrupt`` or :class:`~gyroblock.errors.Terminated` in ``exc``'s chain of causes and contexts.

    A signal raises its exception in whatever Python code runs when it is handled; inside a
    conversion that C code drives (numpy reading a CasADi matrix through ``__array__``, a SWIG
    wrapper) the C caller may replace it by its own error (``SystemError: ... returned a result
    with an exception set``), with the interrupt as its cause or context. Such an error is the
    interrupt, not a failure of the computation. None if there is no interrupt in the chain.
    """
    seen: set[int] = set()
    todo: list[BaseException | None] = [exc]
    while todo:
        e = todo.pop()
        if e is None or id(e) in seen:
            continue
        if isinstance(e, (KeyboardInterrupt, Terminated)):
            return e
        seen.add(id(e))
        todo += [e.__cause__, e.__context__]
    return None


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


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



def _t_end(text: str) -> float | str:
    """argparse type of --t-end: a float in seconds or 'auto'."""
    if text == "auto":
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds (a float) or 'auto', got {text!r}") from None


#: the fields of ``gyroblock design --json``, in order
DESIGN_FIELDS = (
    "theta21_deg", "theta1_deg", "theta2_deg", "theta3_deg", "N3", "free", "weights", "J", "J_lqr",
    "closed_form_gap", "P", "F", "eigenvalues", "success", "status", "sigma_min_output", "sigma_min_input",
    "min_singular_value", "mounting_margin_deg", "mountable", "verdict", "mounting_text", "n_starts", "n_distinct",
    "iterations", "solve_time_s",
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


def _angles(v: Any) -> str:
    if _missing(v):
        return "(none)"
    return "(" + ", ".join(f"{x:.4f}" for x in np.asarray(v, float)) + ") deg"


def _num(v: Any, fmt: str) -> str:
    """``format(v, fmt)``, or "n/a" for a value a failed design does not have (None)."""
    return "n/a" if v is None else format(v, fmt)


def _design_text(r: dict[str, Any]) -> str:
    """The text report of ``gyroblock design`` from its :func:`design_record`."""
    lines = [
        f"free = {r['free']}, weights = {tuple(r['weights'] or ())}, theta21 = {_num(r['theta21_deg'], '.4f')} deg",
        f"gyro 2: {_angles(r['theta2_deg'])}   gyro 3: {_angles(r['theta3_deg'])}",
    ]
    if not _missing(r["N3"]):
        # what a mechanic needs to mount gyro 3: its axes in the body frame U
        lines.append("N^3 (rows: output, input, spin axis of gyro 3 in the body frame U):")
        lines.append(_fmt_matrix(np.asarray(r["N3"], float), "  "))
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


@subcommand(
    "design",
    "direct NLP design: the orientation minimizing J at theta^2_1 (physical convention)",
    arg("theta21", type=float, nargs="?", default=40.0, metavar="THETA21",
        help="theta^2_1 in degrees, not a multiple of 180 (default 40; the start for --free gyro2+gyro3, ignored "
             "for theta21+theta3)"),
    arg("--free", choices=("theta3", "theta21+theta3", "gyro2+gyro3"), default="theta3",
        help="free angles (default theta3: gyro 3 only)"),
    arg("--weights", type=float, nargs=3, default=(1.0, 1.0, 1.0), metavar=("A1", "A2", "A3"),
        help="weights a_j of criterion (8) (default 1 1 1)"),
    arg("--min-singular-value", type=float, default=None, metavar="S",
        help="lower bound in (0, 1) on the smallest singular values of the output- and input-axis matrices "
             "(default: 0.3 for gyro2+gyro3, off otherwise)"),
    arg("--n-starts", type=int, default=4, metavar="N", help="starts of the NLP (default 4)"),
    arg("--json", action="store_true", help="print the result as JSON"),
)
def cmd_design(args: argparse.Namespace) -> int:
    """``gyroblock design [THETA21] [--free F] [--weights a1 a2 a3] [--min-singular-value S] [--json]``."""
    d = design(args.theta21, free=args.free, weights=tuple(args.weights),
               min_singular_value=args.min_singular_value, options=DesignOptions(n_starts=args.n_starts))
    rec = design_record(d)
    if args.json:
        print(json.dumps(rec, indent=2, allow_nan=False))
    else:
        print(_design_text(rec))
    if not d.success:
        return _fail(f"no verified design at theta21 = {d.theta21_deg:g} deg: {d.status}", EXIT_FAILURE)
    return 0


@subcommand(
    "sweep",
    "optimal gyro-3 orientation over a theta^2_1 grid (gb.sweep), optionally written to CSV or JSON",
    arg("--start", type=float, default=0.0, help="first theta^2_1, degrees (default 0)"),
    arg("--stop", type=float, default=360.0, help="end of the grid, degrees, excluded (default 360)"),
    arg("--step", type=float, default=1.0, help="grid step, degrees (> 0, default 1)"),
    arg("--weights", type=float, nargs=3, default=(1.0, 1.0, 1.0), metavar=("A1", "A2", "A3"),
        help="weights a_j of criterion (8) (default 1 1 1)"),
    arg("--n-starts", type=int, default=4, metavar="N", help="starts at each block's first point (default 4)"),
    arg("--out", metavar="FILE", help="write the rows to FILE.csv or FILE.json (atomically)"),
    arg("--json", action="store_true", help="print the table as JSON (metadata and rows) on stdout"),
    arg("--no-progress", action="store_true", help="no progress bar"),
)
def cmd_sweep(args: argparse.Namespace) -> int:
    """``gyroblock sweep [--start A --stop B --step H] [--weights ...] [--out FILE] [--json]``."""
    grid = _grid(args.start, args.stop, args.step)
    out = None
    if args.out:
        out = Path(args.out).expanduser()
        if out.suffix not in (".csv", ".json"):
            raise InvalidParameterError(f"--out must end in .csv or .json, got {args.out!r}")
        check_writable(out.parent, argument="--out")
    weights = tuple(args.weights)
    df = sweep(grid, weights=weights, options=DesignOptions(n_starts=args.n_starts),
               progress=False if args.no_progress else None)
    params = {"theta21_deg": {"start": args.start, "stop": args.stop, "step": args.step, "n": int(grid.size)},
              "n_starts": args.n_starts, "free": "theta3"}
    meta = table_metadata(df, "sweep", params, "physical", weights)
    if out is not None:
        write_table(df, out.parent, out.stem, (out.suffix[1:],), metadata=meta)
    if args.json:
        print(to_json_text(df, meta), end="")
        return 0
    ok = df[df.success]
    print(f"{len(df)} points ({args.start:g} .. {args.stop:g} deg, step {args.step:g}), {len(ok)} with a design, "
          f"{int(df.realizable.sum())} realizable (J = J_lqr)")
    if len(ok):
        best = ok.loc[ok.J.idxmin()]
        print(f"smallest J = {best.J:.6f} at theta21 = {best.theta21_deg:g} deg, theta3 = "
              f"{_angles([best.theta3_1_deg, best.theta3_2_deg, best.theta3_3_deg])}")
    if out is not None:
        print(f"rows written to {out.resolve()}")
    return 0


def _grid(start: float, stop: float, step: float) -> np.ndarray:
    return theta21_grid(start, stop, step)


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


@subcommand(
    "simulate",
    "the paper's step response (Sec. 3): gyros (1) + onboard algorithm (2) at theta^2_1",
    arg("theta21", type=float, nargs="?", default=40.0, metavar="THETA21",
        help="theta^2_1 in degrees (default 40)"),
    arg("--theta3", type=float, nargs=3, metavar=("T1", "T2", "T3"),
        help="gyro 3's Euler angles, degrees (default: the J-optimal design at THETA21)"),
    arg("--step", type=float, default=0.10472, metavar="W", help="step of w on each axis, rad/s (default 0.10472)"),
    arg("--t-end", type=_t_end, default=0.1, metavar="T",
        help="simulated span in s, or 'auto' (12 time constants of the slowest eigenvalue; default 0.1)"),
    arg("--n-points", type=int, default=4001, metavar="N", help="output points (default 4001)"),
    arg("--rtol", type=float, default=1e-10, help="CVODES relative tolerance (default 1e-10)"),
    arg("--atol", type=float, default=1e-12,
        help="CVODES absolute tolerance per rad/s of the step (abstol = atol x its size; default 1e-12)"),
    arg("--json", action="store_true", help="print the metrics as JSON"),
)
def cmd_simulate(args: argparse.Namespace) -> int:
    """``gyroblock simulate [THETA21] [--theta3 t1 t2 t3] [--t-end T|auto] [--json]``."""
    if args.theta3 is None:
        d = design(args.theta21)
        if not d.success:
            raise InvalidParameterError(
                f"theta21={args.theta21!r}: no J-optimal design of gyro 3 ({d.status}); give --theta3 or another theta21"
            )
        theta3 = np.asarray(d.theta3_deg, float)
    else:
        theta3 = np.asarray(args.theta3, float)
    T = args.t_end
    if T == "auto":
        T = auto_t_end(BlockOrientation.paper(args.theta21, theta3))
    s = simulate_step(args.theta21, theta3, amplitude=args.step, t_end=T, n_points=args.n_points, rtol=args.rtol,
                      atol=args.atol)
    if args.json:
        rec = simulation_record(s)
        rec["theta21_deg"] = float(args.theta21)
        rec["theta3_deg"] = theta3.tolist()
        print(json.dumps(rec, indent=2, allow_nan=False))
        return 0
    print(f"theta21 = {args.theta21:g} deg, theta3 = {_angles(theta3)}, step {args.step:g} rad/s, t_end = {T:g} s")
    print("eigenvalues of the linearized inverse problem (1/s): "
          + "  ".join(f"{z:.2f}" for z in np.asarray(s.eigenvalues, complex)))
    print(f"status: {s.status}")
    rows = (("overshoot sigma_j (%)", s.overshoot_pct, 1.0), ("settling x_j 5 % (ms)", s.settling_time_s, 1e3),
            ("settling x_j 2 % (ms)", s.settling_time_2pct_s, 1e3),
            ("settling gyro i 5 % (ms)", s.gyro_settling_time_s, 1e3),
            ("static error x_j (%)", s.static_error_pct, 1.0), ("classic error gyro i (%)", s.classic_error_pct, 1.0))
    for label, v, k in rows:
        print(f"  {label:<26}" + "".join(f"{x * k:>14.6g}" for x in np.asarray(v, float)))
    print(f"  settling ratio gyros / x: {s.settling_ratio:.3f} (5 %), {s.settling_ratio_2pct:.3f} (2 %)")
    return 0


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
