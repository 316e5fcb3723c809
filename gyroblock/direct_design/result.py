"""The result of a direct design (:class:`DesignResult`), what a failed one answers, and the
record of what the search tried (:class:`SearchRecord`, one :class:`Attempt` per strategy)."""

from __future__ import annotations

import html
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any

import numpy as np

from ..block import Block
from ..errors import GyroblockError
from ..mounting import MountingMargin, mounting_margin, verdict_text, verdict_words
from ..orientation import BlockOrientation, dcm
from ..symmetry import canonical_gyro  # re-exported: the sibling modules' one canonical form

__all__ = ["Attempt", "DesignResult", "NoDesignError", "SearchRecord", "canonical_gyro", "failed_result"]


class NoDesignError(GyroblockError, ValueError):
    """An attribute that needs a design was asked of a failed :class:`DesignResult`."""


@dataclass(frozen=True)
class Attempt:
    """What one strategy of the design search tried at one theta^2_1.

    Attributes
    ----------
    strategy : str
        One of :data:`gyroblock.direct_design.search.STRATEGIES` ("start grid", "LQR
        realization", "continuation", "phase 1", "fine grid", "given start").
    solves : int
        Solver calls made by the strategy at this point.
    found : int
        Verified optima it returned (distinct orientations, before the equal-J completion).
    outcome : str
        What was searched and what came of it, in words.
    stable_starts : int
        Stable starts the strategy had (grids and phase 1; -1 where the notion does not apply).
    source_deg : float
        The theta^2_1 continued from (continuation; NaN otherwise).
    """

    strategy: str
    solves: int
    found: int
    outcome: str
    stable_starts: int = -1
    source_deg: float = float("nan")


@dataclass(frozen=True)
class SearchRecord:
    """What the search for the design at one theta^2_1 tried, in order (see :mod:`~gyroblock.direct_design.search`).

    Attributes
    ----------
    theta21_deg : float
        The point searched.
    attempts : tuple of Attempt
        The strategies run, in order.
    mirrored_from : float or None
        When the design is the mirror image of the one at 360 - theta^2_1: that angle.
    solver_status : str
        The convergence status of the reported optimum ("" without design).
    """

    theta21_deg: float
    attempts: tuple[Attempt, ...] = ()
    mirrored_from: float | None = None
    solver_status: str = ""

    @property
    def found_by(self) -> tuple[str, ...]:
        """The strategies that found a verified optimum."""
        return tuple(a.strategy for a in self.attempts if a.found > 0)

    def attempt(self, strategy: str) -> Attempt | None:
        """The attempt of ``strategy`` (None when it did not run)."""
        return next((a for a in self.attempts if a.strategy == strategy), None)

    @property
    def status(self) -> str:
        """The record in one sentence: the solver status and how the optimum was reached, or why
        there is no design and what was searched."""
        tail = f"; mirror image of theta21 = {self.mirrored_from:.10g} deg" if self.mirrored_from is not None else ""
        if self.solver_status:
            how = [a.outcome for a in self.attempts if a.found > 0 and a.strategy not in ("start grid", "given start")]
            return "; ".join([self.solver_status, *how]) + tail
        grid = self.attempt("start grid")
        if grid is not None and grid.stable_starts > 0:  # the solver failed from stable starts
            return "; ".join(a.outcome for a in self.attempts) + tail
        return "no stable orientation found: " + "; ".join(a.outcome for a in self.attempts) + tail


