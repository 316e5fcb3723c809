"""The mounting margin of a gyro block: the largest mounting error whose block stays stable.

Definition
----------
A mounting error of gyro i is a small rotation ``delta_i`` (3 angles, rad) of its case about its
own case axes (output, input, spin), the convention of
:attr:`gyroblock.error_budget.ErrorBudget.misalignment_arcmin`::

    N^i  ->  R(delta_i) N^i,    R(delta) = exp(-[delta]x) = I - sin t [k]x + (1 - cos t) [k]x^2,

``t = |delta|``, ``k = delta / t``, ``[k]x`` the cross-product matrix: the passive rotation by the
angle ``|delta_i|`` about ``k``, equal to first order to the Euler angles ``dcm_rad(delta_i)`` of
:func:`gyroblock.robustness.perturbations.misalign`. The nine angles form ``delta = (delta_1,
delta_2, delta_3)``; ``|delta|`` is their Euclidean norm (root sum of squares of the 9 angles).
The block's error dynamics ``y' = F y``, ``F = -M^{-1} N_in`` (:func:`gyroblock.model.axes_F`), are
stable when F is Hurwitz, and the **mounting margin** is

    margin = min { |delta| : F(delta) is not Hurwitz }

(0 when the nominal block is not stable or M is singular): every mounting error of norm below
the margin leaves the block stable, and there is one just beyond it that does not. Rotating about
the body axes instead, ``N^i R(delta_i)``, gives the same margin: ``N R(delta) = R(N delta) N``
for orthogonal N, the same rotations with the same norms.

First order (eigenvalue sensitivity)
------------------------------------
``dN^i = -[delta_i]x N^i`` changes the rows (n_1, n_2, n_3: output, input, spin axes) of gyro i
by ``dM_i = delta_i3 n_2 - delta_i2 n_3`` and ``dN_in,i = delta_i1 n_3 - delta_i3 n_1``, so that
``dF = -M^{-1} (dN_in + dM F)``. A simple eigenvalue (``F v = lambda v``, ``u^H F = lambda u^H``)
moves by ``d lambda = u^H dF v / u^H v = -w^H (dN_in + lambda dM) v``, ``w^H = u^H M^{-1} / u^H v``
(``dM F v = lambda dM v``)::

    d lambda / d delta_i1 = -conj(w_i) (n_3 . v)
    d lambda / d delta_i2 = +conj(w_i) lambda (n_3 . v)
    d lambda / d delta_i3 = +conj(w_i) (n_1 . v - lambda n_2 . v)

With ``V`` the right eigenvectors and ``U^H = V^{-1}`` (so ``u^H v = 1``) the ``w^H`` are the rows
of ``(M V)^{-1}``. ``g = grad Re lambda`` (9,) per radian; the worst direction for lambda is
``g / |g|`` and the first-order margin ``min over eigenvalues of -Re lambda / |g|`` (both members
of a complex pair have the same g). At a mounted block ``R(delta) N`` the same formula gives the
gradient with respect to a further rotation ``R(delta') R(delta)``; the gradient in ``delta``
itself is ``J(delta_i) g'_i`` per gyro, ``J(d) = I + (1 - cos t)/t^2 [d]x + (t - sin t)/t^3 [d]x^2``
(the left Jacobian of the rotation vector, :func:`abscissa_gradient`).

The margin computed
-------------------
First order can be wrong both ways: optimistic when the boundary curves towards the origin, and
meaningless for a nearly defective eigenvalue (two nearly equal eigenvalues: ``|g|`` grows like
the eigenvalue condition number ``kappa = |u| |v| / |u^H v|`` while the eigenvalues move like
``sqrt(|delta|)``). And F has a second way out of the left half-plane: where M turns singular a
real eigenvalue runs off to -infinity and comes back from +infinity (``mu = 1/lambda``, an
eigenvalue of ``-N_in^{-1} M``, crosses 0). Its first-order distance is the same number,
``|lambda| / |grad lambda| = |mu| / |grad mu|``, in the opposite direction ``-g``. So:

1. **Bisection.** Along the first-order worst direction of each eigenvalue (``+g``; also ``-g``
   for a real one), the first unstable norm is bracketed on a scan grid around the first-order
   estimate (ratio 1.25 near it, 2 farther; the whole range from :data:`SCAN_MIN_RAD` to
   :data:`MAX_MARGIN_RAD` in ratios :data:`SCAN_FACTOR` when it lies outside) and the bracket
   shrunk by multisection. Stability is the Routh-Hurwitz test of the cubic ``det(s M + N_in) =
   det(M) det(s I - F)``, its coefficients from ``det M``, ``det N_in`` and ``det(N_in +- M)``:
   no eigenvectors, so defective or nearly repeated eigenvalues, and a singular M on the way,
   are handled alike.
2. **Refinement.** The nearest boundary point lies along the boundary's own normal there: the
   gradient of the crossing eigenvalue (the rightmost one; ``-grad lambda`` of the largest when
   det M changed sign, i.e. ``grad mu``). While the tangent plane at a direction's boundary point
   is nearer to the origin than the point by more than :data:`REFINE_RTOL` (relative), and not
   beyond :data:`REFINE_PRUNE` times the block's nearest point so far, the bisection is repeated
   along the normal, up to :data:`REFINE_STEPS` times. Brackets are kept to 1e-3 while the
   directions move; every bracket that may hold the nearest point is then shrunk to
   :data:`BISECTION_RTOL`. Each point found is an exact boundary point along its direction, so
   ``margin_deg``, the nearest, is an upper bound of the margin, equal to it when the nearest
   direction was found (on the designs of a 1-deg sweep and random blocks it was within 1.3e-4
   of a constrained minimization of ``|delta|`` over the three boundary pieces, det M = 0,
   det N_in = 0 and the Hurwitz determinant = 0).
3. **Sampling check.** ``samples`` directions uniform on the 9-sphere (seeded) at the norms
   :data:`SAMPLE_SCALES` x margin; the fraction that keeps F Hurwitz is reported. An unstable
   sample at or below the margin is a nearer direction: it is bisected and the margin lowered
   (``method`` says so).

If the eigenvectors do not form a basis (an exactly defective F), the first-order estimate is
NaN and the bisection starts along the 18 signed coordinate directions; an eigenvalue condition
above :data:`NEAR_DEFECTIVE_KAPPA` is named in ``method`` (first order unreliable, the margin
still from steps 1-3). :func:`mounting_margins` computes many blocks at once (a sweep's rows),
vectorized over the blocks, with the results of :func:`mounting_margin` block by block (to
rounding).

The verdict is :data:`MOUNTABLE` when the margin reaches the tolerance, by default
:func:`default_tolerance_deg`: :data:`TOLERANCE_SIGMAS` = 3 times the reference budget's
misalignment (1 arcmin, the standard deviation of each of the 9 angles). A random mounting error
of the budget, ``delta ~ N(0, sigma^2 I_9)``, leaves the block unstable (to first order) only when
its component along the worst direction exceeds the margin: its norm is about 3 sigma, but that
component is ``N(0, sigma^2)``, so a margin of 3 sigma keeps 99.87 % of such blocks stable (and the
sampling check says what the nonlinear boundary does). :func:`verdict_text` adds
"ILL-CONDITIONED" when ``min(sigma_min(M), sigma_min(N_in)) < ILL_CONDITIONED_SIGMA``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .error_budget import ErrorBudget
from .errors import InvalidParameterError, ShapeError
from .model import SINGULAR_M_TOL
from .orientation import BlockOrientation, dcm_rad
from .validation import angle_array_deg, finite_array, integer, memory_budget, positive_scalar

__all__ = [
    "BISECTION_RTOL",
    "ILL_CONDITIONED_SIGMA",
    "MAX_MARGIN_RAD",
    "MOUNTABLE",
    "NEAR_DEFECTIVE_KAPPA",
    "NOT_MOUNTABLE",
    "REFINE_PRUNE",
    "REFINE_RTOL",
    "REFINE_STEPS",
    "SAMPLE_SCALES",
    "SCAN_FACTOR",
    "SCAN_MIN_RAD",
    "MountingMargin",
    "abscissa_gradient",
    "TOLERANCE_SIGMAS",
    "default_tolerance_deg",
    "verdict_words",
    "mounting_margin",
    "mounting_margins",
    "rotated_axes",
    "verdict_text",
]

#: a design with min(sigma_min(M), sigma_min(N_in)) below this is flagged ill-conditioned:
#: the onboard algorithm inverts M (errors amplified by 1/sigma_min(M)), and a nearly singular
#: N_in leaves a direction of rotation almost unsensed (a slow eigenvalue of F); 0.01 is an
#: amplification of 100, about ten times the worst of the well-conditioned optima's range
#: (the value of ``gyroblock.direct_design.sweeps.ILL_CONDITIONED_SIGMA``, moved to this layer)
ILL_CONDITIONED_SIGMA = 0.01
#: the verdict when the margin reaches the tolerance
MOUNTABLE = "mountable"
#: the verdict otherwise (and for an unstable or singular block)
NOT_MOUNTABLE = "NOT MOUNTABLE"
#: relative width of the final bracket of a bisection: the boundary along a direction is known
#: to this (a margin is printed to 3 digits and compared with a tolerance)
BISECTION_RTOL = 1e-6
#: smallest norm tried, rad: a block unstable already there has margin 0 (1e-14 rad is the
#: rounding of the DCM entries, 1e-16, times the 1e2 a nearly singular M or N_in amplifies it)
SCAN_MIN_RAD = 1e-14
#: largest norm tried, rad (180 deg): no instability up to there gives margin_deg = inf
MAX_MARGIN_RAD = math.pi
#: ratio of consecutive norms of the bracketing scan
SCAN_FACTOR = 2.0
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

#: points of each multisection round, at most (the bracket shrinks 33-fold a round)
_MULTISECTION = 32
#: relative width of the brackets while the directions are refined (the final pass shrinks the
#: candidates' to BISECTION_RTOL): enough to place the boundary point whose normal is taken
_COARSE_RTOL = 1e-3
#: blocks computed together, at most
_CHUNK = 256
#: sampled directions checked together (blocks x samples), at most, unless one block has more
_SAMPLED_RAYS = 16384
#: M V whose condition number exceeds this has no usable eigenvector basis
_BASIS_COND = 1e14
_SCAN = np.append(SCAN_MIN_RAD * SCAN_FACTOR ** np.arange(
    math.ceil(math.log(MAX_MARGIN_RAD / SCAN_MIN_RAD) / math.log(SCAN_FACTOR))), MAX_MARGIN_RAD)
#: the scan grid around a guess, in units of the guess: ratio 2 far from it, 1.25 near it
_LOCAL = np.concatenate([2.0 ** np.arange(-12, -1), 1.25 ** np.arange(-4, 5), 2.0 ** np.arange(2, 6)])


#: the default tolerance in standard deviations of the reference budget's misalignment (module docstring)
TOLERANCE_SIGMAS = 3.0


def default_tolerance_deg() -> float:
    """:data:`TOLERANCE_SIGMAS` x the reference budget's misalignment, degrees (3 x 1 arcmin = 0.05 deg)."""
    return TOLERANCE_SIGMAS * ErrorBudget.reference().misalignment_arcmin / 60.0


