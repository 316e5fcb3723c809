"""Reproduction audit: every number printed in the paper beside the project's, in both conventions.

:func:`audit` computes, for each printed number (:mod:`gyroblock.paper_data`), the project's
value in the physical and in the paper-printed convention (where the convention matters), compares
each with the printed value by a stated test (:class:`Check`: absolute or relative tolerance, a
bound, a sign) and derives the status from that test — ``"reproduced"`` or ``"differs"`` — never
typed in. The reason column says why, with the numbers that explain it; ``verdict`` says in
which convention a number is reproduced (the one status column of the LaTeX/Markdown excerpt,
where each reason is printed once as a numbered note).

The paper: V. V. Aleshkin, "Optimization of the orientation of rate gyroscopes in a block with
algorithmic compensation of their errors" (Saratov State Technical University; Russian
original). Its printed numbers are :mod:`gyroblock.paper_data`.

One function per section of the paper builds that section's rows: :func:`riccati_rows` (A_ij at
140 deg), :func:`n3_rows` (the printed N^3), :func:`euler_rows` (its Euler angles (12)),
:func:`best_orientation_rows` (theta^3 at 220 deg), :func:`band_rows` (the existence band),
:func:`claim_rows` (the Section 3 claims, one definition per claim in :data:`CLAIMS`, also
behind :func:`claims_table`), :func:`classic_error_rows` (which reading of a gyro gives the
printed 3.3 %, from :func:`classic_error_candidates`) and :func:`parameter_rows` (the
simulation parameters).

Tolerances (module constants) follow the printed precision: four decimals for A_ij and N^3,
three for the Euler angles, the paper's 10 deg steps for the band, "about" (25 %) for the
Section 3 claims, half a unit of the last printed digit for the 3.3 % candidates, and an
order-of-magnitude bound for the static error, which the paper calls "only computational".
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import paper_data as pdat
from ..conventions import CONVENTIONS, convention_setup
from ..direct_design import design
from ..errors import InvalidParameterError
from ..experiments import simulate_step
from ..model import controllability_rank, reduced_system
from ..orientation import PAPER_PRINTED_GYRO1_DEG, BlockOrientation, dcm, euler_from_dcm
from ..paper_method import evaluate_orientation, paper_route, realizable_bands
from ..simulation import Simulation, describe_orientation, last_exit_time, simulate, step_profile
from ..validation import positive_scalar
from .schema import Excerpt
from .table_io import FORMATS, table_metadata, write_table

__all__ = [
    "AUDIT_COLUMNS", "AUDIT_EXCERPT", "CLAIMS", "CONVENTION_LABELS", "Audit", "Check", "Claim", "Relabelling",
    "audit", "band_rows", "best_orientation_rows", "best_relabelling", "claim_rows", "claims_table",
    "classic_error_candidates", "classic_error_rows", "euler_rows", "n3_rows", "parameter_rows", "riccati_rows",
    "status_counts", "write_audit",
]

#: the two project columns
CONVENTION_LABELS = {"physical": "physical", "paper-printed": "paper_printed"}

#: columns of :attr:`Audit.table`
AUDIT_COLUMNS = [
    "section", "quantity", "printed", "physical", "paper_printed", "check", "physical_status",
    "paper_printed_status", "status", "verdict", "reason",
]

#: entries of A_ij and N^3 are printed with four decimals
TOL_4_DECIMALS = 5e-4
#: Euler angles printed with three decimals; 0.05 deg also covers the 4-digit rounding of N^3
TOL_ANGLE_DEG = 0.05
#: the paper solved (10)-(12) at 10 deg steps of theta^2_1
TOL_BAND_DEG = 10.0
#: "about 4 times", "after 1.31e-2 s", "3.3 %": relative tolerance of the Section 3 claims
TOL_CLAIM_REL = 0.25
#: static error "of order 1e-7 %": reproduced when the project's is at most 10 times that
STATIC_ERROR_FACTOR = 10.0
#: simulation parameters must be the same numbers
TOL_EXACT_REL = 1e-12
#: the printed 3.3 % has two significant digits: a candidate reading matches within half a unit of the last
TOL_CLASSIC_PRINTED = 0.05
#: Fig. 3's windows: x_j over 0..2.4e-2 s, the gyro's classic reading over 0..6e-2 s
FIG3_X_WINDOW_S = 2.4e-2
FIG3_GYRO_WINDOW_S = 6.0e-2


@dataclass(frozen=True)
class Check:
    """How a project value is compared with the printed one.

    Attributes
    ----------
    kind : {"abs", "rel", "angle", "le_factor", "lt"}
        ``abs``: |v - p| <= tol; ``rel``: |v - p| <= tol |p|; ``angle``: |wrap(v - p)| <= tol
        (degrees, modulo 360); ``le_factor``: |v| <= tol |p| (an upper bound); ``lt``: v < p.
    tol : float
    """

    kind: str
    tol: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("abs", "rel", "angle", "le_factor", "lt"):
            raise InvalidParameterError(f"kind must be one of abs, rel, angle, le_factor, lt, got {self.kind!r}")

    def passes(self, printed: float, value: float) -> bool:
        """True when ``value`` reproduces ``printed``; False for NaN (no project value)."""
        if not (math.isfinite(printed) and math.isfinite(value)):
            return False
        if self.kind == "abs":
            return abs(value - printed) <= self.tol
        if self.kind == "rel":
            return abs(value - printed) <= self.tol * abs(printed)
        if self.kind == "angle":
            return abs((value - printed + 180.0) % 360.0 - 180.0) <= self.tol
        if self.kind == "le_factor":
            return abs(value) <= self.tol * abs(printed)
        return value < printed

    def describe(self) -> str:
        return {
            "abs": f"|project - printed| <= {self.tol:g}",
            "rel": f"|project - printed| <= {self.tol:g} |printed|",
            "angle": f"|project - printed| <= {self.tol:g} deg (mod 360)",
            "le_factor": f"|project| <= {self.tol:g} x printed",
            "lt": "project < printed",
        }[self.kind]


def _status(ok: bool) -> str:
    return "reproduced" if ok else "differs"


@dataclass(frozen=True)
class Relabelling:
    """The signed row permutation of a printed N^3 closest to a computed admissible branch.

    Attributes
    ----------
    perm : tuple of int
        Row k of the relabelled matrix is ``signs[k]`` times printed row ``perm[k]`` (0-based).
    signs : tuple of int
    distance : float
        max |relabelled - branch| over the entries (inf when there is no admissible branch).
    N3 : (3, 3) ndarray
        The relabelled matrix.
    branch_theta3_deg : (3,) ndarray
        Euler angles of the nearest branch.
    """

    perm: tuple[int, int, int]
    signs: tuple[int, int, int]
    distance: float
    N3: np.ndarray
    branch_theta3_deg: np.ndarray

    @property
    def description(self) -> str:
        names = ("output", "input", "spin")
        parts = [f"{names[k]} axis = {'+' if self.signs[k] > 0 else '-'}printed row {self.perm[k] + 1}" for k in range(3)]
        return ", ".join(parts)


def best_relabelling(N3_printed: Any, theta21_deg: float, convention: str) -> Relabelling:
    """The proper signed row permutation of ``N3_printed`` nearest an admissible closed-form branch.

    Tries the 24 signed permutations with det = +1 against every admissible branch of
    :func:`gyroblock.paper_route` at ``theta21_deg`` in ``convention``.
    """
    N = np.asarray(N3_printed, float)
    branches = paper_route(theta21_deg, convention).admissible_branches
    best = Relabelling((0, 1, 2), (1, 1, 1), math.inf, N.copy(), np.full(3, np.nan))
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            M = np.diag(signs) @ N[list(perm)]
            if np.linalg.det(M) < 0:
                continue
            for b in branches:
                d = float(np.max(np.abs(M - b.N3)))
                if d < best.distance:
                    best = Relabelling(tuple(perm), tuple(signs), d, M, np.asarray(b.theta3_deg, float))
    return best


def _nearest_branch(N: np.ndarray, theta21_deg: float, convention: str) -> tuple[np.ndarray, np.ndarray, float]:
    """(N3, theta3) of the admissible branch nearest N (max-abs), and the distance; NaN if none."""
    branches = paper_route(theta21_deg, convention).admissible_branches
    if not branches:
        return np.full((3, 3), np.nan), np.full(3, np.nan), math.nan
    d = [float(np.max(np.abs(N - b.N3))) for b in branches]
    b = branches[int(np.argmin(d))]
    return b.N3, np.asarray(b.theta3_deg, float), min(d)


def _angle_dist(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs((np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0)))


def _nearest_theta3(printed: np.ndarray, theta21_deg: float, convention: str) -> tuple[np.ndarray, str]:
    """The J-optimal theta^3 nearest the printed one: an admissible branch, else the NLP design."""
    branches = paper_route(theta21_deg, convention).admissible_branches
    if branches:
        th = [np.asarray(b.theta3_deg, float) for b in branches]
        k = int(np.argmin([_angle_dist(t, printed) for t in th]))
        return th[k], f"nearest of {len(th)} admissible closed-form branches"
    kw = {} if convention == "physical" else {"weights": (0.0, 1.0, 1.0), "gyro1_deg": PAPER_PRINTED_GYRO1_DEG}
    d = design(theta21_deg, **kw)
    if not d.success:
        return np.full(3, np.nan), f"no design ({d.status})"
    return np.asarray(d.theta3_deg, float), f"direct NLP design (no admissible branch), J = {d.J:.4g} vs J_lqr = {d.J_lqr:.4g}"


@dataclass(frozen=True, eq=False)
class Audit:
    """Result of :func:`audit`.

    Attributes
    ----------
    table : DataFrame
        Columns :data:`AUDIT_COLUMNS`, one row per printed number.
    simulations : dict
        convention -> the step response (:class:`gyroblock.simulation.Simulation`) behind the Sec. 3 rows.
    designs : dict
        convention -> (theta21_deg, theta3_deg) simulated.
    relabelling : Relabelling
        Of the printed N^3 at 140 deg in the paper-printed convention.
    bands : dict
        convention -> realizable bands of theta^2_1 (first, last), on the scan grid.
    classic_candidates : DataFrame
        Every candidate reading of the classic error (:func:`classic_error_candidates`).
    parameters : dict
    """

    table: pd.DataFrame
    simulations: dict[str, Any] = field(default_factory=dict)
    designs: dict[str, tuple[float, np.ndarray]] = field(default_factory=dict)
    relabelling: Relabelling | None = None
    bands: dict[str, list[tuple[float, float]]] = field(default_factory=dict)
    classic_candidates: pd.DataFrame = field(default_factory=pd.DataFrame)
    parameters: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """Counts of statuses, the quantity -> status map and the 3.3 % finding (JSON-ready)."""
        c = self.classic_candidates
        match = c[c.matches_printed] if len(c) else c
        return {"counts": status_counts(self.table),
                "status": dict(zip(self.table["quantity"], self.table["status"])),
                "classic_error_matches": [] if not len(match) else
                [{k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in r.items()}
                 for r in match[["convention", "orientation", "gyro", "reading", "value_pct"]].to_dict("records")]}


def status_counts(table: pd.DataFrame) -> dict[str, int]:
    """Number of rows per overall status."""
    return {k: int(v) for k, v in table["status"].value_counts().sort_index().items()}


def _verdict(ok_ph: bool, ok_pp: bool) -> str:
    if ok_ph and ok_pp:
        return "reproduced (both)"
    if ok_ph:
        return "reproduced (physical)"
    if ok_pp:
        return "reproduced (paper-printed)"
    return "differs"


def _row(section: str, quantity: str, printed: float, physical: float, paper_printed: float, check: Check,
         reason: str) -> dict[str, Any]:
    ok_ph = check.passes(printed, physical)
    ok_pp = check.passes(printed, paper_printed)
    return {
        "section": section, "quantity": quantity, "printed": float(printed), "physical": float(physical),
        "paper_printed": float(paper_printed), "check": check.describe(), "physical_status": _status(ok_ph),
        "paper_printed_status": _status(ok_pp), "status": _status(ok_ph or ok_pp), "verdict": _verdict(ok_ph, ok_pp),
        "reason": reason,
    }


def _band_limits(bands: list[tuple[float, float]]) -> tuple[float, float]:
    if not bands:
        return math.nan, math.nan
    lo, hi = max(bands, key=lambda b: (b[1] - b[0]) % 360.0)
    return float(lo), float(hi)


# --------------------------------------------------------------------------------------------
# Section 2


def riccati_rows(routes: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The printed A_ij at 140 deg against the stabilizing Riccati solution (9) of each convention."""
    sec = "Sec. 2: Riccati (9) at theta21 = 140 deg, a_j = 1"
    dev = {c: float(np.max(np.abs(routes[c].A - pdat.EXAMPLE_A))) for c in CONVENTIONS}
    reason = (f"paper-printed convention (gyro 1 turned 180 deg about its output axis, a_1 = 0, i.e. y1' = +y2 and no "
              f"a_1 term) matches all six to {dev['paper-printed']:.1e}; the physical convention (y1' = -y2 from (1), (4), "
              f"which (7) and (9) are written for, full (8)) gives A11 = {routes['physical'].A[0, 0]:.4f} "
              f"(max deviation {dev['physical']:.3g}): the printed A_ij solve (9) only in the paper-printed reading")
    return [_row(sec, name, pdat.EXAMPLE_A[i, j], routes["physical"].A[i, j], routes["paper-printed"].A[i, j],
                 Check("abs", TOL_4_DECIMALS), reason)
            for name, (i, j) in zip(("A11", "A22", "A33", "A12", "A13", "A23"),
                                    ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)))]


