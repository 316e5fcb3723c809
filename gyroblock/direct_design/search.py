"""The design at one theta^2_1 (free="theta3"): a function of the block and the options alone.

The answer at theta^2_1 = t never depends on how it was asked: :func:`gyroblock.design` at t,
any :func:`gyroblock.sweep` whose grid holds t (any grid, order, executor), with or without an
extra start, all run the same computation, :func:`search_point`. Its strategies, in order
(:data:`STRATEGIES`), each recorded as an :class:`~gyroblock.direct_design.result.Attempt`:

1. **start grid**: a solve from each of the ``n_starts`` best stable points of the deterministic
   start grid over gyro 3's angles at t (:func:`~gyroblock.direct_design.starts.grid_starts`;
   sqpmethod, IPOPT where it fails, an end point accepted when verified and stationary by the
   Newton decrement);
2. **LQR realization**: where the LQR gain of the reduced problem (7) is realizable by an
   orthonormal N^3, its realizations (:func:`~gyroblock.direct_design.solve.lqr_realizations`):
   J = J_lqr, the global optimum by the bound; added where the grid's best is above the bound
   (large weight ratios make the NLP badly scaled around them);
3. **continuation** (only where the start grid has no stable point: near 180 deg the stable
   orientations are a sliver near n^3_13 = 0 that a grid misses): the design at the
   neighbouring point of a fixed lattice (:data:`LATTICE_STEP_DEG`, the integers in degrees),
   on the side of the nearest 90 + 180 k deg, continued to t. That design is itself this
   function at the lattice point, so the chain runs over fixed lattice points from the first one
   whose grid has a stable point (the *anchor*) and never through the neighbouring grid points of
   a sweep. The designs at lattice points are remembered (per process, per problem and
   options), so a sweep pays for each once;
4. **phase 1** (still nothing, and no stable grid point): the spectral abscissa minimized from
   the least unstable grid points, then a solve from the stable orientations it reaches;
5. **fine grid** (``exhaustive`` only): a 6 deg start grid;
6. **given start**: the caller's ``x0_deg``, solved last; an orientation the others did not
   find is added (it can add an optimum, never remove a strategy or change an optimum found).

Where the start grid has stable points and the solver fails from all of them, continuation and
phase 1 are not tried (the failure is the solver's, not the starts'); the record says so.

**The mirror.** Where theta^2_1 -> 360 - theta^2_1 keeps J (:func:`gyroblock.symmetry.mirror_applies`),
the design at t in (180, 360) deg is the mirror image of the design at 360 - t, verified at t
(its status says so): one computation for both halves of the circle.

Every verified optimum is completed with its orientations of equal J and one is reported by
:func:`~gyroblock.direct_design.tiebreak.choose`, whose rule looks at the candidates alone.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..symmetry import mirror_applies, mirror_gyro3
from .continuation import PointResult, Walker
from .problem import DesignOptions, DesignProblem
from .result import Attempt, SearchRecord
from .solve import Candidate, frame, lqr_optimum, lqr_realizations, merge, verify
from .starts import grid_starts, phase1_starts
from .tiebreak import EQUAL_J_RTOL

__all__ = ["LATTICE_STEP_DEG", "MEMO_POINTS", "PLAN", "STRATEGIES", "canonical_point", "clear_memo", "lattice_previous",
           "mirror_point", "search_point"]

#: the strategies of the search, in the order they are tried
STRATEGIES = ("start grid", "LQR realization", "continuation", "phase 1", "fine grid", "given start")
#: step of the fixed lattice of theta^2_1 along which designs are continued, degrees
LATTICE_STEP_DEG = 1.0
#: designs at lattice points remembered per process (about 10 kB each)
MEMO_POINTS = 4096

_MEMO: OrderedDict[tuple[Any, ...], PointResult] = OrderedDict()


def clear_memo() -> None:
    """Forget the remembered lattice designs (they are recomputed identically when needed)."""
    _MEMO.clear()


def _key(problem: DesignProblem, options: DesignOptions) -> tuple[Any, ...]:
    """What the design at a point depends on besides theta^2_1: the problem and the options."""
    return (problem.free, tuple(map(float, problem.theta1)), tuple(map(float, problem.weights)),
            problem.objective.tobytes(), problem.min_sv_output, problem.min_sv_input,
            options.n_starts, options.grid_step_deg, options.fine_step_deg)


def _target(t: float) -> float:
    """The nearest 90 + 180 k deg on t's half circle: where continuation chains start from."""
    return 180.0 * math.floor(t / 180.0) + 90.0