@dataclass(frozen=True)
class MountingMargin:
    """How large a mounting error a block's stability survives (:func:`mounting_margin`).

    Angles in degrees; the norm of a mounting error is the Euclidean norm of its 9 angles (rad or
    deg alike). Eigenvalues in tau = (H/A) t units.

    Attributes
    ----------
    margin_deg : float
        The margin: the nearest destabilizing mounting error found (module docstring). 0 for an
        unstable or singular block, inf when none was found up to :data:`MAX_MARGIN_RAD`.
    first_order_deg : float
        ``min over eigenvalues of -Re lambda / |grad Re lambda|`` (NaN when not computable).
    bisection_deg : float
        The exact boundary along the first-order worst direction (before refinement).
    tolerance_deg : float
        The mounting tolerance the verdict compares with.
    verdict : str
        :data:`MOUNTABLE` if stable and ``margin_deg >= tolerance_deg``, else :data:`NOT_MOUNTABLE`.
    reason : str
        In words: what makes the block unstable at the margin, or why it has none.
    method : str
        Which step gave ``margin_deg``, and whether first order is reliable.
    stable : bool
        The nominal F is Hurwitz (M regular).
    ill_conditioned : bool
        ``min(sigma_min_output, sigma_min_input) < ILL_CONDITIONED_SIGMA``.
    sigma_min_output, sigma_min_input : float
        Smallest singular values of M (output axes) and N_in (input axes).
    eigenvalues : tuple of 3 complex
        Of the nominal F (NaN when M is singular).
    critical_eigenvalue : complex
        The eigenvalue with the smallest first-order estimate (the rightmost one when unstable).
    eigenvalue_condition : float
        Its condition number ``|u| |v| / |u^H v|`` (1 for a normal F).
    gradient : tuple of 9 float
        ``d Re(critical_eigenvalue) / d delta``, 1/rad (tau units), ordered gyro 1 (out, in, spin),
        gyro 2, gyro 3.
    worst_direction : tuple of 9 float
        The unit 9-vector along which ``margin_deg`` was found (NaN without a margin).
    n_samples : int
        Directions of the sampling check (0: not run).
    sample_scales : tuple of float
        Norms of the sampling check in units of the margin (:data:`SAMPLE_SCALES`).
    stable_fractions : tuple of float
        Fraction of the sampled mounting errors of each norm that keep F Hurwitz (NaN: not run).
    stable_fraction_at_margin : float
        The fraction at 1 x margin (NaN: not run).
    """

    margin_deg: float
    first_order_deg: float
    bisection_deg: float
    tolerance_deg: float
    verdict: str
    reason: str
    method: str
    stable: bool
    ill_conditioned: bool
    sigma_min_output: float
    sigma_min_input: float
    eigenvalues: tuple[complex, ...]
    critical_eigenvalue: complex
    eigenvalue_condition: float
    gradient: tuple[float, ...]
    worst_direction: tuple[float, ...]
    n_samples: int
    sample_scales: tuple[float, ...]
    stable_fractions: tuple[float, ...]
    stable_fraction_at_margin: float

    @property
    def mountable(self) -> bool:
        """``verdict == MOUNTABLE``."""
        return self.verdict == MOUNTABLE

    @property
    def margin_arcmin(self) -> float:
        """``margin_deg`` in arc-minutes."""
        return self.margin_deg * 60.0

    def as_dict(self) -> dict[str, Any]:
        """Plain values for a table row: the margins, the verdict and its wording."""
        return {"mounting_margin_deg": self.margin_deg, "first_order_margin_deg": self.first_order_deg,
                "bisection_margin_deg": self.bisection_deg, "tolerance_deg": self.tolerance_deg,
                "verdict": self.verdict, "ill_conditioned": self.ill_conditioned,
                "stable_fraction_at_margin": self.stable_fraction_at_margin, "mounting": verdict_text(self)}


