"""Start points of the design NLP: a deterministic grid screened in batch, and phase 1.

Solvers from random starts often stop infeasible or outside the stable set, so every cold solve
starts from a *stable* orientation: the best points of a grid over gyro 3's Euler angles
(:func:`stable_start_grid`), screened for stability and ranked by J in one batch
(:func:`batch_cost`, numpy: about 2 ms for the 15 deg grid). The grid is screened once per
orientation: a point and its spin-turned twin (:func:`gyroblock.symmetry.canonical_gyro`) give
the same F, so only the canonical representatives are evaluated. Where no grid point is stable,
phase 1 (:func:`gyroblock.direct_design.nlp.phase1_solver`) minimizes the spectral abscissa from
the least unstable ones, and exhaustive mode scans a fine grid.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache
from typing import Any

import numpy as np

from ..orientation import dcm_rad
from ..params import as_weights
from ..solver_options import solve
from ..symmetry import canonical_gyro, spin_turn_angles
from .nlp import phase1_solver
from .problem import DesignProblem
from .solve import numpy_F

__all__ = ["batch_F", "batch_cost", "best_stable", "canonical_start_grid", "cost_of_F", "grid_candidates", "grid_frames",
           "grid_starts", "gyro3_F", "phase1_starts", "stable_start_grid"]


def batch_F(angles_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """F = -M^{-1} N_in of many blocks at once: (F (n, 3, 3), ok (n,)); ok False (F = 0) where M is singular."""
    r = np.radians(np.asarray(angles_deg, float)).reshape(-1, 3, 3)
    N = dcm_rad(r[..., 0], r[..., 1], r[..., 2])  # (n, 3 gyros, 3, 3)
    M, Nin = N[:, :, 0, :], N[:, :, 1, :]
    det = np.linalg.det(M)
    ok = np.abs(det) > 1e-12
    F = np.zeros_like(M)
    if np.any(ok):
        F[ok] = -np.linalg.solve(M[ok], Nin[ok])
    ok &= np.all(np.isfinite(F), axis=(1, 2))
    return F, ok


def batch_cost(angles_deg: np.ndarray, weights: Any = (1.0, 1.0, 1.0), objective_matrix: np.ndarray | None = None,
               max_real: bool = True, preselect: int | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """J = trace(W P) of many orientations at once.

    Stability by the Routh-Hurwitz conditions on det(sI - F) = s^3 + c2 s^2 + c1 s + c0
    (c2 > 0, c0 > 0, c2 c1 > c0); P of the stable ones by one batched 9x9 solve of
    ``(F^T kron I + I kron F^T) vec(P) = -vec(I + F^T diag(a) F)``.

    Parameters
    ----------
    angles_deg : (n, 9) ndarray
        The nine Euler angles (gyros 1, 2, 3) of n blocks, degrees.
    weights : sequence of 3 float
    objective_matrix : (3, 3) ndarray, optional
        W (default I).
    max_real : bool
        Also return the spectral abscissa (costs an eigenvalue computation per point).
    preselect : int, optional
        With ``max_real``, compute eigenvalues only for the ``preselect`` points closest to
        stability by the normalized Routh-Hurwitz margin (the others get inf): enough to rank
        the least unstable points.

    Returns
    -------
    J : (n,) ndarray
        Cost, ``inf`` where F is not Hurwitz or M is singular.
    max_real : (n,) ndarray or None
        Largest real part of the eigenvalues of F (tau units); inf where M is singular.
    """
    F, ok = batch_F(angles_deg)
    return cost_of_F(F, ok, weights, objective_matrix, max_real, preselect)


def cost_of_F(F: np.ndarray, ok: np.ndarray, weights: Any = (1.0, 1.0, 1.0), objective_matrix: np.ndarray | None = None,
              max_real: bool = True, preselect: int | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """:func:`batch_cost` of given closed loops F (n, 3, 3), ``ok`` False where M is singular."""
    a = as_weights(weights).diag
    Wj = np.eye(3) if objective_matrix is None else objective_matrix
    n = F.shape[0]
    c2 = -np.trace(F, axis1=1, axis2=2)
    c1 = (F[:, 0, 0] * F[:, 1, 1] - F[:, 0, 1] * F[:, 1, 0] + F[:, 0, 0] * F[:, 2, 2] - F[:, 0, 2] * F[:, 2, 0]
          + F[:, 1, 1] * F[:, 2, 2] - F[:, 1, 2] * F[:, 2, 1])
    c0 = -_det3(F)
    margin = 1e-12 * (1.0 + np.abs(c2 * c1))
    stable = ok & (c2 > 0) & (c0 > 0) & (c2 * c1 - c0 > margin)
    J = np.full(n, np.inf)
    if np.any(stable):
        Ft = np.transpose(F[stable], (0, 2, 1))
        m = Ft.shape[0]
        Q = np.eye(3) + Ft @ a @ F[stable]
        I3 = np.eye(3)
        L = np.einsum("ij,nkl->nikjl", I3, Ft).reshape(m, 9, 9) + np.einsum("nij,kl->nikjl", Ft, I3).reshape(m, 9, 9)
        J[stable] = np.einsum("ij,nij->n", Wj, _lyapunov_batch(L, -Q.reshape(m, 9, 1)))
    mr = None
    if max_real:
        mr = np.full(n, np.inf)
        pick = ok
        if preselect is not None and ok.sum() > preselect:
            scale = 1.0 + np.abs(c2) + np.abs(c1) + np.abs(c0)
            rh = np.minimum(np.minimum(c2, c0), c2 * c1 - c0) / scale
            rh = np.where(ok, rh, -np.inf)
            pick = np.zeros(n, bool)
            pick[np.argsort(-rh)[:preselect]] = True
        mr[pick] = np.linalg.eigvals(F[pick]).real.max(axis=1)
    return J, mr


def _lyapunov_batch(L: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """P (m, 3, 3) of the batched 9x9 systems ``L vec(P) = rhs``; inf where a system is singular.

    A block whose Routh-Hurwitz test passes at the edge of stability (or of the float range:
    a nearly singular M makes F huge) can leave its Lyapunov operator singular to rounding: that
    block gets J = inf (no start), the others their P.
    """
    try:
        return np.linalg.solve(L, rhs).reshape(-1, 3, 3)
    except np.linalg.LinAlgError:
        P = np.full((L.shape[0], 3, 3), np.inf)
        for k in range(L.shape[0]):
            try:
                P[k] = np.linalg.solve(L[k], rhs[k]).reshape(3, 3)
            except np.linalg.LinAlgError:
                pass
        return P


def _det3(A: np.ndarray) -> np.ndarray:
    """Determinants of a stack of 3x3 matrices by the rule of Sarrus (no LAPACK call per matrix)."""
    return (A[:, 0, 0] * (A[:, 1, 1] * A[:, 2, 2] - A[:, 1, 2] * A[:, 2, 1])
            - A[:, 0, 1] * (A[:, 1, 0] * A[:, 2, 2] - A[:, 1, 2] * A[:, 2, 0])
            + A[:, 0, 2] * (A[:, 1, 0] * A[:, 2, 1] - A[:, 1, 1] * A[:, 2, 0]))


def gyro3_F(problem: DesignProblem, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """F = -M^{-1} N_in with gyros 1 and 2 of ``problem`` and gyro 3 at each of ``frames`` (n, 3, 3).

    M has the rows m1, m2 (gyros 1, 2, fixed) and m3 (gyro 3's output axis), so its inverse has the
    columns (m2 x m3, m3 x m1, m1 x m2) / det M with det M = m3 . (m1 x m2), and
    ``F = -(c1 n1^T + c2 n2^T + c3 n3^T) / det M`` (n_i the input axes): closed form, vectorized.

    Returns
    -------
    F : (n, 3, 3) ndarray
        0 where M is singular.
    ok : (n,) bool ndarray
        False where |det M| <= 1e-12 (the same test as :func:`batch_F`).
    """
    (m1, m2), (n1, n2) = problem.base_rows
    m3, n3 = frames[:, 0, :], frames[:, 1, :]
    c3 = np.cross(m1, m2)
    det = m3 @ c3
    ok = np.abs(det) > 1e-12
    c1 = np.cross(m2, m3)
    c2 = np.cross(m3, m1)
    num = c1[:, :, None] * n1[None, None, :] + c2[:, :, None] * n2[None, None, :] + c3[None, :, None] * n3[:, None, :]
    F = np.zeros_like(num)
    F[ok] = -num[ok] / det[ok, None, None]
    return F, ok


@cache
def stable_start_grid(step_deg: float = 15.0) -> np.ndarray:
    """Deterministic grid over one gyro's Euler angles: (n, 3) degrees, read-only.

    theta_1, theta_3 on [0, 360) at ``step_deg``; theta_2 on (-90, 90) at ``step_deg`` plus
    +-1, +-3 deg. The extra values matter: where the stable set is a thin sliver it lies near
    n_13 = -sin(theta_2) = 0, the high-gain limit of the third row of (7).
    """
    t1 = np.arange(0.0, 360.0, step_deg)
    t2 = np.union1d(np.arange(-90.0 + step_deg / 2, 90.0, step_deg), [-3.0, -1.0, 1.0, 3.0])
    g = np.stack(np.meshgrid(t1, t2, t1, indexing="ij"), axis=-1).reshape(-1, 3)
    g.setflags(write=False)
    return g


@cache
def canonical_start_grid(step_deg: float = 15.0) -> np.ndarray:
    """The orientations of :func:`stable_start_grid`, each once: its canonical angles, read-only.

    Grid points that are each other's spin-turned twin give one row; the order is the grid's
    (first occurrence), so the screening is deterministic.
    """
    g = stable_start_grid(step_deg)
    c = np.where((g[:, 1] < 0)[:, None], spin_turn_angles(g), g)
    c[:, [0, 2]] %= 360.0
    zero = np.flatnonzero(g[:, 1] == 0)  # n_13 = 0: the rule looks at the other components
    if zero.size:
        c[zero] = np.array([canonical_gyro(g[k]) for k in zero])
    _, first = np.unique(np.round(c, 9), axis=0, return_index=True)
    out = c[np.sort(first)]
    out.setflags(write=False)
    return out


@cache
def grid_frames(step_deg: float = 15.0) -> np.ndarray:
    """N of every row of :func:`canonical_start_grid` (n, 3, 3), read-only: gyro 3's frames, built once."""
    g = np.radians(canonical_start_grid(step_deg))
    N = dcm_rad(g[:, 0], g[:, 1], g[:, 2])
    N.setflags(write=False)
    return N


def grid_candidates(problem: DesignProblem, grid: np.ndarray, chunk: int = 40000,
                    frames: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(angles (n, 9), J (n,)) with gyro 3 at every row of ``grid``, gyros 1 and 2 from ``problem``.

    Evaluated in chunks, so that the batched 9x9 Lyapunov systems of a fine grid fit in memory.
    ``frames``: gyro 3's N of every row (:func:`grid_frames`), when known; F is then formed in
    closed form (:func:`gyro3_F`) instead of by a batched solve per block.
    """
    base = np.concatenate([problem.theta1, problem.theta2])
    ang = np.hstack([np.broadcast_to(base, (grid.shape[0], 6)), grid])
    if frames is None:
        frames = dcm_rad(*np.radians(grid).T)
    parts = []
    for k in range(0, ang.shape[0], chunk):
        F, ok = gyro3_F(problem, frames[k : k + chunk])
        parts.append(cost_of_F(F, ok, problem.weights, problem.objective, max_real=False)[0])
    return ang, np.concatenate(parts)


def best_stable(ang: np.ndarray, J: np.ndarray, n: int, distinct: bool = True) -> list[np.ndarray]:
    """The n lowest-J stable rows of ``ang``; with ``distinct``, near-duplicates in J (the equal-J
    orientations of :mod:`gyroblock.symmetry`, which lead to the same optima) are skipped."""
    starts: list[np.ndarray] = []
    Js: list[float] = []
    for k in np.argsort(J, kind="stable"):
        if not np.isfinite(J[k]) or len(starts) >= n:
            break
        if distinct and any(abs(J[k] - j) < 1e-6 * j for j in Js):
            continue
        starts.append(ang[k])
        Js.append(float(J[k]))
    return starts


def grid_starts(problem: DesignProblem, n: int, step_deg: float, phase1_from: Sequence[np.ndarray] = (),
                fine_step_deg: float | None = None, phase1: bool = True) -> tuple[list[np.ndarray], str]:
    """The n best stable points of the start grid (gyro 3 varied); else phase-1 starts (from
    ``phase1_from`` and the least unstable grid points, with ``phase1``); else the fine grid.

    Returns
    -------
    starts : list of (9,) ndarray
        Nine angles each, degrees.
    note : str
        What was searched when the grid had no stable point ("" otherwise).
    """
    grid = canonical_start_grid(step_deg)
    ang, J = grid_candidates(problem, grid, frames=grid_frames(step_deg))
    starts = best_stable(ang, J, n)
    if starts:
        return starts, ""
    note = f"start grid ({step_deg:g} deg, {grid.shape[0]} orientations): no stable point"
    if phase1:
        starts, p1_note = phase1_starts(problem, n, step_deg, phase1_from)
        note += "; " + p1_note
    if not starts and fine_step_deg:
        fine = canonical_start_grid(float(fine_step_deg))
        starts = best_stable(*grid_candidates(problem, fine, frames=grid_frames(float(fine_step_deg))), n, distinct=False)
        note += f"; fine grid ({fine_step_deg:g} deg, {fine.shape[0]} orientations): " + (
            "no stable point" if not starts else f"{len(starts)} stable points")
    return starts, note


def phase1_starts(problem: DesignProblem, n: int, step_deg: float, phase1_from: Sequence[np.ndarray] = ()
                  ) -> tuple[list[np.ndarray], str]:
    """Phase 1: minimize the spectral abscissa from ``phase1_from`` and the least unstable grid points.

    Returns the stable orientations found (at most n) and a note with the lowest abscissa reached.
    """
    ang, _ = grid_candidates(problem, canonical_start_grid(step_deg))
    max_real = batch_cost(ang, problem.weights, problem.objective, preselect=256)[1]
    S = phase1_solver()
    best_s = np.inf
    starts: list[np.ndarray] = []
    cands = [np.asarray(x, float) for x in phase1_from]
    cands += [ang[k] for k in np.argsort(max_real, kind="stable")[: max(2, n // 2)] if np.isfinite(max_real[k])]
    for c in cands:
        F = numpy_F(c)[0]
        if not np.all(np.isfinite(F)):
            continue
        x0 = np.concatenate([np.radians(c[6:]), [np.max(np.linalg.eigvals(F).real) + 0.05]])
        try:
            sol = solve(S, x0=x0, p=np.radians(c))[0]
        except RuntimeError:  # CasADi raises on evaluation errors it cannot recover from: skip the start
            continue
        x = sol["x"].ravel()
        best_s = min(best_s, x[-1])
        if x[-1] < -1e-6:
            starts.append(np.concatenate([c[:6], np.degrees(x[:3])]))
            if len(starts) >= n:
                break
    return starts, ("phase 1 (spectral abscissa minimized from the least unstable grid points): "
                    f"min max Re(lambda) = {best_s:.3g}")
