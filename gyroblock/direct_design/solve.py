"""Solving the design NLP from starts, verifying every optimum independently, and its equals.

Every solver result is checked again in numpy before it counts (:func:`verify`): M non-singular,
F Hurwitz, conditioning bounds met, J recomputed in numpy (:func:`cost_P`). A
verified optimum is a :class:`Candidate`; :func:`equal_optima` adds every orientation of gyro 3
with the same J that :mod:`gyroblock.symmetry` derives from it (the other realizations of its F
and, where the output/input swap keeps J, the swap's twin), each verified the same way.

Solvers: grid (cold) starts and constrained problems go to IPOPT (:func:`solve_ipopt`); warm
starts of the unconstrained gyro-3 problem to ``sqpmethod`` (:func:`solve_warm`), accepted when
verified and stationary by the Newton decrement, and otherwise solved again by IPOPT from the
same start. Statuses use IPOPT's words: "Solve_Succeeded" (converged), "Solved_To_Acceptable_Level"
(converged to the looser acceptable tolerance); for sqpmethod these mean a relative Newton
decrement below :data:`DECREMENT_TOL` and :data:`ACCEPTABLE_DECREMENT_TOL`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..errors import ConvergenceError
from ..matrix_equations import solve_care
from ..model import SINGULAR_M_TOL, controllability_rank, reduced_system
from ..orientation import dcm_rad, euler_from_dcm
from ..solver_options import solve, succeeded
from ..symmetry import canonical_gyro, realizations, spin_turn_angles, swap_applies, swap_matrix, swap_twin
from .nlp import derivatives, solver, sqp_solver
from .problem import DesignProblem

__all__ = [
    "ACCEPTABLE_DECREMENT_TOL", "DECREMENT_TOL", "SAME_ORIENTATION_TOL", "SOLVED_ORIGINS", "STALL_DECREMENT_MAX", "STALL_RTOL",
    "Candidate", "equal_optima", "lqr_bound",
    "cost_P", "frame", "lqr_optimum", "lqr_realizations", "merge", "numpy_F", "quick_J", "solve_ipopt", "solve_starts", "solve_warm", "swap_for", "verify",
]

#: relative Newton decrement ``grad^T hess^{-1} grad / 2`` (of J / J_scale) below which a warm
#: sqpmethod result is a converged minimum: J is then within 1e-12 of the local minimum (IPOPT's
#: tol 1e-10 on the gradient gives the same at well-conditioned points)
DECREMENT_TOL = 1e-12
#: the acceptable level: where J itself is computed only to ~1e-8 relative (near-singular
#: blocks, J up to 1e8, the Lyapunov operator's condition number up to 1e14) the decrement
#: cannot fall much further; J is then within 1e-6 of the local minimum
ACCEPTABLE_DECREMENT_TOL = 1e-6
#: a second sqpmethod round that lowers J by less than this (relative) has stalled at the
#: precision of J itself: the near-singular optima, where the decrement stays above
#: ACCEPTABLE_DECREMENT_TOL only through rounding, are accepted at the acceptable level
STALL_RTOL = 1e-9
#: the largest relative Newton decrement accepted as a stall: J within 1e-5 of the local minimum
#: by the Newton model (a looser bound accepted, near 176 deg, points 4.5e-4 above the minimum)
STALL_DECREMENT_MAX = 1e-5
#: origins of candidates that are optima in their own right (continued by warm solves, completed by
#: their equal-J orientations): solver results, and the closed-form realizations of the LQR gain
SOLVED_ORIGINS = ("ipopt", "sqpmethod", "lqr")
#: max abs difference of the canonical N^3 entries below which two optima are one orientation:
#: optima converge to ~1e-8 where J is well conditioned; near-singular optima (J ~ 1e5 .. 1e9,
#: the Lyapunov operator's condition number up to 1e16) are located, and their other
#: realizations computed, only to ~1e-4, while distinct orientations of equal J are 0.3 or more apart
SAME_ORIENTATION_TOL = 1e-3


@dataclass(frozen=True, eq=False)
class Candidate:
    """A verified orientation of the block: a local optimum, or an orientation of equal J.

    Attributes
    ----------
    angles : (9,) ndarray
        Degrees; gyro 3 (entries 6-8) canonical (:func:`gyroblock.symmetry.canonical_gyro`).
    J : float
    P, F : (3, 3) ndarray
    eigenvalues : (3,) complex ndarray
    sigma_min_output, sigma_min_input : float
    status : str
        The solver's convergence status (or how the orientation was derived).
    origin : str
        "ipopt", "sqpmethod", "lqr" (a realization of the LQR gain of (7): the global optimum by
        the bound), "realization" (same F as another optimum), "swap" (the swap's twin of
        another optimum).
    iterations : int
    lineage : int
        Which branch of the continuation the candidate belongs to (-1 until assigned).
    previous : (9,) ndarray or None
        The angles of its branch at the previous point (for the secant predictor).
    family : int
        Candidates derived by symmetry from one optimum share its family (their J are equal
        exactly, computed J to rounding); -1 when not assigned.
    """

    angles: np.ndarray
    J: float
    P: np.ndarray
    F: np.ndarray
    eigenvalues: np.ndarray
    sigma_min_output: float
    sigma_min_input: float
    status: str
    origin: str
    iterations: int = 0
    lineage: int = -1
    previous: np.ndarray | None = field(default=None, repr=False)
    N3: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    family: int = -1

    def __post_init__(self) -> None:
        if self.N3 is None:
            object.__setattr__(self, "N3", frame(self.angles[6:]))

    def same_orientation(self, other: Candidate) -> bool:
        """Equal gyros within :data:`SAME_ORIENTATION_TOL` (canonical frames compared entrywise)."""
        return bool(np.abs(self.N3 - other.N3).max() < SAME_ORIENTATION_TOL
                    and np.abs(self.angles[:6] - other.angles[:6]).max() < 1e-9)

    def with_(self, **changes: Any) -> Candidate:
        return replace(self, **changes)


def frame(theta_deg: np.ndarray) -> np.ndarray:
    """N(t1, t2, t3) of one gyro, degrees: :func:`gyroblock.orientation.dcm_rad` for three scalars.

    The same 3-2-1 matrix written out for a single gyro (the general function broadcasts and
    stacks arrays, ten times the cost on this hot path; tests/test_direct_design_solve.py checks
    the two agree to rounding).
    """
    t1, t2, t3 = (math.radians(float(v)) for v in theta_deg)
    c1, s1, c2, s2, c3, s3 = math.cos(t1), math.sin(t1), math.cos(t2), math.sin(t2), math.cos(t3), math.sin(t3)
    return np.array([[c2 * c3, c2 * s3, -s2],
                     [s1 * s2 * c3 - c1 * s3, s1 * s2 * s3 + c1 * c3, s1 * c2],
                     [c1 * s2 * c3 + s1 * s3, c1 * s2 * s3 - s1 * c3, c1 * c2]])


def numpy_F(angles_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F, M, N_in) of nine angles in degrees, in numpy: ``F = -M^{-1} N_in`` (NaN F if M singular)."""
    r = np.radians(np.asarray(angles_deg, float).reshape(3, 3))
    N = dcm_rad(r[:, 0], r[:, 1], r[:, 2])
    M, Nin = N[:, 0, :], N[:, 1, :]
    try:
        F = -np.linalg.solve(M, Nin)
    except np.linalg.LinAlgError:
        F = np.full((3, 3), np.nan)
    return F, M, Nin


