"""Design of an n-gyro block: every free Euler angle by the NLPs of :mod:`.nlp`.

:func:`design_redundant` solves, from seeded starts, one of

* ``"floor"`` — the static floor and the noise of the least-squares estimate (their common
  factor trace(G G^T)); the input axes it finds are the classical tight frame
  ``N_in^T N_in = (n/3) I``;
* ``"one-failure"`` — the worst of those factors over the loss of any one gyro;
* ``"transient"`` — criterion (8), J = trace(P) of the n-gyro inverse problem, under the
  conditioning bounds ``sigma_min(M), sigma_min(N_in) >= s`` (without them J is approached by
  near-parallel gyros, which cannot observe the rate).

The floor-optimal input axes alone (:func:`static_optimum`, the classical tight frame) never give
an asymptotically stable inverse problem (2) (:mod:`.nlp`), so the floor criteria design a
working block: the floor (or its worst over one failure) is minimized subject to
``J <= J_cap_factor * J_transient``, J_transient the transient optimum of the same block, which is
also the start. Every start is screened for stability first (the barrier needs a stable start).
Optima of the starts that are one geometry (rotated, relabelled, axes reversed:
:func:`.geometry.same_geometry`) are counted as one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..block import Block, as_block, require_gyros
from ..errors import InvalidParameterError
from ..params import as_weights
from ..solver_options import solve, succeeded
from ..validation import choice, integer, options_of
from .floor import estimate_gain, without_gyro
from .geometry import geometry_invariants, same_geometry
from .model import InverseOptions, linearized_F_n_function, n_gyro_J
from .nlp import BARRIER_MU, CRITERIA, cost_function, design_solver, nlp_layout

__all__ = [
    "RedundantDesign",
    "RedundantDesignOptions",
    "design_redundant",
    "failure_factor",
    "floor_factor",
    "static_optimum",
]


@dataclass(frozen=True)
class RedundantDesignOptions:
    """Options of :func:`design_redundant`.

    Attributes
    ----------
    n_starts : int
        Seeded random starts of the main NLP (>= 1).
    seed : int
    min_singular_value : float or None
        The transient criterion's bound s on sigma_min(M) and sigma_min(N_in); None:
        ``0.5 sqrt(n/3)``, half the tight frame's value.
    weights : (3,) of criterion (8)
    inverse : InverseOptions
        How (2) is combined (default: the weighted least-squares rate).
    J_cap_factor : float
        The floor criteria's cap on J, relative to the transient optimum (> 1).
    J_cap : float or None
        An absolute cap on J instead (> the transient optimum; the same cap compares blocks of
        different n at equal transients).
    min_axis_angle_deg : float or None
        Every two input axes at least this far from parallel (and antiparallel), degrees, in
        (0, 90); None: no bound. The floor criteria are degenerate for n >= 5 (a family of tight
        frames, some with nearly parallel axes, which parity cannot tell apart): the bound keeps
        the designs that can isolate a failed gyro.
    """

    n_starts: int = 6
    seed: int = 0
    min_singular_value: float | None = None
    weights: tuple[float, float, float] = (1.0, 1.0, 1.0)
    inverse: InverseOptions = field(default_factory=InverseOptions)
    J_cap_factor: float = 1.5
    J_cap: float | None = None
    min_axis_angle_deg: float | None = None

    def __post_init__(self) -> None:
        integer(self.n_starts, "n_starts", minimum=1)
        integer(self.seed, "seed", minimum=0)
        if not (isinstance(self.J_cap_factor, (int, float)) and self.J_cap_factor > 1.0):
            raise InvalidParameterError(f"J_cap_factor must be a number > 1, got {self.J_cap_factor!r}")
        if self.min_axis_angle_deg is not None and not 0.0 < float(self.min_axis_angle_deg) < 90.0:
            raise InvalidParameterError(f"min_axis_angle_deg must be in (0, 90) degrees or None, got {self.min_axis_angle_deg!r}")
        if not isinstance(self.inverse, InverseOptions):
            raise InvalidParameterError(f"inverse must be an InverseOptions, got {self.inverse!r}")


@dataclass(frozen=True, eq=False)
class RedundantDesign:
    """A designed n-gyro block and what it achieves.

    Attributes
    ----------
    block : Block
        Every angle given; ``block.input_axes`` is H (n, 3).
    criterion : str
    objective : float
        The criterion's optimum: trace(G G^T) ("floor"), its worst over one failure
        ("one-failure"), or J ("transient").
    J : float
        trace(P) of criterion (8) of the block (NaN: its inverse problem is not stable).
    floor_factor : float
        trace(G G^T) of the block: the isotropic floor and noise are this times a budget's constant
        (9/n for the tight frame).
    failure_factor : float
        The worst trace(G_k G_k^T) over the loss of one gyro (NaN for n = 3).
    gram_eigenvalues : (3,) ndarray
        Of H^T H, ascending.
    success : bool
    status : str
    n_starts : int
    n_geometries : int
        Distinct geometries among the starts that reached the optimum (equivalent ones as one).
    """

    block: Block
    criterion: str
    objective: float
    J: float
    floor_factor: float
    failure_factor: float
    gram_eigenvalues: np.ndarray
    success: bool
    status: str
    n_starts: int
    n_geometries: int

    @property
    def input_axes(self) -> np.ndarray:
        """H (n, 3): the designed block's input axes."""
        return self.block.input_axes


