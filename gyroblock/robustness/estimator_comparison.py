"""The onboard estimators compared under an error budget: Monte Carlo, trade-off, goals.

:func:`compare_estimators` runs the paper's step on ``runs`` copies of the block drawn from an
:class:`~gyroblock.error_budget.ErrorBudget` (misalignment, parameter spread: as
:func:`gyroblock.monte_carlo`, same draws for the same seed) and feeds every estimator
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
    (:meth:`~gyroblock.estimation.estimators.Estimator.noise_covariance`).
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
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..error_budget import ErrorBudget, as_budget
from ..errors import InvalidParameterError
from ..estimation import Classic, Measurements, Onboard, as_estimators
from ..estimation.sensors import measure
from ..execution import check_executor, run_chunks, worker_count
from ..model import check_input_axes, check_output_axes, param_vector, resolve_orientation, theta_rad
from ..orientation import BlockOrientation
from ..paper_data import STEP_RAD_S
from ..params import GyroParams, as_gyro_triple
from ..simulation import simulate, simulate_gyros, step_profile
from ..simulation.integrators import steady_state_solver
from ..simulation.metrics import BAND_5PCT, BLOWUP_FACTOR, max_defined, max_or_nan, settling_times
from ..validation import choice, flag, integer, memory_budget, positive_scalar, vector3
from .memory import allocation_guard, comparison_bytes, failure_status, is_run_failure
from .perturbations import ARCMIN, draws, misalign, perturb_params
from .trials import LOWER, STARTS, STEADY_FRACTION

__all__ = ["COLUMNS", "ComparisonSpec", "compare_estimators", "comparison_chunk", "comparison_run",
           "estimator_responses", "goals", "recommend", "run_measurements", "steady_beta", "tradeoff"]

#: the columns of :func:`compare_estimators`, in order
COLUMNS = ("estimator", "tuning", "tuning_name", "label", "bias_p95_pct", "noise_rms_rad_s", "noise_rms_lyapunov_rad_s",
           "total_error_p95_pct", "settling_time_s", "settling_time_p95_s", "gyro_settling_time_s", "settling_ratio",
           "bandwidth_hz", "runs", "diverged_frac", "status")


@dataclass(frozen=True)
class ComparisonSpec:
    """Everything one run of :func:`compare_estimators` needs (picklable, sent to the workers)."""

    orientation: BlockOrientation
    params: tuple[GyroParams, GyroParams, GyroParams]
    budget: ErrorBudget
    estimators: tuple[Any, ...]
    amplitude: tuple[float, float, float] = (STEP_RAD_S, STEP_RAD_S, STEP_RAD_S)
    t_end: float = 0.1
    seed: int = 0
    start: str = "after_step"
    rtol: float = 1e-10
    atol: float = 1e-12

    @property
    def n_samples(self) -> int:
        """Samples of a sampled run (0: continuous, the simulation's default output grid)."""
        r = self.budget.rate_hz
        return 0 if r is None else round(self.t_end * r) + 1

    @property
    def onboard(self) -> Onboard:
        """The onboard computer: the nominal block with the budget's rate and noise."""
        return Onboard(self.orientation, self.params, self.budget.rate_hz, self.budget.noise)


def run_measurements(spec: ComparisonSpec, i: int) -> tuple[Any, Measurements, Measurements]:
    """Run ``i`` of ``spec``: the simulation of its true block and what the computer reads.

    Returns ``(sim, clean, noisy)``: the simulation of the block drawn for run i (misalignment,
    parameter spread: the draws of :func:`gyroblock.monte_carlo`'s run i; a sampled budget: the
    gyros alone, :class:`gyroblock.simulation.GyroResponse`; a continuous one: with the nominal
    block's algorithm (2), :class:`gyroblock.Simulation`), and the
    :class:`~gyroblock.estimation.estimators.Measurements` without and with the sensor noise (the
    same object when the budget has no noise or is continuous).
    """
    b = spec.budget
    n = spec.n_samples
    delta, factors, nb, nq = draws(spec.seed, i, b.misalignment_arcmin * ARCMIN, b.param_spread, n)
    o_true = misalign(spec.orientation, delta)
    p_true = spec.params if b.param_spread == 0.0 else perturb_params(spec.params, factors)
    sampled = b.rate_hz is not None
    kw: dict[str, Any] = {"rtol": spec.rtol, "atol": spec.atol, "onboard_params": spec.params}
    if sampled:  # the estimators run on samples of beta and Q: the gyros alone
        sim = simulate_gyros(o_true, p_true, step_profile(spec.amplitude), spec.t_end, n_points=n, **kw)
    else:  # the continuous algorithm (2) of the nominal block, integrated with the gyros
        sim = simulate(o_true, p_true, step_profile(spec.amplitude), spec.t_end, onboard_orientation=spec.orientation,
                       **kw)
    t = np.asarray(sim.t, float)
    beta, Q = np.asarray(sim.beta, float), np.asarray(sim.Q, float)
    d0 = np.asarray(sim.dbeta[0], float) if (sampled and spec.start == "after_step") else None
    clean = Measurements(t, beta, Q, d0, None if sampled else np.asarray(sim.x, float))
    noisy = clean
    if sampled and not b.noise.is_zero:
        bm, qm = measure(beta, Q, b.noise, nb, nq)
        noisy = Measurements(t, bm, qm, d0, None)
    return sim, clean, noisy


def comparison_run(spec: ComparisonSpec, i: int) -> dict[str, Any]:
    """Run ``i``: one simulation of the true block, every estimator with and without noise.

    Returns a dict with ``run``, ``gyro_settling_time_s`` and, per estimator (list in the order
    of ``spec.estimators``): the worst-axis relative errors of the steady window (noisy run),
    the worst-axis bias, the sum of squared noise and its count, the settling time, whether
    the estimate diverged, and ``failed``: None, or why the estimate could not be computed
    (:func:`gyroblock.robustness.memory.failure_status`; a failed simulation fails every
    estimator of the run). A failed run or estimate does not affect the others.

    Raises
    ------
    OutOfMemoryError
        An allocation failed (numpy's MemoryError, CasADi's std::bad_alloc).
    """
    n = spec.n_samples
    size = f"{n} samples a run at rate_hz={spec.budget.rate_hz:g}, t_end={spec.t_end:g}" if n else "continuous"
    with allocation_guard(f"compare_estimators run {i} ({size}, {len(spec.estimators)} estimators)", LOWER):
        try:
            sim, clean, noisy = run_measurements(spec, i)
        except Exception as exc:  # is_run_failure decides; the rest propagates
            if not is_run_failure(exc):
                raise
            why = failure_status(exc)
            return {"run": i, "gyro_settling_time_s": float("nan"), "failed": why,
                    "per": [_failed_estimate(why) for _ in spec.estimators]}
        return _estimates(spec, i, sim, clean, noisy)


def _failed_estimate(why: str) -> dict[str, Any]:
    return {"rel": np.zeros(0), "bias": float("nan"), "ss": float("nan"), "count": 0, "settling": float("nan"),
            "diverged": False, "failed": why}


def _estimates(spec: ComparisonSpec, i: int, sim: Any, clean: Measurements, noisy: Measurements) -> dict[str, Any]:
    t = clean.t
    w = np.asarray(sim.omega, float)
    wf = w[-1]
    onboard = spec.onboard
    steady = t >= (1.0 - STEADY_FRACTION) * t[-1]
    scale = np.abs(wf)
    bound = BLOWUP_FACTOR * max(float(np.max(np.abs(w))), 1e-12)
    out: dict[str, Any] = {"run": i, "gyro_settling_time_s": max_defined(sim.gyro_settling_time_s), "failed": None,
                           "per": []}
    for e in spec.estimators:
        try:
            xc = e.estimate(clean, onboard)
            xn = xc if noisy is clean else e.estimate(noisy, onboard)
        except Exception as exc:  # is_run_failure decides; the rest propagates
            if not is_run_failure(exc):
                raise
            out["per"].append(_failed_estimate(failure_status(exc)))
            continue
        ok = bool(np.all(np.isfinite(xc)) and np.all(np.isfinite(xn)) and np.max(np.abs(xn)) <= bound
                  and np.max(np.abs(xc)) <= bound)
        if ok:
            rel = np.max(np.abs(xn[steady] - w[steady]) / scale * 100.0, axis=1)
            bias = float(np.max(np.abs(np.mean(xc[steady] - w[steady], axis=0)) / scale * 100.0))
            dn = xn[steady] - xc[steady]
            ss, cnt = float(np.sum(dn**2)), int(dn.size)
            ts = max_or_nan(settling_times(t, np.abs(xc - w), wf, BAND_5PCT))
        else:
            rel, bias, ss, cnt, ts = np.full(int(steady.sum()), np.nan), float("nan"), float("nan"), 0, float("nan")
        out["per"].append({"rel": rel, "bias": bias, "ss": ss, "count": cnt, "settling": ts, "diverged": not ok,
                           "failed": None})
    return out


def comparison_chunk(args: tuple[ComparisonSpec, Sequence[int]]) -> list[dict[str, Any]]:
    """The runs ``indices`` of ``spec`` (top-level, so executors can pickle it)."""
    spec, indices = args
    return [comparison_run(spec, int(i)) for i in indices]


def estimator_responses(
    theta21_deg: float | None = None,
    theta3_deg: Any = None,
    budget: ErrorBudget | None = None,
    estimators: Sequence[Any] | None = None,
    run: int = 0,
    seed: int = 0,
    *,
    orientation: BlockOrientation | None = None,
    params: GyroParams | Sequence[GyroParams] | None = None,
    amplitude: Any = STEP_RAD_S,
    t_end: float = 0.1,
    start: str = "after_step",
) -> dict[str, Any]:
    """The sampled simulation of one run: every estimator's output over time, with and without noise.

    Run ``run`` of :func:`compare_estimators` with the same arguments (the same block, draws and
    samples). Returns a dict: ``t`` (n,) s, ``w`` (n, 3) the true rate, ``gyro_reading`` (n, 3)
    the classic readings -Q_i/H_i of the gyros, and ``estimates``: label -> ``{"noisy": (n, 3),
    "clean": (n, 3)}`` rad/s.
    """
    b = as_budget(budget)
    ests = as_estimators(estimators, None, b.rate_hz is not None)
    o = resolve_orientation(theta21_deg, theta3_deg, orientation, (0.0, 0.0, 0.0))
    gy = as_gyro_triple(params)
    choice(start, "start", STARTS)
    spec = ComparisonSpec(o, gy, b, tuple(ests), vector3(amplitude, "amplitude"), positive_scalar(t_end, "t_end"),
                          integer(seed, "seed", minimum=0), start)
    sim, clean, noisy = run_measurements(spec, integer(run, "run", minimum=0))
    onboard = spec.onboard
    out = {"t": clean.t, "w": np.asarray(sim.omega, float), "gyro_reading": np.asarray(sim.x_classic, float),
           "estimates": {}}
    for e in ests:
        xc = e.estimate(clean, onboard)
        xn = xc if noisy is clean else e.estimate(noisy, onboard)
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


def _median_or_nan(v: np.ndarray) -> float:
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


def compare_estimators(
    theta21_deg: float | None = None,
    theta3_deg: Any = None,
    budget: ErrorBudget | None = None,
    estimators: Sequence[Any] | None = None,
    tunings: Any = None,
    runs: int = 50,
    seed: int = 0,
    executor: Any = None,
    *,
    orientation: BlockOrientation | None = None,
    gyro1_deg: Any = (0.0, 0.0, 0.0),
    params: GyroParams | Sequence[GyroParams] | None = None,
    amplitude: Any = STEP_RAD_S,
    t_end: float = 0.1,
    start: str = "after_step",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    n_workers: int | None = None,
    chunk_size: int | None = None,
    progress: bool = False,
) -> pd.DataFrame:
    """Monte Carlo of the paper's step for every onboard estimator under an error budget.

    Parameters
    ----------
    theta21_deg, theta3_deg :
        The paper's placement (degrees), or ``orientation``: the nominal block (known on board).
    budget : ErrorBudget, optional
        Default :meth:`ErrorBudget.reference`. A continuous budget (rate_hz None) runs the exact
        simulation; "kalman" needs a sampled one.
    estimators : sequence, optional
        Names of :data:`gyroblock.estimation.ESTIMATORS` and/or estimator objects; default every
        family (the sampled-only ones when sampled). A tuned family given by name is swept.
    tunings : mapping, optional
        Family name -> its tunings (cutoffs in Hz, q in rad^2/s^3); default
        :data:`gyroblock.estimation.DEFAULT_TUNINGS`.
    runs : int
        Monte Carlo runs (>= 1); run i draws its errors as run i of :func:`gyroblock.monte_carlo`.
    seed : int
    executor : None, "serial", "process" or concurrent.futures.Executor
        As :func:`gyroblock.monte_carlo`; the rows do not depend on it.
    amplitude : float or (3,)
        The step, rad/s (default the paper's 0.10472 rad/s per axis).
    t_end : float
        Span, s (the steady window is its last quarter).
    start : {"after_step", "at_rest"}
        When the sampled computer starts (:data:`gyroblock.robustness.trials.STARTS`).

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
        An unknown estimator name, a bad tuning, a budget that is not an ErrorBudget, "kalman"
        with a continuous budget, runs < 1, a bad executor, a span with fewer than 10 samples.
    SingularOrientationError
        The nominal block's input-axis matrix N_in is singular (no estimator resolves the body
        rate), or its output-axis matrix M with a compensated estimator.
    ResourceLimitError
        Before any work: the estimated memory exceeds the limit (the estimate is derived in
        :mod:`gyroblock.robustness.memory`).
    OutOfMemoryError
        An allocation failed all the same while the runs ran; the message says what to lower.
    """
    b = as_budget(budget)
    n_runs = integer(runs, "runs", minimum=1)
    seed = integer(seed, "seed", minimum=0)
    ex, nw = check_executor(executor, n_workers)
    size = None if chunk_size is None else integer(chunk_size, "chunk_size", minimum=1)
    choice(start, "start", STARTS)
    T = positive_scalar(t_end, "t_end")
    if b.rate_hz is not None and b.rate_hz * T < 10:
        raise InvalidParameterError(f"budget.rate_hz * t_end must be >= 10 samples, got rate_hz={b.rate_hz!r}, t_end={T!r}")
    ests = as_estimators(estimators, tunings, b.rate_hz is not None)
    n_samples = 0 if b.rate_hz is None else round(T * b.rate_hz) + 1
    if ex is None:
        size = 1
    elif size is None:
        size = max(1, math.ceil(n_runs / (4 * worker_count(ex, nw))))
    workers = 1 if ex is None else min(worker_count(ex, nw), math.ceil(n_runs / size))
    total, per_worker = comparison_bytes(n_runs, n_samples, {type(e) for e in ests}, len(ests), STEADY_FRACTION, workers,
                                         own_processes=ex == "process")
    memory_budget(total, f"compare_estimators(runs={n_runs}, {len(ests)} estimators, rate_hz={b.rate_hz!r}, t_end={T!r}: "
                  f"{n_samples} samples a run, {workers} worker{'s' if workers > 1 else ''})", per_process=per_worker,
                  lower=f"{LOWER}, or the estimators and tunings")
    late = [e.label for e in ests if e.sampled_only and b.rate_hz is None]
    if late:
        raise InvalidParameterError(
            f"estimator {late[0]!r} is a sampled-data filter: it needs budget.rate_hz > 0, got a continuous budget; "
            "expected a sampled budget (e.g. ErrorBudget.reference()) or estimators without it"
        )
    o = resolve_orientation(theta21_deg, theta3_deg, orientation, gyro1_deg)
    if any(e.integrates_inverse_problem for e in ests):
        check_output_axes(o)  # (2) is solved for x' with M
    check_input_axes(o)  # no estimator resolves the body rate without it
    gy = as_gyro_triple(params)
    amp = vector3(amplitude, "amplitude")
    spec = ComparisonSpec(o, gy, b, tuple(ests), amp, T, seed, start, float(rtol), float(atol))
    tic = time.perf_counter()
    chunks = [range(k, min(k + size, n_runs)) for k in range(0, n_runs, size)]
    res = run_chunks(comparison_chunk, [(spec, c) for c in chunks], executor=ex, n_workers=nw,
                     progress=flag(progress, "progress"), desc="compare estimators", sizes=[len(c) for c in chunks])
    res.sort(key=lambda r: r["run"])
    onboard = spec.onboard
    beta0 = steady_beta(o, gy, amp)
    gyro_ts = np.array([r["gyro_settling_time_s"] for r in res if r["failed"] is None])
    rows = []
    for k, e in enumerate(ests):
        per = [r["per"][k] for r in res]
        rel = np.concatenate([p["rel"] for p in per])
        bias = np.array([p["bias"] for p in per])
        cnt = sum(p["count"] for p in per)
        ss = sum(p["ss"] for p in per if p["count"])
        ts = np.array([p["settling"] for p in per])
        failed = np.array([p["failed"] is not None for p in per])
        div = np.array([p["diverged"] for p in per]) | failed  # no usable estimate
        lyap, bw = float("nan"), float("nan")
        if b.rate_hz is not None or not e.discrete:
            try:
                lyap = e.noise_rms_rad_s(onboard, beta0, np.asarray(amp))
            except (ValueError, ArithmeticError):  # an unstable scheme has no stationary noise; an
                pass  # ill-conditioned Riccati equation (LinAlgError) no solution: NaN
        try:
            bw = e.bandwidth_hz(onboard)
        except (ValueError, ArithmeticError):  # a sampled filter under a continuous budget, a failed Riccati
            pass
        ok = ~div
        status = "ok"
        if failed.any():
            first = int(np.flatnonzero(failed)[0])
            status = (f"failed in {int(failed.sum())} of {len(div)} runs (run {res[first]['run']}: "
                      f"{per[first]['failed']}); the other runs' statistics are given")
            if (div & ~failed).any():
                status += f"; diverged in {int((div & ~failed).sum())} of {len(div)} runs"
        elif div.any():
            status = f"diverged in {int(div.sum())} of {len(div)} runs"
        elif not np.isfinite(_median_or_nan(ts)):
            status = "not settled within the 5 % band at t_end in most runs"
        gts = _median_or_nan(gyro_ts)
        settle = _median_or_nan(ts[ok]) if ok.any() else float("nan")
        rows.append({
            "estimator": e.name, "tuning": e.tuning, "tuning_name": e.tuning_name or "",
            "label": e.label,
            "bias_p95_pct": _p95_or_nan(bias[ok]) if ok.any() else float("nan"),
            "noise_rms_rad_s": float(math.sqrt(ss / cnt)) if cnt else float("nan"),
            "noise_rms_lyapunov_rad_s": lyap,
            "total_error_p95_pct": float(np.percentile(rel[np.isfinite(rel)], 95)) if np.isfinite(rel).any() else float("nan"),
            "settling_time_s": settle, "settling_time_p95_s": _p95_or_nan(ts[ok]) if ok.any() else float("nan"),
            "gyro_settling_time_s": gts,
            "settling_ratio": gts / settle if np.isfinite(settle) and settle > 0 and np.isfinite(gts) else float("nan"),
            "bandwidth_hz": bw, "runs": n_runs, "diverged_frac": float(div.mean()), "status": status,
        })
    df = pd.DataFrame(rows, columns=list(COLUMNS))
    df.attrs.update(budget=b.as_dict(), angles_deg=o.angles_deg.tolist(), runs=n_runs, seed=seed, t_end=T, start=start,
                    amplitude=list(amp), wall_time_s=time.perf_counter() - tic)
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
            "total_error_p95_pct": float(r["total_error_p95_pct"]), "settling_time_s": float(r["settling_time_s"]),
            "bias_p95_pct": float(r["bias_p95_pct"]), "noise_rms_rad_s": float(r["noise_rms_rad_s"]),
            "classic_total_error_p95_pct": e_cl, "gyro_settling_time_s": g_ts,
            "error_ratio_to_classic": float(r["total_error_p95_pct"]) / e_cl if e_cl > 0 else float("nan"),
            "speed_ratio_to_gyros": g_ts / float(r["settling_time_s"]) if float(r["settling_time_s"]) > 0 else float("inf"),
            "settles_no_slower_than_gyros": bool(float(r["settling_time_s"]) <= g_ts)}
