"""The mounting margin computed: :func:`mounting_margin` and :func:`mounting_margins`.

The steps of :mod:`gyroblock.mounting` (whose docstring has the definition and the equations),
each a function here, vectorized over a chunk of blocks:

* :func:`_nominal` — the nominal F: singular values, eigenvalues, stability, first order;
* :func:`_first_rays` — the rays of step 1, the first-order worst directions;
* :func:`_bisect_and_refine` — step 1, the bisection along them, then step 2,
  :func:`_refine` along the boundary's normal and :func:`_final_pass`, the candidates' brackets
  shrunk to :data:`~gyroblock.mounting.rays.BISECTION_RTOL`;
* :func:`_sampling_check` — step 3;
* :func:`_reasons` and :func:`_results` — what fails beyond the margin, in words, and the
  :class:`~gyroblock.mounting.verdict.MountingMargin` of each block.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidParameterError
from ..model import SINGULAR_M_TOL
from ..orientation import BlockOrientation
from ..validation import integer, memory_budget, positive_scalar
from .geometry import as_orientation, blocks_dcms, eigen_gradients, hurwitz, left_jacobian_t, rotated_axes
from .rays import BISECTION_RTOL, Rays
from .verdict import (
    ILL_CONDITIONED_SIGMA,
    MOUNTABLE,
    NOT_MOUNTABLE,
    MountingMargin,
    default_tolerance_deg,
    format_angle,
)

__all__ = [
    "NEAR_DEFECTIVE_KAPPA",
    "REFINE_PRUNE",
    "REFINE_RTOL",
    "REFINE_STEPS",
    "SAMPLE_SCALES",
    "mounting_margin",
    "mounting_margins",
]

#: at most this many refinements along the boundary's normal
REFINE_STEPS = 6
#: a refinement is tried while the tangent plane at the boundary point is nearer than the point
#: by more than this, relative
REFINE_RTOL = 1e-4
#: a direction is refined only while its tangent plane is nearer than this times the block's
#: nearest boundary point found so far: farther ones do not come down to it (on 584 stable
#: blocks, 358 designs and 226 random, this pruning changed no margin by more than 4e-5)
REFINE_PRUNE = 1.5
#: norms of the sampling check, in units of the margin
SAMPLE_SCALES = (0.5, 1.0, 2.0)
#: eigenvalue condition number above which an eigenvalue counts as nearly defective: its
#: first-order estimate is kept but marked unreliable in ``method``
NEAR_DEFECTIVE_KAPPA = 1e6

#: relative width of the brackets while the directions are refined (the final pass shrinks the
#: candidates' to BISECTION_RTOL): enough to place the boundary point whose normal is taken
_COARSE_RTOL = 1e-3
#: blocks computed together, at most
_CHUNK = 256
#: sampled directions checked together (blocks x samples), at most, unless one block has more
_SAMPLED_RAYS = 16384


def mounting_margin(orientation: Any, *, tolerance_deg: Any = None, samples: Any = 64, seed: Any = 0) -> MountingMargin:
    """The mounting margin of a block (:mod:`gyroblock.mounting`): the largest mounting error it survives.

    Parameters
    ----------
    orientation : BlockOrientation or array_like, shape (9,) or (3, 3)
        The block, or its nine Euler angles in degrees (row i = gyro i+1, as
        :attr:`~gyroblock.orientation.BlockOrientation.angles_deg`).
    tolerance_deg : float, optional
        Mounting tolerance the verdict compares with, degrees (>= 0); default
        :func:`~gyroblock.mounting.default_tolerance_deg`, 3 x the reference budget's
        misalignment (3 arcmin).
    samples : int
        Directions of the sampling check (0 to 1e7; 0 skips it; about 4 kB each).
    seed : int
        Seed of the sampling check's directions (>= 0).

    Returns
    -------
    MountingMargin
        An unstable block (F not Hurwitz, N_in singular) or a singular M gives margin 0 and a
        verdict saying why, not an exception.

    Raises
    ------
    InvalidParameterError
        ``orientation`` neither a BlockOrientation nor nine finite angles (ShapeError for another
        number of angles); ``tolerance_deg`` negative or not finite; ``samples`` or ``seed`` not a
        non-negative integer; ResourceLimitError for ``samples`` beyond the memory limit.
    """
    o = as_orientation(orientation, "orientation")
    return mounting_margins([o], tolerance_deg=tolerance_deg, samples=samples, seed=seed)[0]


def mounting_margins(orientations: Sequence[Any], *, tolerance_deg: Any = None, samples: Any = 64,
                     seed: Any = 0) -> tuple[MountingMargin, ...]:
    """:func:`mounting_margin` of many blocks at once, vectorized over the blocks (a sweep's rows).

    Parameters
    ----------
    orientations : sequence of BlockOrientation or of nine Euler angles (deg), or ndarray (K, 9) or (K, 3, 3)
        The blocks, any number (0 gives an empty tuple).
    tolerance_deg, samples, seed
        As in :func:`mounting_margin` (every block gets the same sampled directions).

    Returns
    -------
    tuple of MountingMargin
        One per block, the same as :func:`mounting_margin` gives it.

    Raises
    ------
    InvalidParameterError
        As :func:`mounting_margin`, naming ``orientations[i]``; ``orientations`` not a sequence.
    ResourceLimitError
        ``samples`` so large that the check would exceed the memory limit
        (:func:`gyroblock.validation.memory_budget`).
    """
    if isinstance(orientations, np.ndarray) and orientations.ndim >= 2:
        orientations = list(orientations)            # (K, 9) or (K, 3, 3) angles
    if isinstance(orientations, (str, bytes, BlockOrientation)) or not isinstance(orientations, Sequence):
        raise InvalidParameterError(
            f"orientations must be a sequence (list, tuple) of BlockOrientation or of nine Euler angles, or an "
            f"array of shape (K, 9) or (K, 3, 3), got {type(orientations).__name__}")
    blocks = [as_orientation(v, f"orientations[{i}]") for i, v in enumerate(orientations)]
    tol = default_tolerance_deg() if tolerance_deg is None else positive_scalar(tolerance_deg, "tolerance_deg",
                                                                                allow_zero=True)
    n_samples = integer(samples, "samples", minimum=0, maximum=10**7)
    seed_ = integer(seed, "seed", minimum=0)
    z = np.random.default_rng(seed_).standard_normal((n_samples, 9))
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    # blocks computed together: up to _CHUNK, fewer with many samples (about 4 kB a sampled
    # direction and 20 kB a block at once)
    chunk = max(1, min(_CHUNK, _SAMPLED_RAYS // max(n_samples, 1)))
    memory_budget(min(chunk, max(len(blocks), 1)) * (4e3 * n_samples + 20e3), f"mounting_margins(samples={n_samples})")
    out: list[MountingMargin] = []
    for start in range(0, len(blocks), chunk):
        part = blocks[start:start + chunk]
        out += _margins(np.array([b.angles_deg for b in part]), tol, z)
    return tuple(out)


def _margins(angles_deg: np.ndarray, tol: float, z: np.ndarray) -> list[MountingMargin]:
    """The margins of (B, 3, 3) blocks (validated angles, degrees), sampled along the unit rows of z."""
    nom = _nominal(angles_deg)
    found = _bisect_and_refine(nom, *_first_rays(nom))
    fractions = _sampling_check(nom, z, found)
    return _results(nom, found, fractions, _reasons(nom, found), tol, len(z))


# --------------------------------------------------------------------------------------------
# the nominal blocks and the first order


@dataclass
class _Nominal:
    """The nominal blocks of a chunk (B of them), and their first-order margins."""

    N: np.ndarray               # (B, 3, 3, 3) DCMs
    M: np.ndarray               # (B, 3, 3) output axes
    s_out: np.ndarray           # (B,) sigma_min(M)
    s_in: np.ndarray            # (B,) sigma_min(N_in)
    sing: np.ndarray            # (B,) M singular
    lam: np.ndarray             # (B, 3) eigenvalues of F (NaN when M singular)
    re: np.ndarray              # (B, 3) their real parts
    grad: np.ndarray            # (B, 3, 9) gradients of the real parts, 1/rad
    gnorm: np.ndarray           # (B, 3) their norms
    kappa: np.ndarray           # (B, 3) eigenvalue conditions
    stable: np.ndarray          # (B,) the nominal F Hurwitz, M and N_in regular
    usable: np.ndarray          # (B, 3) one of each complex pair, with a usable gradient
    fo: np.ndarray              # (B, 3) first-order margin of each eigenvalue, rad (inf: not usable)
    crit: np.ndarray            # (B,) the critical eigenvalue
    first_order: np.ndarray     # (B,) the first-order margin, rad


def _nominal(angles_deg: np.ndarray) -> _Nominal:
    """The nominal F of each block: singular values, eigenvalues, stability and first order."""
    N = blocks_dcms(angles_deg)
    M, Nin = N[:, :, 0, :], N[:, :, 1, :]
    sv = np.linalg.svd(np.stack([M, Nin], axis=1), compute_uv=False)[..., -1]
    s_out, s_in = sv[:, 0], sv[:, 1]
    lam, grad, kappa = eigen_gradients(N)
    sing = s_out < SINGULAR_M_TOL
    lam[sing] = complex(math.nan, math.nan)
    re = np.real(lam)
    stable = ~sing & (s_in >= SINGULAR_M_TOL) & np.all(re < 0, axis=1) & hurwitz(M, Nin)

    # first order, each eigenvalue (one of a complex pair) with a usable gradient
    gnorm = np.linalg.norm(grad, axis=2)
    usable = (np.imag(lam) >= 0) & np.isfinite(gnorm) & (gnorm > 0) & stable[:, None]
    fo = np.where(usable, -re / np.where(usable, gnorm, 1.0), np.inf)                   # (B, 3) rad
    crit = np.where(stable, np.argmin(fo, axis=1), np.argmax(np.where(np.isnan(re), -np.inf, re), axis=1))
    first_order = np.where(usable.any(axis=1), fo.min(axis=1), np.nan)
    first_order[~stable] = 0.0
    return _Nominal(N=N, M=M, s_out=s_out, s_in=s_in, sing=sing, lam=lam, re=re, grad=grad, gnorm=gnorm,
                    kappa=kappa, stable=stable, usable=usable, fo=fo, crit=crit, first_order=first_order)


def _first_rays(nom: _Nominal) -> tuple[list, list, list, list]:
    """The rays of step 1: (owner block, directions, critical?, first-order guess), lists.

    The first-order worst directions (both signs for a real eigenvalue: towards 0 and through
    infinity), or the 18 signed coordinate axes of a block without a gradient.
    """
    owner, dirs, is_crit, guess = [], [], [], []
    for b in np.flatnonzero(nom.stable):
        ks = np.flatnonzero(nom.usable[b])
        if ks.size:
            real = np.imag(nom.lam[b, ks]) == 0
            d = nom.grad[b, ks] / nom.gnorm[b, ks, None]
            owner += [b] * (len(ks) + int(real.sum()))
            dirs += [d, -d[real]]
            is_crit += list(ks == nom.crit[b]) + list(ks[real] == nom.crit[b])
            guess += list(nom.fo[b, ks]) + list(nom.fo[b, ks[real]])
        else:
            owner += [b] * 18
            dirs.append(np.concatenate([np.eye(9), -np.eye(9)]))
            is_crit += [True] * 18
            guess += [math.nan] * 18
    return owner, dirs, is_crit, guess


# --------------------------------------------------------------------------------------------
# steps 1 and 2: bisection and refinement along the boundary's normal


@dataclass
class _Found:
    """The nearest boundary point of each block found so far (updated by steps 2 and 3)."""

    margin: np.ndarray          # (B,) rad: stable up to here along ``direction``
    margin_hi: np.ndarray       # (B,) rad: unstable here
    bisection: np.ndarray       # (B,) rad: the boundary along the first-order worst direction
    direction: np.ndarray       # (B, 9)
    how: list[str]              # which step found it


def _bisect_and_refine(nom: _Nominal, owner: list, dirs: list, is_crit: list, guess: list) -> _Found:
    """Steps 1 and 2: every ray bisected, refined along the boundary's normal, the candidates shrunk."""
    B = len(nom.N)
    found = _Found(margin=np.zeros(B), margin_hi=np.zeros(B), bisection=np.where(nom.stable, np.inf, 0.0),
                   direction=np.full((B, 9), np.nan), how=["no margin"] * B)
    if owner:
        # every direction tried is kept (owner, direction, bracket, refined?, critical?); the
        # brackets are coarse (_COARSE_RTOL) until the final pass
        r_owner = np.asarray(owner, int)
        r_dir = np.concatenate(dirs)
        r_lo, r_hi = Rays(nom.N[r_owner], r_dir).boundary(guess=np.asarray(guess), rtol=_COARSE_RTOL)
        tried = [(r_owner, r_dir, r_lo, r_hi, np.zeros(len(r_owner), bool), np.asarray(is_crit))]
        tried += _refine(nom, r_owner, r_dir, r_lo, r_hi)
        _final_pass(nom, tried, found)
    return found


def _refine(nom: _Nominal, r_owner: np.ndarray, r_dir: np.ndarray, r_lo: np.ndarray, r_hi: np.ndarray
            ) -> list[tuple[np.ndarray, ...]]:
    """Step 2: the rays refined along the boundary's normal at their boundary points.

    Returns the directions tried, as ``(owner, direction, lo, hi, refined, critical)`` arrays
    per refinement round.
    """
    N, B = nom.N, len(nom.N)
    tried = []
    cur_dir, cur_lo, cur_hi = r_dir.copy(), r_lo.copy(), r_hi.copy()
    active = np.isfinite(cur_lo) & (cur_lo > 0)
    detM0 = np.linalg.det(nom.M)
    for _ in range(REFINE_STEPS):
        act = np.flatnonzero(active)
        if not act.size:
            break
        own = r_owner[act]
        delta = cur_lo[act, None] * cur_dir[act]
        beyond = rotated_axes(N[own], cur_hi[act, None] * cur_dir[act])
        through_inf = np.sign(np.linalg.det(beyond[:, :, 0, :])) != np.sign(detM0[own])
        lam_b, grad_b, _kap = eigen_gradients(rotated_axes(N[own], delta))
        # crossing 0 or the imaginary axis: the rightmost eigenvalue; through infinity (M
        # singular): the largest, whose reciprocal mu = 1/lambda rises through 0 (grad mu =
        # -grad lambda / lambda^2: the normal is -grad lambda)
        nan = np.isnan(lam_b.real)
        k = np.where(through_inf, np.argmax(np.where(nan, -np.inf, np.abs(lam_b)), axis=1),
                     np.argmax(np.where(nan, -np.inf, lam_b.real), axis=1))
        rows = np.arange(len(act))
        sign = np.where(through_inf, -1.0, 1.0)
        g = left_jacobian_t(delta.reshape(-1, 3, 3), (sign[:, None] * grad_b[rows, k]).reshape(-1, 3, 3))
        g = g.reshape(-1, 9)
        gn = np.linalg.norm(g, axis=1)
        ok = np.isfinite(gn) & (gn > 0)
        nrm = g / np.where(ok, gn, 1.0)[:, None]
        cos = np.sum(nrm * cur_dir[act], axis=1)
        ok &= (cos > 0) & (cos < 1.0 - REFINE_RTOL)     # the tangent plane is nearer than the point
        # ... and not far beyond the block's nearest point found so far
        best = np.full(B, np.inf)
        np.minimum.at(best, r_owner, cur_lo)
        ok &= cur_lo[act] * cos < REFINE_PRUNE * best[own]
        active[act[~ok]] = False
        act, nrm, cos = act[ok], nrm[ok], cos[ok]
        if not act.size:
            break
        # bracketed around the tangent plane's distance
        e_lo, e_hi = Rays(N[r_owner[act]], nrm).boundary(guess=cur_lo[act] * cos, rtol=_COARSE_RTOL)
        tried.append((r_owner[act], nrm, e_lo, e_hi, np.ones(len(act), bool), np.zeros(len(act), bool)))
        better = e_lo < cur_lo[act]
        cur_dir[act[better]], cur_lo[act[better]], cur_hi[act[better]] = nrm[better], e_lo[better], e_hi[better]
        active[act[~better]] = False
    return tried


def _final_pass(nom: _Nominal, tried: list[tuple[np.ndarray, ...]], found: _Found) -> None:
    """Every bracket that may hold a block's nearest point (or the first-order worst direction's
    boundary) shrunk to BISECTION_RTOL; the nearest per block into ``found``."""
    B = len(nom.N)
    t_owner, t_dir, t_lo, t_hi, t_ref, t_crit = (np.concatenate(x) for x in zip(*tried))
    best_hi = np.full(B, np.inf)
    np.minimum.at(best_hi, t_owner, t_hi)
    final = np.flatnonzero((t_lo <= best_hi[t_owner]) | t_crit)
    f_lo, f_hi = Rays(nom.N[t_owner[final]], t_dir[final]).shrink(np.arange(len(final)), t_lo[final], t_hi[final],
                                                                  BISECTION_RTOL)
    t_lo[final], t_hi[final] = f_lo, f_hi
    np.minimum.at(found.bisection, t_owner[t_crit], t_lo[t_crit])
    found.margin[nom.stable], found.margin_hi[nom.stable] = np.inf, np.inf
    for r in final[np.argsort(-t_lo[final], kind="stable")]:       # the nearest per block last
        b = t_owner[r]
        found.margin[b], found.margin_hi[b], found.direction[b] = t_lo[r], t_hi[r], t_dir[r]
        found.how[b] = ("bisection along the boundary's normal (refined)" if t_ref[r]
                        else "bisection along a first-order worst direction")


# --------------------------------------------------------------------------------------------
# step 3 and the results


def _sampling_check(nom: _Nominal, z: np.ndarray, found: _Found) -> np.ndarray:
    """Step 3: the stable fraction (B, len(SAMPLE_SCALES)) of the sampled directions ``z`` at each
    scale (NaN: not run); an unstable sample at or below the margin lowers it in ``found``."""
    B = len(nom.N)
    margin = found.margin
    fractions = np.full((B, len(SAMPLE_SCALES)), np.nan)
    n_s = len(z)
    scales = np.asarray(SAMPLE_SCALES)
    check = np.flatnonzero(nom.stable & np.isfinite(margin) & (margin > 0)) if n_s else np.array([], int)
    if check.size:
        rays = Rays(np.repeat(nom.N[check], n_s, axis=0), np.tile(z, (len(check), 1)))
        todo = np.arange(len(check))
        for sweep_pass in range(3):
            sel = (todo[:, None] * n_s + np.arange(n_s)).ravel()
            st = rays.stable(np.repeat(margin[check[todo]], n_s)[:, None] * scales, sel).reshape(len(todo), n_s, -1)
            fractions[check[todo]] = st.mean(axis=1)
            nearer = ~st[:, :, scales <= 1.0].all(axis=2)                    # (todo, n_s)
            again = []
            for j in np.flatnonzero(nearer.any(axis=1)) if sweep_pass < 2 else ():
                b, idx = check[todo[j]], todo[j] * n_s + np.flatnonzero(nearer[j])
                e_lo, e_hi = rays.boundary(idx, guess=np.full(len(idx), margin[b]))
                if e_lo.min() < margin[b]:
                    i = int(np.argmin(e_lo))
                    margin[b], found.margin_hi[b], found.direction[b] = e_lo[i], e_hi[i], z[idx[i] % n_s]
                    found.how[b] = "lowered by the sampling check (bisection along a sampled direction)"
                    again.append(todo[j])
            todo = np.asarray(again, int)
            if not todo.size:
                break
    return fractions


def _reasons(nom: _Nominal, found: _Found) -> list[str]:
    """In words, for each stable block with a finite margin: what fails just beyond it ("" for the others)."""
    B = len(nom.N)
    margin = found.margin
    reason = [""] * B
    fin = np.flatnonzero(nom.stable & np.isfinite(margin))
    if fin.size:
        beyond = rotated_axes(nom.N[fin], found.margin_hi[fin, None] * found.direction[fin])      # unstable there
        Mx = beyond[:, :, 0, :]
        ok_x = np.abs(np.linalg.det(Mx)) > SINGULAR_M_TOL
        lam_x = np.full((len(fin), 3), complex(math.nan, math.nan))
        if np.any(ok_x):
            lam_x[ok_x] = np.linalg.eigvals(-np.linalg.solve(Mx[ok_x], beyond[ok_x, :, 1, :]))
        flip = np.sign(np.linalg.det(beyond[:, :, 0, :])) != np.sign(np.linalg.det(nom.M[fin]))
        for j, b in enumerate(fin):
            lx = lam_x[j][np.nanargmax(lam_x[j].real)] if np.any(np.isfinite(lam_x[j])) else complex(math.nan)
            if flip[j] or not np.isfinite(lx):
                kind = "the output axes become coplanar (M singular, an eigenvalue through infinity)"
            elif abs(lx.imag) <= 1e-9 * max(1.0, abs(lx)):
                kind = "a real eigenvalue crosses 0"
            else:
                kind = f"a complex pair of eigenvalues crosses the imaginary axis at +-{abs(lx.imag):.3g}j"
            reason[b] = f"a mounting error of {format_angle(math.degrees(margin[b]))} makes F unstable: {kind}"
    return reason


def _results(nom: _Nominal, found: _Found, fractions: np.ndarray, reason: list[str], tol: float, n_s: int
             ) -> list[MountingMargin]:
    """The :class:`MountingMargin` of each block, with the reasons and methods of the blocks without a margin."""
    s_out, s_in, stable, usable, kappa = nom.s_out, nom.s_in, nom.stable, nom.usable, nom.kappa
    lam, crit, margin, how = nom.lam, nom.crit, found.margin, found.how
    results = []
    for b in range(len(nom.N)):
        if nom.sing[b]:
            reason[b] = (f"the output-axis matrix M is singular (sigma_min(M) = {s_out[b]:.3g}): the onboard "
                         "algorithm cannot solve for the rate, F is undefined")
            how[b] = "no margin: M singular"
        elif not stable[b]:
            why = (f"N_in is singular (sigma_min(N_in) = {s_in[b]:.3g}): F has an eigenvalue at 0"
                   if s_in[b] < SINGULAR_M_TOL else f"max Re lambda = {np.nanmax(nom.re[b]):+.3g}")
            reason[b] = f"the nominal block is not stable ({why})"
            how[b] = "no margin: nominal F not Hurwitz"
        elif math.isinf(margin[b]):
            reason[b] = "no mounting error up to 180 deg along the directions tried makes F unstable"
        method = how[b]
        if stable[b] and not usable[b].any():
            method += "; no eigenvalue gradient (defective F): bisection along the 18 coordinate directions"
        elif stable[b] and np.any(kappa[b][usable[b]] > NEAR_DEFECTIVE_KAPPA):
            method += (f"; first order unreliable: nearly defective eigenvalue (condition "
                       f"{np.max(kappa[b][usable[b]]):.2g})")
        m_deg = math.degrees(margin[b])
        fr = tuple(float(x) for x in fractions[b])
        results.append(MountingMargin(
            margin_deg=m_deg, first_order_deg=math.degrees(nom.first_order[b]),
            bisection_deg=math.degrees(found.bisection[b]),
            tolerance_deg=tol, verdict=MOUNTABLE if stable[b] and m_deg >= tol else NOT_MOUNTABLE,
            reason=reason[b], method=method, stable=bool(stable[b]),
            ill_conditioned=bool(min(s_out[b], s_in[b]) < ILL_CONDITIONED_SIGMA),
            sigma_min_output=float(s_out[b]), sigma_min_input=float(s_in[b]),
            eigenvalues=tuple(complex(x) for x in lam[b]), critical_eigenvalue=complex(lam[b, crit[b]]),
            eigenvalue_condition=float(kappa[b, crit[b]]), gradient=tuple(float(x) for x in nom.grad[b, crit[b]]),
            worst_direction=tuple(float(x) for x in found.direction[b]),
            n_samples=n_s if np.isfinite(fractions[b]).all() else 0, sample_scales=SAMPLE_SCALES,
            stable_fractions=fr, stable_fraction_at_margin=fr[SAMPLE_SCALES.index(1.0)]))
    return results
