"""The result of a mounting margin and its verdict: :class:`MountingMargin`, the tolerance, the words.

The verdict is :data:`MOUNTABLE` when the margin reaches the tolerance, by default
:func:`default_tolerance_deg` (:data:`TOLERANCE_SIGMAS` times the reference budget's
misalignment, the account in :mod:`gyroblock.mounting`); :func:`verdict_words` says it in a few
words for a table column, :func:`verdict_text` in a line for the CLI, both flagging an
ill-conditioned block (:data:`ILL_CONDITIONED_SIGMA`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..error_budget import ErrorBudget
from ..errors import InvalidParameterError

__all__ = [
    "ILL_CONDITIONED_SIGMA",
    "MOUNTABLE",
    "NOT_MOUNTABLE",
    "TOLERANCE_SIGMAS",
    "MountingMargin",
    "default_tolerance_deg",
    "format_angle",
    "verdict_text",
    "verdict_words",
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
#: the default tolerance in standard deviations of the reference budget's misalignment (:mod:`gyroblock.mounting`)
TOLERANCE_SIGMAS = 3.0


def default_tolerance_deg() -> float:
    """:data:`TOLERANCE_SIGMAS` x the reference budget's misalignment, degrees (3 x 1 arcmin = 0.05 deg)."""
    return TOLERANCE_SIGMAS * ErrorBudget.reference().misalignment_arcmin / 60.0


@dataclass(frozen=True)
class MountingMargin:
    """How large a mounting error a block's stability survives (:func:`~gyroblock.mounting.mounting_margin`).

    Angles in degrees; the norm of a mounting error is the Euclidean norm of its 9 angles (rad or
    deg alike). Eigenvalues in tau = (H/A) t units.

    Attributes
    ----------
    margin_deg : float
        The margin: the nearest destabilizing mounting error found (:mod:`gyroblock.mounting`). 0 for an
        unstable or singular block, inf when none was found up to :data:`~gyroblock.mounting.MAX_MARGIN_RAD`.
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
        Norms of the sampling check in units of the margin (:data:`~gyroblock.mounting.SAMPLE_SCALES`).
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


def format_angle(deg: float) -> str:
    """An angle for a sentence: degrees, with arc-minutes or arc-seconds below 1 deg; "more than 180 deg" for inf."""
    if not math.isfinite(deg):
        return "more than 180 deg"
    if deg >= 1.0 or deg == 0.0:
        return f"{deg:.3g} deg"
    if deg * 60.0 >= 1.0:
        return f"{deg:.3g} deg ({deg * 60.0:.3g} arcmin)"
    return f"{deg:.3g} deg ({deg * 3600.0:.3g} arcsec)"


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
    tol = format_angle(margin.tolerance_deg)
    if not margin.stable:
        text = f"{margin.verdict}: {margin.reason}"
    elif margin.mountable:
        text = f"{margin.verdict}: stable for every mounting error up to {format_angle(margin.margin_deg)} (tolerance {tol})"
        if math.isfinite(margin.margin_deg):
            text += f"; beyond, {margin.reason.split(': ', 1)[-1]}"
    else:
        text = f"{margin.verdict}: {margin.reason}, below the mounting tolerance {tol}"
    if margin.ill_conditioned:
        which = "M" if margin.sigma_min_output <= margin.sigma_min_input else "N_in"
        s = min(margin.sigma_min_output, margin.sigma_min_input)
        text += f"; ILL-CONDITIONED: sigma_min({which}) = {s:.2g} < {ILL_CONDITIONED_SIGMA:g}"
    return text
