"""The verdict on a run: converged, not settled, too short, other equilibrium, unstable equilibrium, diverged.

Every simulation ends with one of :data:`OUTCOMES` and a status that says what is true, with the
numbers (:func:`verdict`; the definitions are those of :attr:`gyroblock.simulation.result.Verdict.outcome`).
Every threshold is relative: to max |w|, or to the size of the states when w = 0.
"""

from __future__ import annotations

import numpy as np

from .metrics import BAND_5PCT, JUDGE_TIME_CONSTANTS
from .profiles import Profile
from .result import readonly
from .run import Run
from .steady_state import SteadyState

__all__ = ["OTHER_EQUILIBRIUM_FRACTION", "OUTCOMES", "verdict"]

#: Outcomes of a simulation (:attr:`~gyroblock.simulation.result.Simulation.outcome`), each with its own status text.
OUTCOMES = ("converged", "not_settled", "too_short", "other_equilibrium", "unstable_equilibrium", "diverged")

#: x(t_end) is at "another equilibrium" when the equilibrium of (2) nearest it is farther than
#: this fraction of |w| from the intended one (and x(t_end) is nearer to it)
OTHER_EQUILIBRIUM_FRACTION = 1e-3


def _instability_note(steady: SteadyState) -> str:
    """``"; x = w itself is unstable ..."`` when a mode of (1) + (2) at the steady state has Re > 0, else ``""``."""
    if not steady.modes.size or float(np.max(steady.modes.real)) <= 0:
        return ""
    lam = steady.modes[int(np.argmax(steady.modes.real))]
    return (f"; x = w itself is unstable at the gyros' steady state (eigenvalue {lam.real:+.4g} 1/s of the "
            "linearization of (1) + (2) at beta = beta_ss, x = w)")


def _fmt3(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{float(a):.6g}" for a in v) + ")"


def verdict(run: Run, stable: bool, x0: np.ndarray, prof: Profile, steady: SteadyState | None, ev: np.ndarray,
            T: float, scale: float) -> tuple[str, str, np.ndarray]:
    """(outcome, status, equilibrium) of a run (see :data:`OUTCOMES`).

    ``stable``: F at beta = 0 (eigenvalues ``ev``) is Hurwitz; ``steady``: the step's steady state
    (:func:`~gyroblock.simulation.steady_state.steady_state`); ``T`` the span; every threshold is
    relative: to max |w| (``scale``, the size of the states, when w = 0).
    """
    nan3 = np.full(3, np.nan)
    if run.failed_at is not None:
        return "diverged", f"diverged: {run.failed_at}", nan3
    if not run.finite:
        return "diverged", "diverged: non-finite values", nan3
    if not stable:
        return "diverged", ("diverged: the onboard inverse problem is unstable (eigenvalue of its linearization with "
                            f"Re >= 0: max Re = {float(np.max(ev.real)):.4g} 1/s)"), nan3
    w_end = run.w[-1]
    wscale = float(np.max(np.abs(run.w))) or scale
    if steady is not None and steady.x_end is not None and steady.x_target is not None:
        gap = float(np.max(np.abs(steady.x_end - steady.x_target)))
        near_end = float(np.max(np.abs(run.x[-1] - steady.x_end)))
        near_target = float(np.max(np.abs(run.x[-1] - steady.x_target)))
        if gap > OTHER_EQUILIBRIUM_FRACTION * wscale and near_end < near_target:
            intended = (f"w = {_fmt3(w_end)} rad/s" if np.allclose(steady.x_target, w_end, rtol=1e-9, atol=0) else
                        f"the intended {_fmt3(steady.x_target)} rad/s (w = {_fmt3(w_end)} rad/s)")
            return "other_equilibrium", (
                f"other equilibrium: x converged to {_fmt3(steady.x_end)} rad/s, an equilibrium of (2) other than "
                f"{intended} ((2) is quadratic in x through its B term; |x(t_end) - that equilibrium| = {near_end:.2g} "
                f"rad/s){_instability_note(steady)}; no metrics of x"), readonly(steady.x_end)
    if steady is not None and steady.modes.size and float(np.max(steady.modes.real)) > 0:
        lam = steady.modes[int(np.argmax(steady.modes.real))]
        return "unstable_equilibrium", (
            f"unstable equilibrium: x = w is unstable in the full model at the gyros' steady state (eigenvalue "
            f"{lam.real:+.4g} 1/s of the linearization of (1) + (2) at beta = beta_ss, x = w, while F at beta = 0 is "
            f"stable, max Re {float(np.max(ev.real)):.4g} 1/s): x leaves w (at t_end |x - w| = "
            f"{float(np.max(np.abs(run.x[-1] - w_end))):.3g} rad/s), towards another equilibrium of (2); no metrics of x"), \
            nan3
    rate = -float(np.max(ev.real))
    rel_end = float(np.max(np.abs(run.x[-1] - w_end))) / wscale
    judge = JUDGE_TIME_CONSTANTS / rate
    x_eq = readonly(steady.x_end) if steady is not None and steady.x_end is not None else nan3
    if T < judge and rel_end > BAND_5PCT:
        return "too_short", (
            f"too short: t_end = {T:.3g} s is less than {JUDGE_TIME_CONSTANTS:g} time constants of the slowest mode of x "
            f"({JUDGE_TIME_CONSTANTS:g} / {rate:.4g} 1/s = {judge:.3g} s) and x is still {100 * rel_end:.3g} % of w "
            "away from w: convergence cannot be judged, no metrics of x"), x_eq
    err = np.abs(run.x - run.w)
    ref = max(float(np.max(np.abs(run.x[0] - run.w[0]))), wscale, float(np.max(np.abs(x0))))
    if float(np.max(err[-1])) > ref:
        return "diverged", ("diverged: |x - w| at t_end exceeds its initial value and the size of w, with no "
                            "equilibrium of (2) found in reach of x(t_end)"), x_eq
    if prof.is_step and rel_end > BAND_5PCT:
        far = [j + 1 for j in range(3) if abs(run.x[-1, j] - w_end[j]) > BAND_5PCT * abs(w_end[j])]
        slow = ""
        if steady is not None and steady.modes.size:
            lam = float(np.max(steady.modes.real))
            slow = (f"; the slowest mode of the block at its steady state decays at {-lam:.4g} 1/s "
                    f"({-lam * T:.3g} time constants in the span)")
        return "not_settled", (
            f"not settled: x_{', x_'.join(map(str, far))} outside the 5 % band at t_end = {T:.3g} s ({T * rate:.3g} time "
            f"constants of the slowest mode of F{slow}): no settling time"), x_eq
    return "converged", "ok", x_eq