def cost_P(F: np.ndarray, weights: Any) -> np.ndarray:
    """P with ``F^T P + P F + I + F^T diag(a) F = 0``: the 9x9 Kronecker system solved by LU.

    The same P as :func:`gyroblock.model.cost_matrix` (Bartels-Stewart) to rounding: relative
    differences of trace P below 1e-14 for well-conditioned blocks and about 1e-8 for the
    near-singular ones, where the operator's condition number reaches 1e14 and LU leaves the
    smaller residual (measured).
    """
    a = np.asarray(weights, float)
    Ft = F.T
    Q = _I3 + Ft @ (a[:, None] * F)
    L = (np.einsum("ij,kl->ikjl", _I3, Ft) + np.einsum("ij,kl->ikjl", Ft, _I3)).reshape(9, 9)
    P = np.linalg.solve(L, -Q.reshape(9)).reshape(3, 3)
    return 0.5 * (P + P.T)


_I3 = np.eye(3)


def verify(problem: DesignProblem, x_deg: np.ndarray, N3: np.ndarray | None = None
           ) -> tuple[bool, str, dict[str, Any]]:
    """Check a solver's result independently: M non-singular, F Hurwitz, bounds met; J in numpy.

    Parameters
    ----------
    problem : DesignProblem
    x_deg : (9,) ndarray
        The nine angles, degrees.
    N3 : (3, 3) ndarray, optional
        Gyro 3's frame of ``x_deg`` when already known (free="theta3").

    Returns
    -------
    ok : bool
    why : str
        The failed check ("" when ok).
    info : dict
        sigma_min_output, sigma_min_input, and (as far as computed) F, eigenvalues, P, J.
    """
    if problem.free == "theta3":
        M12, N12 = problem.base_rows
        if N3 is None:
            N3 = frame(np.asarray(x_deg, float)[6:])
        M = np.vstack([M12, N3[0]])
        Nin = np.vstack([N12, N3[1]])
        try:
            F = -np.linalg.solve(M, Nin)
        except np.linalg.LinAlgError:
            F = np.full((3, 3), np.nan)
    else:
        F, M, Nin = numpy_F(x_deg)
    info: dict[str, Any] = {
        "sigma_min_output": float(np.linalg.svd(M, compute_uv=False)[-1]),
        "sigma_min_input": float(np.linalg.svd(Nin, compute_uv=False)[-1]),
        "N3": N3,
    }
    if info["sigma_min_output"] < SINGULAR_M_TOL or not np.all(np.isfinite(F)):
        return False, "singular output-axis matrix", info
    ev = np.linalg.eigvals(F)
    info.update(F=F, eigenvalues=ev)
    if not np.all(ev.real < 0):
        return False, "unstable (F not Hurwitz)", info
    P = cost_P(F, problem.weights)
    info.update(P=P, J=float(np.sum(problem.objective * P)))
    if not np.isfinite(info["J"]) or info["J"] <= 0:
        return False, "cost not finite", info
    tol = 1e-6
    if problem.min_sv_output > 0 and info["sigma_min_output"] < problem.min_sv_output - tol:
        return False, f"conditioning bound violated (sigma_min(M) = {info['sigma_min_output']:.4g})", info
    if problem.min_sv_input > 0 and info["sigma_min_input"] < problem.min_sv_input - tol:
        return False, f"conditioning bound violated (sigma_min(N_in) = {info['sigma_min_input']:.4g})", info
    return True, "", info