def n3_rows(physical_band: tuple[float, float]) -> tuple[list[dict[str, Any]], Relabelling]:
    """The printed N^3 at 140 deg: against the nearest admissible branch, relabelled, and its stability."""
    sec = "Sec. 2: printed N^3 at theta21 = 140 deg"
    t_ex = pdat.EXAMPLE_THETA21_DEG
    N = pdat.EXAMPLE_N3
    near = {c: _nearest_branch(N, t_ex, c) for c in CONVENTIONS}
    rel = {c: best_relabelling(N, t_ex, c) for c in CONVENTIONS}
    chk = {c: evaluate_orientation(t_ex, N3=N, convention=c) for c in CONVENTIONS}
    rl = rel["paper-printed"]
    reason = (f"no admissible closed-form branch at 140 deg in the physical convention (its realizable band is "
              f"{physical_band[0]:g}..{physical_band[1]:g} deg); the nearest paper-printed branch is "
              f"{near['paper-printed'][2]:.3g} away (max entry). As printed (rows = output, input, spin axes) N^3 makes "
              f"the inverse problem unstable (max Re eig F = {np.max(chk['physical'].eigenvalues.real):+.3g} physical, "
              f"{np.max(chk['paper-printed'].eigenvalues.real):+.3g} paper-printed). Relabelled ({rl.description}) it "
              f"matches a computed admissible branch to {rl.distance:.1e}: the paper's matrix appears to list the input "
              "axis before the output axis, one of them reversed")
    rows = [_row(sec, f"n3_{i + 1}{j + 1}", N[i, j], near["physical"][0][i, j], near["paper-printed"][0][i, j],
                 Check("abs", TOL_4_DECIMALS), reason) for i in range(3) for j in range(3)]
    dist = {c: rel[c].distance if math.isfinite(rel[c].distance) else math.nan for c in CONVENTIONS}  # NaN: no branch
    rows.append(_row(sec, "distance of the relabelled printed N^3 to an admissible branch", 0.0, dist["physical"],
                     dist["paper-printed"], Check("abs", 1e-4),
                     f"best proper signed row permutation of the printed matrix: {rl.description} (paper-printed); "
                     f"distance {rl.distance:.1e} <= 1e-4 (four printed decimals); in the physical convention there is "
                     "no branch at 140 deg"))
    rows.append(_row(sec, "max Re eig F of the printed N^3 (an optimum must be stable: < 0)", 0.0,
                     float(np.max(chk["physical"].eigenvalues.real)), float(np.max(chk["paper-printed"].eigenvalues.real)),
                     Check("lt"), "taken literally the printed N^3 gives an unstable inverse problem in both conventions "
                                  "(evaluate_orientation); see the relabelling row"))
    return rows, rl