def lattice_previous(t: float) -> float | None:
    """The lattice point next to ``t`` on the side of :func:`_target` (None at the target itself).

    For t on the lattice this is the neighbouring lattice point; otherwise floor or ceil of t.
    """
    target = _target(t)
    if t == target:
        return None
    h = LATTICE_STEP_DEG
    if t > target:
        x = math.floor(t / h) * h
        return x - h if x == t else x
    x = math.ceil(t / h) * h
    return x + h if x == t else x


def _on_lattice(t: float) -> bool:
    return math.floor(t / LATTICE_STEP_DEG) * LATTICE_STEP_DEG == t


def canonical_point(problem: DesignProblem, t: float) -> float:
    """The theta^2_1 actually searched for ``t`` (in [0, 360)): 360 - t where the mirror applies and t > 180."""
    if 180.0 < t < 360.0 and mirror_applies(problem.theta1, problem.objective):
        return 360.0 - t  # exact (Sterbenz)
    return t


@dataclass
class _Grid:
    """The start-grid strategy at one point."""

    found: list[Candidate]
    attempt: Attempt
    cost: tuple[int, int, float]  # (solves, iterations, solve time) of the grid's solves

    @property
    def stable(self) -> bool:
        return self.attempt.stable_starts > 0


@dataclass
class _Point:
    """What the strategies at one point share: the point, its grid, the seed to continue, what was found."""

    t: float
    prob: DesignProblem
    grid: _Grid
    seed: PointResult | None
    source: float | None
    found: list[Candidate]
    searched: bool  # an optimum was found by a search strategy (grid, continuation, phase 1)
    previous: Sequence[Candidate] = ()


def _lqr_strategy(search: _Search, pt: _Point) -> Attempt | None:
    """LQR realization: where the grid's best is above the bound and the LQR gain is realizable."""
    F_lqr, J_lqr = lqr_optimum(pt.prob)
    best = min((c.J for c in pt.found), default=float("inf"))
    lqr = lqr_realizations(pt.prob, F_lqr) if F_lqr is not None and not best <= J_lqr * (1.0 + EQUAL_J_RTOL) else []
    if not lqr:
        return None
    pt.found += [c for c in lqr if not any(c.same_orientation(f) for f in pt.found)]
    return Attempt("LQR realization", 0, len(lqr), "the LQR gain of (7) realized in closed form by "
                   f"{len(lqr)} orientations (J = J_lqr), missed by the start grid")


def _continuation_strategy(search: _Search, pt: _Point) -> Attempt | None:
    """Continuation from the design at the lattice point ``pt.source``, where the grid has no stable point."""
    if pt.grid.stable or pt.source is None or pt.seed is None:
        return None
    src = pt.source
    if not pt.seed.candidates:
        return Attempt("continuation", 0, 0, f"continuation: no design at theta21 = {src:.10g} deg to continue from",
                       source_deg=src)
    cont, _ = search.walker.continue_all(pt.prob, pt.seed.candidates)
    pt.previous = pt.seed.candidates
    for c in cont:
        merge(pt.found, c)
    pt.searched = pt.searched or bool(cont)
    outcome = (f"continued from theta21 = {src:.10g} deg: no stable point on the start grid here" if cont
               else f"continuation from theta21 = {src:.10g} deg: every branch lost at {pt.t:.10g} deg")
    return Attempt("continuation", 0, len(cont), outcome, source_deg=src)


def _phase1_strategy(search: _Search, pt: _Point) -> Attempt | None:
    """Phase 1, where the grid has no stable point and nothing was found."""
    if pt.grid.stable or pt.searched:
        return None
    p1, note = phase1_starts(pt.prob, search.options.n_starts, search.options.grid_step_deg)
    got = search.walker.solve_cold(pt.prob, p1)
    for c in got:
        merge(pt.found, c)
    pt.searched = bool(got)
    tail = "" if got or not p1 else f"; no verified optimum from its {len(p1)} starts"
    return Attempt("phase 1", 0, len(got), note + tail, stable_starts=len(p1))


