"""The commands that compute one result: ``paper-route``, ``design``, ``sweep``, ``simulate``.

Each prints its result as text or, with ``--json``, as its record (:mod:`gyroblock.cli.records`).
A design that fails still prints its record (``--json``: ``"success": false`` and nulls), then
exits with status 1. ``sweep --out`` checks its folder before computing anything and writes its
file atomically.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..block import Block, require_gyros
from ..direct_design import DesignOptions, design, sweep
from ..errors import InvalidParameterError
from ..experiments import simulate_step
from ..orientation import BlockOrientation
from ..paper_method import paper_route
from ..reports.table_io import check_writable, table_metadata, to_json_text, write_table
from ..reports.tables import theta21_grid
from ..simulation import auto_t_end
from .app import EXIT_FAILURE, arg, fail, subcommand
from .records import angles_text, design_record, design_text, matrix_text, paper_route_record, simulation_record

__all__ = ["cmd_design", "cmd_paper_route", "cmd_simulate", "cmd_sweep"]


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
    print(matrix_text(r.A))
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
    "design",
    "direct NLP design: the orientation minimizing J at theta^2_1 (physical convention)",
    arg("theta21", type=float, nargs="?", default=None, metavar="THETA21",
        help="theta^2_1 in degrees, not a multiple of 180 (default 40; the start for --free gyro2+gyro3, ignored "
             "for theta21+theta3)"),
    arg("--free", choices=("theta3", "theta21+theta3", "gyro2+gyro3"), default=None,
        help="free angles (default theta3: gyro 3 only)"),
    arg("--weights", type=float, nargs=3, default=(1.0, 1.0, 1.0), metavar=("A1", "A2", "A3"),
        help="weights a_j of criterion (8) (default 1 1 1)"),
    arg("--min-singular-value", type=float, default=None, metavar="S",
        help="lower bound in (0, 1) on the smallest singular values of the output- and input-axis matrices "
             "(default: 0.3 for gyro2+gyro3, off otherwise)"),
    arg("--n-starts", type=int, default=4, metavar="N", help="starts of the NLP (default 4)"),
    arg("--block", metavar="FILE", help="design this block instead (a gb.Block's JSON, e.g. the \"block\" of "
                                         "design --json; its null angles are the free ones); no THETA21 or --free"),
    arg("--json", action="store_true", help="print the result as JSON (its \"block\": the designed gb.Block)"),
)
def cmd_design(args: argparse.Namespace) -> int:
    """``gyroblock design [THETA21 | --block FILE] [--free F] [--weights a1 a2 a3] [--min-singular-value S] [--json]``."""
    what: float | Block = args.theta21
    free: str | None = args.free
    if args.block is not None:
        if args.theta21 is not None or args.free is not None:
            raise InvalidParameterError("--block FILE gives the block and its free angles: expected no THETA21 and no "
                                        "--free with it")
        what, free = read_block(args.block), None
    elif what is None:
        what = 40.0
    d = design(what, free=free, weights=tuple(args.weights),
               min_singular_value=args.min_singular_value, options=DesignOptions(n_starts=args.n_starts))
    rec = design_record(d)
    if args.json:
        print(json.dumps(rec, indent=2, allow_nan=False))
    else:
        print(design_text(rec))
    if not d.success:
        return fail(f"no verified design at theta21 = {d.theta21_deg:g} deg: {d.status}", EXIT_FAILURE)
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
              f"{angles_text([best.theta3_1_deg, best.theta3_2_deg, best.theta3_3_deg])}")
    if out is not None:
        print(f"rows written to {out.resolve()}")
    return 0


def _grid(start: float, stop: float, step: float) -> np.ndarray:
    return theta21_grid(start, stop, step)


def _t_end(text: str) -> float | str:
    """argparse type of --t-end: a float in seconds or 'auto'."""
    if text == "auto":
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds (a float) or 'auto', got {text!r}") from None


@subcommand(
    "simulate",
    "the paper's step response (Sec. 3): gyros (1) + onboard algorithm (2) at theta^2_1",
    arg("theta21", type=float, nargs="?", default=None, metavar="THETA21",
        help="theta^2_1 in degrees (default 40)"),
    arg("--theta3", type=float, nargs=3, metavar=("T1", "T2", "T3"),
        help="gyro 3's Euler angles, degrees (default: the J-optimal design at THETA21)"),
    arg("--block", metavar="FILE", help="simulate this block instead (a gb.Block's JSON with every angle given, e.g. "
                                         "the \"block\" of design --json); no THETA21 or --theta3"),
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
    """``gyroblock simulate [THETA21 [--theta3 t1 t2 t3] | --block FILE] [--t-end T|auto] [--json]``."""
    if args.block is not None:
        if args.theta21 is not None or args.theta3 is not None:
            raise InvalidParameterError("--block FILE gives every angle: expected no THETA21 and no --theta3 with it")
        return _simulate_block(args, read_block(args.block))
    if args.theta21 is None:
        args.theta21 = 40.0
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
    _print_simulation(s, f"theta21 = {args.theta21:g} deg, theta3 = {angles_text(theta3)}", args.step, T)
    return 0


def read_block(path: str) -> Block:
    """The :class:`~gyroblock.block.Block` in the JSON file ``path`` (``--block``): a bare block or a
    record holding one under ``"block"`` (``design --json``)."""
    p = Path(path).expanduser()
    try:
        text = p.read_text()
    except OSError as exc:
        raise InvalidParameterError(f"--block: cannot read {str(p)!r}: {exc.strerror or exc}") from None
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise InvalidParameterError(f"--block: {str(p)!r} is not JSON: {exc}") from None
    if isinstance(data, dict) and isinstance(data.get("block"), dict):
        data = data["block"]
    try:
        return Block.from_dict(data)
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"--block {str(p)!r}: {exc}") from None


def _simulate_block(args: argparse.Namespace, block: Block) -> int:
    o = require_gyros(block, 3, "gyroblock simulate", allow_free=False).orientation
    T = auto_t_end(o, block.params) if args.t_end == "auto" else args.t_end
    s = simulate_step(block, amplitude=args.step, t_end=T, n_points=args.n_points, rtol=args.rtol, atol=args.atol)
    if args.json:
        rec = simulation_record(s)
        rec["block"] = block.to_dict()
        print(json.dumps(rec, indent=2, allow_nan=False))
        return 0
    _print_simulation(s, "block " + "; ".join(f"gyro {i + 1} {angles_text(a)}" for i, a in enumerate(block.angles_deg)),
                      args.step, T)
    return 0


def _print_simulation(s: Any, what: str, step: float, T: float) -> None:
    print(f"{what}, step {step:g} rad/s, t_end = {T:g} s")
    print("eigenvalues of the linearized inverse problem (1/s): "
          + "  ".join(f"{z:.2f}" for z in np.asarray(s.eigenvalues, complex)))
    print(f"status: {s.status}")
    rows = (("overshoot OS_j (%)", s.overshoot_pct, 1.0), ("settling x_j 5 % (ms)", s.settling_time_s, 1e3),
            ("settling x_j 2 % (ms)", s.settling_time_2pct_s, 1e3),
            ("settling gyro i 5 % (ms)", s.gyro_settling_time_s, 1e3),
            ("static error x_j (%)", s.static_error_pct, 1.0), ("classic error gyro i (%)", s.classic_error_pct, 1.0))
    for label, v, k in rows:
        print(f"  {label:<26}" + "".join(f"{x * k:>14.6g}" for x in np.asarray(v, float)))
    print(f"  settling ratio gyros / x: {s.settling_ratio:.3f} (5 %), {s.settling_ratio_2pct:.3f} (2 %)")