def floor_factor(block: Block, inverse: InverseOptions | None = None) -> float:
    """trace(G G^T) (:func:`.floor.estimate_gain`) of a designed block of identical gyros, in tau-scaled units.

    G of the paper's gyro carries A/H; this is that trace times (H/A)^2: 9/n for a tight frame.
    """
    G = estimate_gain(block, inverse)
    g = block.params[0]
    return float(np.sum(G**2) * (g.H / g.A) ** 2)


def failure_factor(block: Block, inverse: InverseOptions | None = None) -> float:
    """max over k of :func:`floor_factor` of the block without gyro k (NaN for three gyros)."""
    if block.n == 3:
        return float("nan")
    inv = inverse or InverseOptions()
    gw = inv.weights(block.n)
    return max(floor_factor(without_gyro(block, k), InverseOptions(inv.combination, tuple(np.delete(gw, k))))
               for k in range(block.n))


def _params(b: Block, opts: RedundantDesignOptions, s_bound: float = 0.0, J_cap: float = 1.0) -> np.ndarray:
    theta = np.nan_to_num(np.radians(b.euler_deg.ravel()))
    c_max = 1.0 if opts.min_axis_angle_deg is None else math.cos(math.radians(opts.min_axis_angle_deg))
    return nlp_layout(b.n).pack(theta=theta, gw=opts.inverse.weights(b.n), a=np.diag(as_weights(opts.weights).diag),
                                s=s_bound, mu=BARRIER_MU, J_cap=J_cap, c_max=c_max)


def _solve_main(b: Block, criterion: str, opts: RedundantDesignOptions, x0s: list[np.ndarray], p: np.ndarray,
                capped: bool) -> list[tuple[float, np.ndarray, str]]:
    """(f, free angles rad, status) of every converged start, best first."""
    free = tuple(bool(v) for v in b.free_mask.ravel())
    S = design_solver(b.n, free, criterion, opts.inverse.combination, capped, opts.min_axis_angle_deg is not None)
    ng = S.size1_out("g")
    out = []
    for x0 in x0s:
        x0 = np.append(x0, 10.0) if criterion == "one-failure" else x0
        sol, status, _ = solve(S, x0=x0, p=p, lbg=np.zeros(ng), ubg=np.full(ng, np.inf))
        f = float(sol["f"].ravel()[0])
        if succeeded(status) and math.isfinite(f):
            out.append((f, sol["x"].ravel()[: len(x0) - (criterion == "one-failure")], status))
    return sorted(out, key=lambda r: r[0])


def _conditioned(b: Block, s_bound: float) -> bool:
    """sigma_min of M and N_in at least ``s_bound`` (to 1e-4): the transient criterion's bounds, checked.

    The NLP meets the characteristic coefficients to 1e-9; where two eigenvalues of
    ``N_in^T N_in - s^2 I`` sit at the bound together (the transient optima do), that bounds them only
    to about sqrt(1e-9) ~ 3e-5.
    """
    return all(np.linalg.svd(A, compute_uv=False)[-1] >= s_bound - 1e-4 for A in (b.output_axes, b.input_axes))


def _fill(b: Block, x: np.ndarray) -> Block:
    th = b.euler_deg.ravel().copy()
    th[b.free_mask.ravel()] = np.degrees(x)
    return Block.from_euler(th.reshape(b.n, 3), params=b.params, convention=b.convention)


def _geometries(blocks: list[Block]) -> int:
    reps: list[np.ndarray] = []
    for blk in blocks:
        H = blk.input_axes
        if not any(same_geometry(H, r, tol=1e-6) for r in reps):
            reps.append(H)
    return len(reps)


def _stable_starts(b: Block, opts: RedundantDesignOptions) -> list[np.ndarray]:
    """The ``n_starts`` seeded random free-angle vectors of least J among those whose inverse problem is stable."""
    free = b.free_mask.ravel()
    rng = np.random.default_rng(np.random.SeedSequence([opts.seed, b.n]))
    xs = rng.uniform(-np.pi, np.pi, (200 * opts.n_starts, int(free.sum())))
    Fn = linearized_F_n_function(b.n, opts.inverse.combination)
    Jf = cost_function(b.n, tuple(bool(v) for v in free), opts.inverse.combination)
    p = _params(b, opts)
    theta = np.nan_to_num(np.radians(b.euler_deg.ravel()))
    gw = opts.inverse.weights(b.n)
    scored = []
    for x in xs:
        th = theta.copy()
        th[free] = x
        F, _, N_in, _ = (v.full() for v in Fn(th, gw))
        if np.max(np.linalg.eigvals(F).real) < 0 and np.linalg.svd(N_in, compute_uv=False)[-1] > 0.3:
            scored.append((float(Jf(x, p)), x))
    scored.sort(key=lambda r: r[0])
    return [x for _, x in scored[: opts.n_starts]]