def euler_rows(relabelling: Relabelling) -> list[dict[str, Any]]:
    """The printed Euler angles (12) at 140 deg: against the J-optimal theta^3, and against the printed N^3."""
    sec = "Sec. 2: Euler angles (12) of gyro 3 at theta21 = 140 deg"
    t_ex = pdat.EXAMPLE_THETA21_DEG
    th_printed = pdat.EXAMPLE_THETA3_DEG
    th_of_N = euler_from_dcm(pdat.EXAMPLE_N3, tol=1e-3)
    opt = {c: _nearest_theta3(th_printed, t_ex, c) for c in CONVENTIONS}
    rows = [_row(sec, f"theta3_{k + 1} (deg)", th_printed[k], opt["physical"][0][k], opt["paper-printed"][0][k],
                 Check("angle", TOL_ANGLE_DEG),
                 f"project: the J-optimal theta^3 at 140 deg nearest the printed one (physical: {opt['physical'][1]}; "
                 f"paper-printed: {opt['paper-printed'][1]}). The printed angles are those of the printed, mislabelled "
                 f"matrix (next rows); the relabelled matrix is the branch "
                 f"{np.round(relabelling.branch_theta3_deg, 3).tolist()} deg") for k in range(3)]
    rows += [_row(sec, f"theta3_{k + 1} (deg) from the printed N^3 by (12)", th_printed[k], th_of_N[k], th_of_N[k],
                  Check("angle", TOL_ANGLE_DEG),
                  f"internal consistency, independent of the convention: (12) applied to the printed N^3 gives "
                  f"{np.round(th_of_N, 3).tolist()} deg (largest difference {_angle_dist(th_of_N, th_printed):.3f} deg, "
                  "a little more than the 4-digit rounding of N^3 explains, within the check)") for k in range(3)]
    return rows


