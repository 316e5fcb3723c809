"""The command that writes the onboard computer's code: ``onboard-c``.

``gyroblock onboard-c [THETA21 | --block FILE] [--estimator NAME] [--tuning T] [--rate-hz R] --out DIR``
writes the C of the estimator on the J-optimal block at THETA21 (default 40 deg) or on the block of
FILE, an example, a Makefile and the reference run into DIR
(:func:`gyroblock.onboard.write_onboard_code`: the folder checked before any work, the files one
atomic commit), then prints what it wrote and the verdict of the check of the CasADi step against
the Python estimator (when they differ nothing is written: exit status 1).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import InvalidParameterError
from ..estimation import ESTIMATOR_NAMES
from ..onboard import RECOMMENDED, OnboardOptions, write_onboard_code
from ..reports.commit import check_writable
from .app import arg, subcommand
from .design_commands import read_block

__all__ = ["cmd_onboard_c"]


@subcommand(
    "onboard-c",
    "the onboard computer's code: the estimator as C99 generated from its CasADi model, with a reference run",
    arg("theta21", type=float, nargs="?", default=None, metavar="THETA21",
        help="theta^2_1 in degrees: the J-optimal gyro 3 there (default 40)"),
    arg("--block", metavar="FILE", help="this block instead (a gb.Block's JSON, e.g. the \"block\" of design --json; "
                                         "designed first if it has free angles); no THETA21"),
    arg("--estimator", choices=(*ESTIMATOR_NAMES, RECOMMENDED), default=None,
        help=f"the estimator family (default: the paper's algorithm (2)); {RECOMMENDED}: the choice of a "
             "compare_estimators run of the block under the budget"),
    arg("--tuning", type=float, default=None, metavar="T",
        help="its tuning: the filter's cutoff in Hz, the Kalman filter's q in rad^2/s^3 (default: the family's)"),
    arg("--rate-hz", type=float, default=2000.0, metavar="R", help="the computer's rate, Hz (default 2000)"),
    arg("--t-end", type=float, default=0.1, metavar="T", help="span of the reference run, s (default 0.1)"),
    arg("--seed", type=int, default=0, help="seed of the reference run's errors and noise (default 0)"),
    arg("--out", required=True, metavar="DIR", help="the folder of the files (created if needed)"),
)
def cmd_onboard_c(args: argparse.Namespace) -> int:
    """``gyroblock onboard-c [THETA21 | --block FILE] [--estimator NAME] [--tuning T] [--rate-hz R] --out DIR``."""
    options = OnboardOptions(rate_hz=args.rate_hz, t_end=args.t_end, seed=args.seed)
    what: object = 40.0 if args.theta21 is None else args.theta21
    if args.block is not None:
        if args.theta21 is not None:
            raise InvalidParameterError("--block FILE gives the block: expected no THETA21 with it")
        what = read_block(args.block)
    check_writable(args.out, argument="--out")  # before any work, named as on the command line
    code = write_onboard_code(what, args.out, args.estimator, args.tuning, options)
    folder = Path(args.out).expanduser().resolve()
    ob = code.step.onboard
    angles = "; ".join("(" + ", ".join(f"{v:.6g}" for v in row) + ")" for row in ob.orientation.angles_deg.tolist())
    print(f"{code.step.estimator.label} on the block {angles} deg at {ob.rate_hz:g} Hz")
    print(f"state: {code.step.state_size} doubles ({code.state_bytes} bytes)")
    for name in code.files:
        print(f"  {folder / name}")
    print(code.verdict)
    print(f"build and check: make -C {folder} run")
    return 0