# --------------------------------------------------------------------------------------------
# rotations, stability, eigenvalue gradients (all vectorized over leading axes)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _stable4(X: np.ndarray) -> np.ndarray:
    """Routh-Hurwitz from ``X = (M, N_in, M + N_in, N_in - M)`` on axis -3 (shape (..., 4, 3, 3)).

    ``det(s M + N_in) = c3 s^3 + c2 s^2 + c1 s + c0`` (multilinear in the rows) has the
    eigenvalues of ``F = -M^{-1} N_in`` as roots: ``c3 = det M``, ``c0 = det N_in``, and its values
    at s = 1, -1 give ``c2 = (p(1) + p(-1))/2 - c0``, ``c1 = (p(1) - p(-1))/2 - c3``
    (``p(-1) = det(N_in - M)``). F is Hurwitz iff ``c3 c2 > 0``, ``c3 c0 > 0`` and ``c2 c1 > c3 c0``
    (``c3 c1 > 0`` follows); ``c3 = 0`` (M singular, F undefined) is not Hurwitz.
    """
    a0, a1, a2 = X[..., 0, 0], X[..., 0, 1], X[..., 0, 2]
    b0, b1, b2 = X[..., 1, 0], X[..., 1, 1], X[..., 1, 2]
    e0, e1, e2 = X[..., 2, 0], X[..., 2, 1], X[..., 2, 2]
    d = a0 * (b1 * e2 - b2 * e1) + a1 * (b2 * e0 - b0 * e2) + a2 * (b0 * e1 - b1 * e0)
    c3, c0, p1, pm1 = d[..., 0], d[..., 1], d[..., 2], d[..., 3]
    c2 = 0.5 * (p1 + pm1) - c0
    c1 = 0.5 * (p1 - pm1) - c3
    return (c3 * c2 > 0) & (c3 * c0 > 0) & (c2 * c1 > c3 * c0)


