"""The schema of the export tables: every column with its description, units and type.

One definition read by the table builders (:mod:`gyroblock.reports.tables`), the writers
(:mod:`gyroblock.reports.writers`) and readers (:mod:`gyroblock.reports.readers`), the JSON
metadata and the README's schema section (:func:`schema_markdown` prints its rows).

Symbols, each used for one thing only: OS_j is the overshoot of x_j (the paper's sigma_j),
sigma_min the smallest singular value of a matrix, theta^i_k the Euler angles (degrees), J the
transient cost trace(P) in tau = (H/A) t units.

The LaTeX and Markdown versions are excerpts (:class:`Excerpt`) that fit a portrait page: a
subset of the columns, split into parts that are printed one below the other, each long text
(a status, a reason) printed once as a numbered note referenced from the rows, and the
orientation table every 10 deg of theta^2_1 (the full table stays in CSV and JSON).

The estimator comparison tables (:func:`gyroblock.compare_estimators` and its
:func:`~gyroblock.robustness.estimator_comparison.tradeoff`) have columns of their own,
:data:`ESTIMATOR_COLUMNS`, and their excerpt ``EXCERPTS["estimators"]``: a tuning is a value
(``tuning``) and its unit (``tuning_unit``: Hz for a filter's cutoff, rad^2/s^3 for a Kalman
filter's q), never a column of numbers in two units.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import pandas as pd

from ..mounting import ILL_CONDITIONED_SIGMA, default_tolerance_deg

__all__ = [
    "BOOL_COLUMNS",
    "COLUMNS",
    "COMPLEX_COLUMNS",
    "DESIGN_COLUMNS",
    "ESTIMATOR_COLUMNS",
    "EXCERPTS",
    "INT_COLUMNS",
    "LATEX_LABELS",
    "MARKDOWN_LABELS",
    "MOUNTING_COLUMNS",
    "N3_COLUMNS",
    "ORIENTATION_COLUMNS",
    "SIM_COLUMNS",
    "STR_COLUMNS",
    "SWEEP_COLUMNS",
    "TABLE_STEMS",
    "Excerpt",
    "column_type",
    "schema",
    "schema_markdown",
]

#: file stems (without extension) of the two export tables
TABLE_STEMS = {"orientation": "orientation_table", "designs": "named_designs"}

#: Every column of the export tables: name -> description (units in brackets).
COLUMNS: dict[str, str] = {
    "name": "identifier of the named design (designs table only)",
    "description": "what the named design is and how it was obtained (designs table only)",
    "convention": "'physical' (gyro 1 N^1 = I, full criterion (8)) or 'paper-printed' (gyro 1 at (180, 0, 0) deg, a_1 = 0)",
    "free": "angles optimized: 'theta3', 'theta21+theta3', 'gyro2+gyro3', or 'none' for an orientation evaluated as given",
    "a1": "weight a_1 of criterion (8) actually used [-]",
    "a2": "weight a_2 of criterion (8) [-]",
    "a3": "weight a_3 of criterion (8) [-]",
    "theta1_1_deg": "gyro 1 Euler angle theta^1_1 [deg] (designs table only)",
    "theta21_deg": "theta^2_1, the swept angle of gyro 2 [deg]",
    "theta2_2_deg": "theta^2_2 [deg] (0 for the paper's placement; free for 'gyro2+gyro3')",
    "theta2_3_deg": "theta^2_3 [deg] (90 for the paper's placement; free for 'gyro2+gyro3')",
    "theta3_1_deg": "gyro 3 Euler angle theta^3_1 (12) [deg]; NaN without a design",
    "theta3_2_deg": "gyro 3 Euler angle theta^3_2 [deg]",
    "theta3_3_deg": "gyro 3 Euler angle theta^3_3 [deg]",
    **{f"n3_{i}{j}": f"element ({i}, {j}) of N^3 (row {i}: {ax} axis of gyro 3 in the body frame U) [-]"
       for i, ax in zip((1, 2, 3), ("output", "input", "spin")) for j in (1, 2, 3)},
    "branch": "id of the branch of optima the row lies on (changes only where the chosen branch changes) [-]",
    "n_equal_optima": "number of distinct orientations of gyro 3 with J equal to the chosen one (within the sweep's "
                      "tolerance) [-]",
    "ill_conditioned": f"min(sigma_min_output, sigma_min_input) < {ILL_CONDITIONED_SIGMA:g}: a nearly singular "
                       "block, stable but amplifying noise and errors by more than 1/threshold",
    "mounting_margin_deg": "mounting margin: the largest mounting error (Euclidean norm of the 9 small rotations of "
                           "the three gyros about their case axes) that keeps F Hurwitz [deg]; NaN without a design",
    "mountable": f"the mounting margin reaches the mounting tolerance ({default_tolerance_deg():g} deg: 3 times the "
                 "reference budget's misalignment of 1 arcmin per angle)",
    "mounting": "the verdict in words: 'mountable' or 'NOT MOUNTABLE', with ', ILL-CONDITIONED' where "
                "ill_conditioned; 'no design'",
    "J": "transient cost J = trace(P), F^T P + P F + I + F^T diag(a) F = 0 [tau units]; NaN if F is not Hurwitz",
    "J_lqr": "LQR lower bound trace(A) of the reduced problem (7) at theta^2_1 [tau units]; NaN where undefined "
             "(rank W < 3, free gyro 2)",
    "closed_form_gap": "J / J_lqr - 1 [-]: 0 where the closed form (10)-(12) realizes the LQR optimum",
    "realizable": "an admissible closed-form branch (10)-(12) exists at theta^2_1 (LQR gain exactly realizable)",
    "eigenvalues": "eigenvalues of the linearized inverse problem F [1/tau, tau = (H/A) t]; "
                   "CSV: 're+imj;re+imj;re+imj', JSON: [[re, im], ...]; empty/null without a design",
    "max_real_eig": "largest real part of the eigenvalues of F [1/tau]; < 0 means stable",
    "sigma_min_output": "smallest singular value of M, the output-axis matrix (rows: output axes of the 3 gyros) [-]",
    "sigma_min_input": "smallest singular value of N_in, the input-axis matrix (rows: input axes) [-]",
    "min_singular_value": "conditioning bound imposed on sigma_min_output and sigma_min_input [-] (0: none)",
    "overshoot_1_pct": "overshoot OS_1 = max(0, max_t (x_1 - w_1)/w_1) of x_1 for the paper's step (0.10472 rad/s "
                       "on each axis, direction (1, 1, 1)), nonlinear simulation [%]",
    "overshoot_2_pct": "overshoot OS_2 of x_2, as overshoot_1_pct [%]",
    "overshoot_3_pct": "overshoot OS_3 of x_3, as overshoot_1_pct [%]",
    "overshoot_mean_pct": "mean of OS_1..3 [%] (the paper's Fig. 2)",
    "overshoot_worst_pct": "largest mean overshoot over the 26 step directions of gyroblock.step_response (cube faces, "
                           "edges, corners), linearized inverse problem [%]",
    "overshoot_rms_pct": "root mean square of the mean overshoot over the 26 step directions, linearized [%]",
    "overshoot_best_pct": "smallest mean overshoot over the 26 step directions, linearized [%]",
    "settling_time_s": "max_j settling time of x_j into the 5 % band [s]; NaN if not settled by sim_t_end_s",
    "settling_time_2pct_s": "max_j settling time of x_j into the 2 % band [s]",
    "gyro_settling_time_s": "max_i settling time of the classic readings -Q_i/H into 5 % of their steady state [s]",
    "settling_ratio": "gyro_settling_time_s / settling_time_s: how much faster x settles than the gyros [-]",
    "static_error_max_pct": "max_j |x_j(t_end) - w_j| / |w_j| [%] (integration error only)",
    "classic_error_max_pct": "max_i |classic reading error| of the gyros at steady state [%]",
    "sim_t_end_s": "simulated span [s] (auto: 12 time constants of the slowest mode of x, of F or of the block at "
                   "its steady state, at least 0.1 s and at most the table's cap, 2 s by default: sim_status says "
                   "when it was capped)",
    "sim_outcome": "outcome of the simulation: converged, not_settled, too_short, other_equilibrium, "
                   "unstable_equilibrium, diverged, or 'not simulated'",
    "sim_diverged": "the simulation diverged (unstable inverse problem, failed integration or growing error)",
    "sim_status": "'ok', or what happened, with the numbers ('other equilibrium: ...', 'diverged: ...', "
                  "'not simulated: ...')",
    "success": "a verified optimal (or, for 'none', a stable) orientation exists for this row",
    "status": "solver status (IPOPT return status) or why there is no design",
}

#: the sweep's columns that the orientation table takes when the sweep provides them
SWEEP_COLUMNS = ("branch", "n_equal_optima", "ill_conditioned", "mounting_margin_deg", "mountable", "mounting")

#: columns of :func:`~gyroblock.reports.tables.orientation_table` (those of :data:`SWEEP_COLUMNS`
#: only when :func:`gyroblock.sweep` provides them)
ORIENTATION_COLUMNS = [
    "theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg",
    *[f"n3_{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)],
    "branch", "n_equal_optima", "J", "J_lqr", "closed_form_gap", "realizable", "eigenvalues", "max_real_eig",
    "sigma_min_output", "sigma_min_input", "ill_conditioned", "mounting_margin_deg", "mountable", "mounting",
    "overshoot_1_pct", "overshoot_2_pct", "overshoot_3_pct",
    "overshoot_mean_pct", "overshoot_worst_pct", "overshoot_rms_pct", "overshoot_best_pct", "settling_time_s",
    "settling_time_2pct_s", "gyro_settling_time_s", "settling_ratio", "static_error_max_pct", "classic_error_max_pct",
    "sim_t_end_s", "sim_outcome", "sim_diverged", "sim_status", "success", "status",
]

#: the mounting margin and verdict: in the orientation table (from the sweep) and the designs table
MOUNTING_COLUMNS = ("ill_conditioned", "mounting_margin_deg", "mountable", "mounting")

#: columns of :func:`~gyroblock.reports.tables.designs_table`
DESIGN_COLUMNS = [
    "name", "description", "convention", "free", "a1", "a2", "a3", "theta1_1_deg", "theta21_deg", "theta2_2_deg",
    "theta2_3_deg",
    *[c for c in ORIENTATION_COLUMNS if c != "theta21_deg" and c not in ("success", "status")
      and (c not in SWEEP_COLUMNS or c in MOUNTING_COLUMNS)],
    "min_singular_value", "success", "status",
]

#: columns of the simulation part of a row
SIM_COLUMNS = [
    "overshoot_1_pct", "overshoot_2_pct", "overshoot_3_pct", "overshoot_mean_pct", "overshoot_worst_pct",
    "overshoot_rms_pct", "overshoot_best_pct", "settling_time_s", "settling_time_2pct_s", "gyro_settling_time_s",
    "settling_ratio", "static_error_max_pct", "classic_error_max_pct", "sim_t_end_s", "sim_outcome", "sim_diverged",
    "sim_status",
]

#: the columns of the estimator comparison tables (module docstring; defined in
#: :mod:`gyroblock.robustness.estimator_comparison`) that the export tables do not have: name -> description
ESTIMATOR_COLUMNS: dict[str, str] = {
    "estimator": "the estimator family (a name of gyroblock.estimation.ESTIMATORS)",
    "tuning": "the family's tuning, in the unit of tuning_unit (NaN for an untuned family)",
    "tuning_unit": "unit of tuning: 'Hz' (a filter's cutoff), 'rad^2/s^3' (a Kalman filter's q), '' untuned",
    "tuning_name": "what tuning is: 'cutoff_hz', 'q_rad2_s3', '' untuned",
    "label": "the family and its tuning in words ('compensated+filter 50 Hz', 'kalman q=1e-06')",
    "bias_p95_pct": "95th percentile over the runs of the worst axis' steady bias of the run without noise [%]",
    "noise_rms_rad_s": "RMS of the estimate's noise (the same run with and without sensor noise) [rad/s]",
    "noise_rms_lyapunov_rad_s": "the noise RMS predicted by the linearized estimator [rad/s]",
    "total_error_p95_pct": "95th percentile of the worst axis' |x_j - w_j| / |w_j| in the steady window, noisy run [%]",
    "settling_time_p95_s": "95th percentile over the runs of the worst axis' 5 % settling time [s]",
    "bandwidth_hz": "the slowest decay rate of the estimator's error dynamics at rest over 2 pi [Hz]",
    "runs": "Monte Carlo runs [-]",
    "diverged_frac": "fraction of the runs without a usable estimate [-]",
    "frontier": "no row settles no slower with a smaller total error (tradeoff tables only)",
}

#: columns holding a sequence of complex numbers
COMPLEX_COLUMNS = frozenset({"eigenvalues"})

#: columns of booleans, integers and text (the CSV reader restores their types from these)
BOOL_COLUMNS = frozenset({"realizable", "sim_diverged", "success", "stable", "controllable", "ill_conditioned",
                          "mountable", "frontier"})
INT_COLUMNS = frozenset({"branch", "n_equal_optima", "runs"})
STR_COLUMNS = frozenset({"name", "description", "convention", "free", "sim_outcome", "sim_status", "status",
                         "mounting", "estimator", "tuning_unit", "tuning_name", "label"})


def column_type(name: str) -> str | None:
    """The type of a documented column: "complex_list", "bool", "int", "str" or "float"; None if undocumented."""
    if name in COMPLEX_COLUMNS:
        return "complex_list"
    if name in BOOL_COLUMNS:
        return "bool"
    if name in INT_COLUMNS:
        return "int"
    if name in STR_COLUMNS:
        return "str"
    return "float" if name in COLUMNS or name in ESTIMATOR_COLUMNS else None


@dataclass(frozen=True)
class Excerpt:
    """What the LaTeX and Markdown versions of a table show.

    Attributes
    ----------
    parts : tuple of (str, tuple of str)
        (title, columns) of each part, printed one below the other (a wide table split so that
        each part fits a portrait page). The pseudo-column ``row`` is the row's number (1, 2, ...)
        by which the parts refer to each other.
    note_column : str or tuple of str, optional
        Long text columns (status, reason): each row's texts (joined with "; ", "ok" left out)
        are printed once per distinct text, as a numbered note under the table, and the rows
        show its number in a column ``note``.
    every_deg : float, optional
        Keep only the rows whose ``theta21_deg`` is a multiple of this (the orientation table's
        excerpt: every 10 deg); all rows when None.
    text_width_cm : dict
        Width of the paragraph (``p{}``) column of each text column in LaTeX, cm.
    """

    parts: tuple[tuple[str, tuple[str, ...]], ...]
    note_column: str | tuple[str, ...] | None = None
    every_deg: float | None = None
    text_width_cm: tuple[tuple[str, float], ...] = ()

    @property
    def columns(self) -> list[str]:
        """Every column shown, in order of first appearance."""
        return list(dict.fromkeys(c for _, cols in self.parts for c in cols))


#: the excerpts of the two export tables
N3_COLUMNS = tuple(f"n3_{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))
EXCERPTS = {
    "orientation": Excerpt(
        parts=(
            ("direction cosines N3 of gyro 3 (rows: output, input, spin axis in the body frame)",
             ("theta21_deg", *N3_COLUMNS)),
            ("Euler angles of gyro 3, cost and conditioning",
             ("theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "J", "closed_form_gap",
              "max_real_eig", "sigma_min_output", "sigma_min_input")),
            ("mounting margin and verdict", ("theta21_deg", "mounting_margin_deg", "mounting")),
            ("step response (overshoot of the paper's step; worst and RMS over 26 step directions, linearized)",
             ("theta21_deg", "branch", "overshoot_mean_pct", "overshoot_worst_pct", "overshoot_rms_pct",
              "settling_time_s", "settling_ratio")),
        ),
        note_column=("status", "sim_status"),
        every_deg=10.0,
    ),
    "designs": Excerpt(
        parts=(
            ("what each design is", ("row", "name", "description")),
            ("Euler angles", ("row", "name", "convention", "theta21_deg", "theta3_1_deg", "theta3_2_deg",
                              "theta3_3_deg")),
            ("direction cosines N3 of gyro 3 (rows: output, input, spin axis in the body frame)", ("row", *N3_COLUMNS)),
            ("cost and conditioning", ("name", "J", "J_lqr", "closed_form_gap", "max_real_eig", "sigma_min_output",
                                       "sigma_min_input")),
            ("mounting margin and verdict", ("name", "mounting_margin_deg", "mounting")),
            ("step response", ("name", "overshoot_mean_pct", "overshoot_worst_pct", "overshoot_rms_pct",
                               "settling_time_s", "settling_ratio")),
        ),
        note_column=("status", "sim_status"),
        text_width_cm=(("name", 3.0), ("convention", 2.0), ("description", 7.5)),
    ),
    "estimators": Excerpt(
        parts=(("error of the estimate", ("estimator", "tuning", "tuning_unit", "total_error_p95_pct", "bias_p95_pct",
                                            "noise_rms_rad_s")),
               ("speed", ("estimator", "tuning", "tuning_unit", "settling_time_s", "gyro_settling_time_s",
                          "bandwidth_hz"))),
        note_column="status",
        text_width_cm=(("estimator", 2.5), ("tuning_unit", 1.2)),
    ),
}


def _two_lines(top: str, unit: str) -> str:
    return rf"\shortstack{{{top}\\{unit}}}"


#: column headers of the LaTeX versions (units on a second line)
LATEX_LABELS = {
    "name": "design", "convention": "convention", "description": "what it is",
    "theta21_deg": _two_lines(r"$\theta^2_1$", "(deg)"), "theta2_2_deg": _two_lines(r"$\theta^2_2$", "(deg)"),
    "theta2_3_deg": _two_lines(r"$\theta^2_3$", "(deg)"),
    **{f"theta3_{k}_deg": _two_lines(rf"$\theta^3_{k}$", "(deg)") for k in (1, 2, 3)},
    **{f"n3_{i}{j}": rf"$n^3_{{{i}{j}}}$" for i in (1, 2, 3) for j in (1, 2, 3)},
    "branch": "branch", "n_equal_optima": _two_lines("equal", "optima"),
    "J": _two_lines("$J$", r"($\tau$)"), "J_lqr": _two_lines(r"$J_{\mathrm{lqr}}$", r"($\tau$)"),
    "closed_form_gap": r"$J/J_{\mathrm{lqr}} - 1$",
    "max_real_eig": _two_lines(r"$\max \operatorname{Re}\lambda$", r"($1/\tau$)"),
    "sigma_min_output": r"$\sigma_{\min}(M)$", "sigma_min_input": r"$\sigma_{\min}(N_{\mathrm{in}})$",
    "overshoot_mean_pct": _two_lines(r"$\overline{\mathrm{OS}}$", r"(\%)"),
    "overshoot_worst_pct": _two_lines(r"$\mathrm{OS}_{\mathrm{worst}}$", r"(\%)"),
    "overshoot_rms_pct": _two_lines(r"$\mathrm{OS}_{\mathrm{rms}}$", r"(\%)"),
    "settling_time_s": _two_lines(r"$t_{5\%}$", "(ms)"), "settling_ratio": _two_lines("gyro / $x$", "(-)"),
    "mounting_margin_deg": _two_lines("mounting margin", "(deg)"), "mounting": "verdict",
    "success": "ok", "note": "note", "row": "\\#", "paper_printed": "paper-printed", "verdict": "status",
    "estimator": "estimator", "tuning": "tuning", "tuning_unit": "unit", "label": "estimator",
    "total_error_p95_pct": _two_lines("error p95", r"(\%)"), "bias_p95_pct": _two_lines("bias p95", r"(\%)"),
    "noise_rms_rad_s": _two_lines("noise RMS", "(rad/s)"),
    "gyro_settling_time_s": _two_lines("gyros'", r"$t_{5\%}$ (ms)"),
    "bandwidth_hz": _two_lines("bandwidth", "(Hz)"),
}

#: column headers of the Markdown versions
MARKDOWN_LABELS = {
    "name": "design", "convention": "convention", "description": "what it is",
    "theta21_deg": "θ²₁ (deg)", "theta3_1_deg": "θ³₁ (deg)", "theta3_2_deg": "θ³₂ (deg)", "theta3_3_deg": "θ³₃ (deg)",
    **{f"n3_{i}{j}": f"n³_{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)},
    "branch": "branch", "n_equal_optima": "equal optima",
    "J": "J (τ)", "J_lqr": "J_lqr (τ)", "closed_form_gap": "J/J_lqr − 1", "max_real_eig": "max Re λ (1/τ)",
    "sigma_min_output": "σ_min(M)", "sigma_min_input": "σ_min(N_in)", "overshoot_mean_pct": "mean OS (%)",
    "overshoot_worst_pct": "worst OS (%)", "overshoot_rms_pct": "RMS OS (%)", "settling_time_s": "t_5% (ms)",
    "settling_ratio": "gyro / x", "mounting_margin_deg": "mounting margin (deg)", "mounting": "verdict",
    "success": "ok", "note": "note", "row": "#", "paper_printed": "paper-printed",
    "verdict": "status",
    "estimator": "estimator", "tuning": "tuning", "tuning_unit": "unit", "label": "estimator",
    "total_error_p95_pct": "error p95 (%)", "bias_p95_pct": "bias p95 (%)", "noise_rms_rad_s": "noise RMS (rad/s)",
    "gyro_settling_time_s": "gyros' t_5% (ms)", "bandwidth_hz": "bandwidth (Hz)",
}


def schema(columns: Sequence[str] | None = None) -> pd.DataFrame:
    """The documented columns (:data:`COLUMNS`) as a DataFrame: column, type, description, tables."""
    names = list(COLUMNS) if columns is None else list(columns)
    rows = []
    for c in names:
        where = [t for t, cols in (("orientation", ORIENTATION_COLUMNS), ("designs", DESIGN_COLUMNS)) if c in cols]
        rows.append({"column": c, "type": column_type(c), "description": COLUMNS[c], "tables": ", ".join(where)})
    return pd.DataFrame(rows)


def schema_markdown() -> str:
    """The rows of the README's column table: ``| `name` | O/D | description |`` (O = orientation, D = designs)."""
    lines = []
    for c, desc in COLUMNS.items():
        where = "/".join(t for t, cols in (("O", ORIENTATION_COLUMNS), ("D", DESIGN_COLUMNS)) if c in cols)
        lines.append(f"| `{c}` | {where} | {desc.replace('|', '/')} |")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# the recommendation table (gyroblock.reports.recommendation_table): the headers of its columns