@dataclass(frozen=True)
class DesignResult:
    """An optimal orientation found by :func:`gyroblock.design`.

    Angles in degrees; P, F and eigenvalues in tau = (H/A) t units.

    Attributes
    ----------
    theta21_deg : float
    theta3_deg : (3,) ndarray
        Canonical (:func:`gyroblock.symmetry.canonical_gyro`: theta_2 > 0, the gyro's two
        equivalent frames reported as one).
    theta2_deg : (3,) ndarray
        All three angles of gyro 2 (``(theta21, 0, 90)`` unless free="gyro2+gyro3").
    theta1_deg : (3,) ndarray
        Gyro 1, the block reference.
    free : str
    J : float
        Objective at the optimum (trace(P) by default); NaN when no stable orientation was found.
    P, F : (3, 3) ndarray
    eigenvalues : (3,) complex ndarray
    J_lqr : float
        The LQR lower bound of the reduced problem at theta21 (NaN for free="gyro2+gyro3").
    success : bool
        A solver converged *and* the result was verified (F Hurwitz, constraints met).
    status : str
        The solver's convergence status ("Solve_Succeeded", "Solved_To_Acceptable_Level"), or
        why there is no design and what was searched.
    sigma_min_output, sigma_min_input : float
        Smallest singular values of M (output axes) and N_in (input axes).
    min_singular_value : float
        The conditioning bound imposed (0 when off).
    weights : tuple of 3 float
    n_starts : int
        Starts solved; ``n_distinct`` distinct local optima (distinct J) among the results.
    iterations : int
        Solver iterations over all starts.
    solve_time_s : float
        Wall time of the solves (not of the start search).
    n_equal_optima : int
        Orientations of gyro 3 found with the reported J (within
        :data:`~gyroblock.direct_design.tiebreak.EQUAL_J_RTOL`), the reported one included; the
        choice among them is :func:`~gyroblock.direct_design.tiebreak.choose`.
    noise_rms_rad_s : float
        RMS error of the estimate under sensor noise, rad/s (filled by noise-aware designs, NaN
        otherwise).
    search : SearchRecord or None
        What the search tried, strategy by strategy (free="theta3"; None for the other free sets).
    template : Block or None
        The block the design was asked for (None for the float shorthand: the paper's placement);
        :attr:`block` is it with the designed angles.

    Notes
    -----
    A failed result (``success`` False) answers its numbers with NaN (J, theta3_deg, N3,
    sigma_min_*...) and raises :class:`NoDesignError` ("no design: <status>") for
    :attr:`orientation`, which has no meaning without a design.
    """

    theta21_deg: float
    theta3_deg: np.ndarray
    theta2_deg: np.ndarray
    theta1_deg: np.ndarray
    free: str
    J: float
    P: np.ndarray
    F: np.ndarray
    eigenvalues: np.ndarray
    J_lqr: float
    success: bool
    status: str
    sigma_min_output: float
    sigma_min_input: float
    min_singular_value: float
    weights: tuple[float, float, float] = (1.0, 1.0, 1.0)
    n_starts: int = 0
    n_distinct: int = 0
    iterations: int = 0
    solve_time_s: float = 0.0
    n_equal_optima: int = 0
    noise_rms_rad_s: float = float("nan")
    search: SearchRecord | None = None
    template: Block | None = None

    @property
    def block(self) -> Block:
        """The designed block (:class:`gyroblock.Block`): the block asked for (or the paper's
        placement) with the designed angles; gyro 3 free without a design."""
        angles = (tuple(self.theta1_deg), tuple(self.theta2_deg), tuple(self.theta3_deg))
        if self.template is None:
            return Block(angles)
        return Block(angles, self.template.params, self.template.convention)

    @cached_property
    def mounting(self) -> MountingMargin | None:
        """The design's mounting margin and verdict (:func:`gyroblock.mounting.mounting_margin`,
        computed when first asked for); None without a design."""
        return mounting_margin(self.orientation) if self.success else None

    @property
    def mounting_margin_deg(self) -> float:
        """The largest mounting error (deg, norm of the 9 small rotations of the gyros) that keeps
        the block stable; NaN without a design."""
        return float("nan") if self.mounting is None else self.mounting.margin_deg

    @property
    def mountable(self) -> bool:
        """The margin reaches the mounting tolerance (:func:`gyroblock.mounting.default_tolerance_deg`)."""
        return self.mounting is not None and self.mounting.mountable

    @property
    def verdict(self) -> str:
        """"mountable" or "NOT MOUNTABLE" (with ", ILL-CONDITIONED" where it applies), "no design"."""
        return verdict_words(self.mounting)

    @property
    def closed_form_gap(self) -> float:
        """J / J_lqr - 1 (0 where the LQR gain is realizable; NaN without a design or bound)."""
        return self.J / self.J_lqr - 1.0 if np.isfinite(self.J_lqr) and np.isfinite(self.J) else float("nan")

    @property
    def orientation(self) -> BlockOrientation:
        """The designed block.

        Raises
        ------
        NoDesignError
            The design failed (``success`` False).
        """
        if not self.success:
            raise NoDesignError(f"no design: {self.status}")
        return BlockOrientation(tuple(self.theta1_deg), tuple(self.theta2_deg), tuple(self.theta3_deg))

    @property
    def N3(self) -> np.ndarray:
        """N^3 of gyro 3: rows its output, input and spin axes in the body frame U (NaN without a design)."""
        if not self.success or not np.all(np.isfinite(self.theta3_deg)):
            return np.full((3, 3), np.nan)
        return dcm(self.theta3_deg)

    def replace(self, **changes: Any) -> DesignResult:
        """A copy with some fields changed."""
        return replace(self, **changes)

    def _summary(self) -> list[tuple[str, str]]:
        def ang(v: np.ndarray) -> str:
            return "(" + ", ".join(f"{x:.4f}" for x in np.asarray(v, float)) + ") deg"

        rows = [("free", self.free), ("theta21", f"{self.theta21_deg:.4f} deg")]
        if self.free == "gyro2+gyro3":
            rows.append(("theta2", ang(self.theta2_deg)))
        if not self.success:
            return rows + [("no design", self.status)]
        gap = self.closed_form_gap
        rows += [
            ("theta3", ang(self.theta3_deg)),
            ("J", f"{self.J:.6g}" + (f" (J_lqr {self.J_lqr:.6g}, gap {gap:.3g})" if np.isfinite(self.J_lqr) else "")),
            ("sigma_min(M), sigma_min(N_in)", f"{self.sigma_min_output:.4g}, {self.sigma_min_input:.4g}"),
            ("max Re eig(F)", f"{float(np.max(np.real(self.eigenvalues))):.4g} (tau units)"),
            ("status", self.status),
        ]
        if self.n_equal_optima > 0:  # 0: not counted (a design for another criterion than J alone)
            rows.insert(-1, ("orientations of equal J", f"{self.n_equal_optima} (the reported one included)"))
        if self.mounting is not None:
            rows.insert(5, ("mounting", verdict_text(self.mounting)))
        if np.isfinite(self.noise_rms_rad_s):
            rows.append(("noise RMS", f"{self.noise_rms_rad_s:.4g} rad/s"))
        return rows

    def __repr__(self) -> str:
        return "DesignResult(" + ", ".join(f"{k}: {v}" for k, v in self._summary()) + ")"

    def _repr_html_(self) -> str:
        body = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th><td style='text-align:left'>"
                       f"{html.escape(v)}</td></tr>" for k, v in self._summary())
        return f"<table><caption>DesignResult</caption>{body}</table>"


def failed_result(problem: Any, status: str, J_lqr: float, n_starts: int = 0, iterations: int = 0,
                  search: SearchRecord | None = None) -> DesignResult:
    """A result without design: ``success`` False, ``status`` saying why, NaN numbers."""
    nan3 = np.full(3, np.nan)
    nan33 = np.full((3, 3), np.nan)
    return DesignResult(
        theta21_deg=float(problem.theta2[0]), theta3_deg=nan3, theta2_deg=np.asarray(problem.theta2, float).copy(),
        theta1_deg=np.asarray(problem.theta1, float).copy(), free=problem.free, J=float("nan"), P=nan33, F=nan33,
        eigenvalues=np.full(3, np.nan + 0j), J_lqr=J_lqr, success=False, status=status,
        sigma_min_output=float("nan"), sigma_min_input=float("nan"), min_singular_value=problem.bound,
        weights=problem.weights, n_starts=n_starts, iterations=iterations, search=search,
    )