def quick_J(problem: DesignProblem, x_deg: np.ndarray) -> float:
    """J of a start (inf where it is not stable): the objective scale of a warm solve."""
    ok, _, info = verify(problem, x_deg)
    return info["J"] if ok else float("inf")


def _canonical3(th: np.ndarray) -> np.ndarray:
    """Canonical angles of one gyro; angles already canonical (0 < theta_2 < 90) or their spin
    twins (-90 < theta_2 < 0) are mapped without a matrix round trip."""
    t2 = float(th[1])
    if 1e-6 < abs(t2) < 90.0 - 1e-6:
        out = th.copy() if t2 > 0 else spin_turn_angles(th)
        out[0] %= 360.0
        out[2] %= 360.0
        return out
    return canonical_gyro(th)


def _canonical_angles(problem: DesignProblem, x: np.ndarray) -> np.ndarray:
    out = np.asarray(x, float).copy()
    out[6:] = _canonical3(out[6:])
    if problem.free == "gyro2+gyro3":
        out[3:6] = _canonical3(out[3:6])
    elif problem.free == "theta21+theta3":
        out[3] = out[3] % 360.0
    return out


def _candidate(problem: DesignProblem, x: np.ndarray, status: str, origin: str, iterations: int,
               info: dict[str, Any] | None = None, N3: np.ndarray | None = None) -> Candidate | None:
    """A Candidate of the canonical form of x (verified unless ``info`` is given for it)."""
    if N3 is None:
        x0 = np.asarray(x, float)
        x = _canonical_angles(problem, x0)
        if info is not None:
            # the spin turn leaves F, P, J and the singular values unchanged (gyroblock.symmetry):
            # only gyro 3's frame of the verified result changes
            info = dict(info, N3=frame(x[6:]))
    if info is None:
        ok, _, info = verify(problem, x, N3)
        if not ok:
            return None
    return Candidate(angles=x, J=info["J"], P=info["P"], F=info["F"], eigenvalues=info["eigenvalues"],
                     sigma_min_output=info["sigma_min_output"], sigma_min_input=info["sigma_min_input"],
                     status=status, origin=origin, iterations=iterations, N3=info.get("N3"))