def static_optimum(block: Any, criterion: str = "floor", options: RedundantDesignOptions | None = None
                   ) -> tuple[np.ndarray, float, int]:
    """The input axes (n, 3) minimizing the floor factor (or its worst over one failure), stability aside.

    Returns
    -------
    H : (n, 3) ndarray
        The best start's input axes (for "floor" the tight frame ``H^T H = (n/3) I``).
    factor : float
        Its trace(G G^T) (its worst over one failure for "one-failure").
    n_geometries : int
        Distinct geometries among the starts that reached it.
    """
    b = require_gyros(as_block(block), range(3, 13), "static_optimum", identical=True)
    choice(criterion, "criterion", ("floor", "one-failure"))
    opts = options_of(options, RedundantDesignOptions)
    rng = np.random.default_rng(np.random.SeedSequence([opts.seed, 0]))
    starts = [rng.uniform(-np.pi, np.pi, int(b.free_mask.sum())) for _ in range(opts.n_starts)]
    sols = _solve_main(b, criterion, opts, starts, _params(b, opts), capped=False)
    if not sols:
        raise InvalidParameterError("static_optimum: no start converged")
    best = [_fill(b, x) for f, x, _ in sols if f <= sols[0][0] * (1 + 1e-8)]
    return best[0].input_axes, sols[0][0], _geometries(best)


def design_redundant(block: Any, criterion: str = "floor", options: RedundantDesignOptions | None = None
                     ) -> RedundantDesign:
    """Design the free Euler angles of an n-gyro block (module docstring).

    Parameters
    ----------
    block : Block
        3..12 identical gyros with free angles (e.g. ``gb.Block.free(6)``).
    criterion : {"floor", "one-failure", "transient"}
    options : RedundantDesignOptions, optional

    Returns
    -------
    RedundantDesign
        ``success`` False (with NaN numbers) when no start converged.

    Raises
    ------
    UnsupportedBlockError
        Not 3..12 identical gyros.
    InvalidParameterError
        No free angle, or "one-failure" for three gyros.
    """
    b = require_gyros(as_block(block), range(3, 13), "design_redundant", identical=True)
    choice(criterion, "criterion", CRITERIA)
    opts = options_of(options, RedundantDesignOptions)
    if not b.is_free:
        raise InvalidParameterError("block: design_redundant needs free angles to design, got every angle given")
    if criterion == "one-failure" and b.n < 4:
        raise InvalidParameterError("criterion 'one-failure' needs n >= 4 gyros (n - 1 >= 3 must still resolve the rate)")
    s_bound = opts.min_singular_value if opts.min_singular_value is not None else 0.5 * math.sqrt(b.n / 3.0)
    starts = _stable_starts(b, opts)
    sols = [r for r in _solve_main(b, "transient", opts, starts, _params(b, opts, s_bound), capped=False)
            if math.isfinite(n_gyro_J(_fill(b, r[1]), opts.weights, opts.inverse))
            and _conditioned(_fill(b, r[1]), s_bound)]
    if not sols:
        return _failed(b, criterion, opts)
    status, x_t = sols[0][2], sols[0][1]
    J_t = n_gyro_J(_fill(b, x_t), opts.weights, opts.inverse)
    if criterion != "transient":
        cap = opts.J_cap_factor * J_t if opts.J_cap is None else float(opts.J_cap)
        if not cap > J_t:
            raise InvalidParameterError(f"J_cap must exceed the transient optimum J = {J_t:.6g} of this block, got {cap!r}")
        capped = _solve_main(b, criterion, opts, [x_t] + [r[1] for r in sols[1:]], _params(b, opts, 0.0, cap),
                             capped=True)
        sols = [r for r in capped if n_gyro_J(_fill(b, r[1]), opts.weights, opts.inverse) <= cap * (1 + 1e-5)]
        if not sols:
            return _failed(b, criterion, opts)
        status = sols[0][2]
    chosen = _fill(b, sols[0][1])
    tol = 1e-6 * max(1.0, abs(sols[0][0]))
    n_geo = _geometries([_fill(b, r[1]) for r in sols if r[0] <= sols[0][0] + tol])
    J = n_gyro_J(chosen, opts.weights, opts.inverse)
    ff, fail = floor_factor(chosen, opts.inverse), failure_factor(chosen, opts.inverse)
    objective = {"transient": J, "floor": ff, "one-failure": fail}[criterion]
    return RedundantDesign(
        block=chosen, criterion=criterion, objective=float(objective), J=J, floor_factor=ff, failure_factor=fail,
        gram_eigenvalues=geometry_invariants(chosen.input_axes)["gram_eigenvalues"], success=True, status=status,
        n_starts=len(starts), n_geometries=n_geo)


def _failed(b: Block, criterion: str, opts: RedundantDesignOptions) -> RedundantDesign:
    nan = float("nan")
    return RedundantDesign(block=b, criterion=criterion, objective=nan, J=nan, floor_factor=nan, failure_factor=nan,
                           gram_eigenvalues=np.full(3, nan), success=False, status="no start converged",
                           n_starts=opts.n_starts, n_geometries=0)
