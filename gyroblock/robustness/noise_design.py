"""Orientations designed for noise: the J-against-noise front, and how much the orientation matters
to the Kalman filter.

:func:`noise_pareto` solves the transient+noise design
(:func:`gyroblock.direct_design.noise_criterion.design_transient_noise`) for a sweep of
``noise_weight`` and tabulates J against the exact noise of the estimate (and the first-order
static error the budget leaves, which a noise-only design may worsen: it trades the input axes'
conditioning for the output axes').

:func:`kalman_orientation_study` evaluates the steady Kalman filter of the block
(:meth:`gyroblock.estimation.estimators.Kalman.steady_state`) over gyro 3's orientations at a fixed theta^2_1
(seeded uniform draws of its Euler angles, plus the named designs) and compares the spread of
its error with the spread of the compensated estimator's noise and of the static error floor over
the same orientations: the measure of how much the orientation still matters when the estimator
is optimal.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from ..direct_design import DesignOptions, DesignProblem
from ..direct_design.noise_criterion import REFERENCE_RATE_NORM, design_kalman, design_transient_noise
from ..error_budget import ErrorBudget, as_budget, rate_equivalent_noise
from ..errors import InvalidParameterError, SingularOrientationError
from ..estimation import Compensated, Kalman, Onboard, as_estimator
from ..estimation.static_error import isotropic_static_variance
from ..execution import run_chunks
from ..model import cost_matrix, linearized_F
from ..orientation import BlockOrientation
from ..params import as_gyro_triple
from ..validation import angle_deg, finite_array, integer, positive_scalar

__all__ = ["kalman_orientation_study", "noise_pareto", "noise_pareto_point", "noise_pareto_points", "orientation_row",
           "paper_problem"]


def paper_problem(theta21_deg: float, free: str = "theta3") -> DesignProblem:
    """The paper's placement (gyro 1 N = I, gyro 2 at (theta21, 0, 90)) as a transient design problem,
    weights (1, 1, 1), J = trace(P), no conditioning bound."""
    t21 = angle_deg(theta21_deg, "theta21_deg")
    return DesignProblem(theta1=np.zeros(3), theta2=np.array([t21, 0.0, 90.0]), free=free, weights=(1.0, 1.0, 1.0),
                         objective=np.eye(3))


def _static_rms(o: BlockOrientation, b: ErrorBudget) -> float:
    return math.sqrt(isotropic_static_variance(o.input_axes, b.misalignment_arcmin * math.pi / 10800.0,
                                               b.param_spread, REFERENCE_RATE_NORM))


def noise_pareto_point(args: tuple) -> dict[str, Any]:
    """One point of :func:`noise_pareto`: ``args = (theta21_deg, noise_weight, budget, kwargs)``."""
    t21, wgt, b, kw = args
    d = design_transient_noise(paper_problem(t21), DesignOptions(n_starts=kw.pop("n_starts", 4)), wgt, b, **kw)
    s_in = rate_equivalent_noise(b.noise, as_gyro_triple(kw.get("params")))
    row: dict[str, Any] = {"noise_weight": wgt, "success": d.success, "status": d.status, "J": d.J}
    if d.success:
        nr = as_estimator(kw.get("estimator")).noise_rms_rad_s(Onboard.of(d.orientation, kw.get("params"), b))
        row.update(noise_rms_rad_s=nr, noise_amplification=nr / s_in, static_rms_rad_s=_static_rms(d.orientation, b),
                   sigma_min_output=d.sigma_min_output, sigma_min_input=d.sigma_min_input,
                   **{f"theta3_{k + 1}_deg": float(d.theta3_deg[k]) for k in range(3)})
    else:
        row.update(noise_rms_rad_s=float("nan"), noise_amplification=float("nan"), static_rms_rad_s=float("nan"),
                   sigma_min_output=float("nan"), sigma_min_input=float("nan"),
                   **{f"theta3_{k + 1}_deg": float("nan") for k in range(3)})
    return row


def noise_pareto_points(chunk: Sequence[tuple]) -> list[dict[str, Any]]:
    """:func:`noise_pareto_point` of each entry (a chunk for :func:`gyroblock.execution.run_chunks`)."""
    return [noise_pareto_point((a[0], a[1], a[2], dict(a[3]))) for a in chunk]


def noise_pareto(
    theta21_deg: float = 40.0,
    noise_weights: Sequence[float] = (0.0, 1e-5, 1e-4, 1e-3, 1e-2),
    budget: ErrorBudget | None = None,
    *,
    estimator: Any = None,
    include_static: bool = False,
    n_starts: int = 4,
    params: Any = None,
    executor: Any = None,
) -> pd.DataFrame:
    """J against the exact noise of the estimate over ``noise_weight`` (the transient+noise design).

    Parameters
    ----------
    theta21_deg : float
        Gyro 2's theta^2_1, degrees (gyro 3 designed).
    noise_weights : sequence of float
        >= 0; 0 is the transient-only optimum.
    budget : ErrorBudget, optional
        Default :meth:`ErrorBudget.reference`.
    estimator, include_static, n_starts, params :
        As :func:`gyroblock.direct_design.noise_criterion.design_transient_noise`.
    executor :
        As :func:`gyroblock.monte_carlo` (each point independent: the rows do not depend on it).

    Returns
    -------
    pandas.DataFrame
        One row per weight: ``noise_weight``, ``success``, ``status``, ``J``, ``noise_rms_rad_s``,
        ``noise_amplification`` (over the sensors' rate-equivalent noise), ``static_rms_rad_s``
        (isotropic first-order static error of the budget), the conditioning, gyro 3's angles,
        and ``pareto`` (no other point has both a smaller J and a smaller noise).
    """
    b = as_budget(budget)
    ws = [positive_scalar(w, "noise_weights", allow_zero=True) for w in np.atleast_1d(np.asarray(noise_weights, float))]
    if not ws:
        raise InvalidParameterError("noise_weights must hold at least one weight >= 0")
    est = as_estimator(estimator)
    kw = {"estimator": est, "include_static": bool(include_static),
          "params": params, "n_starts": integer(n_starts, "n_starts", minimum=1)}
    args = [(float(theta21_deg), w, b, tuple(kw.items())) for w in ws]
    rows = run_chunks(noise_pareto_points, [[a] for a in args], executor=executor, desc="noise pareto")
    df = pd.DataFrame(rows)
    J = df["J"].to_numpy(float)
    A = df["noise_rms_rad_s"].to_numpy(float)
    fin = np.isfinite(J) & np.isfinite(A)
    df["pareto"] = [bool(fin[i] and not np.any(fin & (J < J[i]) & (A < A[i]))) for i in range(len(df))]
    df.attrs.update(theta21_deg=float(theta21_deg), budget=b.as_dict(), estimator=est.label,
                    include_static=bool(include_static))
    return df


def orientation_row(o: BlockOrientation, b: ErrorBudget, q: float, params: Any = None) -> dict[str, Any]:
    """The numbers of one orientation in :func:`kalman_orientation_study`."""
    onboard, kalman = Onboard.of(o, params, b), Kalman(q)
    row = {"kalman_rate_rms_rad_s": kalman.rate_rms_rad_s(onboard),
           "kalman_noise_rms_rad_s": kalman.noise_rms_rad_s(onboard),
           "static_rms_rad_s": _static_rms(o, b),
           "sigma_min_output": float(np.linalg.svd(o.output_axes, compute_uv=False)[-1]),
           "sigma_min_input": float(np.linalg.svd(o.input_axes, compute_uv=False)[-1])}
    J, comp = float("nan"), float("nan")
    try:
        F = linearized_F(orientation=o)
        if np.all(np.linalg.eigvals(F).real < 0):
            J = float(np.trace(cost_matrix(F)))
            comp = Compensated().noise_rms_rad_s(onboard)
    except SingularOrientationError:
        pass
    row.update(J=J, compensated_noise_rms_rad_s=comp)
    return row


def kalman_orientation_study(
    theta21_deg: float = 40.0,
    budget: ErrorBudget | None = None,
    q: float = 1e-6,
    n_orientations: int = 200,
    seed: int = 0,
    *,
    named: dict[str, Any] | None = None,
    design: bool = True,
    include_static: bool = True,
    n_starts: int = 3,
    params: Any = None,
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """How much gyro 3's orientation matters to the steady Kalman filter (module docstring).

    Parameters
    ----------
    theta21_deg : float
    budget : ErrorBudget, optional
        Default :meth:`ErrorBudget.reference`.
    q : float
        The filter's tuning, rad^2/s^3.
    n_orientations : int
        Seeded draws of gyro 3's Euler angles (theta_1, theta_3 uniform on [0, 360), sin(theta_2)
        uniform on [-1, 1]: uniform over the rotations' first two axes); those with
        sigma_min(N_in) < 0.05 are dropped (the rate is then barely observable).
    named : dict, optional
        name -> gyro 3's angles (degrees), evaluated too (e.g. the J-optimal design).
    design : bool
        Also design for the filter (:func:`gyroblock.direct_design.noise_criterion.design_kalman`,
        ``include_static``, ``n_starts``) and add the optimum as the row "kalman-optimal".

    Returns
    -------
    table : pandas.DataFrame
        One row per orientation: ``name`` ("" for the draws), gyro 3's angles,
        ``kalman_rate_rms_rad_s`` (the filter's own steady rate error, from its Riccati
        equation), ``kalman_noise_rms_rad_s`` (its estimate's noise for a constant rate: the
        Lyapunov equation of the steady filter with the sensor noises only),
        ``static_rms_rad_s``, ``compensated_noise_rms_rad_s`` and ``J`` (NaN where F is not
        Hurwitz), the conditioning.
    summary : dict
        Over the draws: min, median and max of each quantity and the ratio max/min (the spread
        the orientation makes), and the named rows' values.
    """
    b = as_budget(budget)
    n = integer(n_orientations, "n_orientations", minimum=1, maximum=100_000)
    qq = positive_scalar(q, "q")
    t21 = angle_deg(theta21_deg, "theta21_deg")
    rng = np.random.default_rng(np.random.SeedSequence(integer(seed, "seed", minimum=0)))
    t1 = rng.uniform(0.0, 360.0, n)
    t2 = np.degrees(np.arcsin(rng.uniform(-1.0, 1.0, n)))
    t3 = rng.uniform(0.0, 360.0, n)
    entries: list[tuple[str, np.ndarray]] = [("", np.array([t1[k], t2[k], t3[k]])) for k in range(n)]
    for name, th in (named or {}).items():
        entries.append((str(name), finite_array(th, f"named[{name!r}]", shape=(3,))))
    rows = []
    for name, th in entries:
        o = BlockOrientation.paper(t21, th)
        if not name and np.linalg.svd(o.input_axes, compute_uv=False)[-1] < 0.05:
            continue
        rows.append({"name": name, **{f"theta3_{k + 1}_deg": float(th[k]) for k in range(3)},
                     **orientation_row(o, b, qq, params)})
    kd = None
    if design:
        starts = [np.concatenate([[0.0, 0.0, 0.0, t21, 0.0, 90.0], np.asarray(th, float)]) for th in (named or {}).values()]
        kd = design_kalman(paper_problem(t21), DesignOptions(n_starts=n_starts), b, Kalman(qq), include_static=include_static,
                           params=params, extra_starts=starts or None)
        th = np.asarray(kd.orientation.theta3_deg, float)
        rows.append({"name": "kalman-optimal", **{f"theta3_{k + 1}_deg": float(th[k]) for k in range(3)},
                     **orientation_row(kd.orientation, b, qq, params)})
    df = pd.DataFrame(rows)
    draws = df[df["name"] == ""]
    summary: dict[str, Any] = {"q": qq, "theta21_deg": t21, "n_draws": len(draws), "budget": b.as_dict()}
    for col in ("kalman_rate_rms_rad_s", "kalman_noise_rms_rad_s", "static_rms_rad_s", "compensated_noise_rms_rad_s",
                "J"):
        v = draws[col].to_numpy(float)
        v = v[np.isfinite(v)]
        if v.size:
            summary[col] = {"min": float(v.min()), "median": float(np.median(v)), "max": float(v.max()),
                            "max_over_min": float(v.max() / v.min()) if v.min() > 0 else float("inf"),
                            "n": int(v.size)}
    summary["named"] = {r["name"]: {k: r[k] for k in ("kalman_rate_rms_rad_s", "kalman_noise_rms_rad_s",
                                                       "static_rms_rad_s", "compensated_noise_rms_rad_s", "J")}
                        for _, r in df[df["name"] != ""].iterrows()}
    if kd is not None:
        summary["kalman_design"] = {"status": kd.status, "success": kd.success,
                                    "objective_rms_rad_s": kd.objective_rms_rad_s,
                                    "start_rms_rad_s": kd.start_rms_rad_s,
                                    "theta3_deg": list(map(float, kd.orientation.theta3_deg))}
    return df, summary