def _start(problem: DesignProblem, x0_deg: np.ndarray) -> np.ndarray:
    idx = list(problem.free_index)
    start = problem.given()
    start[idx] = np.asarray(x0_deg, float)[idx]
    return start


def solve_ipopt(problem: DesignProblem, x0_deg: np.ndarray, J_scale: float = 1.0, fallback: bool = False
                ) -> tuple[Candidate | None, str, int]:
    """One IPOPT solve from the 9 angles ``x0_deg`` (the fixed ones taken from ``problem``).

    ``fallback`` uses the short iteration limit of
    :data:`~gyroblock.direct_design.nlp.FALLBACK_OPTIONS`.

    Returns
    -------
    candidate : Candidate or None
        The verified optimum (None when IPOPT failed or the result was rejected).
    status : str
        IPOPT's return status (with "; rejected: <why>" when the check failed), or CasADi's error.
    iterations : int
    """
    idx = list(problem.free_index)
    start = _start(problem, x0_deg)
    S = solver(problem.free, problem.conditioning, fallback)
    lbg = np.zeros(6) if problem.conditioning else np.zeros(0)
    if problem.conditioning:
        lbg[:3] = 0.0 if problem.min_sv_output > 0 else -np.inf
        lbg[3:] = 0.0 if problem.min_sv_input > 0 else -np.inf
    try:
        sol, status, iterations = solve(S, x0=np.radians(start[idx]), p=problem.nlp_parameters(start, J_scale),
                                        lbg=lbg, ubg=np.inf)
    except RuntimeError as exc:  # CasADi raises on evaluation errors it cannot recover from
        return None, f"casadi error: {str(exc).splitlines()[0][:120]}", 0
    out = start.copy()
    out[idx] = np.degrees(sol["x"].ravel())
    if not succeeded(status):
        # IPOPT's tolerance on the gradient is out of reach where the optimum is badly scaled
        # (large weight ratios: a high-gain optimum, n^3_13 -> 0): its end point counts when it
        # is verified and stationary by the scale-invariant Newton decrement, as a warm solve's
        word = _stationary(problem, sol["x"].ravel(), start, J_scale)
        if word is None:
            return None, status, iterations
        ok, why, info = verify(problem, out)
        if not ok:
            return None, f"{status}; rejected: {why}", iterations
        return _candidate(problem, out, word, "ipopt", iterations, info), word, iterations
    ok, why, info = verify(problem, out)
    if not ok:
        return None, f"{status}; rejected: {why}", iterations
    return _candidate(problem, out, status, "ipopt", iterations, info), status, iterations


def _stationary(problem: DesignProblem, x: np.ndarray, start: np.ndarray, J_scale: float) -> str | None:
    """The status word of an unconstrained end point ``x`` (radians) by its relative Newton decrement
    ("Solve_Succeeded" below :data:`DECREMENT_TOL`, "Solved_To_Acceptable_Level" below
    :data:`ACCEPTABLE_DECREMENT_TOL`), None otherwise or for a constrained problem."""
    if problem.conditioning or not np.all(np.isfinite(x)):
        return None
    dec = _decrement(problem, x, problem.nlp_parameters(start, J_scale))
    if dec <= DECREMENT_TOL:
        return "Solve_Succeeded"
    return "Solved_To_Acceptable_Level" if dec <= ACCEPTABLE_DECREMENT_TOL else None


def _decrement(problem: DesignProblem, x: np.ndarray, p: np.ndarray) -> float:
    """Relative Newton decrement ``g^T H^{-1} g / 2`` of J/J_scale at x (inf if H is not > 0)."""
    f, g, H = (np.asarray(v, float) for v in derivatives(problem.free)(x, p))
    g = g.ravel()
    w, V = np.linalg.eigh(0.5 * (H + H.T))
    if not np.all(np.isfinite(w)) or w.min() <= 0:
        return float("inf")
    return float(0.5 * np.sum((V.T @ g) ** 2 / w) / max(abs(float(f.ravel()[0])), 1e-300))