def _four(M: np.ndarray, N_in: np.ndarray) -> np.ndarray:
    """``(M, N_in, M + N_in, N_in - M)`` stacked on axis -3."""
    return np.stack([M, N_in, M + N_in, N_in - M], axis=-3)


def _hurwitz(M: np.ndarray, N_in: np.ndarray) -> np.ndarray:
    """True where ``F = -M^{-1} N_in`` is Hurwitz; M, N_in of shape (..., 3, 3), rows = gyros (:func:`_stable4`)."""
    return _stable4(_four(M, N_in))


def _skew(k: np.ndarray) -> np.ndarray:
    """[k]x of shape (..., 3, 3) for k of shape (..., 3)."""
    z = np.zeros(k.shape[:-1])
    return np.stack([np.stack([z, -k[..., 2], k[..., 1]], -1),
                     np.stack([k[..., 2], z, -k[..., 0]], -1),
                     np.stack([-k[..., 1], k[..., 0], z], -1)], -2)


def rotated_axes(dcms: Any, delta_rad: Any) -> np.ndarray:
    """The DCMs of the mounted gyros, ``R(delta_i) N^i`` with ``R(delta) = exp(-[delta]x)``.

    Parameters
    ----------
    dcms : array_like, shape (..., 3, 3, 3)
        ``dcms[..., i, :, :]`` = N^{i+1} (:attr:`gyroblock.orientation.BlockOrientation.dcms`).
    delta_rad : array_like, shape (..., 9) or (..., 3, 3)
        Row i: the rotation vector of gyro i+1 in its case axes (output, input, spin), rad; the
        rotation angle of gyro i+1 is its norm.

    Returns
    -------
    ndarray, shape (..., 3, 3, 3)
        The rotated DCMs (rows: output, input, spin axes in the body frame).
    """
    N = np.asarray(dcms, float)
    d = np.asarray(delta_rad, float)
    if d.shape[-1] == 9:
        d = d.reshape(d.shape[:-1] + (3, 3))
    th = np.linalg.norm(d, axis=-1)[..., None, None]
    K = _skew(d)
    # sin(t)/t and (1 - cos t)/t^2 = 2 sin^2(t/2)/t^2, without 0/0 at t = 0
    R = np.eye(3) - np.sinc(th / np.pi) * K + 0.5 * np.sinc(th / (2.0 * np.pi)) ** 2 * (K @ K)
    return R @ N


