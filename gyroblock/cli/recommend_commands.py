"""The command that says what to build: ``recommend``.

``gyroblock recommend THETA21 [--settling S] [--runs N] [--seed K] [--json]``: the block to mount at
theta^2_1 under the reference budget (the J-optimal one or the one designed for the estimator's front,
whichever is mountable and better at the target on the same runs), its mounting verdict, the onboard
estimator and tuning of least p95 total error that settles within S (default: the gyros' own settling
time), and why (:func:`gyroblock.robustness.recommendation.recommend`). A theta^2_1 without a mountable design
prints the recommendation that says so and exits with status 1.
"""

from __future__ import annotations

import argparse
import json

from ..robustness.recommendation import Recommendation, recommend
from .app import EXIT_FAILURE, arg, subcommand
from .records import angles_text

__all__ = ["cmd_recommend", "recommendation_text"]


def recommendation_text(r: Recommendation) -> str:
    """The recommendation in a few lines of text."""
    lines = [f"theta21 = {r.theta21_deg:g} deg: mount gyro 3 at theta3 = {angles_text(r.theta3_deg)}"
             + (f" ({r.design})" if r.design else ""),
             "N3 (rows: output, input, spin axes of gyro 3 in the body frame):"]
    lines += ["  " + "  ".join(f"{v:+.6f}" for v in row) for row in r.N3]
    lines.append(f"mounting margin {r.mounting_margin_deg:.4g} deg: {r.mounting_verdict}")
    if r.estimator is not None:
        lines.append(f"estimator: {r.estimator.label}")
        lines.append(f"settling {r.settling_time_s * 1e3:.3g} ms (target {r.settling_target_s * 1e3:.3g} ms, gyros "
                     f"{r.gyro_settling_time_s * 1e3:.3g} ms), overshoot {r.overshoot_pct:.3g} %")
        lines.append(f"p95 total error {r.total_error_p95_pct:.4g} % = {r.x_floor:.3g} x the static floor "
                     f"{r.floor_pct:.4g} %, {r.x_classic:.3g} x the classic reading's "
                     f"{r.classic_total_error_p95_pct:.4g} % ({r.runs} runs)")
    lines.append(f"why: {r.why}")
    return "\n".join(lines)


@subcommand(
    "recommend",
    "what to build at theta^2_1: the orientation to mount, the onboard estimator and its tuning, their error",
    arg("theta21", type=float, metavar="THETA21",
        help="theta^2_1 in degrees (its J-optimal or front-designed block is mounted)"),
    arg("--settling", type=float, default=None, metavar="S",
        help="settling target in seconds (default: the gyros' own settling time)"),
    arg("--runs", type=int, default=50, metavar="N", help="Monte Carlo runs under the reference budget (default 50)"),
    arg("--seed", type=int, default=0, metavar="K", help="seed of the runs (default 0)"),
    arg("--json", action="store_true", help="print the recommendation as JSON"),
)
def cmd_recommend(args: argparse.Namespace) -> int:
    """``gyroblock recommend THETA21 [--settling S] [--runs N] [--seed K] [--json]``."""
    r = recommend(args.theta21, settling_s=args.settling, runs=args.runs, seed=args.seed)
    if args.json:
        print(json.dumps(r.as_dict(), indent=2, allow_nan=False))
    else:
        print(recommendation_text(r))
    return 0 if r.estimator is not None else EXIT_FAILURE
