"""Gyro 3's optima at one theta^2_1 and their continuation along theta^2_1.

A :class:`Walker` keeps the optima of the previous point (every verified local optimum and every
orientation of equal J, each on a numbered *branch*, its lineage) and continues each of them to
the next point by a warm solve (:func:`~gyroblock.direct_design.solve.solve_warm`) from a secant
prediction; a branch that does not converge is retried over 2, 4 and 8 substeps of theta^2_1.
The start grid is screened again only where a branch is lost (or at the first point). A point
whose start grid has no stable orientation (near theta^2_1 = 0 or 180 deg, where the stable set
is a sliver near n^3_13 = 0) is reached by continuation from the nearest theta^2_1, stepping
towards 90 deg (or 270 deg) by :data:`HOMOTOPY_STEP_DEG`, where the grid finds one; then phase 1,
then (exhaustive mode) the fine grid. A point with no design says what was searched.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .problem import DesignOptions, DesignProblem
from .solve import Candidate, equal_optima, merge, quick_J, solve_ipopt, solve_warm, swap_for
from .starts import grid_starts, phase1_starts
from .tiebreak import EQUAL_J_RTOL, equal_J

__all__ = ["HOMOTOPY_STEP_DEG", "LINK_TOL_PER_DEG", "MAX_CLASSES", "MAX_TRACKED", "SUBSTEP_DEPTH", "PointResult",
           "Walker", "j_classes"]

#: theta^2_1 step of the search for a start grid with stable points, degrees
HOMOTOPY_STEP_DEG = 4.0
#: a lost branch is retried over 2**k substeps, k = 1..SUBSTEP_DEPTH
SUBSTEP_DEPTH = 3
#: where every branch is lost, they are retried once more down to 2**-DEEP_SUBSTEP_DEPTH of the
#: step (near 180 deg the sliver of stable designs moves faster than its width)
DEEP_SUBSTEP_DEPTH = 6
#: at most this many candidates (the lowest-J classes) are continued to the next point
MAX_TRACKED = 8
#: at most this many distinct-J classes are continued
MAX_CLASSES = 2
#: an orientation derived by symmetry continues the branch of the previous point's candidate
#: nearest in N^3 when the largest entry change is below this per degree of theta21 (along a
#: branch the entries change by 0.01-0.03 per degree; distinct orientations of equal J differ by
#: 0.3 or more)
LINK_TOL_PER_DEG = 0.1
_SOLVED = ("ipopt", "sqpmethod")


@dataclass
class PointResult:
    """Everything found at one theta^2_1.

    Attributes
    ----------
    theta21_deg : float
    candidates : list of Candidate
        Verified orientations, lowest J first (empty: no design).
    status : str
        Why there is no design and what was searched ("" with candidates).
    J_lqr : float
    n_starts : int
        Solves made (warm and cold).
    iterations : int
    solve_time_s : float
        Wall time of the solves.
    controllable : bool
        False at rank W < 3 (no solve made).
    note : str
        How the optima were reached when not from this point's grid or neighbour.
    """

    theta21_deg: float
    candidates: list[Candidate] = field(default_factory=list)
    status: str = ""
    J_lqr: float = float("nan")
    n_starts: int = 0
    iterations: int = 0
    solve_time_s: float = 0.0
    controllable: bool = True
    note: str = ""

    @property
    def success(self) -> bool:
        return bool(self.candidates)

    @property
    def n_distinct(self) -> int:
        """Distinct local optima: classes of equal J among the candidates."""
        return len(j_classes(self.candidates))


def j_classes(cands: Sequence[Candidate]) -> list[list[Candidate]]:
    """The candidates grouped by equal J, lowest first (:func:`~gyroblock.direct_design.tiebreak.equal_J`
    applied repeatedly: J within EQUAL_J_RTOL, or the same family)."""
    out: list[list[Candidate]] = []
    rest = list(cands)
    while rest:
        cls = equal_J(rest)
        out.append(cls)
        rest = [c for c in rest if all(c is not d for d in cls)]
    return out


def _wrap(d: np.ndarray) -> np.ndarray:
    return (d + 180.0) % 360.0 - 180.0


class Walker:
    """Continuation along theta^2_1 for one problem (free="theta3") and options.

    Deterministic: the same sequence of calls gives the same candidates, branch numbers included.
    """

    def __init__(self, problem: DesignProblem, options: DesignOptions, homotopy: bool = True,
                 phase1: bool = True) -> None:
        self.problem = problem
        self.options = options
        self.homotopy = homotopy
        self.phase1 = phase1
        self._lineage = 0
        self.n_solves = 0
        self.iterations = 0
        self.solve_time = 0.0
        self._statuses: list[str] = []

    # ---------------------------------------------------------------- bookkeeping

    def _new_lineages(self, cands: list[Candidate]) -> list[Candidate]:
        out = []
        for c in cands:
            if c.lineage < 0:
                c = c.with_(lineage=self._lineage)
                self._lineage += 1
            out.append(c)
        return out

    def _count(self, t0: float, iterations: int) -> None:
        self.n_solves += 1
        self.iterations += iterations
        self.solve_time += time.perf_counter() - t0

    # ---------------------------------------------------------------- solves

    def _warm_one(self, prob: DesignProblem, c: Candidate) -> Candidate | None:
        """One warm solve of branch ``c`` at ``prob`` (secant predictor first when it is stable)."""
        fixed = np.concatenate([prob.theta1, prob.theta2])
        plain = np.concatenate([fixed, c.angles[6:]])
        starts = [plain]
        if c.previous is not None:
            d_old = float(c.angles[3] - c.previous[3])
            d_new = float(prob.theta2[0] - c.angles[3])
            if d_old != 0.0 and 0.2 <= d_new / d_old <= 5.0:
                pred = np.concatenate([fixed, c.angles[6:] + _wrap(c.angles[6:] - c.previous[6:]) * (d_new / d_old)])
                if np.isfinite(quick_J(prob, pred)):
                    starts.insert(0, pred)
        for s in starts:
            t0 = time.perf_counter()
            r, _, it = solve_warm(prob, s, c.J, fallback=c.origin in _SOLVED)
            self._count(t0, it)
            if r is not None:
                return r.with_(lineage=c.lineage, previous=c.angles)
        return None

    def continue_branch(self, prob: DesignProblem, c: Candidate, depth: int = 0, max_depth: int = SUBSTEP_DEPTH
                        ) -> Candidate | None:
        """Branch ``c`` continued to ``prob``'s theta21 (None when lost), over substeps when the direct step fails.

        An orientation derived by symmetry (origin "realization" or "swap") gets one attempt: the
        symmetries give it again from the continued optima.
        """
        r = self._warm_one(prob, c)
        if r is not None or depth >= max_depth or c.origin not in _SOLVED:
            return r
        mid = 0.5 * (float(c.angles[3]) + float(prob.theta2[0]))
        m = self.continue_branch(prob.at_theta21(mid), c, depth + 1, max_depth)
        if m is None:
            return None
        return self.continue_branch(prob, m, depth + 1, max_depth)

    def _cold(self, prob: DesignProblem, starts: list[np.ndarray]) -> list[Candidate]:
        found: list[Candidate] = []
        self._statuses = []
        for s in starts:
            t0 = time.perf_counter()
            r, status, it = solve_ipopt(prob, s)
            self._count(t0, it)
            self._statuses.append(status)
            merge(found, r)
        return found

    # ---------------------------------------------------------------- points

    def _finish(self, prob: DesignProblem, cands: list[Candidate], previous: Sequence[Candidate] = ()
                ) -> list[Candidate]:
        """Add the equal-J orientations of every solved optimum, link or number their branches, prune.

        A derived orientation continues the branch of the nearest unclaimed candidate of
        ``previous`` (the previous point's) within :data:`LINK_TOL_PER_DEG`; otherwise, like a new
        solved optimum, it starts a branch.
        """
        swap = swap_for(prob)
        covered: list[Candidate] = []
        # derived orientations are derived again (with their family); given ones link their branch
        previous = [c for c in cands if c.origin not in _SOLVED] + list(previous)
        cands = [c.with_(family=k) for k, c in enumerate(cands) if c.origin in _SOLVED]
        for r in list(cands):
            if r.origin not in _SOLVED or any(r.same_orientation(e) for e in covered):
                continue
            for e in equal_optima(prob, r, swap):
                covered.append(e)
                merge(cands, e)
        claimed = {c.lineage for c in cands if c.lineage >= 0}
        t = float(prob.theta2[0])
        for k, c in enumerate(cands):
            if c.lineage >= 0:
                continue
            best, dist = None, np.inf
            for q in previous:
                if q.lineage in claimed:
                    continue
                d = float(np.abs(q.N3 - c.N3).max())
                tol = LINK_TOL_PER_DEG * max(1.0, abs(t - float(q.angles[3])))
                if d < tol and d < dist:
                    best, dist = q, d
            if best is not None:
                cands[k] = c.with_(lineage=best.lineage, previous=best.angles)
                claimed.add(best.lineage)
        cands = self._new_lineages(cands)
        kept: list[Candidate] = []
        for cls in j_classes(cands)[:MAX_CLASSES]:
            kept += cls
        return sorted(kept, key=lambda c: (c.J, c.lineage))[:MAX_TRACKED]

    def _snapshot(self) -> tuple[int, int, float]:
        return self.n_solves, self.iterations, self.solve_time

    def _point(self, theta: float, cands: list[Candidate], snap: tuple[int, int, float], J_lqr: float,
               status: str = "", note: str = "") -> PointResult:
        n0, i0, t0 = snap
        return PointResult(theta21_deg=theta, candidates=cands, status="" if cands else status, J_lqr=J_lqr,
                           n_starts=self.n_solves - n0, iterations=self.iterations - i0,
                           solve_time_s=self.solve_time - t0, note=note)

    def cold(self, theta21: float, J_lqr: float, extra: Sequence[np.ndarray] = (),
             snap: tuple[int, int, float] | None = None, after: float | None = None) -> PointResult:
        """The optima at theta21 from the start grid (and ``extra`` starts, 9 angles each).

        ``after``: the theta21 from which every branch of a continuation was just lost here (the
        search for a start by continuation is then not repeated).
        """
        snap = self._snapshot() if snap is None else snap
        prob = self.problem.at_theta21(theta21)
        o = self.options
        fixed = np.concatenate([prob.theta1, prob.theta2])
        starts = [np.concatenate([fixed, np.asarray(e, float)[-3:]]) for e in extra]
        grid, note = grid_starts(prob, o.n_starts, o.grid_step_deg, phase1=False)
        found = self._cold(prob, starts + grid)
        searched = [note] if note else []
        if after is not None:
            searched.insert(0, f"every branch continued from theta21 = {after:g} deg lost (substeps down to "
                               f"1/{2 ** DEEP_SUBSTEP_DEPTH} of the step)")
        how = ""
        stable_start = bool(starts + grid)  # where the solver failed from stable starts, other starts would not help
        if not found and self.homotopy and after is None and not stable_start:
            found, how = self._homotopy(prob)
            if not found:
                searched.append(how)
                how = ""
        if not found and self.phase1 and not stable_start:
            p1, p1_note = phase1_starts(prob, o.n_starts, o.grid_step_deg, starts)
            found = self._cold(prob, p1)
            searched.append(p1_note)
        if not found and o.fine_step_deg and not stable_start:
            fine, fine_note = grid_starts(prob, o.n_starts, o.grid_step_deg, fine_step_deg=o.fine_step_deg,
                                          phase1=False)
            found = self._cold(prob, fine)
            searched.append(fine_note.split("; ", 1)[-1])
        head = "no stable orientation found: "
        if not found and stable_start:
            head = (f"no verified optimum from {len(starts + grid)} stable starts: "
                    + "; ".join(dict.fromkeys(self._statuses)))
            searched = []
        cands = self._finish(prob, found) if found else []
        return self._point(theta21, cands, snap, J_lqr, head + "; ".join(searched), how)

    def warm(self, theta21: float, tracked: Sequence[Candidate], J_lqr: float, rescreen: bool = False
             ) -> PointResult:
        """The optima at theta21 continued from ``tracked`` (the previous point's candidates).

        The start grid is screened when a branch is lost, when ``rescreen``, or with
        ``options.warm_starts`` grid starts at every point; a point where every branch is lost
        gets the full :meth:`cold` search.
        """
        snap = self._snapshot()
        prob = self.problem.at_theta21(theta21)
        found: list[Candidate] = []
        lost = False
        solved = [c for c in tracked if c.origin in _SOLVED]
        for c in solved:
            r = self.continue_branch(prob, c)
            if r is not None:
                merge(found, r)
                continue
            # the optimum's branch is lost: the orientations of its J (derived by symmetry) try
            members = [m for m in tracked if m.origin not in _SOLVED and abs(m.J - c.J) <= EQUAL_J_RTOL * c.J]
            rescued = False
            for m in members:
                rm = self.continue_branch(prob, m.with_(origin="sqpmethod"))
                if rm is not None:
                    merge(found, rm)
                    rescued = True
            lost = lost or not rescued
        if not found:  # every branch lost: once more with deep substeps
            for c in solved:
                merge(found, self.continue_branch(prob, c, max_depth=DEEP_SUBSTEP_DEPTH))
        if not found:  # no homotopy then: this walk was one
            return self.cold(theta21, J_lqr, snap=snap, after=float(tracked[0].angles[3]))
        n_grid = self.options.n_starts if (lost or rescreen) else self.options.warm_starts
        if n_grid:
            grid, _ = grid_starts(prob, n_grid, self.options.grid_step_deg, phase1=False)
            for r in self._cold(prob, grid):
                merge(found, r)
        return self._point(theta21, self._finish(prob, found, tracked), snap, J_lqr)

    def walk(self, thetas: Sequence[float], tracked: Sequence[Candidate] = (), J_lqrs: Sequence[float] | None = None,
             controllable: Sequence[bool] | None = None, rescreen_first: bool = False) -> list[PointResult]:
        """Points along ``thetas`` in order, each continued from the previous one's candidates.

        Points with ``controllable`` False (rank W < 3) give a PointResult without solves and cut
        the branches; the first point (and the first after a cut) is solved :meth:`cold` unless
        ``tracked`` is given.
        """
        out: list[PointResult] = []
        prev = list(tracked)
        for k, t in enumerate(thetas):
            J_lqr = float("nan") if J_lqrs is None else J_lqrs[k]
            if controllable is not None and not controllable[k]:
                out.append(PointResult(float(t), controllable=False, J_lqr=J_lqr,
                                       status="uncontrollable: rank W < 3 (theta21 multiple of 180 deg)"))
                prev = []
                continue
            p = self.warm(float(t), prev, J_lqr, rescreen_first and k == 0) if prev else self.cold(float(t), J_lqr)
            out.append(p)
            prev = p.candidates
        return out

    def _homotopy(self, prob: DesignProblem) -> tuple[list[Candidate], str]:
        """Continuation from the nearest theta21 (towards 90 or 270 deg) whose start grid has stable points."""
        t = float(prob.theta2[0])
        target = 180.0 * math.floor(t / 180.0) + 90.0
        step = math.copysign(HOMOTOPY_STEP_DEG, target - t) if target != t else 0.0
        if step == 0.0:
            return [], "continuation: no stable point on the start grid at 90 deg"
        inner = Walker(self.problem, self.options, homotopy=False, phase1=False)
        inner._lineage = self._lineage
        tj = t
        while True:
            tj = tj + step
            if (tj - target) * step > 0:
                tj = target
            origin = inner.cold(tj, float("nan"))
            if origin.success or tj == target:
                break
        if not origin.success:
            return [], f"continuation: no stable point on the start grids at theta21 = {t + step:g} .. {tj:g} deg"
        n = max(1, int(math.ceil(abs(tj - t) - 1e-9)))
        path = [tj + (t - tj) * (k + 1) / n for k in range(n)]
        path[-1] = t
        cands = origin.candidates
        lost_at = None
        for x in path:
            p = inner.warm(x, cands, float("nan")) if cands else None
            if p is None or not p.success:
                lost_at = x
                break
            cands = p.candidates
        self.n_solves += inner.n_solves
        self.iterations += inner.iterations
        self.solve_time += inner.solve_time
        self._lineage = inner._lineage
        if lost_at is not None:
            return [], f"continuation from theta21 = {tj:g} deg: every branch lost at {lost_at:.6g} deg"
        return [c.with_(previous=None) for c in cands], (f"continued from theta21 = {tj:g} deg: no stable point "
                                                         "on the start grid here")
