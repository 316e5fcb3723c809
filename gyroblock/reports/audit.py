"""Reproduction audit: every number printed in the paper beside the project's, in both conventions.

:func:`audit` computes, for each printed number (:mod:`gyroblock.paper_data`), the project's
value in the physical and in the paper-printed convention (where the convention matters), compares
each with the printed value by a stated test (:class:`Check`: absolute or relative tolerance, a
bound, a sign) and derives the status from that test — ``"reproduced"`` or ``"differs"`` — never
typed in. The reason column says why, with the numbers that explain it (reproduction-notes.md).

Tolerances (module constants) follow the printed precision: four decimals for A_ij and N^3,
three for the Euler angles, the paper's 10 deg steps for the band, "about" (25 %) for the
Section 3 claims, and an order-of-magnitude bound for the static error, which the paper calls
"only computational".
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from .. import paper_data as pdat
from ..conventions import CONVENTIONS, convention_setup
from ..direct_design import design
from ..errors import InvalidParameterError
from ..model import controllability_rank, reduced_system
from ..orientation import PAPER_PRINTED_GYRO1_DEG, BlockOrientation, dcm, euler_from_dcm
from ..paper_method import evaluate_orientation, paper_route, realizable_bands
from ..params import PAPER_GYRO
from ..simulation import Simulation, last_exit_time, simulate_step
from ..validation import positive_scalar

__all__ = [
    "AUDIT_COLUMNS",
    "CONVENTION_LABELS",
    "Audit",
    "Check",
    "Relabelling",
    "audit",
    "claims_table",
    "best_relabelling",
    "status_counts",
]

#: the two project columns
CONVENTION_LABELS = {"physical": "physical", "paper-printed": "paper_printed"}

#: columns of :attr:`Audit.table`
AUDIT_COLUMNS = [
    "section", "quantity", "printed", "physical", "paper_printed", "check", "physical_status",
    "paper_printed_status", "status", "reason",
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
        convention -> the step response (:class:`gyroblock.simulate.Simulation`) behind the Sec. 3 rows.
    designs : dict
        convention -> (theta21_deg, theta3_deg) simulated.
    relabelling : Relabelling
        Of the printed N^3 at 140 deg in the paper-printed convention.
    bands : dict
        convention -> realizable bands of theta^2_1 (first, last), on the scan grid.
    parameters : dict
    """

    table: pd.DataFrame
    simulations: dict[str, Any] = field(default_factory=dict)
    designs: dict[str, tuple[float, np.ndarray]] = field(default_factory=dict)
    relabelling: Relabelling | None = None
    bands: dict[str, list[tuple[float, float]]] = field(default_factory=dict)
    parameters: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """Counts of statuses and the quantity -> status map (JSON-ready)."""
        return {"counts": status_counts(self.table),
                "status": dict(zip(self.table["quantity"], self.table["status"]))}


def status_counts(table: pd.DataFrame) -> dict[str, int]:
    """Number of rows per overall status."""
    return {k: int(v) for k, v in table["status"].value_counts().sort_index().items()}


class _Rows:
    def __init__(self) -> None:
        self.rows: list[dict[str, Any]] = []

    def add(self, section: str, quantity: str, printed: float, physical: float, paper_printed: float, check: Check,
            reason: str) -> None:
        ok_ph = check.passes(printed, physical)
        ok_pp = check.passes(printed, paper_printed)
        self.rows.append({
            "section": section, "quantity": quantity, "printed": float(printed), "physical": float(physical),
            "paper_printed": float(paper_printed), "check": check.describe(), "physical_status": _status(ok_ph),
            "paper_printed_status": _status(ok_pp), "status": _status(ok_ph or ok_pp), "reason": reason,
        })