def best_orientation_rows() -> list[dict[str, Any]]:
    """The printed 'best' theta^3 at 220 deg: against the J-optimal one, and its stability as printed."""
    sec = "Sec. 3: best orientation theta^3 at theta21 = 220 deg"
    t_best = pdat.BEST_THETA21_DEG
    bt = pdat.BEST_THETA3_DEG
    opt = {c: _nearest_theta3(bt, t_best, c) for c in CONVENTIONS}
    chk = {c: evaluate_orientation(t_best, theta3_deg=bt, convention=c) for c in CONVENTIONS}
    rel = best_relabelling(dcm(bt), t_best, "paper-printed")
    rows = [_row(sec, f"theta3_{k + 1} (deg)", bt[k], opt["physical"][0][k], opt["paper-printed"][0][k],
                 Check("angle", TOL_ANGLE_DEG),
                 f"project: the J-optimal theta^3 at 220 deg nearest the printed one (physical: {opt['physical'][1]}; "
                 f"paper-printed: {opt['paper-printed'][1]}). The printed angles, taken literally, make the inverse "
                 f"problem unstable (max Re eig F = {np.max(chk['physical'].eigenvalues.real):+.3g} physical, "
                 f"{np.max(chk['paper-printed'].eigenvalues.real):+.3g} paper-printed); unlike N^3 at 140 deg, no "
                 f"relabelling of their rows reaches a branch (best distance {rel.distance:.2g})") for k in range(3)]
    rows.append(_row(sec, "max Re eig F of the printed theta^3 (< 0 for a usable orientation)", 0.0,
                     float(np.max(chk["physical"].eigenvalues.real)), float(np.max(chk["paper-printed"].eigenvalues.real)),
                     Check("lt"), "the printed best orientation is unstable as printed in both conventions "
                                  "(evaluate_orientation)"))
    return rows


def band_rows(bands: Mapping[str, list[tuple[float, float]]], step: float) -> list[dict[str, Any]]:
    """The printed existence band 140..220 deg against the realizable bands, and rank W at 0 deg."""
    sec = "Sec. 2: existence band 140 <= theta21 <= 220 deg (180 excluded)"
    limits = {c: _band_limits(bands[c]) for c in CONVENTIONS}
    rows = [_row(sec, label, printed, limits["physical"][k], limits["paper-printed"][k], Check("abs", TOL_BAND_DEG),
                 f"realizable bands on a {step:g} deg grid: physical {bands['physical']}, paper-printed "
                 f"{bands['paper-printed']} (first, last realizable angle); the paper's 10 deg steps cannot resolve "
                 "137 vs 140 deg. With a_1 = 0 the physical reduced system at theta equals the paper-printed one at "
                 "theta + 180 deg (y2 -> -y2): the physical band is the paper-printed one moved by 180 deg")
            for k, (label, printed) in enumerate((("lower edge (deg)", pdat.PRINTED_BAND_DEG[0]),
                                                  ("upper edge (deg)", pdat.PRINTED_BAND_DEG[1])))]
    ranks = {}
    for c in CONVENTIONS:
        g1, w = convention_setup(c)
        ranks[c] = controllability_rank(reduced_system(BlockOrientation.paper(0.0, (0.0, 45.0, 0.0), g1), w))
    rows.append(_row(sec, "rank W at theta21 = 0", 1.0, float(ranks["physical"]), float(ranks["paper-printed"]),
                     Check("abs", 0.0), "rank [b, Cb, C^2 b] of the reduced system (7) at theta21 = 0: no solution there"))
    return rows


