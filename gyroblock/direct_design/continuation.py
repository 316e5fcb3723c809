"""Continuing gyro 3's optima from one theta^2_1 to another (free="theta3").

A :class:`Walker` continues each optimum of one point (every verified local optimum, with the
orientations of equal J, each on a numbered *branch*, its lineage) to another theta^2_1 by a
warm solve (:func:`~gyroblock.direct_design.solve.solve_warm`) from a secant prediction; a
branch that does not converge is retried over 2, 4 and 8 substeps of theta^2_1, and where every
branch is lost, once more down to 1/64 of the step. :meth:`Walker.finish` completes what was
found with the orientations of equal J and keeps the lowest classes. The design at one point,
which uses these continuations where its start grid has no stable orientation, is
:mod:`gyroblock.direct_design.search`; the joint design's coarse profile walks with
:meth:`Walker.walk`.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .problem import DesignOptions, DesignProblem
from .result import Attempt, SearchRecord
from .solve import SOLVED_ORIGINS, Candidate, equal_optima, merge, quick_J, solve_warm, swap_for
from .starts import grid_starts
from .tiebreak import EQUAL_J_RTOL, equal_J

__all__ = ["DEEP_SUBSTEP_DEPTH", "LINK_TOL_PER_DEG", "MAX_CLASSES", "MAX_TRACKED", "SUBSTEP_DEPTH", "PointResult",
           "Walker", "j_classes"]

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
_SOLVED = SOLVED_ORIGINS
#: the status of a point where rank W < 3
UNCONTROLLABLE_STATUS = "uncontrollable: rank W < 3 (theta21 a multiple of 180 deg)"
#: branch numbers, unique in the process: a branch continued from a remembered point never shares
#: its number with one started here, whatever the order in which points were computed
_LINEAGES = itertools.count()


@dataclass
class PointResult:
    """Everything found at one theta^2_1.

    Attributes
    ----------
    theta21_deg : float
    candidates : list of Candidate
        Verified orientations, lowest J first (empty: no design).
    search : SearchRecord
        What was tried, strategy by strategy; :attr:`status` renders it.
    J_lqr : float
    n_starts : int
        Solves made for this point (warm and cold; not those of the points it was continued from).
    iterations : int
    solve_time_s : float
        Wall time of the solves.
    controllable : bool
        False at rank W < 3 (no solve made).
    """

    theta21_deg: float
    candidates: list[Candidate] = field(default_factory=list)
    search: SearchRecord | None = None
    J_lqr: float = float("nan")
    n_starts: int = 0
    iterations: int = 0
    solve_time_s: float = 0.0
    controllable: bool = True

    @property
    def success(self) -> bool:
        return bool(self.candidates)

    @property
    def status(self) -> str:
        """Why there is no design and what was searched ("" with candidates)."""
        if not self.controllable:
            return UNCONTROLLABLE_STATUS
        return "" if self.candidates or self.search is None else self.search.status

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
    Counts the solves it makes (``n_solves``, ``iterations``, ``solve_time``).
    """

    def __init__(self, problem: DesignProblem, options: DesignOptions) -> None:
        self.problem = problem
        self.options = options
        self.n_solves = 0
        self.iterations = 0
        self.solve_time = 0.0
        self.statuses: list[str] = []

    # ---------------------------------------------------------------- bookkeeping

    def _new_lineages(self, cands: list[Candidate]) -> list[Candidate]:
        out = []
        for c in cands:
            if c.lineage < 0:
                c = c.with_(lineage=next(_LINEAGES))
            out.append(c)
        return out

    def _count(self, t0: float, iterations: int) -> None:
        self.n_solves += 1
        self.iterations += iterations
        self.solve_time += time.perf_counter() - t0

    # ---------------------------------------------------------------- solves

    def _warm_one(self, prob: DesignProblem, c: Candidate, fallback: bool = True) -> Candidate | None:
        """One warm solve of branch ``c`` at ``prob`` (secant predictor first when it is stable);
        ``fallback`` False: sqpmethod only, no IPOPT where it fails."""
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
            r, _, it = solve_warm(prob, s, c.J, fallback=fallback and c.origin in _SOLVED)
            self._count(t0, it)
            if r is not None:
                return r.with_(lineage=c.lineage, previous=c.angles)
        return None

    def continue_branch(self, prob: DesignProblem, c: Candidate, depth: int = 0, max_depth: int = SUBSTEP_DEPTH,
                        fallback: bool = True) -> Candidate | None:
        """Branch ``c`` continued to ``prob``'s theta21 (None when lost), over substeps when the direct step fails.

        An orientation derived by symmetry (origin "realization" or "swap") gets one attempt: the
        symmetries give it again from the continued optima. ``fallback`` False: sqpmethod only.
        """
        r = self._warm_one(prob, c, fallback)
        if r is not None or depth >= max_depth or c.origin not in _SOLVED:
            return r
        mid = 0.5 * (float(c.angles[3]) + float(prob.theta2[0]))
        m = self.continue_branch(prob.at_theta21(mid), c, depth + 1, max_depth, fallback)
        if m is None:
            return None
        return self.continue_branch(prob, m, depth + 1, max_depth, fallback)

    def solve_cold(self, prob: DesignProblem, starts: Sequence[np.ndarray]) -> list[Candidate]:
        """A solve from each start at ``prob``: the verified optima (distinct orientations); statuses in ``statuses``.

        :func:`~gyroblock.direct_design.solve.solve_warm` (``cold``): sqpmethod (exact Hessian, a
        fraction of IPOPT's cost), accepted only when verified and stationary by the Newton
        decrement, IPOPT from the same start otherwise (and for constrained problems), the
        objective scaled by J of the start. Over the 1 deg sweep it
        reaches the same optima as IPOPT alone (J within 1e-9; 1e-6 at the near-singular points
        near 180 deg, where J is known to about that).
        """
        found: list[Candidate] = []
        self.statuses = []
        for s in starts:
            t0 = time.perf_counter()
            r, status, it = solve_warm(prob, s, None, cold=True)
            self._count(t0, it)
            self.statuses.append(status)
            merge(found, r)
        return found

    def continue_all(self, prob: DesignProblem, tracked: Sequence[Candidate]) -> tuple[list[Candidate], bool]:
        """The optima of ``tracked`` (one point's candidates) continued to ``prob``'s theta21.

        Each solved optimum is continued (:meth:`continue_branch`); where its branch is lost, the
        orientations of its J derived by symmetry try. Where every branch is lost, once more with
        substeps down to 2**-:data:`DEEP_SUBSTEP_DEPTH` of the step.

        Returns
        -------
        found : list of Candidate
            Not yet completed by :meth:`finish`.
        lost : bool
            True when some optimum's branch was lost (and not rescued by an equal-J orientation).
        """
        found: list[Candidate] = []
        lost = False
        solved = [c for c in tracked if c.origin in _SOLVED]
        for c in solved:
            r = self.continue_branch(prob, c)
            if r is not None:
                merge(found, r)
                continue
            members = [m for m in tracked if m.origin not in _SOLVED and abs(m.J - c.J) <= EQUAL_J_RTOL * c.J]
            rescued = False
            for m in members:
                rm = self.continue_branch(prob, m.with_(origin="sqpmethod"))
                if rm is not None:
                    merge(found, rm)
                    rescued = True
            lost = lost or not rescued
        if not found:
            for c in solved:
                merge(found, self.continue_branch(prob, c, max_depth=DEEP_SUBSTEP_DEPTH))
        return found, lost

    # ---------------------------------------------------------------- points

    def finish(self, prob: DesignProblem, cands: list[Candidate], previous: Sequence[Candidate] = ()
               ) -> list[Candidate]:
        """Add the equal-J orientations of every solved optimum, link or number their branches, prune.

        A derived orientation continues the branch of the nearest unclaimed candidate of
        ``previous`` (the previous point's) within :data:`LINK_TOL_PER_DEG`; otherwise, like a new
        solved optimum, it starts a branch. Kept: the :data:`MAX_CLASSES` lowest classes of equal
        J, at most :data:`MAX_TRACKED` candidates, ordered by J and then by their angles (never by
        branch numbers, so that what is kept depends on the point alone).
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
        return sorted(kept, key=lambda c: (c.J, tuple(np.round(c.angles[6:], 9))))[:MAX_TRACKED]

    def snapshot(self) -> tuple[int, int, float]:
        return self.n_solves, self.iterations, self.solve_time

    def grid_attempt(self, prob: DesignProblem, starts: Sequence[np.ndarray], note: str, found: Sequence[Candidate],
                     solves: int) -> Attempt:
        """The :class:`Attempt` of the start grid at ``prob`` (after :meth:`solve_cold` of its ``starts``)."""
        if not starts:
            return Attempt("start grid", solves, 0, note, stable_starts=0)
        if found:
            return Attempt("start grid", solves, len(found), f"start grid: {len(found)} optima from {len(starts)} "
                           "stable starts", stable_starts=len(starts))
        return Attempt("start grid", solves, 0, f"no verified optimum from {len(starts)} stable starts: "
                       + "; ".join(dict.fromkeys(self.statuses)), stable_starts=len(starts))

    def cold(self, theta21: float, J_lqr: float, snap: tuple[int, int, float] | None = None) -> PointResult:
        """The optima at theta21 from the start grid alone."""
        snap = self.snapshot() if snap is None else snap
        prob = self.problem.at_theta21(theta21)
        grid, note = grid_starts(prob, self.options.n_starts, self.options.grid_step_deg, phase1=False)
        n0 = self.n_solves
        found = self.solve_cold(prob, grid)
        attempt = self.grid_attempt(prob, grid, note, found, self.n_solves - n0)
        cands = self.finish(prob, found) if found else []
        status = cands[0].status if cands else ""
        return self.point(theta21, cands, snap, J_lqr, SearchRecord(theta21, (attempt,), solver_status=status))

    def point(self, theta: float, cands: list[Candidate], snap: tuple[int, int, float], J_lqr: float,
              search: SearchRecord) -> PointResult:
        """The :class:`PointResult` of ``cands`` with the solves counted since ``snap``."""
        n0, i0, t0 = snap
        return PointResult(theta21_deg=theta, candidates=cands, search=search, J_lqr=J_lqr,
                           n_starts=self.n_solves - n0, iterations=self.iterations - i0,
                           solve_time_s=self.solve_time - t0)

    def warm(self, theta21: float, tracked: Sequence[Candidate], J_lqr: float) -> PointResult:
        """The optima at theta21 continued from ``tracked`` (the previous point's candidates).

        The start grid is screened again where a branch is lost; a point where every branch is
        lost gets the :meth:`cold` search.
        """
        snap = self.snapshot()
        prob = self.problem.at_theta21(theta21)
        found, lost = self.continue_all(prob, tracked)
        if not found:
            return self.cold(theta21, J_lqr, snap=snap)
        if lost:
            grid, _ = grid_starts(prob, self.options.n_starts, self.options.grid_step_deg, phase1=False)
            for r in self.solve_cold(prob, grid):
                merge(found, r)
        cands = self.finish(prob, found, tracked)
        how = Attempt("continuation", self.n_solves - snap[0], len(found),
                      f"continued from theta21 = {float(tracked[0].angles[3]):.10g} deg",
                      source_deg=float(tracked[0].angles[3]))
        return self.point(theta21, cands, snap, J_lqr, SearchRecord(theta21, (how,), solver_status=cands[0].status))

    def walk(self, thetas: Sequence[float]) -> list[PointResult]:
        """Points along ``thetas`` in order, each continued from the previous one's candidates (the
        first, and any after a point without design, from the start grid)."""
        out: list[PointResult] = []
        prev: list[Candidate] = []
        for t in thetas:
            p = self.warm(float(t), prev, float("nan")) if prev else self.cold(float(t), float("nan"))
            out.append(p)
            prev = p.candidates
        return out