def _fine_grid_strategy(search: _Search, pt: _Point) -> Attempt | None:
    """The fine grid (exhaustive mode), where nothing else found a design."""
    o = search.options
    if pt.grid.stable or pt.searched or not o.fine_step_deg:
        return None
    fine, note = grid_starts(pt.prob, o.n_starts, o.grid_step_deg, fine_step_deg=o.fine_step_deg, phase1=False)
    got = search.walker.solve_cold(pt.prob, fine)
    for c in got:
        merge(pt.found, c)
    return Attempt("fine grid", 0, len(got), note.split("; ", 1)[-1], stable_starts=len(fine))


class _Search:
    """One call's search context: the problem, the options, a walker that counts the solves."""

    def __init__(self, problem: DesignProblem, options: DesignOptions) -> None:
        self.problem = problem
        self.options = options
        self.walker = Walker(problem, options)
        self.key = _key(problem, options)

    def grid(self, t: float) -> _Grid:
        prob = self.problem.at_theta21(t)
        o = self.options
        starts, note = grid_starts(prob, o.n_starts, o.grid_step_deg, phase1=False)
        n0, i0, t0 = self.walker.snapshot()
        found = self.walker.solve_cold(prob, starts)
        n1, i1, t1 = self.walker.snapshot()
        return _Grid(found, self.walker.grid_attempt(prob, starts, note, found, n1 - n0), (n1 - n0, i1 - i0, t1 - t0))

    def remembered(self, x: float) -> PointResult | None:
        p = _MEMO.get((self.key, x))
        if p is not None:
            _MEMO.move_to_end((self.key, x))
        return p

    def remember(self, x: float, p: PointResult) -> None:
        for c in p.candidates:  # remembered designs are shared: nothing may change them
            for arr in (c.angles, c.P, c.F, c.eigenvalues, c.N3):
                arr.setflags(write=False)
        _MEMO[(self.key, x)] = p
        while len(_MEMO) > MEMO_POINTS:
            _MEMO.popitem(last=False)

    def lattice(self, x: float) -> PointResult:
        """The design at lattice point ``x`` (remembered): its chain computed from the anchor outwards."""
        p = self.remembered(x)
        if p is not None:
            return p
        chain: list[tuple[float, _Grid]] = []
        y: float | None = x
        while y is not None:
            if self.remembered(y) is not None:
                break
            g = self.grid(y)
            chain.append((y, g))
            if g.stable:
                break
            y = lattice_previous(y)
        for y, g in reversed(chain):
            prev = lattice_previous(y)
            seed = None if (g.stable or prev is None) else self.remembered(prev)
            self.remember(y, self.complete(y, g, seed, prev, ()))
        out = self.remembered(x)
        assert out is not None
        return out

    def complete(self, t: float, g: _Grid, seed: PointResult | None, source: float | None,
                 extra: Sequence[np.ndarray]) -> PointResult:
        """The strategies after the start grid at ``t`` (``seed``: the design at the lattice point ``source``).

        Each strategy of :data:`PLAN` in turn says whether it applies and, if so, what it tried
        (an :class:`~gyroblock.direct_design.result.Attempt`); then the optima found are completed
        by their equal-J orientations, and the given starts come last. The solves counted are
        those of ``g`` and of these strategies at ``t``.
        """
        w = self.walker
        n_g, i_g, t_g = g.cost
        n0, i0, t0 = w.snapshot()
        snap = (n0 - n_g, i0 - i_g, t0 - t_g)
        pt = _Point(t, self.problem.at_theta21(t), g, seed, source, list(g.found), bool(g.found))
        attempts = [g.attempt]
        for strategy in PLAN:
            n1 = w.n_solves
            attempt = strategy(self, pt)
            if attempt is not None:
                attempts.append(replace(attempt, solves=w.n_solves - n1))
        cands = w.finish(pt.prob, pt.found, pt.previous) if pt.found else []
        if len(extra):
            attempt, cands = self.given_starts(pt, extra, cands)
            attempts.append(attempt)
        return w.point(t, cands, snap, float("nan"), SearchRecord(t, tuple(attempts)))

    def given_starts(self, pt: _Point, extra: Sequence[np.ndarray], cands: list[Candidate]
                     ) -> tuple[Attempt, list[Candidate]]:
        """The caller's starts, last: an orientation the search found is kept as the search found it."""
        w = self.walker
        fixed = np.concatenate([pt.prob.theta1, pt.prob.theta2])
        n0 = w.n_solves
        given = w.solve_cold(pt.prob, [np.concatenate([fixed, np.asarray(e, float)[-3:]]) for e in extra])
        new = [c for c in given if not any(c.same_orientation(f) for f in cands)]
        outcome = (f"given start: {len(given)} optima, {len(new)} not found otherwise" if given
                   else "given start: no verified optimum (" + "; ".join(dict.fromkeys(w.statuses)) + ")")
        if new:
            cands = w.finish(pt.prob, pt.found + new, pt.previous)
        return Attempt("given start", w.n_solves - n0, len(new), outcome), cands

    def point(self, t: float, extra: Sequence[np.ndarray]) -> PointResult:
        if not len(extra) and _on_lattice(t):
            return self.lattice(t)
        g = self.grid(t)
        prev = lattice_previous(t)
        seed = self.lattice(prev) if not g.stable and prev is not None else None
        return self.complete(t, g, seed, prev, extra)