def solve_warm(problem: DesignProblem, x0_deg: np.ndarray, J_scale: float | None = None, fallback: bool = True,
               cold: bool = False) -> tuple[Candidate | None, str, int]:
    """A warm start of the unconstrained gyro-3 problem: sqpmethod, IPOPT where it fails.

    The objective is scaled by ``J_scale`` (default: J of the start; a neighbour's J serves as
    well). The sqpmethod result counts when verified and its relative Newton decrement is below
    :data:`ACCEPTABLE_DECREMENT_TOL` (status "Solve_Succeeded" below :data:`DECREMENT_TOL`,
    "Solved_To_Acceptable_Level" otherwise); else IPOPT solves from the start (unless
    ``fallback`` is False): with the short iteration limit of a warm start's fallback, or, for a
    ``cold`` start (a grid point, far from any optimum), with the full one.
    """
    start = _start(problem, x0_deg)
    J0 = quick_J(problem, start) if J_scale is None else float(J_scale)
    if not np.isfinite(J0):
        return None, "start not stable", 0
    if problem.conditioning or problem.free != "theta3":
        return solve_ipopt(problem, start, J0 if cold else max(1.0, J0))
    idx = list(problem.free_index)
    x0 = np.radians(start[idx])
    iterations = 0
    J_prev = float("inf")
    for _ in range(2):  # a second round from the first one's end point when it stopped short
        p = problem.nlp_parameters(start, J0)
        try:
            sol, status, it = solve(sqp_solver(problem.free), x0=x0, p=p)
        except RuntimeError:  # CasADi raises on evaluation errors it cannot recover from: IPOPT tries
            break
        iterations += it
        x = sol["x"].ravel()
        out = start.copy()
        out[idx] = np.degrees(x)
        ok, _, info = verify(problem, out)
        if not ok:
            break
        dec = 0.0 if status == "Solve_Succeeded" else _decrement(problem, x, p)
        if not np.isfinite(dec):
            break
        # stalled: a second round of iterations that lowered J by less than STALL_RTOL, where the
        # Newton model still predicted a (small) decrease: the model is rounding, not the function
        stalled = it > 0 and dec <= STALL_DECREMENT_MAX and info["J"] >= J_prev * (1.0 - STALL_RTOL)
        if dec <= ACCEPTABLE_DECREMENT_TOL or stalled:
            word = "Solve_Succeeded" if dec <= DECREMENT_TOL else "Solved_To_Acceptable_Level"
            return _candidate(problem, out, word, "sqpmethod", iterations, info), word, iterations
        x0, J0, J_prev = x, info["J"], info["J"]
    if not fallback:
        return None, "sqpmethod found no verified minimum", iterations
    if not np.isfinite(quick_J(problem, start)):
        return None, "start not stable", iterations
    cand, status, it2 = solve_ipopt(problem, start, J0, fallback=not cold)
    return cand, status, iterations + it2


def merge(cands: list[Candidate], new: Candidate | None) -> bool:
    """Add ``new`` to ``cands`` unless the same orientation is there (then keep the lower J); True if added."""
    if new is None:
        return False
    for k, c in enumerate(cands):
        if c.same_orientation(new):
            if new.J < c.J and new.origin in SOLVED_ORIGINS and c.origin in SOLVED_ORIGINS:
                cands[k] = new.with_(lineage=c.lineage, previous=c.previous)
            return False
    cands.append(new)
    return True


def swap_for(problem: DesignProblem) -> np.ndarray | None:
    """The swap matrix S of the problem's gyros 1 and 2 when the swap keeps J, else None."""
    if problem.free != "theta3":
        return None
    r = np.radians(np.concatenate([problem.theta1, problem.theta2]).reshape(2, 3))
    N = dcm_rad(r[:, 0], r[:, 1], r[:, 2])
    S = swap_matrix(N[0], N[1])
    return S if swap_applies(problem.weights, problem.objective, S) else None


