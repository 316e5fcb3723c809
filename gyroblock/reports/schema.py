"""The schema of the export tables: every column with its description and units.

One definition read by the table builders (:mod:`gyroblock.reports.tables`), the writers and
readers (:mod:`gyroblock.reports.table_io`), the JSON metadata and the README's schema section.
"""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

__all__ = [
    "BOOL_COLUMNS", "COLUMNS", "COMPLEX_COLUMNS", "DESIGN_COLUMNS", "DISPLAY_COLUMNS", "LATEX_LABELS", "MARKDOWN_LABELS",
    "ORIENTATION_COLUMNS", "SIM_COLUMNS", "STR_COLUMNS", "TABLE_STEMS", "schema",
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
    "J": "transient cost J = trace(P), F^T P + P F + I + F^T diag(a) F = 0 (tau units) [-]; NaN if F is not Hurwitz",
    "J_lqr": "LQR lower bound trace(A) of the reduced problem (7) at theta^2_1 [-]; NaN where undefined (rank W < 3, free gyro 2)",
    "closed_form_gap": "J / J_lqr - 1 [-]: 0 where the closed form (10)-(12) realizes the LQR optimum",
    "realizable": "an admissible closed-form branch (10)-(12) exists at theta^2_1 (LQR gain exactly realizable)",
    "eigenvalues": "eigenvalues of the linearized inverse problem F (tau = (H/A) t units) [-]; "
                   "CSV: 're+imj;re+imj;re+imj', JSON: [[re, im], ...]; empty/null without a design",
    "max_real_eig": "largest real part of the eigenvalues of F (tau units) [-]; < 0 means stable",
    "sigma_min_output": "smallest singular value of M, the output-axis matrix (rows: output axes of the 3 gyros) [-]",
    "sigma_min_input": "smallest singular value of N_in, the input-axis matrix (rows: input axes) [-]",
    "min_singular_value": "conditioning bound imposed on sigma_min_output and sigma_min_input [-] (0: none)",
    "overshoot_1_pct": "overshoot sigma_1 of x_1 for the paper's step (0.10472 rad/s on each axis) [%]",
    "overshoot_2_pct": "overshoot sigma_2 of x_2 [%]",
    "overshoot_3_pct": "overshoot sigma_3 of x_3 [%]",
    "overshoot_mean_pct": "mean of sigma_1..3 [%] (the paper's Fig. 2)",
    "settling_time_s": "max_j settling time of x_j into the 5 % band [s]; NaN if not settled by sim_t_end_s",
    "settling_time_2pct_s": "max_j settling time of x_j into the 2 % band [s]",
    "gyro_settling_time_s": "max_i settling time of the classic readings -Q_i/H into 5 % of their steady state [s]",
    "settling_ratio": "gyro_settling_time_s / settling_time_s: how much faster x settles than the gyros [-]",
    "static_error_max_pct": "max_j |x_j(t_end) - w_j| / |w_j| [%] (integration error only)",
    "classic_error_max_pct": "max_i |classic reading error| of the gyros at steady state [%]",
    "sim_t_end_s": "simulated span [s] (auto: 12 time constants of the slowest eigenvalue, at least 0.1 s)",
    "sim_diverged": "the simulation diverged (unstable inverse problem, failed integration or growing error)",
    "sim_status": "'ok', or why simulation metrics are missing ('diverged: ...', 'not simulated: ...')",
    "success": "a verified optimal (or, for 'none', a stable) orientation exists for this row",
    "status": "solver status (IPOPT return status) or why there is no design",
}

