"""Orientations that are the same design: the symmetries of the linearized block and their use.

The linearized inverse problem is ``y' = F y`` with ``F = -M^{-1} N_in`` (tau units), M the
output axes and N_in the input axes of the three gyros as rows
(:func:`gyroblock.model.axes_F`); the transient cost is ``J = trace(W P)`` with
``F^T P + P F + I + F^T diag(a) F = 0`` (:func:`gyroblock.model.cost_matrix`). Three kinds of
orientations give the same design numbers.

1. **The spin turn of one gyro** (a symmetry of F and of the whole model). Turning gyro i by
   180 deg about its spin axis, ``N^i -> diag(-1, -1, 1) N^i``, negates its output and input
   axes: row i of ``M y' = -N_in y`` is negated on both sides, so F is unchanged. It is also a
   symmetry of the nonlinear model: with ``D^i = K(beta_i) N^i`` the turned gyro has
   ``D'^i = diag(-1, -1, 1) D^i`` at ``beta'_i = -beta_i``, so equation (1) holds with
   ``beta -> -beta``, ``Q -> -Q`` (a linear regulator) and the onboard equations (2) give the
   same x. It is the only map of one gyro's axes that leaves F unchanged for every block: row
   i of ``M F = -N_in`` reads ``n_1 F = -n_2``, and a linear map of (n_1, n_2) keeping it for
   every F is ``(n_1, n_2) -> c (n_1, n_2)`` with ``|c| = 1``. :func:`canonical_gyro` picks one
   representative of each pair; every design result, closed-form branch and table of the package
   reports that one.

2. **Other orientations that realize the same F** (not a symmetry: a multiplicity of the
   equations). Gyro 3 realizes a closed loop F when ``n_1 F = -n_2`` with ``n_1, n_2`` unit and
   orthogonal: ``n_1^T n_1 = 1``, ``n_1^T S n_1 = 0``, ``n_1^T G n_1 = 1`` with
   ``S = (F + F^T)/2``, ``G = F F^T``, an intersection of two conics with up to four +-n_1
   pairs (:func:`realizations`). They share F, hence J, the eigenvalues and every linearized
   step response, but not the conditioning of M (nor the nonlinear terms, which involve n_3).

3. **Two symmetries of J that change F** (each maps stable blocks to stable blocks and optima
   to optima of equal J).

   * The *mirror* ``theta^2_1 -> 360 deg - theta^2_1`` of the paper's placement
     (:func:`mirror_gyro3`). With the reflection ``R = diag(1, 1, -1)`` of the body frame and
     ``T = diag(1, 1, -1)`` on a gyro's own axes (keeping each frame right-handed), every gyro
     maps to ``N -> T N R``: output and input axes are reflected, ``M -> M R``,
     ``N_in -> N_in R``, so ``F -> R F R``, similar to F (same eigenvalues) and
     ``P -> R P R`` because ``R diag(a) R = diag(a)``; ``J -> trace(R W R P) = J`` when
     ``R W R = W`` (W = I, or any diagonal W). Gyro 1 at (0, 0, 0) or (180, 0, 0) is fixed by
     the map (``T N^1 R = N^1``), gyro 2 at (t, 0, 90) goes exactly to (-t, 0, 90), and gyro 3
     at (t1, t2, t3) to (-t1, -t2, t3): the mirror image of the optimum at theta^2_1 is an
     optimum at 360 - theta^2_1 with the same J, eigenvalues and sigma_min(M), sigma_min(N_in).
   * The *output/input swap* (:func:`swap_matrix`, :func:`swap_twin`). For ``a = (1, 1, 1)``,
     ``P(F^{-1}) = P(F)``: multiplying ``F^{-T} P + P F^{-1} + I + F^{-T} F^{-1} = 0`` by
     ``F^T`` on the left and F on the right gives ``P F + F^T P + F^T F + I = 0``, the equation
     of P(F). And ``F^{-1} = -N_in^{-1} M`` is the F of the block with every gyro's output and
     input axes exchanged. If an orthogonal S maps the exchanged gyros 1 and 2 onto gyros 2 and
     1 (``S n^1_2 = n^2_1``, ``S n^1_1 = n^2_2``, ``S n^2_2 = n^1_1``, ``S n^2_1 = n^1_2``; it
     exists iff ``n^1_1 . n^2_1 = n^1_2 . n^2_2``, true for the paper's placement, where S is
     the reflection exchanging e1 and gyro 2's input axis), then gyro 3 turned to
     ``(S n_2, S n_1, S n_2 x S n_1)`` gives ``F' = S F^{-1} S^T`` and
     ``J' = trace(S^T W S P) = J`` when ``S^T W S = W``. F' is Hurwitz with F (eigenvalues
     ``1/lambda``), and the map exchanges ``sigma_min(M)`` and ``sigma_min(N_in)``. The two
     optima of equal J that alternate along a sweep outside the realizable band are such pairs.

The direct design uses 2 and the swap to report every orientation of equal J
(``n_equal_optima``) and to choose one by a stated rule, and the mirror to solve half of a sweep.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .model import cross3
from .orientation import dcm, euler_from_dcm

__all__ = [
    "CANONICAL_ZERO",
    "MIRROR",
    "canonical_dcm",
    "canonical_gyro",
    "is_canonical",
    "mirror_applies",
    "mirror_gyro3",
    "realizations",
    "spin_turn",
    "spin_turn_angles",
    "swap_applies",
    "swap_matrix",
    "swap_twin",
    "unit_conic_intersections",
]

#: |component| below which an axis component counts as zero in :func:`canonical_dcm`
CANONICAL_ZERO = 1e-12
#: the body-frame reflection of the mirror theta^2_1 -> 360 - theta^2_1 (and the gyro-frame flip)
MIRROR = np.diag([1.0, 1.0, -1.0])
_SPIN = np.diag([-1.0, -1.0, 1.0])


def spin_turn(N: np.ndarray) -> np.ndarray:
    """The gyro turned 180 deg about its spin axis: ``diag(-1, -1, 1) N`` (same F)."""
    return _SPIN @ np.asarray(N, float)


def spin_turn_angles(theta_deg: Any) -> np.ndarray:
    """Euler angles of the spin-turned gyro, ``(t1, t2, t3) -> (-t1, -t2, t3 + 180)`` (mod 360), degrees.

    From ``diag(-1, -1, 1) N``: n_13, n_11, n_12 and n_23 change sign, n_33 does not, so by the
    inverse (12) theta_2 and theta_1 change sign and theta_3 moves by 180 deg. Any shape (..., 3).
    """
    th = np.asarray(theta_deg, float)
    out = np.stack([-th[..., 0], -th[..., 1], th[..., 2] + 180.0], axis=-1)
    out[..., 0] %= 360.0
    out[..., 2] %= 360.0
    return out


def _needs_turn(N: np.ndarray) -> bool:
    n = N[0]
    for v, sign in ((n[2], -1.0), (n[1], 1.0), (n[0], 1.0)):
        if abs(v) > CANONICAL_ZERO:
            return bool(sign * v < 0)
    return False  # pragma: no cover - a unit vector has a non-zero component


def canonical_dcm(N: np.ndarray) -> np.ndarray:
    """The canonical one of a gyro's two equivalent frames N and ``diag(-1, -1, 1) N``.

    The representative's output axis n_1 has n_13 < 0 (Euler angle theta_2 > 0); where
    ``|n_13| <= CANONICAL_ZERO``, n_12 > 0; where also n_12 = 0, n_11 > 0. The paper's gyros 1
    (0, 0, 0) and 2 (theta21, 0, 90) are canonical. For gyro 3 of the paper's placement
    n_13 = 0 makes M singular, so along any branch of valid designs the sign of n_13 never
    changes and the canonical form is continuous.
    """
    N = np.asarray(N, float)
    return spin_turn(N) if _needs_turn(N) else N.copy()


def canonical_gyro(theta_deg: Any) -> np.ndarray:
    """Euler angles (degrees) of the canonical frame of a gyro (see :func:`canonical_dcm`).

    Angles wrapped as by :func:`gyroblock.orientation.euler_from_dcm` (theta_1, theta_3 in
    [0, 360), theta_2 in [-90, 90]); NaN angles give NaN.
    """
    th = np.asarray(theta_deg, float)
    if not np.all(np.isfinite(th)):
        return np.full(3, np.nan)
    return euler_from_dcm(canonical_dcm(dcm(th)))


def is_canonical(theta_deg: Any) -> bool:
    """True when ``theta_deg`` is the canonical representative of its pair."""
    return not _needs_turn(dcm(np.asarray(theta_deg, float)))


# --------------------------------------------------------------------------------------------
# the mirror theta21 -> 360 - theta21


def mirror_applies(theta1_deg: Any, objective: np.ndarray | None = None) -> bool:
    """True when the mirror maps the block onto the block at 360 - theta^2_1 with equal J.

    Needs gyro 1 fixed by ``N -> T N R`` up to its spin turn (true for (0, 0, 0) and (180, 0, 0))
    and ``R W R = W``; the weights never matter (R commutes with diag(a)).
    """
    N1 = dcm(np.asarray(theta1_deg, float))
    img = MIRROR @ N1 @ MIRROR
    fixed = np.abs(img - N1).max() < 1e-14 or np.abs(spin_turn(img) - N1).max() < 1e-14
    if objective is None:
        return bool(fixed)
    W = np.asarray(objective, float)
    return bool(fixed and np.abs(MIRROR @ W @ MIRROR - W).max() <= 1e-14 * max(1.0, np.abs(W).max()))


def mirror_gyro3(theta3_deg: Any) -> np.ndarray:
    """Gyro 3's canonical angles in the mirrored block: (t1, t2, t3) -> (-t1, -t2, t3), degrees.

    ``T N(t1, t2, t3) R = N(-t1, -t2, t3)`` for the 3-2-1 matrices (the reflection negates
    n_13, n_23, n_31, n_32 and keeps the rest), then the canonical form of the pair.
    """
    th = np.asarray(theta3_deg, float)
    return canonical_gyro(np.array([-th[0], -th[1], th[2]]))


# --------------------------------------------------------------------------------------------
# the output/input swap


def swap_matrix(N1: np.ndarray, N2: np.ndarray, tol: float = 1e-12) -> np.ndarray | None:
    """The orthogonal S of the output/input swap for gyros 1 and 2 (module docstring), or None.

    ``S [n^1_2, n^1_1, n^2_2, n^2_1] = [n^2_1, n^2_2, n^1_1, n^1_2]`` (n^i_1 output, n^i_2 input
    axis of gyro i), found by orthogonal Procrustes and accepted when the residual is below
    ``tol`` (it exists iff ``n^1_1 . n^2_1 = n^1_2 . n^2_2``).
    """
    m1, n1, m2, n2 = N1[0], N1[1], N2[0], N2[1]
    A = np.column_stack([n1, m1, n2, m2])
    B = np.column_stack([m2, n2, m1, n1])
    U, _, Vt = np.linalg.svd(B @ A.T)
    S = U @ Vt
    return S if np.abs(S @ A - B).max() < tol else None


def swap_applies(weights: Any, objective: np.ndarray, S: np.ndarray | None) -> bool:
    """True when the swap keeps J: S exists, ``a = (1, 1, 1)`` exactly and ``S^T W S = W``."""
    if S is None or tuple(float(w) for w in weights) != (1.0, 1.0, 1.0):
        return False
    W = np.asarray(objective, float)
    return bool(np.abs(S.T @ W @ S - W).max() <= 1e-13 * max(1.0, np.abs(W).max()))


def swap_twin(N3: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Gyro 3's canonical frame after the swap: rows ``(S n_2, S n_1, S n_2 x S n_1)``.

    Its F is ``S F^{-1} S^T`` for the F of ``N3`` (module docstring).
    """
    a, b = S @ N3[1], S @ N3[0]
    return canonical_dcm(np.vstack([a, b, cross3(a, b)]))