# --------------------------------------------------------------------------------------------
# Section 3: the claims


def _settle_2pct(sim: Simulation) -> float:
    return float(np.max(sim.settling_time_2pct_s))


def _one_pct(sim: Simulation) -> float:
    return last_exit_time(sim.t, np.max(np.abs(sim.x - sim.omega) / np.abs(sim.omega[-1]), axis=1), 0.01)


def _err_at_claim(sim: Simulation) -> float:
    k = int(np.searchsorted(sim.t, pdat.SETTLED_AFTER_S))
    if k >= sim.t.size:
        return math.nan
    return float(np.max(np.abs(sim.x[k] - sim.omega[k]) / np.abs(sim.omega[-1]))) * 100.0


def _each(sims: Mapping[str, Simulation], f: Callable[[Simulation], str]) -> str:
    return "; ".join(f"{c}: {f(s)}" for c, s in sims.items())


def _speedup_reason(sims: Mapping[str, Simulation]) -> str:
    g = next(iter(sims.values())).params[0]
    rate = _each(sims, lambda s: f"{-float(np.max(s.eigenvalues.real)):.0f} 1/s")
    r2 = _each(sims, lambda s: f"{s.settling_ratio_2pct:.2f}")
    return (f"ratio of the slowest gyro's 5 % settling time to the slowest x_j's. x decays at the slowest eigenvalue of "
            f"F times H/A ({rate}), the gyros' own transient at c/(2A) = {g.c / (2 * g.A):.0f} 1/s; the ratio depends "
            f"on the orientation and the band (2 % band: {r2}), which the paper does not state")


def _settled_reason(sims: Mapping[str, Simulation]) -> str:
    one = _each(sims, lambda s: f"{_one_pct(s):.4g} s")
    at = _each(sims, lambda s: f"{_err_at_claim(s):.3g} %")
    return (f"project: max_j 2 % settling time of x_j; 'practically exactly' is not quantified in the paper (1 % band: "
            f"{one}; max_j |x_j - w_j|/w_j at 1.31e-2 s: {at})")


def _static_reason(sims: Mapping[str, Simulation]) -> str:
    tol = _each(sims, lambda s: f"rtol {s.rtol:g}, atol {s.atol:g}")
    return (f"with exact signals x = w solves (2): the static error is the integration error only ({tol}), as the paper "
            "says ('only computational'); the error dynamics (3) are contracting, so errors made during the transient "
            "decay. The paper's 1e-7 % is its integrator's, so the check is an upper bound of its order of magnitude")


def _classic_reason(sims: Mapping[str, Simulation]) -> str:
    parts = []
    for c, s in sims.items():
        w = s.omega[-1]
        n2, n3 = s.orientation.input_axes[0], s.orientation.spin_axes[0]
        b = float(s.beta[-1, 0])
        tilt = (np.cos(b) - 1.0 + np.sin(b) * (n3 @ w) / (n2 @ w)) * 100.0
        parts.append(f"{c}: steady beta_1 = {np.degrees(b):.3f} deg, first-order prediction {tilt:.3g} %, all gyros "
                     + ", ".join(f"{v:.3g}" for v in s.classic_error_pct) + " %")
    return ("steady gimbal angle beta ~ -H n2.w / kappa tilts the input axis towards the spin axis: error ~ cos(beta) - 1 "
            "+ sin(beta) (n3.w)/(n2.w), plus the small B term; it scales with H |w| / kappa and the gyro's spin-axis "
            "component of w (" + "; ".join(parts) + "). Which reading gives 3.3 %: see the next row")


@dataclass(frozen=True)
class Claim:
    """One claim of the paper's Section 3, compared with a step response.

    Attributes
    ----------
    quantity : str
        The claim as an audit row's quantity.
    printed_name : str
        Name of the paper's number in :mod:`gyroblock.paper_data` (read when used: :attr:`printed`).
    check : Check
    value : callable
        ``Simulation -> float``: the project's value.
    paper_text : str
        The printed claim, for :func:`claims_table`.
    project_text : callable
        ``Simulation -> str``: the project's value in words.
    reason : callable
        ``{label: Simulation} -> str``: why the values are what they are, with the numbers.
    """

    quantity: str
    printed_name: str
    check: Check
    value: Callable[[Simulation], float]
    paper_text: str
    project_text: Callable[[Simulation], str]
    reason: Callable[[Mapping[str, Simulation]], str]

    @property
    def printed(self) -> float:
        """The paper's number (:mod:`gyroblock.paper_data`)."""
        return float(getattr(pdat, self.printed_name))


