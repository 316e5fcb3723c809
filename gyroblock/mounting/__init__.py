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

The package
-----------
* :mod:`~gyroblock.mounting.geometry` — small rotations (:func:`rotated_axes`), the Hurwitz test
  of ``det(s M + N_in)``, the eigenvalue gradients, :func:`abscissa_gradient`;
* :mod:`~gyroblock.mounting.rays` — the bisection along rays (step 1's kernel, also used by steps
  2 and 3);
* :mod:`~gyroblock.mounting.margin` — :func:`mounting_margin`, :func:`mounting_margins` and the
  steps above, each a function;
* :mod:`~gyroblock.mounting.verdict` — :class:`MountingMargin`, the tolerance, :func:`verdict_words`
  and :func:`verdict_text`.
"""

from .geometry import abscissa_gradient, rotated_axes
from .margin import (
    NEAR_DEFECTIVE_KAPPA,
    REFINE_PRUNE,
    REFINE_RTOL,
    REFINE_STEPS,
    SAMPLE_SCALES,
    mounting_margin,
    mounting_margins,
)
from .rays import BISECTION_RTOL, MAX_MARGIN_RAD, SCAN_FACTOR, SCAN_MIN_RAD
from .verdict import (
    ILL_CONDITIONED_SIGMA,
    MOUNTABLE,
    NOT_MOUNTABLE,
    TOLERANCE_SIGMAS,
    MountingMargin,
    default_tolerance_deg,
    verdict_text,
    verdict_words,
)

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

# The public functions keep the package as their home (``__module__``), as when it was a single
# module: whatever names a function by its module (the "design" parameter of a step-response
# table, the title of Fig. 2) reads the same as before. The classes keep their defining modules.
for _name in __all__:
    if callable(globals()[_name]) and not isinstance(globals()[_name], type):
        globals()[_name].__module__ = __name__
del _name