def _eigen(N: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigenvalues (B, 3) of F, gradients of their real parts (B, 3, 9) per rad, conditions (B, 3).

    For blocks of DCMs ``N`` (B, 3, 3, 3) mounted as ``R(delta') N`` (module docstring, first
    order). A singular M gives NaN eigenvalues; eigenvectors that are no basis (``M V`` singular
    to working precision) NaN gradients and infinite conditions.
    """
    M, Nin, S = N[:, :, 0, :], N[:, :, 1, :], N[:, :, 2, :]
    eye = np.eye(3)
    try:
        F = -np.linalg.solve(M, Nin)
        sing = np.zeros(len(N), bool)
    except np.linalg.LinAlgError:   # an exactly singular M (rare): set those blocks aside
        sing = ~(np.linalg.cond(M) < _BASIS_COND)
        F = -np.linalg.solve(np.where(sing[:, None, None], eye, M), Nin)
    lam, V = np.linalg.eig(F)
    lam, V = lam.astype(complex), V.astype(complex)   # real dtype when every eigenvalue is real
    MV = M @ V
    try:
        Y = np.linalg.inv(MV)       # Y[k, i] = conj(w_i) of eigenvalue k
    except np.linalg.LinAlgError:
        Y = np.linalg.inv(np.where((sing | ~(np.linalg.cond(MV) < _BASIS_COND))[:, None, None], eye, MV))
    Vinv = Y @ M                    # rows u_k^H, u_k^H v_k = 1
    a, b, c = (np.swapaxes(X, 1, 2) for X in (MV, Nin @ V, S @ V))  # [k, i] = n_1^i.v_k, n_2^i.v_k, n_3^i.v_k
    L = lam[:, :, None]
    g = np.real(np.stack([-Y * c, L * Y * c, Y * (a - L * b)], axis=-1)).reshape(-1, 3, 9)
    kappa = np.linalg.norm(Vinv, axis=2) * np.linalg.norm(V, axis=1)
    nobasis = sing | ~np.all(kappa < _BASIS_COND, axis=1)
    g[nobasis] = np.nan
    kappa[nobasis] = np.inf
    lam[sing] = complex(math.nan, math.nan)
    return lam, g, kappa


def _left_jacobian_t(delta: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``J(delta_i) g_i`` per gyro: the gradient in delta from the one in a further rotation delta'.

    delta, g of shape (..., 3, 3) (row = gyro); ``J(d) = I + (1 - cos t)/t^2 [d]x + (t - sin t)/t^3
    [d]x^2``, the transpose of the left Jacobian of ``exp(-[d]x)`` at -d.
    """
    t = np.linalg.norm(delta, axis=-1, keepdims=True)
    a = 0.5 * np.sinc(t / (2.0 * np.pi)) ** 2
    small = t < 1e-3
    ts = np.where(small, 1.0, t)
    b = np.where(small, 1.0 / 6.0 - t**2 / 120.0, (ts - np.sin(ts)) / ts**3)
    dg = _cross(delta, g)
    return g + a * dg + b * _cross(delta, dg)


class _Rays:
    """Mounting errors ``eps d`` along unit 9-directions d, each of its own block: F Hurwitz as a function of eps.

    ``R(eps d_i) N^i = N^i - sin(eps |d_i|) [k_i]x N^i + (1 - cos(eps |d_i|)) [k_i]x^2 N^i``: the
    output and input rows are three fixed vectors per gyro and ray, combined per eps.
    """

    def __init__(self, N: np.ndarray, dirs: np.ndarray):
        d = dirs.reshape(-1, 3, 3)
        self.rate = np.linalg.norm(d, axis=-1)                                  # (R, 3)
        K = _skew(d / np.where(self.rate > 0, self.rate, 1.0)[..., None])       # (R, 3, 3, 3)
        KN = K @ N
        KKN = K @ KN
        # (R, 1, 4, 3, 3): the rows of (M, N_in, M + N_in, N_in - M), gyro by gyro
        self.base, self.A, self.B = (_four(X[:, :, 0, :], X[:, :, 1, :])[:, None] for X in (N, KN, KKN))
        self.n = len(d)

    def stable(self, eps: np.ndarray, rays: np.ndarray | None = None) -> np.ndarray:
        """(R', P) bools: F Hurwitz at ``eps[r, p] d_r`` (rad), rays ``rays`` (default all)."""
        sel = slice(None) if rays is None else rays
        th = (eps[..., None] * self.rate[sel][:, None, :])[..., None, :, None]  # (R', P, 1, 3, 1)
        c = np.sin(0.5 * th)
        c *= c
        c *= 2.0
        X = c * self.B[sel]                     # (R', P, 4, 3, 3), in place from here on
        X -= np.sin(th) * self.A[sel]
        X += self.base[sel]
        return _stable4(X)

    def boundary(self, rays: np.ndarray | None = None, guess: np.ndarray | None = None,
                 rtol: float = BISECTION_RTOL) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi), each (R',): a bracket of the first instability along each ray, rad.

        F is Hurwitz at ``lo d`` and not at ``hi d``, ``hi - lo <= rtol hi``. The bracket is found
        on a scan grid over ``guess x`` :data:`_LOCAL` when a guess is given (NaN: none), over
        the whole range from :data:`SCAN_MIN_RAD` to :data:`MAX_MARGIN_RAD` (ratio
        :data:`SCAN_FACTOR`) otherwise or when the first instability lies outside, then shrunk
        (:meth:`shrink`). ``lo = hi = 0`` when unstable at :data:`SCAN_MIN_RAD` already, ``lo =
        hi = inf`` when stable up to :data:`MAX_MARGIN_RAD`.
        """
        idx = np.arange(self.n) if rays is None else np.asarray(rays)
        n = len(idx)
        lo, hi = np.zeros(n), np.full(n, np.inf)
        full = np.ones(n, bool) if guess is None else ~(np.asarray(guess) > 0) | ~np.isfinite(guess)
        if not full.all():
            part = np.flatnonzero(~full)
            grid = np.clip(np.asarray(guess)[part, None] * _LOCAL, SCAN_MIN_RAD, MAX_MARGIN_RAD)
            bad = ~self.stable(grid, idx[part])
            first = np.where(bad.any(axis=1), bad.argmax(axis=1), -1)
            rows = np.arange(len(part))
            inside = first > 0
            lo[part[inside]] = grid[rows[inside], first[inside] - 1]
            hi[part[inside]] = grid[rows[inside], first[inside]]
            at_min = (first == 0) & (grid[:, 0] <= SCAN_MIN_RAD)
            hi[part[at_min]] = 0.0
            at_max = (first < 0) & (grid[:, -1] >= MAX_MARGIN_RAD)
            lo[part[at_max]] = np.inf
            full[part[~(inside | at_min | at_max)]] = True
        if full.any():
            part = np.flatnonzero(full)
            bad = ~self.stable(np.broadcast_to(_SCAN, (len(part), len(_SCAN))), idx[part])
            first = np.where(bad.any(axis=1), bad.argmax(axis=1), -1)
            inside = first > 0
            lo[part[inside]], hi[part[inside]] = _SCAN[first[inside] - 1], _SCAN[first[inside]]
            lo[part[first == 0]], hi[part[first == 0]] = 0.0, 0.0
            lo[part[first < 0]] = np.inf
        return self.shrink(idx, lo, hi, rtol)

    def shrink(self, rays: np.ndarray, lo: np.ndarray, hi: np.ndarray, rtol: float) -> tuple[np.ndarray, np.ndarray]:
        """Brackets ``[lo, hi]`` (stable at lo, not at hi) shrunk by multisection to ``hi - lo <= rtol hi``.

        Each round tries points evenly inside and keeps the first unstable one and its stable
        neighbour: 32 points for a few rays (few rounds), down to 4 for many (less memory).
        """
        lo, hi = lo.copy(), hi.copy()
        live = np.flatnonzero(np.isfinite(hi) & (hi > 0) & (hi - lo > rtol * hi))
        if not live.size:
            return lo, hi
        ids, a, b = np.asarray(rays)[live], lo[live], hi[live]
        steps = np.linspace(0.0, 1.0, int(np.clip(4096 // len(ids), 4, _MULTISECTION)) + 2)[1:-1]
        rows = np.arange(len(ids))
        while np.max((b - a) / b) > rtol:
            pts = a[:, None] + (b - a)[:, None] * steps
            bad = ~self.stable(pts, ids)
            k = np.where(bad.any(axis=1), bad.argmax(axis=1), len(steps))       # first unstable point
            b = np.where(k < len(steps), pts[rows, np.minimum(k, len(steps) - 1)], b)
            a = np.where(k > 0, pts[rows, np.maximum(k - 1, 0)], a)
        lo[live], hi[live] = a, b
        return lo, hi


def _blocks_dcms(angles_deg: np.ndarray) -> np.ndarray:
    """(B, 3, 3, 3) DCMs of (B, 3, 3) Euler angles in degrees (validated by BlockOrientation)."""
    r = np.radians(angles_deg)
    return dcm_rad(r[..., 0], r[..., 1], r[..., 2])


# --------------------------------------------------------------------------------------------
# the margin


def _as_orientation(value: Any, name: str) -> BlockOrientation:
    if isinstance(value, BlockOrientation):
        return value
    if value is None or isinstance(value, (str, bytes, dict)):
        raise InvalidParameterError(
            f"{name} must be a BlockOrientation or the nine Euler angles in degrees (shape (9,) or (3, 3), "
            f"row i = gyro i+1), got {type(value).__name__}")
    arr = angle_array_deg(value, name)
    if arr.shape not in ((9,), (3, 3)):
        raise ShapeError(
            f"{name} must be a BlockOrientation or the nine Euler angles in degrees, shape (9,) or (3, 3), "
            f"got shape {arr.shape}")
    a = arr.reshape(3, 3)
    return BlockOrientation(tuple(a[0]), tuple(a[1]), tuple(a[2]))


def _fmt_angle(deg: float) -> str:
    if not math.isfinite(deg):
        return "more than 180 deg"
    if deg >= 1.0 or deg == 0.0:
        return f"{deg:.3g} deg"
    if deg * 60.0 >= 1.0:
        return f"{deg:.3g} deg ({deg * 60.0:.3g} arcmin)"
    return f"{deg:.3g} deg ({deg * 3600.0:.3g} arcsec)"


def mounting_margin(orientation: Any, *, tolerance_deg: Any = None, samples: Any = 64, seed: Any = 0) -> MountingMargin:
    """The mounting margin of a block (module docstring): the largest mounting error it survives.

    Parameters
    ----------
    orientation : BlockOrientation or array_like, shape (9,) or (3, 3)
        The block, or its nine Euler angles in degrees (row i = gyro i+1, as
        :attr:`~gyroblock.orientation.BlockOrientation.angles_deg`).
    tolerance_deg : float, optional
        Mounting tolerance the verdict compares with, degrees (>= 0); default
        :func:`default_tolerance_deg`, 3 x the reference budget's misalignment (3 arcmin).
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
    o = _as_orientation(orientation, "orientation")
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
    blocks = [_as_orientation(v, f"orientations[{i}]") for i, v in enumerate(orientations)]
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
    N = _blocks_dcms(angles_deg)
    B = len(N)
    M, Nin = N[:, :, 0, :], N[:, :, 1, :]
    sv = np.linalg.svd(np.stack([M, Nin], axis=1), compute_uv=False)[..., -1]
    s_out, s_in = sv[:, 0], sv[:, 1]
    lam, grad, kappa = _eigen(N)
    sing = s_out < SINGULAR_M_TOL
    lam[sing] = complex(math.nan, math.nan)
    re = np.real(lam)
    stable = ~sing & (s_in >= SINGULAR_M_TOL) & np.all(re < 0, axis=1) & _hurwitz(M, Nin)

    # first order, each eigenvalue (one of a complex pair) with a usable gradient
    gnorm = np.linalg.norm(grad, axis=2)
    usable = (np.imag(lam) >= 0) & np.isfinite(gnorm) & (gnorm > 0) & stable[:, None]
    fo = np.where(usable, -re / np.where(usable, gnorm, 1.0), np.inf)                   # (B, 3) rad
    crit = np.where(stable, np.argmin(fo, axis=1), np.argmax(np.where(np.isnan(re), -np.inf, re), axis=1))
    first_order = np.where(usable.any(axis=1), fo.min(axis=1), np.nan)
    first_order[~stable] = 0.0

    # the rays: the first-order worst directions (both signs for a real eigenvalue: towards 0 and
    # through infinity), or the signed coordinate axes without a gradient
    owner, dirs, is_crit, guess = [], [], [], []
    for b in np.flatnonzero(stable):
        ks = np.flatnonzero(usable[b])
        if ks.size:
            real = np.imag(lam[b, ks]) == 0
            d = grad[b, ks] / gnorm[b, ks, None]
            owner += [b] * (len(ks) + int(real.sum()))
            dirs += [d, -d[real]]
            is_crit += list(ks == crit[b]) + list(ks[real] == crit[b])
            guess += list(fo[b, ks]) + list(fo[b, ks[real]])
        else:
            owner += [b] * 18
            dirs.append(np.concatenate([np.eye(9), -np.eye(9)]))
            is_crit += [True] * 18
            guess += [math.nan] * 18
    margin, margin_hi = np.zeros(B), np.zeros(B)
    bisection = np.where(stable, np.inf, 0.0)
    direction = np.full((B, 9), np.nan)
    how = ["no margin"] * B
    if owner:
        # every direction tried is kept (owner, direction, bracket, refined?, critical?); the
        # brackets are coarse (_COARSE_RTOL) until the final pass
        r_owner = np.asarray(owner, int)
        r_dir = np.concatenate(dirs)
        r_lo, r_hi = _Rays(N[r_owner], r_dir).boundary(guess=np.asarray(guess), rtol=_COARSE_RTOL)
        tried = [(r_owner, r_dir, r_lo, r_hi, np.zeros(len(r_owner), bool), np.asarray(is_crit))]
        # refinement of every ray along the boundary's normal at its boundary point
        cur_dir, cur_lo, cur_hi = r_dir.copy(), r_lo.copy(), r_hi.copy()
        active = np.isfinite(cur_lo) & (cur_lo > 0)
        detM0 = np.linalg.det(M)
        for _ in range(REFINE_STEPS):
            act = np.flatnonzero(active)
            if not act.size:
                break
            own = r_owner[act]
            delta = cur_lo[act, None] * cur_dir[act]
            beyond = rotated_axes(N[own], cur_hi[act, None] * cur_dir[act])
            through_inf = np.sign(np.linalg.det(beyond[:, :, 0, :])) != np.sign(detM0[own])
            lam_b, grad_b, _kap = _eigen(rotated_axes(N[own], delta))
            # crossing 0 or the imaginary axis: the rightmost eigenvalue; through infinity (M
            # singular): the largest, whose reciprocal mu = 1/lambda rises through 0 (grad mu =
            # -grad lambda / lambda^2: the normal is -grad lambda)
            nan = np.isnan(lam_b.real)
            k = np.where(through_inf, np.argmax(np.where(nan, -np.inf, np.abs(lam_b)), axis=1),
                         np.argmax(np.where(nan, -np.inf, lam_b.real), axis=1))
            rows = np.arange(len(act))
            sign = np.where(through_inf, -1.0, 1.0)
            g = _left_jacobian_t(delta.reshape(-1, 3, 3), (sign[:, None] * grad_b[rows, k]).reshape(-1, 3, 3))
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
            e_lo, e_hi = _Rays(N[r_owner[act]], nrm).boundary(guess=cur_lo[act] * cos, rtol=_COARSE_RTOL)
            tried.append((r_owner[act], nrm, e_lo, e_hi, np.ones(len(act), bool), np.zeros(len(act), bool)))
            better = e_lo < cur_lo[act]
            cur_dir[act[better]], cur_lo[act[better]], cur_hi[act[better]] = nrm[better], e_lo[better], e_hi[better]
            active[act[~better]] = False
        # final pass: every bracket that may hold a block's nearest point (or the first-order
        # worst direction's boundary) shrunk to BISECTION_RTOL
        t_owner, t_dir, t_lo, t_hi, t_ref, t_crit = (np.concatenate(x) for x in zip(*tried))
        best_hi = np.full(B, np.inf)
        np.minimum.at(best_hi, t_owner, t_hi)
        final = np.flatnonzero((t_lo <= best_hi[t_owner]) | t_crit)
        f_lo, f_hi = _Rays(N[t_owner[final]], t_dir[final]).shrink(np.arange(len(final)), t_lo[final], t_hi[final],
                                                                   BISECTION_RTOL)
        t_lo[final], t_hi[final] = f_lo, f_hi
        np.minimum.at(bisection, t_owner[t_crit], t_lo[t_crit])
        margin[stable], margin_hi[stable] = np.inf, np.inf
        for r in final[np.argsort(-t_lo[final], kind="stable")]:       # the nearest per block last
            b = t_owner[r]
            margin[b], margin_hi[b], direction[b] = t_lo[r], t_hi[r], t_dir[r]
            how[b] = ("bisection along the boundary's normal (refined)" if t_ref[r]
                      else "bisection along a first-order worst direction")

    # sampling check
    fractions = np.full((B, len(SAMPLE_SCALES)), np.nan)
    n_s = len(z)
    scales = np.asarray(SAMPLE_SCALES)
    check = np.flatnonzero(stable & np.isfinite(margin) & (margin > 0)) if n_s else np.array([], int)
    if check.size:
        rays = _Rays(np.repeat(N[check], n_s, axis=0), np.tile(z, (len(check), 1)))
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
                    margin[b], margin_hi[b], direction[b] = e_lo[i], e_hi[i], z[idx[i] % n_s]
                    how[b] = "lowered by the sampling check (bisection along a sampled direction)"
                    again.append(todo[j])
            todo = np.asarray(again, int)
            if not todo.size:
                break

    # in words: what fails just beyond the margin
    reason = [""] * B
    fin = np.flatnonzero(stable & np.isfinite(margin))
    if fin.size:
        beyond = rotated_axes(N[fin], margin_hi[fin, None] * direction[fin])      # unstable there
        Mx = beyond[:, :, 0, :]
        ok_x = np.abs(np.linalg.det(Mx)) > SINGULAR_M_TOL
        lam_x = np.full((len(fin), 3), complex(math.nan, math.nan))
        if np.any(ok_x):
            lam_x[ok_x] = np.linalg.eigvals(-np.linalg.solve(Mx[ok_x], beyond[ok_x, :, 1, :]))
        flip = np.sign(np.linalg.det(beyond[:, :, 0, :])) != np.sign(np.linalg.det(M[fin]))
        for j, b in enumerate(fin):
            lx = lam_x[j][np.nanargmax(lam_x[j].real)] if np.any(np.isfinite(lam_x[j])) else complex(math.nan)
            if flip[j] or not np.isfinite(lx):
                kind = "the output axes become coplanar (M singular, an eigenvalue through infinity)"
            elif abs(lx.imag) <= 1e-9 * max(1.0, abs(lx)):
                kind = "a real eigenvalue crosses 0"
            else:
                kind = f"a complex pair of eigenvalues crosses the imaginary axis at +-{abs(lx.imag):.3g}j"
            reason[b] = f"a mounting error of {_fmt_angle(math.degrees(margin[b]))} makes F unstable: {kind}"
    results = []
    for b in range(B):
        if sing[b]:
            reason[b] = (f"the output-axis matrix M is singular (sigma_min(M) = {s_out[b]:.3g}): the onboard "
                         "algorithm cannot solve for the rate, F is undefined")
            how[b] = "no margin: M singular"
        elif not stable[b]:
            why = (f"N_in is singular (sigma_min(N_in) = {s_in[b]:.3g}): F has an eigenvalue at 0"
                   if s_in[b] < SINGULAR_M_TOL else f"max Re lambda = {np.nanmax(re[b]):+.3g}")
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
            margin_deg=m_deg, first_order_deg=math.degrees(first_order[b]), bisection_deg=math.degrees(bisection[b]),
            tolerance_deg=tol, verdict=MOUNTABLE if stable[b] and m_deg >= tol else NOT_MOUNTABLE,
            reason=reason[b], method=method, stable=bool(stable[b]),
            ill_conditioned=bool(min(s_out[b], s_in[b]) < ILL_CONDITIONED_SIGMA),
            sigma_min_output=float(s_out[b]), sigma_min_input=float(s_in[b]),
            eigenvalues=tuple(complex(x) for x in lam[b]), critical_eigenvalue=complex(lam[b, crit[b]]),
            eigenvalue_condition=float(kappa[b, crit[b]]), gradient=tuple(float(x) for x in grad[b, crit[b]]),
            worst_direction=tuple(float(x) for x in direction[b]),
            n_samples=n_s if np.isfinite(fractions[b]).all() else 0, sample_scales=SAMPLE_SCALES,
            stable_fractions=fr, stable_fraction_at_margin=fr[SAMPLE_SCALES.index(1.0)]))
    return results