#: the Section 3 claims, one definition each (the audit's rows and :func:`claims_table`)
CLAIMS = (
    Claim("x settles ~4 times faster than the gyros (ratio)", "SPEEDUP_CLAIM", Check("rel", TOL_CLAIM_REL),
          lambda s: float(s.settling_ratio), f"{pdat.SPEEDUP_CLAIM:g}x",
          lambda s: f"{s.settling_ratio:.2f}x (5 % band), {s.settling_ratio_2pct:.2f}x (2 % band)", _speedup_reason),
    Claim("x practically exact after t (s)", "SETTLED_AFTER_S", Check("rel", TOL_CLAIM_REL), _settle_2pct,
          f"{pdat.SETTLED_AFTER_S:g} s",
          lambda s: f"2 % settling {_settle_2pct(s):.4g} s; max_j |x_j - w_j|/w_j at 1.31e-2 s = {_err_at_claim(s):.3g} %",
          _settled_reason),
    Claim("static error of x (%)", "STATIC_ERROR_PCT_CLAIM", Check("le_factor", STATIC_ERROR_FACTOR),
          lambda s: float(np.max(np.abs(s.static_error_pct))), f"{pdat.STATIC_ERROR_PCT_CLAIM:g} %",
          lambda s: f"max |static error| = {np.max(np.abs(s.static_error_pct)):.2g} % (rtol {s.rtol:g}, atol {s.atol:g})",
          _static_reason),
    Claim("classic reading error of a gyro (%) (gyro 1)", "CLASSIC_ERROR_PCT_CLAIM", Check("rel", TOL_CLAIM_REL),
          lambda s: float(abs(s.classic_error_pct[0])), f"{pdat.CLASSIC_ERROR_PCT_CLAIM:g} %",
          lambda s: f"{s.classic_error_pct[0]:.3g} % at steady state (gyros: "
                    + ", ".join(f"{v:.3g}" for v in s.classic_error_pct) + " %)", _classic_reason),
)

SEC3 = "Sec. 3: simulation of the gyros (1) and of the onboard algorithm (2)"


def claim_rows(sims: Mapping[str, Simulation], where: str = "") -> list[dict[str, Any]]:
    """The Section 3 claims (:data:`CLAIMS`) against the physical and paper-printed step responses."""
    suffix = f" ({where})" if where else ""
    return [_row(SEC3, c.quantity, c.printed, c.value(sims["physical"]), c.value(sims["paper-printed"]), c.check,
                 c.reason(sims) + suffix) for c in CLAIMS]


def claims_table(sim: Simulation, gyro: int = 0) -> pd.DataFrame:
    """The paper's Sec. 3 claims beside what ``sim`` (a step response) gives, with the reasons.

    The same claims, values and reasons as the audit's Section 3 rows (:data:`CLAIMS`), for one
    step response.

    Parameters
    ----------
    sim : Simulation
        A step response (e.g. :func:`gyroblock.simulate_step`).
    gyro : int
        Index (0-based) of the gyro whose classic reading is compared (the paper shows one gyro).

    Returns
    -------
    pandas.DataFrame
        Columns ``claim, paper, project, reason``.
    """
    if not isinstance(sim, Simulation) or not sim.profile.is_step:
        raise InvalidParameterError("claims_table needs a step response (a Simulation with sim.profile.is_step)")
    if isinstance(gyro, bool) or gyro not in (0, 1, 2):
        raise InvalidParameterError(f"gyro must be 0, 1 or 2, got {gyro!r}")
    rows = []
    for c in CLAIMS:
        text = c.project_text(sim)
        quantity = c.quantity
        if c is CLAIMS[3] and gyro != 0:
            quantity = c.quantity.replace("(gyro 1)", f"(gyro {gyro + 1})")
            text = f"{sim.classic_error_pct[gyro]:.3g} % at steady state (gyros: " + \
                ", ".join(f"{v:.3g}" for v in sim.classic_error_pct) + " %)"
        rows.append((quantity, c.paper_text, text, c.reason({"this run": sim})))
    return pd.DataFrame(rows, columns=["claim", "paper", "project", "reason"])


# --------------------------------------------------------------------------------------------
# Section 3: which reading gives the printed 3.3 %


def classic_error_candidates(sims: Mapping[tuple[str, str], Simulation],
                             window_s: float = FIG3_GYRO_WINDOW_S) -> pd.DataFrame:
    """Every candidate reading of a gyro's classic error, beside the printed 3.3 %.

    Parameters
    ----------
    sims : mapping
        (convention, orientation label) -> step response. Only the gyros' signals are read
        (they do not depend on the onboard algorithm).
    window_s : float
        Fig. 3's window of the gyro's classic reading (0..6e-2 s).

    Returns
    -------
    DataFrame
        One row per (convention, orientation, gyro, reading): ``input_rate_fraction`` =
        |n^i_2 . w| / max_j |w_j| (a small fraction makes a relative error large), the reading
        ``value_pct`` = 100 (x*_i - n^i_2 . w) / (n^i_2 . w) at steady state ("steady"), its
        largest value over [0, window_s] ("peak in 0-60 ms", on the output grid) and its value
        at window_s ("at 60 ms"), ``at_s`` where it is read, and ``matches_printed`` = |value -
        3.3| <= :data:`TOL_CLASSIC_PRINTED`. A gyro that reads the same in several orientations
        (gyro 1 depends only on the convention, gyro 2 only on theta^2_1) is listed once.
    """
    rows = []
    seen = set()
    ms = f"{window_s * 1e3:g} ms"
    for (conv, label), s in sims.items():
        w_in = s.omega_input[-1]
        scale = float(np.max(np.abs(s.omega[-1])))
        win = s.t <= window_s * (1 + 1e-12)
        k_end = int(np.flatnonzero(win)[-1])
        for i in range(3):
            rel = (s.x_classic[:, i] - w_in[i]) / w_in[i] * 100.0
            kp = int(np.argmax(np.where(win, rel, -np.inf)))
            key = (conv, tuple(np.round(s.orientation.dcms[i].ravel(), 12)))
            if key in seen:
                continue
            seen.add(key)
            for reading, v, at in (("steady", float(s.classic_error_pct[i]), math.inf),
                                   (f"peak in 0-{ms}", float(rel[kp]), float(s.t[kp])),
                                   (f"at {ms}", float(rel[k_end]), float(s.t[k_end]))):
                rows.append({"convention": conv, "orientation": label, "gyro": i + 1,
                             "input_rate_fraction": abs(float(w_in[i])) / scale, "reading": reading, "value_pct": v,
                             "at_s": at,
                             "matches_printed": bool(abs(v - pdat.CLASSIC_ERROR_PCT_CLAIM) <= TOL_CLASSIC_PRINTED)})
    return pd.DataFrame(rows)