# --------------------------------------------------------------------------------------------
# orientations of gyro 3 that realize a given F


_ROT = None


def _generic_rotation() -> np.ndarray:
    """A fixed rotation putting the conic intersection in general position (seeded)."""
    global _ROT
    if _ROT is None:
        rng = np.random.default_rng(20261212)
        q, r = np.linalg.qr(rng.normal(size=(3, 3)))
        q = q * np.sign(np.diag(r))
        _ROT = q if np.linalg.det(q) > 0 else -q
    return _ROT


def _polish(x: np.ndarray, S: np.ndarray, G: np.ndarray, iters: int = 12) -> np.ndarray | None:
    """Newton's method on ``(x.x - 1, x S x, x G x - 1) = 0`` until the residual stops falling;
    None unless it ends below 1e-12 relative to the size of S and G (their entries reach 1e6 for
    near-singular blocks)."""
    def resid(v: np.ndarray) -> np.ndarray:
        return np.array([v @ v - 1.0, v @ S @ v, v @ G @ v - 1.0])

    f = resid(x)
    r = float(np.max(np.abs(f)))
    for _ in range(iters):
        if r < 1e-15:
            break
        J = 2.0 * np.vstack([x, S @ x, G @ x])
        try:
            dx = np.linalg.solve(J, -f)
        except np.linalg.LinAlgError:  # a tangency (double root): least squares
            dx = np.linalg.lstsq(J, -f, rcond=None)[0]
        x_new = x + dx
        f_new = resid(x_new)
        r_new = float(np.max(np.abs(f_new)))
        if not r_new < r:  # at the rounding floor
            break
        x, f, r = x_new, f_new, r_new
    return x if r < 1e-12 * max(1.0, float(np.abs(S).max()), float(np.abs(G).max())) else None