#: columns of :func:`orientation_table`
ORIENTATION_COLUMNS = [
    "theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg",
    *[f"n3_{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)],
    "J", "J_lqr", "closed_form_gap", "realizable", "eigenvalues", "max_real_eig", "sigma_min_output",
    "sigma_min_input", "overshoot_1_pct", "overshoot_2_pct", "overshoot_3_pct", "overshoot_mean_pct",
    "settling_time_s", "settling_time_2pct_s", "gyro_settling_time_s", "settling_ratio", "static_error_max_pct",
    "classic_error_max_pct", "sim_t_end_s", "sim_diverged", "sim_status", "success", "status",
]

#: columns of :func:`designs_table`
DESIGN_COLUMNS = [
    "name", "description", "convention", "free", "a1", "a2", "a3", "theta1_1_deg", "theta21_deg", "theta2_2_deg",
    "theta2_3_deg", *[c for c in ORIENTATION_COLUMNS if c != "theta21_deg" and c not in ("success", "status")],
    "min_singular_value", "success", "status",
]

#: columns of the simulation part of a row
SIM_COLUMNS = [
    "overshoot_1_pct", "overshoot_2_pct", "overshoot_3_pct", "overshoot_mean_pct", "settling_time_s",
    "settling_time_2pct_s", "gyro_settling_time_s", "settling_ratio", "static_error_max_pct", "classic_error_max_pct",
    "sim_t_end_s", "sim_diverged", "sim_status",
]

#: columns holding a sequence of complex numbers
COMPLEX_COLUMNS = frozenset({"eigenvalues"})

#: columns of booleans and of text (the CSV reader restores their types from these)
BOOL_COLUMNS = frozenset({"realizable", "sim_diverged", "success", "stable", "controllable"})
STR_COLUMNS = frozenset({"name", "description", "convention", "free", "sim_status", "status"})

#: columns shown in the LaTeX and Markdown versions (CSV and JSON carry every column)
DISPLAY_COLUMNS = {
    "orientation": ["theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "J", "J_lqr", "closed_form_gap",
                    "max_real_eig", "sigma_min_output", "overshoot_mean_pct", "settling_time_s", "settling_ratio",
                    "success"],
    "designs": ["name", "convention", "free", "theta21_deg", "theta3_1_deg", "theta3_2_deg", "theta3_3_deg", "J",
                "J_lqr", "closed_form_gap", "max_real_eig", "sigma_min_output", "sigma_min_input",
                "overshoot_mean_pct", "settling_ratio", "success", "status"],
}

#: column headers of the LaTeX and Markdown versions
LATEX_LABELS = {
    "theta21_deg": r"$\theta^2_1$ (deg)", "theta2_2_deg": r"$\theta^2_2$ (deg)", "theta2_3_deg": r"$\theta^2_3$ (deg)",
    "theta3_1_deg": r"$\theta^3_1$ (deg)", "theta3_2_deg": r"$\theta^3_2$ (deg)", "theta3_3_deg": r"$\theta^3_3$ (deg)",
    "J": r"$J$", "J_lqr": r"$J_{\mathrm{lqr}}$", "closed_form_gap": r"$J/J_{\mathrm{lqr}} - 1$",
    "max_real_eig": r"$\max \operatorname{Re}\lambda$", "sigma_min_output": r"$\sigma_{\min}(M)$",
    "sigma_min_input": r"$\sigma_{\min}(N_{\mathrm{in}})$", "overshoot_mean_pct": r"$\bar\sigma$ (\%)",
    "settling_time_s": r"$t_{5\%}$ (ms)", "settling_ratio": r"gyro/$x$", "success": "ok",
}

MARKDOWN_LABELS = {
    "theta21_deg": "θ²₁ (deg)", "theta3_1_deg": "θ³₁ (deg)", "theta3_2_deg": "θ³₂ (deg)", "theta3_3_deg": "θ³₃ (deg)",
    "closed_form_gap": "J/J_lqr − 1", "max_real_eig": "max Re λ", "sigma_min_output": "σ_min(M)",
    "sigma_min_input": "σ_min(N_in)", "overshoot_mean_pct": "mean σ (%)", "settling_time_s": "t_5% (ms)",
    "settling_ratio": "gyro / x", "success": "ok",
}


def schema(columns: Sequence[str] | None = None) -> pd.DataFrame:
    """The documented columns (:data:`COLUMNS`) as a DataFrame: column, description, tables."""
    names = list(COLUMNS) if columns is None else list(columns)
    rows = []
    for c in names:
        where = [t for t, cols in (("orientation", ORIENTATION_COLUMNS), ("designs", DESIGN_COLUMNS)) if c in cols]
        rows.append({"column": c, "description": COLUMNS[c], "tables": ", ".join(where)})
    return pd.DataFrame(rows)