def _classic_sims(designs: Mapping[str, BlockOrientation], t_end: float, n_points: int, rtol: float,
                  atol: float) -> dict[tuple[str, str], Simulation]:
    """Step responses of the designs and of the printed orientations (gyro 3 as printed), both conventions.

    The printed orientations make (2) unstable; their gyros' readings do not depend on (2), so the
    onboard algorithm is given the convention's design (it stays bounded) and only the gyros are read.
    """
    th_N3 = euler_from_dcm(pdat.EXAMPLE_N3, tol=1e-3)
    out = {}
    for c, o_design in designs.items():
        g1 = o_design.theta1_deg
        kw = {"n_points": n_points, "rtol": rtol, "atol": atol}
        out[(c, "design")] = simulate(o_design, None, step_profile(pdat.STEP_RAD_S), t_end, **kw)
        for label, t21, th3 in (("printed theta3 at 220 deg", pdat.BEST_THETA21_DEG, pdat.BEST_THETA3_DEG),
                                ("printed N3 at 140 deg", pdat.EXAMPLE_THETA21_DEG, th_N3)):
            o = BlockOrientation.paper(t21, th3, g1)
            out[(c, label)] = simulate(o, None, step_profile(pdat.STEP_RAD_S), t_end, onboard_orientation=o_design, **kw)
    return out


def classic_error_rows(candidates: pd.DataFrame) -> list[dict[str, Any]]:
    """The candidate reading nearest the printed 3.3 % in each convention, and which candidates match."""
    sec = "Sec. 3: which reading of a gyro gives the printed 3.3 % classic error"
    best = {}
    for c in CONVENTIONS:
        sub = candidates[candidates.convention == c]
        best[c] = sub.loc[(sub.value_pct - pdat.CLASSIC_ERROR_PCT_CLAIM).abs().idxmin()]

    def describe(r: pd.Series) -> str:
        return (f"gyro {r.gyro} of the {r.orientation} ({r.convention}), {r.reading}: {r.value_pct:.3g} % "
                f"(|n2.w| = {r.input_rate_fraction:.2f} of |w_j|)")

    match = candidates[candidates.matches_printed]
    steady1 = candidates[(candidates.gyro == 1) & (candidates.reading == "steady")]  # once per convention
    found = ("; ".join(describe(r) for r in match.itertuples()) if len(match)
             else "none of them")
    reason = (f"{len(candidates)} candidate readings (steady state, peak in Fig. 3's 0-60 ms window, value at 60 ms; gyros "
              f"1-3; the J-optimal designs and the printed orientations; both conventions; each gyro once). Within "
              f"+-{TOL_CLASSIC_PRINTED:g} of 3.3: {found}. Gyro 1 (the paper shows x*_1) reads, at steady state, "
              + ", ".join(f"{r.value_pct:.3g} % ({r.convention})" for r in steady1.itertuples())
              + "; its peak in the window is "
              + ", ".join(f"{r.value_pct:.3g} % ({r.convention})" for r in candidates[
                  (candidates.gyro == 1) & candidates.reading.str.startswith("peak") &
                  (candidates.orientation == "design")].itertuples())
              + ". A match on a gyro whose input axis sees a small part of w is a coincidence of a large relative "
                "error, not an explanation. Nearest per convention: " + "; ".join(describe(best[c]) for c in CONVENTIONS))
    return [_row(sec, "classic reading error: the candidate nearest 3.3 % (%)", pdat.CLASSIC_ERROR_PCT_CLAIM,
                 float(best["physical"].value_pct), float(best["paper-printed"].value_pct),
                 Check("abs", TOL_CLASSIC_PRINTED), reason)]


def parameter_rows(sim: Simulation) -> list[dict[str, Any]]:
    """The simulation parameters of Section 3 (normalized to H) against the project's."""
    sec = "Sec. 3: simulation parameters (normalized to H)"
    g = sim.params[0]
    return [_row(sec, label, printed, value, value, Check("rel", TOL_EXACT_REL),
                 "the project's simulation uses the paper's gyro (gyroblock.params.PAPER_GYRO: Q = kappa beta, other "
                 f"feedback coefficients zero) and step (gyroblock.paper_data.STEP_RAD_S = {pdat.STEP_RAD_S})")
            for label, printed, value in (("H", 1.0, g.H), ("A (s)", 0.1e-2, g.A), ("B (s)", 0.1e-2, g.B),
                                          ("c", 0.144, g.c), ("kappa", 10.0, g.kappa),
                                          ("step of w on each axis (rad/s)", pdat.STEP_RAD_S,
                                           float(np.max(sim.omega[-1]))))]


# --------------------------------------------------------------------------------------------
# the audit