def equal_optima(problem: DesignProblem, optimum: Candidate, swap: np.ndarray | None) -> list[Candidate]:
    """The orientations of gyro 3 with the J of ``optimum`` that the symmetries give, verified.

    The other realizations of its F (:func:`gyroblock.symmetry.realizations`) and, with
    ``swap`` (:func:`swap_for`), the swap's twin and the realizations of the twin's F. ``optimum``
    itself is not included. Each is verified like a solver result (a realization can make M
    singular or break a conditioning bound).
    """
    if problem.free != "theta3":
        return []
    M12 = problem.base_rows[0]
    # the optimum itself, and the other realizations of its F (gyros 1 and 2 among them: M singular)
    same_F = [optimum.N3] + [N for N in realizations(optimum.F)
                             if np.abs(N - optimum.N3).max() >= SAME_ORIENTATION_TOL]
    frames = [(N, "realization") for N in same_F]
    if swap is not None:  # the swap maps the realizations of F onto those of the twin's F
        frames += [(swap_twin(N, swap), "swap") for N in same_F]
    fam = optimum.family
    out: list[Candidate] = [optimum]
    for N, origin in frames:
        if abs(np.linalg.det(np.vstack([M12, N[0]]))) < SINGULAR_M_TOL:
            continue  # an output axis of gyro 1 or 2 (M singular)
        if any(np.abs(c.N3 - N).max() < SAME_ORIENTATION_TOL for c in out):
            continue
        x = np.concatenate([optimum.angles[:6], euler_from_dcm(N, tol=1e-8)])
        N_x = frame(x[6:])  # the frame of the reported angles
        c = _candidate(problem, x, optimum.status, origin, 0, N3=N_x)
        merge(out, None if c is None else c.with_(family=fam))
    return out[1:]


def solve_starts(problem: DesignProblem, starts: list[np.ndarray]) -> tuple[list[Candidate], list[str], int]:
    """IPOPT from every start; the verified optima (distinct orientations), best first; statuses; iterations."""
    optima: list[Candidate] = []
    statuses: list[str] = []
    iters_total = 0
    for x0 in starts:
        cand, status, iters = solve_ipopt(problem, x0)
        iters_total += iters
        statuses.append(status)
        merge(optima, cand)
    optima.sort(key=lambda o: o.J)
    return optima, statuses, iters_total


def lqr_bound(problem: DesignProblem) -> float:
    """trace(W A) of the stabilizing Riccati solution of the reduced problem (7) (NaN if undefined).

    No orientation of gyro 3 does better: with n^3_13 != 0 the third line of (7) is some linear
    feedback U = k.y, so J(theta^3) >= the LQR optimum for every initial condition. NaN where
    rank W < 3 or the Riccati equation has no finite stabilizing solution.
    """
    rs = reduced_system(problem.base_orientation(), problem.weights)
    if controllability_rank(rs) < 3 or rs.R <= 0:
        return float("nan")
    try:
        A = solve_care(rs.C, rs.b, rs.Q, rs.R, rs.N)
    except ConvergenceError:  # no finite stabilizing solution (theta21 within ~1e-6 deg of 180)
        return float("nan")
    return float(np.sum(problem.objective * A))



def lqr_optimum(problem: DesignProblem) -> tuple[np.ndarray | None, float]:
    """(F*, J_lqr): the optimal loop of the reduced problem (7) and its cost, (None, NaN) where undefined.

    The stabilizing Riccati solution A gives ``F* = C - b K``, ``K = (b^T A + N^T) / R``, and
    ``J_lqr = trace(W A)`` (:func:`lqr_bound`).
    """
    rs = reduced_system(problem.base_orientation(), problem.weights)
    if controllability_rank(rs) < 3 or rs.R <= 0:
        return None, float("nan")
    try:
        A = solve_care(rs.C, rs.b, rs.Q, rs.R, rs.N)
    except ConvergenceError:
        return None, float("nan")
    return rs.C - np.outer(rs.b, (rs.b @ A + rs.N) / rs.R), float(np.sum(problem.objective * A))


def lqr_realizations(problem: DesignProblem, F_lqr: np.ndarray) -> list[Candidate]:
    """The orientations of gyro 3 that realize the LQR loop ``F_lqr`` (:func:`lqr_optimum`), verified.

    Every frame with ``n_1 F* + n_2 = 0`` (:func:`gyroblock.symmetry.realizations`, the closed
    form (10)-(12) of any placement) that keeps M non-singular. Each has J = J_lqr, the lower
    bound of every orientation (:func:`lqr_bound`): where one exists it is the global optimum,
    however badly scaled the NLP around it (large weight ratios). Origin "lqr"; empty where the
    gain is not realizable by an orthonormal N^3.
    """
    M12 = problem.base_rows[0]
    out: list[Candidate] = []
    for N in realizations(F_lqr):
        if abs(np.linalg.det(np.vstack([M12, N[0]]))) < SINGULAR_M_TOL:
            continue
        x = np.concatenate([problem.theta1, problem.theta2, euler_from_dcm(N, tol=1e-8)])
        merge(out, _candidate(problem, x, "Solve_Succeeded", "lqr", 0))
    return out