#: the strategies after the start grid, in order (each returns what it tried, or None where it does not apply)
PLAN = (_lqr_strategy, _continuation_strategy, _phase1_strategy, _fine_grid_strategy)


def search_point(problem: DesignProblem, options: DesignOptions, theta21_deg: float,
                 extra: Sequence[np.ndarray] = ()) -> PointResult:
    """The design at ``theta21_deg`` (in [0, 360), controllable) by the strategies of the module docstring.

    Parameters
    ----------
    problem : DesignProblem
        free="theta3"; its gyro 2 is moved to each point searched.
    options : DesignOptions
    theta21_deg : float
        Degrees, reduced to [0, 360).
    extra : sequence of array_like
        Extra starts for gyro 3 (the last three entries of each are used), in the frame of
        ``theta21_deg``.

    Returns
    -------
    PointResult
        Its candidates (empty: no design) and the :class:`SearchRecord`; ``J_lqr`` NaN (the
        caller's).
    """
    t = float(theta21_deg)
    c = canonical_point(problem, t)
    search = _Search(problem, options)
    if c == t:
        return search.point(t, extra)
    mirrored = [np.concatenate([np.zeros(6), mirror_gyro3(np.asarray(e, float)[-3:])]) for e in extra]
    return mirror_point(problem, search.point(c, mirrored), t)


def mirror_point(problem: DesignProblem, source: PointResult, t: float) -> PointResult:
    """The design at ``t`` as the mirror image of ``source`` (the design at 360 - t), each candidate
    verified at t; one that fails the check (which an exact symmetry cannot) is dropped and said."""
    prob = problem.at_theta21(t)
    out: list[Candidate] = []
    rejected = 0
    for c in source.candidates:
        x = np.concatenate([prob.theta1, prob.theta2, mirror_gyro3(c.angles[6:])])
        N3 = frame(x[6:])
        ok, _, info = verify(prob, x, N3)
        if not ok:
            rejected += 1
            continue
        out.append(Candidate(angles=x, J=info["J"], P=info["P"], F=info["F"], eigenvalues=info["eigenvalues"],
                             sigma_min_output=info["sigma_min_output"], sigma_min_input=info["sigma_min_input"],
                             status=c.status, origin=c.origin, iterations=0, lineage=c.lineage, N3=N3,
                             family=c.family))
    rec = source.search or SearchRecord(float(source.theta21_deg))
    attempts = rec.attempts
    if rejected:
        attempts = (*attempts, Attempt("mirror", 0, 0, f"{rejected} mirror images rejected at {t:.10g} deg"))
    return replace(source, theta21_deg=t, candidates=out,
                   search=replace(rec, theta21_deg=t, attempts=attempts, mirrored_from=float(source.theta21_deg)))