def audit(
    *,
    band_step_deg: float = 1.0,
    physical_theta21_deg: float = 40.0,
    t_end: float = 0.1,
    n_points: int = 4001,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> Audit:
    """Every printed number of the paper beside the project's, with computed statuses.

    Parameters
    ----------
    band_step_deg : float
        Grid step of the theta^2_1 scan that locates the realizable bands.
    physical_theta21_deg : float
        theta^2_1 of the physical-convention design simulated for the Section 3 claims (default
        40 deg: the paper's best point 220 deg moved by 180 deg, the shift that maps the
        paper-printed convention onto the physical one). The paper-printed design is simulated
        at the printed 220 deg.
    t_end, n_points, rtol, atol :
        Of the step responses (:func:`gyroblock.simulate_step`); t_end must cover Fig. 3's
        60 ms window.

    Returns
    -------
    Audit
    """
    step = positive_scalar(band_step_deg, "band_step_deg")
    T = positive_scalar(t_end, "t_end")
    if T < FIG3_GYRO_WINDOW_S:
        raise InvalidParameterError(f"t_end must cover Fig. 3's window of {FIG3_GYRO_WINDOW_S:g} s, got {T!r}")
    routes = {c: paper_route(pdat.EXAMPLE_THETA21_DEG, c) for c in CONVENTIONS}
    bands = {c: realizable_bands(c, step) for c in CONVENTIONS}
    rows = riccati_rows(routes)
    rows_n3, rl = n3_rows(_band_limits(bands["physical"]))
    rows += rows_n3 + euler_rows(rl) + best_orientation_rows() + band_rows(bands, step)

    sims, designs, orients = _design_sims(physical_theta21_deg, T, n_points, rtol, atol)
    where = (f"physical: J-optimal design at {physical_theta21_deg:g} deg; paper-printed: J-optimal design at 220 deg "
             "(gyro 1 at (180, 0, 0) deg); the paper's printed orientations are unstable as printed, so the paper's own "
             "orientation cannot be simulated")
    rows += claim_rows(sims, where)
    candidates = classic_error_candidates(
        {**{(c, "design"): s for c, s in sims.items()},
         **{k: v for k, v in _classic_sims(orients, T, n_points, rtol, atol).items() if k[1] != "design"}})
    rows += classic_error_rows(candidates) + parameter_rows(sims["physical"])

    table = pd.DataFrame(rows, columns=AUDIT_COLUMNS)
    for c in ("section", "quantity", "check", "physical_status", "paper_printed_status", "status", "verdict", "reason"):
        table[c] = table[c].astype(object)  # text as Python str, as the table readers give it back
    params = {"band_step_deg": step, "physical_theta21_deg": float(physical_theta21_deg), "t_end": float(T),
              "n_points": int(n_points), "rtol": float(rtol), "atol": float(atol)}
    table.attrs["parameters"] = params
    return Audit(table=table, simulations=sims, designs=designs, relabelling=rl, bands=bands,
                 classic_candidates=candidates, parameters=params)


def _design_sims(physical_theta21_deg: float, T: float, n_points: int, rtol: float, atol: float):
    """The J-optimal designs simulated for Section 3: physical at ``physical_theta21_deg``, paper-printed at 220 deg."""
    t_best = pdat.BEST_THETA21_DEG
    d_ph = design(physical_theta21_deg)
    d_pp = design(t_best, weights=(0.0, 1.0, 1.0), gyro1_deg=PAPER_PRINTED_GYRO1_DEG)
    designs, sims, orients = {}, {}, {}
    for c, d, t21, g1 in (("physical", d_ph, physical_theta21_deg, (0.0, 0.0, 0.0)),
                          ("paper-printed", d_pp, t_best, PAPER_PRINTED_GYRO1_DEG)):
        if not d.success:
            raise InvalidParameterError(f"no design at theta21 = {t21} deg in the {c} convention ({d.status}); "
                                        "expected a theta21 inside the realizable band")
        designs[c] = (float(t21), np.asarray(d.theta3_deg, float))
        sims[c] = simulate_step(t21, d.theta3_deg, gyro1_deg=g1, t_end=T, n_points=n_points, rtol=rtol, atol=atol)
        orients[c] = sims[c].orientation
    return sims, designs, orients


#: what the LaTeX and Markdown versions of the audit show: one status column, each reason once as a note
AUDIT_EXCERPT = Excerpt(
    parts=(("", ("quantity", "printed", "physical", "paper_printed", "verdict")),),
    note_column=("section", "reason"),
    text_width_cm=(("quantity", 3.6), ("verdict", 2.4)),
)


def write_audit(result: Audit, folder: str | Path, stem: str = "audit", formats: Any = FORMATS,
                date: Any = None) -> dict[str, Path]:
    """Write the audit table (CSV and JSON: every column; LaTeX and Markdown: :data:`AUDIT_EXCERPT`).

    Returns format -> path (:func:`gyroblock.reports.table_io.write_table`).
    """
    meta = table_metadata(result.table, "audit", result.parameters, convention="both", date=date)
    sims = "; ".join(f"{c}: {describe_orientation(s.orientation)}" for c, s in result.simulations.items())
    caption = (f"Reproduction audit: the paper's printed numbers beside the project's in both conventions "
               f"(Section 3 from {sims}; t_end {result.parameters.get('t_end', 0.1):g} s, rtol "
               f"{result.parameters.get('rtol', 1e-10):g})")
    return write_table(result.table, folder, stem, formats, metadata=meta, display_columns=AUDIT_EXCERPT, caption=caption)
