"""The onboard estimators compared under an error budget: Monte Carlo, trade-off, goals.

:func:`compare_estimators` runs the paper's step on ``runs`` copies of the block drawn from an
:class:`~gyroblock.error_budget.ErrorBudget` (misalignment, parameter spread: as
:func:`gyroblock.monte_carlo`, same draws for the same seed: both are trials of one engine,
:mod:`gyroblock.robustness.engine`) and feeds every estimator
(:mod:`gyroblock.estimation.estimators`) with the same measured samples (common random numbers):
one simulation per run, every estimator and tuning on it, once with the sensor noise and once
without. :func:`tradeoff` reduces the table to each family's frontier (total error against
settling time), :func:`goals` checks the two goals of a block designer against the classic
reading, :func:`recommend` picks what to build.

Definitions (per row of :func:`compare_estimators`, i.e. per estimator and tuning)
-----------------------------------------------------------------------------------
steady window
    The last quarter of the span (:data:`gyroblock.robustness.trials.STEADY_FRACTION`).
``total_error_p95_pct``
    The 95th percentile, pooled over the runs and over the samples of the steady window, of the
    worst axis' ``|x_j - w_j| / |w_j| * 100`` of the run with noise (bias and noise together).
``bias_p95_pct``
    The 95th percentile over the runs of the worst axis' ``|mean over the steady window of
    (x_j - w_j)| / |w_j| * 100`` of the run without noise (misalignment, parameter spread, the
    estimator's own static error and the gyros' transient left in the window).
``noise_rms_rad_s``
    ``sqrt(mean over runs, steady samples and axes of (x_noisy - x_clean)^2)``: the noise part of
    the estimate, exactly (the same run with and without sensor noise).
``noise_rms_lyapunov_rad_s``
    The prediction of the linearized estimator at the step's steady state
    (:meth:`~gyroblock.estimation.estimators.Estimator.noise_covariance`; NaN for a sampled-data
    estimator on the continuous computer).
``diverged_frac``, ``status``
    The fraction of runs without a usable estimate (diverged, or failed: the run could not be
    computed), and what went wrong, if anything ("ok", "diverged in k of N runs", "failed in k of
    N runs (run i: failed: <error>: <message>)", "not settled ...").
``settling_time_s``
    The median over the runs of the worst axis' 5 % settling time of the run without noise
    (:func:`gyroblock.simulation.metrics.settling_times` on the sample grid; NaN when more
    than half of the runs have an axis outside the band at t_end): the estimator's dynamics,
    not its noise.
``gyro_settling_time_s``
    The median over the runs of the slowest gyro's 5 % settling time (as in
    :func:`gyroblock.simulate_step`).
``bandwidth_hz``
    :meth:`~gyroblock.estimation.estimators.Estimator.bandwidth_hz` of the nominal block.
``tuning``, ``tuning_unit``, ``tuning_name``
    The tuning's value, its unit and what it is (:data:`TUNING_UNITS`): a low-pass filter's cutoff
    in ``Hz`` (``tuning_name`` "cutoff_hz"), a Kalman filter's process-noise density q in
    ``rad^2/s^3`` ("q_rad2_s3"); NaN, "" and "" for an untuned family. One column holds the
    numbers and the next their unit, so that no column mixes Hz and q without saying so.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pandas as pd

from ..block import Block, refuse_angles_beside
from ..error_budget import ErrorBudget, as_budget
from ..errors import InvalidParameterError
from ..estimation import Classic, Estimator, Measurements, Onboard, RegulatedKalman, as_estimators
from ..estimation.sensors import measure
from ..execution import RunOptions
from ..model import param_vector, theta_rad
from ..orientation import BlockOrientation
from ..redundancy.onboard_n import FAMILIES_N, family_n
from ..simulation.integrators import steady_state_solver
from ..simulation.metrics import (
    BAND_5PCT,
    BLOWUP_FACTOR,
    clip_overshoot,
    max_defined,
    max_or_nan,
    peak_deviation_pct,
    settling_times,
)
from ..validation import integer
from .engine import LOWER, StepExperiment, experiment_keywords, guarded_run, run_trials, step_experiment
from .experiment_n import StepExperimentN, gyro_groups, step_experiment_n
from .memory import comparison_bytes
from .trials import STEADY_FRACTION

__all__ = ["COLUMNS", "TUNING_UNITS", "ComparisonTrial", "Truth", "estimator_row", "failed_estimate", "median_or_nan", "one_estimate", "compare_estimators", "comparison_run", "estimator_responses", "goals",
           "recommend", "tuning_unit", "run_measurements", "steady_beta", "tradeoff"]

#: the columns of :func:`compare_estimators`, in order
COLUMNS = ("estimator", "tuning", "tuning_unit", "tuning_name", "label", "bias_p95_pct", "noise_rms_rad_s",
           "noise_rms_lyapunov_rad_s", "total_error_p95_pct", "settling_time_s", "settling_time_p95_s",
           "gyro_settling_time_s", "settling_ratio", "bandwidth_hz", "runs", "diverged_frac", "status")


#: the unit of each kind of tuning (an estimator family's ``tuning_name``): the ``tuning_unit`` column
TUNING_UNITS = {"cutoff_hz": "Hz", "q_rad2_s3": "rad^2/s^3"}


def tuning_unit(tuning_name: str | None) -> str:
    """The unit of a tuning named ``tuning_name`` (:data:`TUNING_UNITS`; "" for an untuned family: None or "").

    Raises
    ------
    InvalidParameterError
        A tuning name without a unit here (a new tuned family must add its unit to :data:`TUNING_UNITS`).
    """
    if not tuning_name:
        return ""
    if tuning_name not in TUNING_UNITS:
        raise InvalidParameterError(f"tuning_name must be one of {sorted(TUNING_UNITS)} (a tuning with a known unit) "
                                    f"or empty, got {tuning_name!r}")
    return TUNING_UNITS[tuning_name]


@dataclass(frozen=True)
class ComparisonTrial:
    """The runs of one :func:`compare_estimators` call (picklable, sent to the workers): the experiment
    and the estimators compared on it."""

    experiment: StepExperiment
    estimators: tuple[Estimator, ...]

    def run(self, i: int) -> dict[str, Any]:
        """Run i (:func:`comparison_run`)."""
        return comparison_run(self, i)


@dataclass(frozen=True, eq=False)
class Truth:
    """What an estimate is judged against: the times since the step (n,), s, the true rate (n, 3) and the
    classic readings (n, 3) there, and the computer's samples before the step (``n_pre``: its estimates
    there are dropped)."""

    t: np.ndarray
    w: np.ndarray
    x_classic: np.ndarray
    n_pre: int = 0


def run_measurements(trial: ComparisonTrial, i: int) -> tuple[Any, Measurements, Measurements, Truth]:
    """Run ``i`` of ``trial``: the simulation of its true block, what the computer reads, and the truth.

    Returns ``(sim, clean, noisy, truth)``: the simulation of the block drawn for run i (misalignment,
    parameter spread: the draws of :func:`gyroblock.monte_carlo`'s run i; a sampled budget: the
    gyros alone, :class:`gyroblock.simulation.GyroResponse`; a continuous one: with the nominal
    block's algorithm (2), :class:`gyroblock.Simulation`), and the
    :class:`~gyroblock.estimation.computer.Measurements` without and with the sensor noise (the
    same object when the budget has no noise or is continuous), from the computer's first sample
    (:meth:`~gyroblock.robustness.engine.StepExperiment.record`: by default before the step), and
    the :class:`Truth` at the samples after the step.
    """
    exp = trial.experiment
    block = exp.draw(i)
    sim = exp.simulate(block)
    if not exp.sampled:
        t = np.asarray(sim.t, float)
        clean = Measurements(t, np.asarray(sim.beta, float), np.asarray(sim.Q, float), None, np.asarray(sim.x, float))
        return sim, clean, clean, Truth(t, np.asarray(sim.omega, float), np.asarray(sim.x_classic, float))
    rec = exp.record(block, sim)
    t = rec.computer_t
    clean = Measurements(t, rec.beta, rec.Q, rec.dbeta0, None)
    noisy = clean
    if not exp.budget.noise.is_zero:
        bm, qm = measure(rec.beta, rec.Q, exp.budget.noise, block.nb, block.nq)
        noisy = Measurements(t, bm, qm, rec.dbeta0, None)
    return sim, clean, noisy, Truth(rec.t, rec.omega, rec.x_classic, rec.n_pre)


def comparison_run(trial: ComparisonTrial, i: int) -> dict[str, Any]:
    """Run ``i``: one simulation of the true block, every estimator with and without noise.

    Returns a dict with ``run``, ``gyro_settling_time_s`` and, per estimator (list in the order
    of ``trial.estimators``): the worst-axis relative errors of the steady window (noisy run),
    the worst-axis bias, the sum of squared noise and its count, the settling time, whether
    the estimate diverged, and ``failed``: None, or why the estimate could not be computed
    (:func:`gyroblock.robustness.memory.failure_status`; a failed simulation fails every
    estimator of the run). A failed run or estimate does not affect the others.

    Raises
    ------
    OutOfMemoryError
        An allocation failed (numpy's MemoryError, CasADi's std::bad_alloc).
    """
    exp = trial.experiment

    def failed(why: str) -> dict[str, Any]:
        return {"run": i, "gyro_settling_time_s": float("nan"), "failed": why,
                "per": [failed_estimate(why) for _ in trial.estimators]}

    return guarded_run(f"compare_estimators run {i} ({exp.size_text()}, {len(trial.estimators)} estimators)",
                       lambda: _estimates(trial, i, *run_measurements(trial, i)), failed)


def failed_estimate(why: str) -> dict[str, Any]:
    """An estimator's part of a run that could not be computed (``why``: the status)."""
    return {"rel": np.zeros(0), "bias": float("nan"), "ss": float("nan"), "count": 0, "settling": float("nan"),
            "overshoot": float("nan"), "diverged": False, "failed": why}


def _estimate_pair(e: Estimator, clean: Measurements, noisy: Measurements, onboard: Onboard, n_pre: int = 0
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The estimates without and with noise at the samples after the step (the first ``n_pre`` dropped)."""
    xc = onboard.estimate(e, clean)  # the computer of three gyros, or of n (experiment_n)
    xn = xc if noisy is clean else onboard.estimate(e, noisy)
    return xc[n_pre:], xn[n_pre:]


def one_estimate(e: Estimator, truth: Truth, clean: Measurements, noisy: Measurements, onboard: Onboard
                  ) -> dict[str, Any]:
    """Estimator ``e``'s part of a run: the steady window's errors, bias, noise, settling, and the worst axis'
    overshoot of the clean estimate (%, :func:`gyroblock.simulation.metrics.clip_overshoot`)."""
    t, w = truth.t, truth.w
    wf = w[-1]
    steady = t >= (1.0 - STEADY_FRACTION) * t[-1]
    scale = np.abs(wf)
    bound = BLOWUP_FACTOR * max(float(np.max(np.abs(w))), 1e-12)
    xc, xn = _estimate_pair(e, clean, noisy, onboard, truth.n_pre)
    ok = bool(np.all(np.isfinite(xc)) and np.all(np.isfinite(xn)) and np.max(np.abs(xn)) <= bound
              and np.max(np.abs(xc)) <= bound)
    if ok:
        rel = np.max(np.abs(xn[steady] - w[steady]) / scale * 100.0, axis=1)
        bias = float(np.max(np.abs(np.mean(xc[steady] - w[steady], axis=0)) / scale * 100.0))
        dn = xn[steady] - xc[steady]
        ss, cnt = float(np.sum(dn**2)), int(dn.size)
        ts = max_or_nan(settling_times(t, np.abs(xc - w), wf, BAND_5PCT))
        over = max_or_nan(clip_overshoot(peak_deviation_pct(xc, wf)))
    else:
        rel, bias, ss, cnt, ts = np.full(int(steady.sum()), np.nan), float("nan"), float("nan"), 0, float("nan")
        over = float("nan")
    return {"rel": rel, "bias": bias, "ss": ss, "count": cnt, "settling": ts, "overshoot": over, "diverged": not ok,
            "failed": None}


def _estimates(trial: ComparisonTrial, i: int, sim: Any, clean: Measurements, noisy: Measurements, truth: Truth
               ) -> dict[str, Any]:
    onboard = trial.experiment.onboard
    per = [guarded_run(f"compare_estimators run {i} ({e.label})", lambda: one_estimate(e, truth, clean, noisy, onboard),
                       failed_estimate) for e in trial.estimators]
    return {"run": i, "gyro_settling_time_s": max_defined(sim.gyro_settling_time_s), "failed": None, "per": per}


def _experiment(theta21_deg: Any, theta3_deg: Any, budget: Any, estimators: Any, tunings: Any, seed: int, **kw: Any
                ) -> ComparisonTrial:
    """The checked trial of :func:`compare_estimators` (``kw``: the experiment's other arguments)."""
    b = as_budget(budget)
    ests = as_estimators(estimators, tunings, b.sampled)
    late = [e.label for e in ests if e.sampled_only and not b.sampled]
    if late:
        raise InvalidParameterError(
            f"estimator {late[0]!r} is a sampled-data filter: it needs budget.rate_hz > 0, got a continuous budget; "
            "expected a sampled budget (e.g. ErrorBudget.reference()) or estimators without it"
        )
    needs_m = any(e.integrates_inverse_problem for e in ests)
    if isinstance(theta21_deg, Block) and theta21_deg.n != 3:  # a block of n gyros: experiment_n
        refuse_angles_beside("theta21_deg/theta3_deg", theta3_deg=theta3_deg)
        if estimators is None:  # every family its computer runs, the regulated filter least-squares (onboard_n)
            ests = [replace(e, static="least-squares") if isinstance(e, RegulatedKalman) else e for e in ests
                    if type(e) in FAMILIES_N]
        for e in ests:
            family_n(e, theta21_deg.n)  # a family n gyros do not run: refused before any work
        return ComparisonTrial(step_experiment_n(theta21_deg, b, seed=seed, output_axes=needs_m, **kw), tuple(ests))
    exp = step_experiment(theta21_deg, theta3_deg, b, seed=seed, output_axes=needs_m, **kw)
    return ComparisonTrial(exp, tuple(ests))


def estimator_responses(theta21_deg: float | None = None, theta3_deg: Any = None, budget: ErrorBudget | None = None,
                        estimators: Sequence[Any] | None = None, run: int = 0, seed: int = 0, **experiment: Any
                        ) -> dict[str, Any]:
    """The sampled simulation of one run: every estimator's output over time, with and without noise.

    Run ``run`` of :func:`compare_estimators` with the same arguments (the same block, draws and
    samples; ``experiment`` its keywords). Returns a dict: ``t`` (n,) s since the step (the samples
    after it), ``w`` (n, 3) the true
    rate, ``gyro_reading`` (n, 3) the classic readings -Q_i/H_i of the gyros, and ``estimates``:
    label -> ``{"noisy": (n, 3), "clean": (n, 3)}`` rad/s.
    """
    kw = experiment_keywords("estimator_responses", experiment)
    trial = _experiment(theta21_deg, theta3_deg, budget, estimators, None, integer(seed, "seed", minimum=0), **kw)
    _, clean, noisy, truth = run_measurements(trial, integer(run, "run", minimum=0))
    onboard = trial.experiment.onboard
    out = {"t": truth.t, "w": truth.w, "gyro_reading": truth.x_classic, "estimates": {}}
    for e in trial.estimators:
        xc, xn = _estimate_pair(e, clean, noisy, onboard, truth.n_pre)
        out["estimates"][e.label] = {"clean": xc, "noisy": xn}
    return out


def steady_beta(orientation: BlockOrientation, params: Any, w: Any) -> np.ndarray:
    """beta of the gyros (1) at their steady state for the constant rate w (Newton from rest), rad (3,)."""
    p, orders = param_vector(params)
    nz = sum(2 + ell for ell in orders)
    zs, _ = steady_state_solver(orders)(np.zeros(nz), np.concatenate([theta_rad(orientation), p, np.asarray(w, float)]))
    zs = np.asarray(zs.full()).ravel()
    idx, k = [], 0
    for ell in orders:
        idx.append(k)
        k += 2 + ell
    return zs[idx]


def median_or_nan(v: np.ndarray) -> float:
    """Median with NaN counted as +inf (not settled); NaN when the median is not settled."""
    if not v.size:
        return float("nan")
    if np.all(np.isfinite(v)):
        return float(np.median(v))
    m = float(np.percentile(np.where(np.isfinite(v), v, np.inf), 50, method="higher"))
    return m if np.isfinite(m) else float("nan")


def _p95_or_nan(v: np.ndarray) -> float:
    """95th percentile with NaN counted as +inf; NaN when it falls on such a value."""
    if not v.size:
        return float("nan")
    if np.all(np.isfinite(v)):
        return float(np.percentile(v, 95))
    m = float(np.percentile(np.where(np.isfinite(v), v, np.inf), 95, method="higher"))
    return m if np.isfinite(m) else float("nan")


def _theory(e: Estimator, onboard: Onboard, beta0: np.ndarray, w0: np.ndarray) -> tuple[float, float]:
    """(the Lyapunov noise RMS at the step's steady state, the bandwidth), NaN where they do not exist."""
    lyap, bw = float("nan"), float("nan")
    if onboard.h is not None or not e.discrete:
        try:
            lyap = e.noise_rms_rad_s(onboard, beta0, w0)
        except (ValueError, ArithmeticError):  # an unstable scheme has no stationary noise; an
            pass  # ill-conditioned Riccati equation (LinAlgError) no solution: NaN
    try:
        bw = e.bandwidth_hz(onboard)
    except (ValueError, ArithmeticError):  # a sampled filter on the continuous computer, a failed Riccati
        pass
    return lyap, bw


def _memory_samples(exp: Any) -> int:
    """The samples the memory estimate counts: a run's, times its groups of three gyros for n gyros (each group a
    three-gyro simulation, and n columns of every signal: :mod:`gyroblock.robustness.experiment_n`)."""
    return exp.n_samples * (len(gyro_groups(exp.block.n)) if isinstance(exp, StepExperimentN) else 1)


def _theories(trial: ComparisonTrial) -> list[tuple[float, float]]:
    """Every estimator's (Lyapunov noise RMS at the step's steady state, bandwidth) on the trial's computer."""
    exp = trial.experiment
    if isinstance(exp, StepExperimentN):  # a block of n gyros: its computer's (experiment_n)
        return exp.theories(trial.estimators)
    beta0 = steady_beta(exp.orientation, exp.params, exp.amplitude)
    return [_theory(e, exp.onboard, beta0, np.asarray(exp.amplitude)) for e in trial.estimators]


def _status(per: list[dict[str, Any]], res: list[dict[str, Any]], ts: np.ndarray) -> tuple[str, np.ndarray]:
    """A row's status and its runs without a usable estimate (diverged or failed)."""
    failed = np.array([p["failed"] is not None for p in per])
    div = np.array([p["diverged"] for p in per]) | failed  # no usable estimate
    status = "ok"
    if failed.any():
        first = int(np.flatnonzero(failed)[0])
        status = (f"failed in {int(failed.sum())} of {len(div)} runs (run {res[first]['run']}: "
                  f"{per[first]['failed']}); the other runs' statistics are given")
        if (div & ~failed).any():
            status += f"; diverged in {int((div & ~failed).sum())} of {len(div)} runs"
    elif div.any():
        status = f"diverged in {int(div.sum())} of {len(div)} runs"
    elif not np.isfinite(median_or_nan(ts)):
        status = "not settled within the 5 % band at t_end in most runs"
    return status, div


def estimator_row(e: Estimator, per: list[dict[str, Any]], res: list[dict[str, Any]], theory: tuple[float, float],
                   gts: float) -> dict[str, Any]:
    """The row of estimator ``e`` from its part of every run (module docstring)."""
    rel = np.concatenate([p["rel"] for p in per])
    bias = np.array([p["bias"] for p in per])
    cnt = sum(p["count"] for p in per)
    ss = sum(p["ss"] for p in per if p["count"])
    ts = np.array([p["settling"] for p in per])
    status, div = _status(per, res, ts)
    ok = ~div
    settle = median_or_nan(ts[ok]) if ok.any() else float("nan")
    return {
        "estimator": e.name, "tuning": e.tuning, "tuning_unit": tuning_unit(e.tuning_name),
        "tuning_name": e.tuning_name or "", "label": e.label,
        "bias_p95_pct": _p95_or_nan(bias[ok]) if ok.any() else float("nan"),
        "noise_rms_rad_s": float(math.sqrt(ss / cnt)) if cnt else float("nan"),
        "noise_rms_lyapunov_rad_s": theory[0],
        "total_error_p95_pct": float(np.percentile(rel[np.isfinite(rel)], 95)) if np.isfinite(rel).any() else float("nan"),
        "settling_time_s": settle, "settling_time_p95_s": _p95_or_nan(ts[ok]) if ok.any() else float("nan"),
        "gyro_settling_time_s": gts,
        "settling_ratio": gts / settle if np.isfinite(settle) and settle > 0 and np.isfinite(gts) else float("nan"),
        "bandwidth_hz": theory[1], "runs": len(per), "diverged_frac": float(div.mean()), "status": status,
    }


def compare_estimators(
    theta21_deg: float | None = None,
    theta3_deg: Any = None,
    budget: ErrorBudget | None = None,
    estimators: Sequence[Any] | None = None,
    tunings: Any = None,
    runs: int = 50,
    seed: int | None = None,
    executor: Any = None,
    *,
    options: RunOptions | None = None,
    **experiment: Any,
) -> pd.DataFrame:
    """Monte Carlo of the paper's step for every onboard estimator under an error budget.

    Parameters
    ----------
    theta21_deg, theta3_deg, **experiment :
        The nominal block and the step, as :func:`gyroblock.monte_carlo` (``theta21_deg`` a
        :class:`gyroblock.Block` of three gyros, or the placement's angles; ``orientation``,
        ``gyro1_deg``, ``params``, ``amplitude``, ``t_end``, ``start``, ``rtol``, ``atol``); the
        steady window is the span's last quarter. A :class:`gyroblock.Block` of n != 3 gyros (every
        angle given; a sampled budget) runs the experiment of :mod:`gyroblock.robustness.experiment_n`:
        misalignment and parameter spread drawn per gyro, the estimators on the n-gyro computer
        (:class:`gyroblock.redundancy.onboard_n.OnboardN`: the least-squares classic reading, the
        compensated algorithm (2) of n gyros, its filter and the regulated Kalman filter; by default
        those families, the regulated filter with ``static="least-squares"``, the static combination
        with which a redundant block reaches its floor).
    budget : ErrorBudget, optional
        Default :meth:`ErrorBudget.reference`. A continuous budget (rate_hz None) runs the exact
        simulation; a sampled-data filter ("kalman") needs a sampled one.
    estimators : sequence, optional
        Names of :data:`gyroblock.estimation.ESTIMATORS` and/or estimator objects; default every
        family (the sampled-only ones when sampled). A tuned family given by name is swept.
    tunings : mapping, optional
        Family name -> its tunings (cutoffs in Hz, q in rad^2/s^3); default
        :data:`gyroblock.estimation.DEFAULT_TUNINGS`.
    runs : int
        Monte Carlo runs (>= 1); run i draws its errors as run i of :func:`gyroblock.monte_carlo`.
    seed, executor, options :
        As :func:`gyroblock.monte_carlo`; the rows do not depend on the executor or the chunking.

    Returns
    -------
    pandas.DataFrame
        One row per (estimator, tuning), the columns :data:`COLUMNS` (defined in the module
        docstring); ``df.attrs`` holds the settings (budget, orientation, runs, seed, wall time).

    A run that cannot be computed (its simulation or one estimator's estimate raises: a singular
    matrix, an overflow, a solver's error) is left out of the statistics of the rows it affects,
    counted in their ``diverged_frac`` (no usable estimate), and their ``status`` says how many
    runs failed and why (the first one's error); the other runs and rows are unaffected.

    Raises
    ------
    InvalidParameterError
        An unknown estimator name, a bad tuning, a budget that is not an ErrorBudget, a
        sampled-data filter with a continuous budget, runs < 1, a bad executor, a span with fewer
        than 10 samples, an argument given twice or no longer taken (as :func:`gyroblock.monte_carlo`).
    SingularOrientationError
        The nominal block's input-axis matrix N_in is singular (no estimator resolves the body
        rate), or its output-axis matrix M with an estimator that integrates (2).
    ResourceLimitError
        Before any work: the estimated memory exceeds the limit (the estimate is derived in
        :mod:`gyroblock.robustness.memory`).
    OutOfMemoryError
        An allocation failed all the same while the runs ran; the message says what to lower.
    """
    kw = experiment_keywords("compare_estimators", experiment)
    opts = RunOptions.resolve(options, seed=seed, executor=executor)
    n_runs = integer(runs, "runs", minimum=1)
    trial = _experiment(theta21_deg, theta3_deg, budget, estimators, tunings, opts.seed, **kw)
    exp, ests = trial.experiment, trial.estimators
    res, wall = run_trials(trial, n_runs, opts, call="compare_estimators", desc="compare estimators",
                           memory=lambda w, own: comparison_bytes(n_runs, _memory_samples(exp),
                                                                  {type(e) for e in ests}, len(ests), STEADY_FRACTION,
                                                                  w, own),
                           what=f"runs={n_runs}, {len(ests)} estimators, rate_hz={exp.budget.rate_hz!r}, "
                                f"t_end={exp.t_end!r}", lower=f"{LOWER}, or the estimators and tunings")
    gts = median_or_nan(np.array([r["gyro_settling_time_s"] for r in res if r["failed"] is None]))
    theories = _theories(trial)
    rows = [estimator_row(e, [r["per"][k] for r in res], res, theories[k], gts) for k, e in enumerate(ests)]
    df = pd.DataFrame(rows, columns=list(COLUMNS))
    df.attrs.update(budget=exp.budget.as_dict(), angles_deg=exp.orientation.angles_deg.tolist(), runs=n_runs,
                    seed=opts.seed, t_end=exp.t_end, start=exp.start, amplitude=list(exp.amplitude), wall_time_s=wall)
    return df


# --------------------------------------------------------------------------------------------
# reading the table


def tradeoff(df: pd.DataFrame) -> pd.DataFrame:
    """Each family's trade-off, slow to fast: the rows of :func:`compare_estimators` sorted by family and
    settling time, with ``frontier`` (True when no row of any family settles no slower with a
    smaller total error and is strictly better in one of the two).
    """
    need = {"estimator", "settling_time_s", "total_error_p95_pct"}
    if not need <= set(df.columns):
        raise InvalidParameterError(f"df must be a compare_estimators table with columns {sorted(need)}")
    t = df.copy()
    ts = t["settling_time_s"].to_numpy(float)
    te = t["total_error_p95_pct"].to_numpy(float)
    front = []
    for i in range(len(t)):
        if not (np.isfinite(ts[i]) and np.isfinite(te[i])):
            front.append(False)
            continue
        dom = (ts <= ts[i]) & (te <= te[i]) & ((ts < ts[i]) | (te < te[i]))
        front.append(not bool(np.any(dom & np.isfinite(ts) & np.isfinite(te))))
    t["frontier"] = front
    order = {n: k for k, n in enumerate(dict.fromkeys(t["estimator"]))}
    t["_o"] = t["estimator"].map(order)
    t = t.sort_values(["_o", "settling_time_s"], na_position="last").drop(columns="_o").reset_index(drop=True)
    return t


def goals(df: pd.DataFrame, error_ratio: float = 10.0, speed_ratio: float = 3.0) -> dict[str, Any]:
    """The two goals of a block designer, checked on a :func:`compare_estimators` table.

    * ``accurate``: some estimator other than the classic reading settles no slower than the gyros
      (``settling_time_s <= gyro_settling_time_s``) with ``total_error_p95_pct`` at most
      ``1 / error_ratio`` of the classic reading's;
    * ``fast``: some estimator settles at least ``speed_ratio`` times faster than the gyros with a
      total error below the classic reading's.

    Returns
    -------
    dict
        ``classic_total_error_p95_pct``, ``gyro_settling_time_s``, and per goal: ``met`` (bool),
        ``best`` (the label of the row meeting it with the smallest total error, resp. the
        fastest; or of the closest row when not met), its ``total_error_p95_pct`` and
        ``settling_time_s``, and ``threshold``.
    """
    cl = df[df["estimator"] == Classic.name]
    if cl.empty:
        raise InvalidParameterError(f"df must contain the {Classic.name!r} estimator (the reference of the goals)")
    e_cl = float(cl["total_error_p95_pct"].iloc[0])
    g_ts = float(np.nanmedian(df["gyro_settling_time_s"].to_numpy(float)))
    others = df[(df["estimator"] != Classic.name) & np.isfinite(df["settling_time_s"].to_numpy(float))
                & np.isfinite(df["total_error_p95_pct"].to_numpy(float))]
    out: dict[str, Any] = {"classic_total_error_p95_pct": e_cl, "gyro_settling_time_s": g_ts}

    def pick(rows: pd.DataFrame, by: str) -> dict[str, Any]:
        r = rows.sort_values(by).iloc[0]
        return {"best": r["label"], "total_error_p95_pct": float(r["total_error_p95_pct"]),
                "settling_time_s": float(r["settling_time_s"])}

    acc = others[(others["settling_time_s"] <= g_ts) & (others["total_error_p95_pct"] <= e_cl / error_ratio)]
    slow_ok = others[others["settling_time_s"] <= g_ts]
    out["accurate"] = {"met": not acc.empty, "threshold_pct": e_cl / error_ratio, "threshold_s": g_ts,
                       **(pick(acc, "total_error_p95_pct") if not acc.empty else
                          pick(slow_ok, "total_error_p95_pct") if not slow_ok.empty else {"best": None})}
    fast = others[(others["settling_time_s"] <= g_ts / speed_ratio) & (others["total_error_p95_pct"] < e_cl)]
    fast_any = others[others["settling_time_s"] <= g_ts / speed_ratio]
    out["fast"] = {"met": not fast.empty, "threshold_pct": e_cl, "threshold_s": g_ts / speed_ratio,
                   **(pick(fast, "total_error_p95_pct") if not fast.empty else
                      pick(fast_any, "total_error_p95_pct") if not fast_any.empty else {"best": None})}
    return out


def recommend(df: pd.DataFrame) -> dict[str, Any]:
    """What to build from a :func:`compare_estimators` table: the row with the smallest total error
    among those that settle no slower than the gyros (else the smallest total error overall), with
    its numbers against the classic reading's.
    """
    cl = df[df["estimator"] == Classic.name]
    if cl.empty:
        raise InvalidParameterError(f"df must contain the {Classic.name!r} estimator (the reference of the recommendation)")
    e_cl = float(cl["total_error_p95_pct"].iloc[0])
    g_ts = float(np.nanmedian(df["gyro_settling_time_s"].to_numpy(float)))
    ok = df[np.isfinite(df["settling_time_s"].to_numpy(float)) & np.isfinite(df["total_error_p95_pct"].to_numpy(float))]
    fast = ok[ok["settling_time_s"] <= g_ts]
    pool = fast if not fast.empty else ok
    r = pool.sort_values(["total_error_p95_pct", "settling_time_s"]).iloc[0]
    return {"label": r["label"], "estimator": r["estimator"], "tuning": float(r["tuning"]),
            "tuning_unit": str(r["tuning_unit"]) if "tuning_unit" in r.index else "",
            "total_error_p95_pct": float(r["total_error_p95_pct"]), "settling_time_s": float(r["settling_time_s"]),
            "bias_p95_pct": float(r["bias_p95_pct"]), "noise_rms_rad_s": float(r["noise_rms_rad_s"]),
            "classic_total_error_p95_pct": e_cl, "gyro_settling_time_s": g_ts,
            "error_ratio_to_classic": float(r["total_error_p95_pct"]) / e_cl if e_cl > 0 else float("nan"),
            "speed_ratio_to_gyros": g_ts / float(r["settling_time_s"]) if float(r["settling_time_s"]) > 0 else float("inf"),
            "settles_no_slower_than_gyros": bool(float(r["settling_time_s"]) <= g_ts)}