# that the tables above do not have (one unit each, on the header's second line)

#: column -> (LaTeX header, Markdown header)
RECOMMENDATION_LABELS = {
    "estimator": ("estimator", "estimator"),
    "tuning": ("tuning", "tuning"),
    "tuning_unit": (_two_lines("tuning", "unit"), "tuning unit"),
    "gyro_settling_time_s": (_two_lines(r"gyros' $t_{5\%}$", "(ms)"), "gyros' t_5% (ms)"),
    "settling_target_s": (_two_lines(r"target $t_{5\%}$", "(ms)"), "target t_5% (ms)"),
    "meets_target": (_two_lines("within", "target"), "within target"),
    "overshoot_pct": (_two_lines("overshoot", r"(\%)"), "overshoot (%)"),
    "total_error_p95_pct": (_two_lines("p95 total", r"(\%)"), "p95 total (%)"),
    "floor_pct": (_two_lines("floor", r"(\%)"), "floor (%)"),
    "x_floor": (_two_lines("p95 / floor", "(-)"), "p95 / floor"),
    "classic_total_error_p95_pct": (_two_lines("classic p95", r"(\%)"), "classic p95 (%)"),
}
LATEX_LABELS.update({c: t for c, (t, _) in RECOMMENDATION_LABELS.items() if c not in LATEX_LABELS})
MARKDOWN_LABELS.update({c: m for c, (_, m) in RECOMMENDATION_LABELS.items() if c not in MARKDOWN_LABELS})