def abscissa_gradient(orientation: Any, delta_rad: Any = None) -> tuple[float, np.ndarray]:
    """The spectral abscissa of F of a mounted block and its gradient in the mounting error.

    Parameters
    ----------
    orientation : BlockOrientation or array_like, shape (9,) or (3, 3)
        The nominal block (Euler angles in degrees).
    delta_rad : array_like, shape (9,) or (3, 3), optional
        The mounting error (module docstring), rad; default none.

    Returns
    -------
    alpha : float
        ``max Re lambda(F(delta))``, tau units (NaN when M is singular).
    grad : ndarray, shape (9,)
        ``d Re lambda / d delta`` of the rightmost eigenvalue, 1/rad: the gradient of alpha where
        that eigenvalue (or complex pair) is simple and alone rightmost; NaN without an
        eigenvector basis.

    Raises
    ------
    InvalidParameterError
        Bad orientation or non-finite delta; ShapeError for delta of another shape.
    """
    o = _as_orientation(orientation, "orientation")
    d = np.zeros((3, 3)) if delta_rad is None else finite_array(delta_rad, "delta_rad")
    if d.shape not in ((9,), (3, 3)):
        raise ShapeError(f"delta_rad must have shape (9,) or (3, 3), got shape {d.shape}")
    d = d.reshape(3, 3)
    N = rotated_axes(_blocks_dcms(o.angles_deg[None]), d[None])
    lam, g, _k = _eigen(N)
    if not np.any(np.isfinite(lam[0])):
        return math.nan, np.full(9, np.nan)
    k = int(np.nanargmax(lam[0].real))
    return float(lam[0, k].real), _left_jacobian_t(d, g[0, k].reshape(3, 3)).reshape(9)