def unit_conic_intersections(S: np.ndarray, G: np.ndarray) -> list[np.ndarray]:
    """Real unit vectors x with ``x^T S x = 0`` and ``x^T G x = 1`` (one per +-x pair).

    Homogeneous form: the conics ``x^T S x = 0`` and ``x^T (G - I) x = 0`` of the projective
    plane, in general position after a fixed rotation; with x = (u, v, 1) each conic is
    ``a v^2 + b(u) v + c(u) = 0`` and their common points are the real roots of the quartic
    resultant ``(a1 c2 - a2 c1)^2 - (a1 b2 - a2 b1)(b1 c2 - b2 c1)`` in u, each with
    ``v = -(a1 c2 - a2 c1) / (a1 b2 - a2 b1)``, then polished by Newton's method on the three
    equations. Returned with the largest-magnitude component positive, duplicates removed.
    """
    R = _generic_rotation()
    Q1 = R.T @ S @ R
    Q2 = R.T @ (G - np.eye(3)) @ R
    # coefficients in increasing powers of u: b(u) = b0 + b1 u, c(u) = c0 + c1 u + c2 u^2
    a1, b1, c1 = Q1[1, 1], np.array([2 * Q1[1, 2], 2 * Q1[0, 1]]), np.array([Q1[2, 2], 2 * Q1[0, 2], Q1[0, 0]])
    a2, b2, c2 = Q2[1, 1], np.array([2 * Q2[1, 2], 2 * Q2[0, 1]]), np.array([Q2[2, 2], 2 * Q2[0, 2], Q2[0, 0]])
    e = a1 * c2 - a2 * c1
    g = a1 * b2 - a2 * b1
    h = np.convolve(b1, c2) - np.convolve(b2, c1)
    res = np.convolve(e, e)
    res = res - np.convolve(g, h)
    nz = np.flatnonzero(res)
    if nz.size == 0:
        return []
    res = res[: nz[-1] + 1]
    roots = np.roots(res[::-1]) if res.size > 1 else np.zeros(0)
    candidates: list[np.ndarray] = []
    for u in roots:
        if abs(u.imag) > 1e-6 * (1 + abs(u)):
            continue
        u = u.real
        den = g[0] + g[1] * u
        vs: list[float] = []
        if abs(den) > 1e-12:
            vs.append(-(e[0] + e[1] * u + e[2] * u * u) / den)
        else:  # both quadratics in v share both roots or a tangency: try the roots of the first
            vs += [v.real for v in np.roots([a1, b1[0] + b1[1] * u, c1[0] + c1[1] * u + c1[2] * u * u])
                   if abs(v.imag) < 1e-6 * (1 + abs(v))]
        for v in vs:
            x = R @ np.array([u, v, 1.0])
            candidates.append(x / np.linalg.norm(x))
    out: list[np.ndarray] = []
    for x in candidates:
        x = _polish(x, S, G)
        if x is None:
            continue
        k = np.argmax(np.abs(x))
        x = x * np.sign(x[k])
        if not any(np.linalg.norm(x - y) < 1e-8 for y in out):
            out.append(x)
    return out


def realizations(F: np.ndarray, tol: float = 1e-10) -> list[np.ndarray]:
    """Every canonical proper frame N^3 of gyro 3 with ``n_1 F + n_2 = 0`` (row 3 of M F = -N_in).

    One per +-n_1 pair of :func:`unit_conic_intersections` (the other sign is the spin turn),
    with ``n_2 = -n_1 F`` and ``n_3 = n_1 x n_2``; kept when the residual of ``N N^T = I`` (n_2
    unit and orthogonal to n_1, the two conics) is below ``tol``. When gyros 1 and 2 realize rows 1 and 2 of F (F
    from a design of this block), each frame gives exactly this F.

    Returns
    -------
    list of (3, 3) ndarray
        Rows: output, input, spin axes of gyro 3 in the body frame.
    """
    F = np.asarray(F, float)
    out = []
    for x in unit_conic_intersections(0.5 * (F + F.T), F @ F.T):
        n2 = -x @ F
        N = np.vstack([x, n2, cross3(x, n2)])
        if np.abs(N @ N.T - np.eye(3)).max() < tol:
            out.append(canonical_dcm(N))
    return out
