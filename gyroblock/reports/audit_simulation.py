"""The audit's rows of the paper's Section 3: the simulation claims, the printed 3.3 %, the parameters.

* :data:`CLAIMS` — the Section 3 claims, one definition each (:class:`Claim`), behind both the
  audit's rows (:func:`claim_rows`) and :func:`claims_table` (one step response);
* :func:`classic_error_candidates` — which reading of a gyro gives the printed 3.3 % (steady
  state, peak in Fig. 3's window, value at its end; every gyro, design and convention), and
  :func:`classic_error_rows`, the audit's row of it;
* :func:`parameter_rows` — the simulation parameters;
* :func:`design_simulations` and :func:`classic_simulations` — the step responses behind them.

Assembled by :func:`gyroblock.reports.audit.audit`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from .. import paper_data as pdat
from ..conventions import CONVENTIONS
from ..block import Block
from ..direct_design import design
from ..errors import InvalidParameterError
from ..orientation import PAPER_PRINTED_GYRO1_DEG, BlockOrientation, euler_from_dcm
from ..experiments import simulate_step
from ..simulation import Simulation, last_exit_time, simulate, step_profile
from .audit_checks import STATIC_ERROR_FACTOR, TOL_CLAIM_REL, TOL_CLASSIC_PRINTED, TOL_EXACT_REL, Check, audit_row

__all__ = [
    "CLAIMS", "FIG3_GYRO_WINDOW_S", "FIG3_X_WINDOW_S", "SEC3", "Claim", "claim_rows", "claims_table",
    "classic_error_candidates", "classic_error_rows", "classic_simulations", "design_simulations", "parameter_rows",
]

#: Fig. 3's windows: x_j over 0..2.4e-2 s, the gyro's classic reading over 0..6e-2 s
FIG3_X_WINDOW_S = 2.4e-2
FIG3_GYRO_WINDOW_S = 6.0e-2


# --------------------------------------------------------------------------------------------
# the claims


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
    return [audit_row(SEC3, c.quantity, c.printed, c.value(sims["physical"]), c.value(sims["paper-printed"]), c.check,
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
# which reading gives the printed 3.3 %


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
    return [audit_row(sec, "classic reading error: the candidate nearest 3.3 % (%)", pdat.CLASSIC_ERROR_PCT_CLAIM,
                 float(best["physical"].value_pct), float(best["paper-printed"].value_pct),
                 Check("abs", TOL_CLASSIC_PRINTED), reason)]


def parameter_rows(sim: Simulation) -> list[dict[str, Any]]:
    """The simulation parameters of Section 3 (normalized to H) against the project's."""
    sec = "Sec. 3: simulation parameters (normalized to H)"
    g = sim.params[0]
    return [audit_row(sec, label, printed, value, value, Check("rel", TOL_EXACT_REL),
                 "the project's simulation uses the paper's gyro (gyroblock.params.PAPER_GYRO: Q = kappa beta, other "
                 f"feedback coefficients zero) and step (gyroblock.paper_data.STEP_RAD_S = {pdat.STEP_RAD_S})")
            for label, printed, value in (("H", 1.0, g.H), ("A (s)", 0.1e-2, g.A), ("B (s)", 0.1e-2, g.B),
                                          ("c", 0.144, g.c), ("kappa", 10.0, g.kappa),
                                          ("step of w on each axis (rad/s)", pdat.STEP_RAD_S,
                                           float(np.max(sim.omega[-1]))))]


# --------------------------------------------------------------------------------------------
# the step responses


def design_simulations(physical_theta21_deg: float, T: float, n_points: int, rtol: float,
                       atol: float) -> tuple[dict[str, Simulation], dict[str, tuple[float, np.ndarray]],
                                         dict[str, BlockOrientation]]:
    """The J-optimal designs simulated for Section 3: physical at ``physical_theta21_deg``, paper-printed at 220 deg."""
    t_best = pdat.BEST_THETA21_DEG
    d_ph = design(physical_theta21_deg)
    d_pp = design(Block.paper(t_best, convention="paper-printed"), weights=(0.0, 1.0, 1.0))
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


def classic_simulations(designs: Mapping[str, BlockOrientation], t_end: float, n_points: int, rtol: float,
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
