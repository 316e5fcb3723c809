"""One optimum per point: which of several orientations of equal J a design reports.

Orientations of equal J are common (:mod:`gyroblock.symmetry`): the other realizations of the
optimal F, and the output/input swap's twin. They are equally good for the transient cost and
differ in what a builder also cares about, so :func:`choose` takes, among the candidates whose J
is within :data:`EQUAL_J_RTOL` of the lowest:

1. the best conditioning: the largest sigma_min(M) (the onboard algorithm inverts M), ties
   within :data:`SIGMA_TIE_RTOL`;
2. then the lowest worst-case linearized overshoot over the 26 step directions
   (:func:`gyroblock.step_response.direction_overshoot_summary`, ``worst_pct``), ties within
   :data:`OVERSHOOT_TIE_PCT`;
3. then, so that the choice is always defined, the smallest canonical angles (lexicographic).

The rule looks at the candidates alone (never at a neighbouring point of a sweep), so the
orientation reported at a theta^2_1 is the same however it is asked for.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..step_response import direction_overshoot_summary
from .solve import Candidate

__all__ = ["EQUAL_J_RTOL", "OVERSHOOT_TIE_PCT", "SIGMA_TIE_RTOL", "choose", "equal_J"]

#: relative J difference below which two optima count as equal: the equal-J orientations of the
#: symmetries agree to ~1e-13 (their J are computed from angles converged to 1e-10), near-singular
#: ones (J ~ 1e7, J known to ~1e-10 relative) to ~1e-10; distinct optima differ by far more
EQUAL_J_RTOL = 1e-9
#: relative difference of sigma_min(M) below which two candidates tie on conditioning
SIGMA_TIE_RTOL = 1e-6
#: difference of the worst-case overshoot (percentage points) below which two candidates tie
OVERSHOOT_TIE_PCT = 1e-3


def equal_J(candidates: Sequence[Candidate]) -> list[Candidate]:
    """The candidates of the lowest J (lowest first): J within :data:`EQUAL_J_RTOL` of the lowest,
    or derived by symmetry from one of those (same ``family``: equal J exactly, whatever the
    rounding of the computed J, which reaches 1e-8 relative for near-singular blocks)."""
    if not candidates:
        return []
    best = min(c.J for c in candidates)
    close = [c for c in candidates if c.J <= best * (1.0 + EQUAL_J_RTOL)]
    fams = {c.family for c in close if c.family >= 0}
    return sorted((c for c in candidates if c in close or c.family in fams), key=lambda c: c.J)


def choose(candidates: Sequence[Candidate]) -> tuple[Candidate, int]:
    """The reported optimum among ``candidates`` (module docstring) and the number of equal-J ones.

    Parameters
    ----------
    candidates : sequence of Candidate
        Verified orientations at one point (non-empty).

    Returns
    -------
    chosen : Candidate
    n_equal : int
        How many candidates have J within :data:`EQUAL_J_RTOL` of the lowest.
    """
    eq = equal_J(candidates)
    s_best = max(c.sigma_min_output for c in eq)
    pool = [c for c in eq if c.sigma_min_output >= s_best * (1.0 - SIGMA_TIE_RTOL)]
    if len(pool) > 1:
        worst = [direction_overshoot_summary(c.F)["worst_pct"] for c in pool]
        w_best = min(worst)
        pool = [c for c, w in zip(pool, worst) if w <= w_best + OVERSHOOT_TIE_PCT]
    if len(pool) > 1:
        pool = sorted(pool, key=lambda c: tuple(np.round(c.angles[6:], 9)))
    return pool[0], len(eq)