def _band_limits(bands: list[tuple[float, float]]) -> tuple[float, float]:
    if not bands:
        return math.nan, math.nan
    lo, hi = max(bands, key=lambda b: (b[1] - b[0]) % 360.0)
    return float(lo), float(hi)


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
        40 deg: the paper's best point 220 deg moved by 180 deg, reproduction-notes item 3). The
        paper-printed design is simulated at the printed 220 deg.
    t_end, n_points, rtol, atol :
        Of the two step responses (:func:`gyroblock.simulate_step`).

    Returns
    -------
    Audit
    """
    step = positive_scalar(band_step_deg, "band_step_deg")
    R = _Rows()
    t_ex = pdat.EXAMPLE_THETA21_DEG
    t_best = pdat.BEST_THETA21_DEG
    routes = {c: paper_route(t_ex, c) for c in CONVENTIONS}
    bands = {c: realizable_bands(c, step) for c in CONVENTIONS}
    limits = {c: _band_limits(bands[c]) for c in CONVENTIONS}

    # ---- A_ij at 140 deg
    sec = "Sec. 2: Riccati (9) at theta21 = 140 deg, a_j = 1"
    dev = {c: float(np.max(np.abs(routes[c].A - pdat.EXAMPLE_A))) for c in CONVENTIONS}
    reason_A = (f"paper-printed convention (gyro 1 turned 180 deg about its output axis, a_1 = 0, i.e. y1' = +y2 and no "
                f"a_1 term) matches all six to {dev['paper-printed']:.1e}; the physical convention (y1' = -y2 from (1), (4), "
                f"which (7) and (9) are written for, full (8)) gives A11 = {routes['physical'].A[0, 0]:.4f} "
                f"(max deviation {dev['physical']:.3g}): the printed A_ij solve (9) only in the paper-printed reading "
                "(notes items 1, 2)")
    for name, (i, j) in zip(("A11", "A22", "A33", "A12", "A13", "A23"), ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))):
        R.add(sec, name, pdat.EXAMPLE_A[i, j], routes["physical"].A[i, j], routes["paper-printed"].A[i, j],
              Check("abs", TOL_4_DECIMALS), reason_A)

    # ---- N^3 at 140 deg
    sec = "Sec. 2: printed N^3 at theta21 = 140 deg"
    N = pdat.EXAMPLE_N3
    near = {c: _nearest_branch(N, t_ex, c) for c in CONVENTIONS}
    rel = {c: best_relabelling(N, t_ex, c) for c in CONVENTIONS}
    chk = {c: evaluate_orientation(t_ex, N3=N, convention=c) for c in CONVENTIONS}
    rl = rel["paper-printed"]
    ph_band = limits["physical"]
    reason_N = (f"no admissible closed-form branch at 140 deg in the physical convention (its realizable band is "
                f"{ph_band[0]:g}..{ph_band[1]:g} deg); the nearest paper-printed branch is {near['paper-printed'][2]:.3g} "
                f"away (max entry). As printed (rows = output, input, spin axes) N^3 makes the inverse problem unstable "
                f"(max Re eig F = {np.max(chk['physical'].eigenvalues.real):+.3g} physical, "
                f"{np.max(chk['paper-printed'].eigenvalues.real):+.3g} paper-printed). Relabelled ({rl.description}) "
                f"it matches a computed admissible branch to {rl.distance:.1e}: the paper's matrix appears to list the "
                "input axis before the output axis, one of them reversed (notes item 4; notebook 01)")
    for i in range(3):
        for j in range(3):
            R.add(sec, f"n3_{i + 1}{j + 1}", N[i, j], near["physical"][0][i, j], near["paper-printed"][0][i, j],
                  Check("abs", TOL_4_DECIMALS), reason_N)
    R.add(sec, "distance of the relabelled printed N^3 to an admissible branch", 0.0, rel["physical"].distance,
          rl.distance, Check("abs", 1e-4),
          f"best proper signed row permutation of the printed matrix: {rl.description} (paper-printed); distance "
          f"{rl.distance:.1e} <= 1e-4 (four printed decimals); in the physical convention there is no branch at 140 deg")
    R.add(sec, "max Re eig F of the printed N^3 (an optimum must be stable: < 0)", 0.0,
          float(np.max(chk["physical"].eigenvalues.real)), float(np.max(chk["paper-printed"].eigenvalues.real)),
          Check("lt"), "taken literally the printed N^3 gives an unstable inverse problem in both conventions "
                       "(evaluate_orientation); see the relabelling row")

    # ---- Euler angles (12) at 140 deg
    sec = "Sec. 2: Euler angles (12) of gyro 3 at theta21 = 140 deg"
    th_printed = pdat.EXAMPLE_THETA3_DEG
    th_of_N = euler_from_dcm(N, tol=1e-3)
    opt140 = {c: _nearest_theta3(th_printed, t_ex, c) for c in CONVENTIONS}
    for k in range(3):
        R.add(sec, f"theta3_{k + 1} (deg)", th_printed[k], opt140["physical"][0][k], opt140["paper-printed"][0][k],
              Check("angle", TOL_ANGLE_DEG),
              f"project: the J-optimal theta^3 at 140 deg nearest the printed one (physical: {opt140['physical'][1]}; "
              f"paper-printed: {opt140['paper-printed'][1]}). The printed angles are those of the printed, mislabelled "
              f"matrix (next rows); the relabelled matrix is the branch {np.round(rl.branch_theta3_deg, 3).tolist()} deg")
    for k in range(3):
        R.add(sec, f"theta3_{k + 1} (deg) from the printed N^3 by (12)", th_printed[k], th_of_N[k], th_of_N[k],
              Check("angle", TOL_ANGLE_DEG),
              f"internal consistency, independent of the convention: (12) applied to the printed N^3 gives "
              f"{np.round(th_of_N, 3).tolist()} deg (largest difference {_angle_dist(th_of_N, th_printed):.3f} deg, "
              "a little more than the 4-digit rounding of N^3 explains, within the check)")

    # ---- the "best" orientation at 220 deg
    sec = "Sec. 3: best orientation theta^3 at theta21 = 220 deg"
    bt = pdat.BEST_THETA3_DEG
    opt = {c: _nearest_theta3(bt, t_best, c) for c in CONVENTIONS}
    chk220 = {c: evaluate_orientation(t_best, theta3_deg=bt, convention=c) for c in CONVENTIONS}
    rel220 = best_relabelling(dcm(bt), t_best, "paper-printed")
    for k in range(3):
        R.add(sec, f"theta3_{k + 1} (deg)", bt[k], opt["physical"][0][k], opt["paper-printed"][0][k],
              Check("angle", TOL_ANGLE_DEG),
              f"project: the J-optimal theta^3 at 220 deg nearest the printed one (physical: {opt['physical'][1]}; "
              f"paper-printed: {opt['paper-printed'][1]}). The printed angles, taken literally, make the inverse problem "
              f"unstable (max Re eig F = {np.max(chk220['physical'].eigenvalues.real):+.3g} physical, "
              f"{np.max(chk220['paper-printed'].eigenvalues.real):+.3g} paper-printed); unlike N^3 at 140 deg, no "
              f"relabelling of their rows reaches a branch (best distance {rel220.distance:.2g})")
    R.add(sec, "max Re eig F of the printed theta^3 (< 0 for a usable orientation)", 0.0,
          float(np.max(chk220["physical"].eigenvalues.real)), float(np.max(chk220["paper-printed"].eigenvalues.real)),
          Check("lt"), "the printed best orientation is unstable as printed in both conventions (notes item 4)")

    # ---- existence band
    sec = "Sec. 2: existence band 140 <= theta21 <= 220 deg (180 excluded)"
    for k, (label, printed) in enumerate((("lower edge (deg)", pdat.PRINTED_BAND_DEG[0]),
                                          ("upper edge (deg)", pdat.PRINTED_BAND_DEG[1]))):
        R.add(sec, label, printed, limits["physical"][k], limits["paper-printed"][k], Check("abs", TOL_BAND_DEG),
              f"realizable bands on a {step:g} deg grid: physical {bands['physical']}, paper-printed "
              f"{bands['paper-printed']} (first, last realizable angle); the paper's 10 deg steps cannot resolve "
              "137 vs 140 deg. The physical band is the paper-printed one moved by 180 deg (notes items 3, 5)")
    ranks = {}
    for c in CONVENTIONS:
        g1, w = convention_setup(c)
        ranks[c] = controllability_rank(reduced_system(BlockOrientation.paper(0.0, (0.0, 45.0, 0.0), g1), w))
    R.add(sec, "rank W at theta21 = 0", 1.0, float(ranks["physical"]), float(ranks["paper-printed"]),
          Check("abs", 0.0), "rank [b, Cb, C^2 b] of the reduced system (7) at theta21 = 0: no solution there")

    # ---- Section 3: simulation
    d_ph = design(physical_theta21_deg)
    d_pp = design(t_best, weights=(0.0, 1.0, 1.0), gyro1_deg=PAPER_PRINTED_GYRO1_DEG)
    designs = {}
    sims = {}
    for c, d, t21, g1 in (("physical", d_ph, physical_theta21_deg, (0.0, 0.0, 0.0)),
                          ("paper-printed", d_pp, t_best, PAPER_PRINTED_GYRO1_DEG)):
        if not d.success:
            raise InvalidParameterError(f"no design at theta21 = {t21} deg in the {c} convention ({d.status}); "
                                        "expected a theta21 inside the realizable band")
        designs[c] = (float(t21), np.asarray(d.theta3_deg, float))
        sims[c] = simulate_step(t21, d.theta3_deg, gyro1_deg=g1, t_end=t_end, n_points=n_points, rtol=rtol, atol=atol)
    sec = "Sec. 3: simulation of the gyros (1) and of the onboard algorithm (2)"
    where = (f"physical: J-optimal design at {physical_theta21_deg:g} deg; paper-printed: J-optimal design at 220 deg "
             "(gyro 1 at (180, 0, 0) deg); the paper's printed orientations are unstable as printed, so the paper's "
             "own orientation cannot be simulated")
    ratio = {c: float(s.settling_ratio) for c, s in sims.items()}
    R.add(sec, "x settles ~4 times faster than the gyros (ratio)", pdat.SPEEDUP_CLAIM, ratio["physical"],
          ratio["paper-printed"], Check("rel", TOL_CLAIM_REL),
          f"slowest gyro's 5 % settling time over the slowest x_j's ({where}); x decays with the slowest eigenvalue "
          f"of F times H/A, the gyros with c/(2A) = {PAPER_GYRO.c / (2 * PAPER_GYRO.A):.0f} 1/s. The ratio depends on "
          f"the orientation and the band (2 % band: physical {sims['physical'].settling_ratio_2pct:.2f}, paper-printed "
          f"{sims['paper-printed'].settling_ratio_2pct:.2f}), which the paper does not state")
    settle = {c: float(np.max(s.settling_time_2pct_s)) for c, s in sims.items()}
    one_pct = {c: last_exit_time(s.t, np.max(np.abs(s.x - s.omega) / np.abs(s.omega[-1]), axis=1), 0.01)
               for c, s in sims.items()}
    R.add(sec, "x practically exact after t (s)", pdat.SETTLED_AFTER_S, settle["physical"], settle["paper-printed"],
          Check("rel", TOL_CLAIM_REL),
          f"project: max_j 2 % settling time of x_j ({where}); 'practically exactly' is not quantified in the paper "
          f"(1 % band: physical {one_pct['physical']:.4g} s, paper-printed {one_pct['paper-printed']:.4g} s)")
    static = {c: float(np.max(np.abs(s.static_error_pct))) for c, s in sims.items()}
    R.add(sec, "static error of x (%)", pdat.STATIC_ERROR_PCT_CLAIM, static["physical"], static["paper-printed"],
          Check("le_factor", STATIC_ERROR_FACTOR),
          f"with exact signals x = w solves (2): the static error is the integration error only (rtol {rtol:g}, atol "
          f"{atol:g}), as the paper says ('only computational'); the paper's 1e-7 % is its integrator's, so the check "
          "is an upper bound of its order of magnitude")
    classic = {c: float(abs(s.classic_error_pct[0])) for c, s in sims.items()}
    all_classic = {c: ", ".join(f"{v:.3g}" for v in s.classic_error_pct) for c, s in sims.items()}
    R.add(sec, "classic reading error of a gyro (%) (gyro 1)", pdat.CLASSIC_ERROR_PCT_CLAIM, classic["physical"],
          classic["paper-printed"], Check("rel", TOL_CLAIM_REL),
          f"steady gimbal angle beta ~ -H n2.w / kappa tilts the input axis towards the spin axis (plus the small B term); "
          f"its size depends on kappa, on w and on the gyro's spin-axis component of w, which the paper does not state "
          f"(all gyros, %: physical {all_classic['physical']}; paper-printed {all_classic['paper-printed']})")
    sec = "Sec. 3: simulation parameters (normalized to H)"
    g = sims["physical"].params[0]
    for label, printed, value in (("H", 1.0, g.H), ("A (s)", 0.1e-2, g.A), ("B (s)", 0.1e-2, g.B),
                                  ("c", 0.144, g.c), ("kappa", 10.0, g.kappa),
                                  ("step of w on each axis (rad/s)", pdat.STEP_RAD_S,
                                   float(np.max(sims["physical"].omega[-1])))):
        R.add(sec, label, printed, value, value, Check("rel", TOL_EXACT_REL),
              "the project's simulation uses the paper's gyro (gyroblock.params.PAPER_GYRO: Q = kappa beta, other "
              f"feedback coefficients zero) and step (gyroblock.paper_data.STEP_RAD_S = {pdat.STEP_RAD_S})")

    table = pd.DataFrame(R.rows, columns=AUDIT_COLUMNS)
    params = {"band_step_deg": step, "physical_theta21_deg": float(physical_theta21_deg), "t_end": float(t_end),
              "n_points": int(n_points), "rtol": float(rtol), "atol": float(atol)}
    table.attrs["parameters"] = params
    return Audit(table=table, simulations=sims, designs=designs, relabelling=rl, bands=bands, parameters=params)


def claims_table(sim: Simulation, gyro: int = 0) -> Any:
    """The paper's Sec. 3 claims beside what ``sim`` (a step response) gives, with the reasons.

    Parameters
    ----------
    sim : Simulation
        A step response (e.g. :func:`simulate_step`).
    gyro : int
        Index (0-based) of the gyro whose classic reading is compared (the paper shows one gyro).

    Returns
    -------
    pandas.DataFrame
        Columns ``claim, paper, project, reason``.
    """
    if not sim.profile.is_step:
        raise InvalidParameterError("claims_table needs a step response (sim.profile.is_step), got another profile")
    if gyro not in (0, 1, 2):
        raise InvalidParameterError(f"gyro must be 0, 1 or 2, got {gyro!r}")
    t = sim.t
    w = sim.omega[-1]
    rel = np.abs(sim.x - sim.omega) / np.abs(w)[None, :]
    k = int(np.searchsorted(t, pdat.SETTLED_AFTER_S))
    err_at_claim = float(np.max(rel[min(k, t.size - 1)])) * 100.0 if k < t.size else float("nan")
    rate = float(-np.max(sim.eigenvalues.real))
    g = sim.params[gyro]
    # first-order decomposition of the classic error of gyro i at steady state:
    # kappa beta = -H d2.w - B (d2.w)(d3.w), d2 = cos b n2 + sin b n3 -> (-Q/H - n2.w)/(n2.w) ~ b (n3.w)/(n2.w) + ...
    n2 = sim.orientation.input_axes[gyro]
    n3 = sim.orientation.spin_axes[gyro]
    beta_ss = float(sim.beta[-1, gyro])
    tilt_pct = (np.cos(beta_ss) - 1.0 + np.sin(beta_ss) * (n3 @ w) / (n2 @ w)) * 100.0
    rows = [
        ("x settles about 4 times faster than the gyros", f"{pdat.SPEEDUP_CLAIM:g}x",
         f"{sim.settling_ratio:.2f}x (5 % band), {sim.settling_ratio_2pct:.2f}x (2 % band)",
         "ratio of the slowest gyro's settling time to the slowest x_j's. x decays at the slowest eigenvalue "
         f"of F times H/A ({rate:.0f} 1/s) while the gyro's own transient decays at c/(2A) = "
         f"{g.c / (2 * g.A):.0f} 1/s; the paper does not say which band or which orientation it used (its printed "
         "orientations are not usable as printed, notes item 4), and this design is the physical-convention J optimum."),
        ("x practically exact after 1.31e-2 s", f"{pdat.SETTLED_AFTER_S:g} s",
         f"max_j |x_j - w_j|/w_j at 1.31e-2 s = {err_at_claim:.3g} %; 2 % settling {np.nanmax(sim.settling_time_2pct_s):.4g} s",
         "'practically exact' is not quantified in the paper; the error at 1.31e-2 s follows from the same decay rate."),
        ("static error of x ~ 1e-7 %", f"{pdat.STATIC_ERROR_PCT_CLAIM:g} %",
         f"max |static error| = {np.nanmax(np.abs(sim.static_error_pct)):.2g} % (rtol {sim.rtol:g}, atol {sim.atol:g})",
         "with exact signals x = w solves (2), so the static error is the integration error only (the paper's "
         "'only computational'): bounded by the tolerances, and at round-off for rtol <= 1e-8 because the error "
         "dynamics (3) are contracting, so errors made during the transient decay. The paper's number reflects its "
         "integrator, not the method."),
        (f"classic reading error 3.3 % (gyro {gyro + 1})", f"{pdat.CLASSIC_ERROR_PCT_CLAIM:g} %",
         f"{sim.classic_error_pct[gyro]:.3g} % (gyros: " + ", ".join(f"{v:.3g}" for v in sim.classic_error_pct) + " %)",
         f"steady gimbal angle beta = {np.degrees(beta_ss):.3f} deg tilts the input axis towards the spin axis: "
         f"predicted {tilt_pct:.3g} % from cos(beta) - 1 + sin(beta) (n3.w)/(n2.w); the B term adds "
         f"~{(g.B / g.H) * (n3 @ w) * 100:.2g} %. The size depends on kappa (beta ~ H w / kappa), on w and on the gyro's "
         "spin-axis component of w, which the paper does not state."),
    ]
    return pd.DataFrame(rows, columns=["claim", "paper", "project", "reason"])