def verdict_words(margin: MountingMargin | None) -> str:
    """The verdict in a few words for a table column: "mountable", "NOT MOUNTABLE", each with
    ", ILL-CONDITIONED" where that applies; "no design" for None."""
    if margin is None:
        return "no design"
    return margin.verdict + (", ILL-CONDITIONED" if margin.ill_conditioned else "")


def verdict_text(margin: MountingMargin) -> str:
    """One line in words for the CLI and tables: the verdict, the margin against the tolerance, why.

    ``"mountable: ..."`` or ``"NOT MOUNTABLE: ..."``, followed by ``"; ILL-CONDITIONED: ..."`` when
    ``min(sigma_min(M), sigma_min(N_in)) < ILL_CONDITIONED_SIGMA``.

    Raises
    ------
    InvalidParameterError
        ``margin`` not a :class:`MountingMargin`.
    """
    if not isinstance(margin, MountingMargin):
        raise InvalidParameterError(f"margin must be a MountingMargin (from mounting_margin), got {type(margin).__name__}")
    tol = _fmt_angle(margin.tolerance_deg)
    if not margin.stable:
        text = f"{margin.verdict}: {margin.reason}"
    elif margin.mountable:
        text = f"{margin.verdict}: stable for every mounting error up to {_fmt_angle(margin.margin_deg)} (tolerance {tol})"
        if math.isfinite(margin.margin_deg):
            text += f"; beyond, {margin.reason.split(': ', 1)[-1]}"
    else:
        text = f"{margin.verdict}: {margin.reason}, below the mounting tolerance {tol}"
    if margin.ill_conditioned:
        which = "M" if margin.sigma_min_output <= margin.sigma_min_input else "N_in"
        s = min(margin.sigma_min_output, margin.sigma_min_input)
        text += f"; ILL-CONDITIONED: sigma_min({which}) = {s:.2g} < {ILL_CONDITIONED_SIGMA:g}"
    return text
