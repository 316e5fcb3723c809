"""Monte Carlo of the paper's step experiment over the errors of a real block.

The paper's onboard computer knows the gyros exactly and receives exact, continuous beta, beta',
beta'' and Q. :func:`monte_carlo` takes each of those assumptions away, on top of
:func:`gyroblock.simulate`, with a seeded generator: mounting misalignment and parameter
mismatch (:mod:`gyroblock.robustness.perturbations`), sensor noise and quantization
(:mod:`gyroblock.estimation.sensors`), and a finite sampling rate, the onboard algorithm (2)
then running as a discrete-time integrator (:mod:`gyroblock.estimation.discrete`).

Metrics of a Monte Carlo run
----------------------------
The columns of :meth:`gyroblock.Simulation.metrics`, with the same definitions, plus the
drawn errors. A sampled run simulates the true gyros alone
(:func:`gyroblock.simulation.simulate_gyros`: the continuous algorithm (2) plays no part in it)
and every metric of x in its row is that of the discrete estimate on the sample grid (peak
deviation and overshoot: the largest sample; settling: last exit by linear interpolation between
samples; outcome: converged, not_settled or diverged); the static error is the mean of
``(x_j - w_j) / w_j * 100`` over the *steady window*, the last :data:`STEADY_FRACTION` of the
span, so that noise averages out; ``stable`` and ``slowest_decay_rate_1_s`` are those of F of
the nominal block, which the discrete algorithm integrates.

Further columns: ``classic_body_error_pct_j`` is the static error of the classic body-rate
estimate ``N_in,nominal^{-1} x*_ss`` (three classic readings at the gyros' exact steady state,
resolved with the nominal input axes: what a classic block computer outputs, misalignment
included), the reference for ``static_error_pct_j``. ``noise_rms_rad_s`` is the RMS over the
axes of the standard deviation of ``x_j - w_j`` in the steady window, ``classic_noise_rms_rad_s``
the same for the classic readings' noise ``-(Q_meas - Q)/H``, and the **noise amplification** is
each divided by the rate-equivalent injected noise

    sigma_in = sqrt(mean_i [ (kappa_i s_beta / H_i)^2 + (s_Q / H_i)^2 ]),    s^2 = sigma^2 + q^2 / 12

(the gyro's own static scale: a steady beta_i reads ``-kappa_i beta_i / H_i`` rad/s, a steady Q_i
reads ``-Q_i / H_i``), so the classic reading's amplification is at most 1 and a value of 300 for x
means the onboard estimate is 300 times noisier than the sensors' static rate-equivalent noise.

Scale-out
---------
The runs are independent trials of the engine (:mod:`gyroblock.robustness.engine`, shared with
:func:`gyroblock.compare_estimators`): ``options`` (:class:`gyroblock.RunOptions`: executor,
n_workers, chunk_size, progress, seed; or the shorthands ``seed=`` and ``executor=``) says where
they run. ``executor=None`` runs serially (in this process, no start-up cost; the same convention
as :func:`gyroblock.sweep`, :mod:`gyroblock.execution`); ``"process"`` makes a
:class:`~concurrent.futures.ProcessPoolExecutor` (``n_workers`` processes, default
``os.cpu_count()``) for the call and shuts it down after; any :class:`concurrent.futures.Executor`
(a Dask ``Client.get_executor()``, a pool of one's own) is used as given. Run i draws everything
from ``SeedSequence(seed, spawn_key=(i,))``, in a fixed order, whatever the spreads (a zero spread
multiplies its draws by zero), so results are identical run for run whatever the executor and the
chunking, and a run's errors scale linearly with the spreads (common random numbers).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..block import Block, refuse_angles_beside
from ..error_budget import ErrorBudget, as_budget
from ..estimation.discrete import METHODS, sampled_onboard
from ..estimation.sensors import measure, rate_equivalent_noise
from ..execution import RunOptions
from ..model import linearized_F_t
from ..redundancy.compensated_n import compensated_n_run, linearized_F_t_n
from ..redundancy.model import n_gyro_param_vector
from ..orientation import BlockOrientation
from ..params import GyroParams
from ..simulation import METRIC_KEYS, GyroResponse
from ..simulation import OUTCOMES as SIMULATION_OUTCOMES
from ..simulation.metrics import (
    BAND_2PCT,
    BAND_5PCT,
    BLOWUP_FACTOR,
    clip_overshoot,
    mean_or_nan,
    peak_deviation_pct,
    safe_div,
    settling_ratio,
    settling_times,
)
from ..validation import choice, integer
from .engine import DrawnBlock, StepExperiment, experiment_keywords, guarded_run, run_trials, step_experiment
from .memory import monte_carlo_bytes
from .experiment_n import StepExperimentN, drawn_columns_n, gyro_groups, step_experiment_n
from .perturbations import drawn_columns

__all__ = ["GYRO_METRICS", "OUTCOMES", "STEADY_FRACTION", "MonteCarloTrial", "classic_body_error", "failed_row",
           "metric_keys", "monte_carlo", "run_one", "sampled_metrics"]

#: the steady window of a sampled run: the last quarter of the span
STEADY_FRACTION = 0.25
#: the outcomes of a Monte Carlo row: a sampled run's (:func:`sampled_metrics`), a continuous run's
#: (:data:`gyroblock.simulation.OUTCOMES`), and "failed": the run could not be computed (:func:`run_one`)
OUTCOMES = (*SIMULATION_OUTCOMES, "failed")


@dataclass(frozen=True)
class MonteCarloTrial:
    """The Monte Carlo of one call (picklable, sent to the workers): the experiment and the discrete scheme.

    Attributes
    ----------
    experiment : StepExperiment
        The block, the budget, the step and the seed (:mod:`gyroblock.robustness.engine`).
    method : str
        Discrete scheme of (2) on a sampled computer (:data:`gyroblock.estimation.METHODS`).
    """

    experiment: StepExperiment
    method: str = "backward_euler"

    def run(self, i: int) -> dict[str, Any]:
        """Run i's row (:func:`run_one`)."""
        return run_one(self, i)


def classic_body_error(sim: Any, o_nom: BlockOrientation) -> np.ndarray:
    """Static error (%) of the classic body-rate estimate ``N_in,nominal^{-1} x*_ss`` per body axis."""
    xs = np.asarray(sim.x_classic_steady, float)
    if not np.all(np.isfinite(xs)):
        return np.full(3, np.nan)
    w = np.asarray(sim.omega[-1], float)
    A = np.asarray(o_nom.input_axes, float)
    xb = np.linalg.solve(A, xs) if A.shape[0] == 3 else np.linalg.lstsq(A, xs, rcond=None)[0]  # n: least squares
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(w != 0, (xb - w) / w * 100.0, np.nan)


def run_one(trial: MonteCarloTrial, i: int) -> dict[str, Any]:
    """Monte Carlo run ``i`` of ``trial``: one row (the metrics and the drawn errors).

    A continuous run simulates the true gyros with the onboard algorithm (2) of the nominal
    block (:func:`gyroblock.simulate`); a sampled run simulates the true gyros alone
    (:func:`gyroblock.simulation.simulate_gyros`) and runs the discrete algorithm on their
    measured samples, so that every metric of x in its row is the discrete estimate's.

    A run that cannot be computed (a singular matrix, an overflow, a solver's error: see
    :func:`gyroblock.robustness.memory.is_run_failure`) is a row too: its drawn errors, NaN
    metrics, ``outcome`` "failed", ``diverged`` True (no usable estimate) and a ``status``
    "failed: <error>: <message>"; the other runs do not depend on it.

    Raises
    ------
    OutOfMemoryError
        An allocation failed (numpy's MemoryError, CasADi's std::bad_alloc): the message says
        what to lower.
    """
    tic = time.perf_counter()
    exp = trial.experiment
    block = exp.draw(i)
    row = guarded_run(f"monte_carlo run {i} ({exp.size_text()})", lambda: _computed_row(trial, i, block),
                      lambda status: failed_row(trial, i, status))
    row.update((drawn_columns if block.delta.shape[0] == 3 else drawn_columns_n)(block.delta, block.factors))
    row["wall_time_s"] = time.perf_counter() - tic
    return row


def _computed_row(trial: MonteCarloTrial, i: int, block: DrawnBlock) -> dict[str, Any]:
    """The row of run i up to its mode (the drawn columns and the wall time are added by :func:`run_one`)."""
    exp = trial.experiment
    sim = exp.simulate(block)
    if exp.sampled:
        metrics, sampled = sampled_metrics(trial, sim, block)
    else:
        metrics, sampled = sim.metrics(), {}
    row: dict[str, Any] = {"run": i, **metrics}
    cb = classic_body_error(sim, exp.orientation)
    for j in range(3):
        row[f"classic_body_error_pct_{j + 1}"] = cb[j]
    _own_columns(row, trial, sampled)
    return row


def _own_columns(row: dict[str, Any], trial: MonteCarloTrial, sampled: dict[str, Any]) -> None:
    nan = float("nan")
    rate = trial.experiment.budget.rate_hz
    row.update(noise_rms_rad_s=nan, classic_noise_rms_rad_s=nan, noise_amplification=nan,
               classic_noise_amplification=nan, max_newton_residual=nan)
    row.update(sampled)
    row["rate_hz"] = nan if rate is None else rate
    row["mode"] = "continuous" if rate is None else f"sampled {trial.method}"


def failed_row(trial: MonteCarloTrial, i: int, status: str) -> dict[str, Any]:
    """The row of a run that could not be computed, up to its mode: NaN metrics and ``status``.

    ``outcome`` is "failed" and ``diverged`` True (the run gives no usable estimate);
    ``stable`` and ``slowest_decay_rate_1_s`` are those of the nominal block, as in every row.
    """
    nan = float("nan")
    row: dict[str, Any] = {"run": i, **{k: nan for k in metric_keys(len(trial.experiment.params))}}
    try:
        ev = _nominal_eigenvalues(trial.experiment)
        row["slowest_decay_rate_1_s"] = float(-np.max(ev.real))
        row["stable"] = bool(np.all(ev.real < 0))
    except (ArithmeticError, ValueError, RuntimeError):
        row["stable"] = False
    row.update(diverged=True, outcome="failed", status=status)
    for j in range(3):
        row[f"classic_body_error_pct_{j + 1}"] = nan
    _own_columns(row, trial, {})
    return row


def sampled_metrics(trial: MonteCarloTrial, gyros: GyroResponse, block: DrawnBlock
                    ) -> tuple[dict[str, Any], dict[str, Any]]:
    """The metric columns of a sampled run, and its own columns: the discrete onboard estimate fed with the samples.

    The keys of :meth:`gyroblock.Simulation.metrics` (in its order), the metrics of x those of
    the discrete estimate on the sample grid (:mod:`gyroblock.simulation.metrics`; the static
    error is the mean over the steady window), the classic readings' from ``gyros``; ``stable``
    and ``slowest_decay_rate_1_s`` are those of F of the nominal block, which the discrete
    algorithm integrates; ``outcome`` is ``converged``, ``not_settled`` (some x_j outside the 5 %
    band at t_end) or ``diverged``. The second dict: the columns that only a sampled run fills
    (Newton residual; noise RMS and amplification when there is noise). The computer reads the
    samples of its start (:meth:`gyroblock.robustness.engine.StepExperiment.record`: by default the
    realistic one, running before the step); the metrics are those of its samples after the step.
    """
    exp = trial.experiment
    noise, rate = exp.budget.noise, exp.budget.rate_hz
    rec = exp.record(block, gyros)
    bm, qm = measure(rec.beta, rec.Q, noise, block.nb, block.nq)
    x, res = _discrete_estimate(trial, bm, qm, rec.dbeta0)
    x, beta, Q = x[rec.n_pre:], rec.beta[rec.n_pre:], rec.Q[rec.n_pre:]
    bm, qm = bm[rec.n_pre:], qm[rec.n_pre:]
    extra: dict[str, Any] = {"max_newton_residual": res}
    t = rec.t
    w = rec.omega
    wf = w[-1]
    err = np.abs(x - w)
    bound = BLOWUP_FACTOR * max(float(np.max(np.abs(w))), 1e-12)
    ok = bool(np.all(np.isfinite(x))) and float(np.max(np.abs(x))) <= bound
    grew = ok and float(np.max(err[-1])) > max(float(np.max(np.abs(wf))), float(np.max(err[0])))
    ok = ok and not grew
    steady = t >= (1.0 - STEADY_FRACTION) * t[-1]
    nan3 = np.full(3, np.nan)
    if ok:
        peak = peak_deviation_pct(x, wf)
        sigma = clip_overshoot(peak)
        ts5 = settling_times(t, err, wf, BAND_5PCT)
        ts2 = settling_times(t, err, wf, BAND_2PCT)
        e = x[steady] - w[steady]
        static = safe_div(e.mean(axis=0), wf) * 100.0
        noise_rms = float(np.sqrt(np.mean(e.std(axis=0) ** 2)))
        outcome = "converged" if np.all(np.isfinite(ts5)) else "not_settled"
        status = ("ok" if np.all(np.isfinite(ts2)) else "ok (some x_j not settled within the 2 % band at t_end)") \
            if outcome == "converged" else "not settled: some x_j outside the 5 % band at t_end: no settling time"
    else:
        peak = sigma = ts5 = ts2 = static = nan3
        noise_rms = float("nan")
        outcome = "diverged"
        why = "blow-up or non-finite values" if not grew else "|x - w| grew"
        status = f"diverged: the discrete onboard algorithm ({trial.method} at {rate:g} Hz): {why}"
        if not np.all(np.isfinite(beta)):  # nothing to estimate from: say why
            status = f"diverged: no measurements ({gyros.status})"
    ev = _nominal_eigenvalues(exp)
    per_axis = {"peak_deviation_pct": peak, "settling_time_s": ts5, "settling_time_2pct_s": ts2,
                "gyro_settling_time_s": gyros.gyro_settling_time_s,
                "gyro_settling_time_2pct_s": gyros.gyro_settling_time_2pct_s, "static_error_pct": static,
                "classic_error_pct": gyros.classic_error_pct}
    out: dict[str, Any] = {f"sigma_{j + 1}_pct": float(sigma[j]) for j in range(3)}
    out["sigma_mean_pct"] = mean_or_nan(sigma)
    for name, v in per_axis.items():
        for j in range(len(v)):  # three body axes, or the block's gyros
            out[f"{name}_{j + 1}"] = float(v[j])
    out["settling_ratio"] = settling_ratio(gyros.gyro_settling_time_s, ts5)
    out["settling_ratio_2pct"] = settling_ratio(gyros.gyro_settling_time_2pct_s, ts2)
    out["slowest_decay_rate_1_s"] = float(-np.max(ev.real))
    out["stable"] = bool(np.all(ev.real < 0))
    out["diverged"] = not ok
    out["outcome"] = outcome
    out["status"] = status
    if not noise.is_zero:
        H = np.array([g.H for g in exp.params])
        sig_in = rate_equivalent_noise(noise, exp.params)
        cn = -(qm - Q)[steady] / H[None, :]
        cl_rms = float(np.sqrt(np.mean(cn.std(axis=0) ** 2)))
        extra["noise_rms_rad_s"] = noise_rms
        extra["classic_noise_rms_rad_s"] = cl_rms
        extra["noise_amplification"] = noise_rms / sig_in if sig_in > 0 else float("nan")
        extra["classic_noise_amplification"] = cl_rms / sig_in if sig_in > 0 else float("nan")
    return {k: out[k] for k in metric_keys(len(exp.params))}, extra


def _nominal_F_eigenvalues(orientation: BlockOrientation, params: tuple[GyroParams, ...]) -> np.ndarray:
    """Eigenvalues of F of the onboard (nominal) block, 1/s (as :attr:`gyroblock.Simulation.eigenvalues`)."""
    return np.linalg.eigvals(linearized_F_t(orientation, params))


# --- a block of n gyros (robustness.experiment_n): its (2) and its gyros' columns


def metric_keys(n_gyros: int) -> tuple[str, ...]:
    """The metric columns of a row: :data:`gyroblock.simulation.METRIC_KEYS`, each gyro's columns
    (``gyro_settling_time_s_i``, ``gyro_settling_time_2pct_s_i``, ``classic_error_pct_i``) for the
    block's ``n_gyros``."""
    if n_gyros == 3:
        return METRIC_KEYS
    out: list[str] = []
    for k in METRIC_KEYS:
        stem, _, j = k.rpartition("_")
        if stem in GYRO_METRICS:
            if j == "1":
                out += [f"{stem}_{i + 1}" for i in range(n_gyros)]
        else:
            out.append(k)
    return tuple(out)


#: the metrics of a row that are one per gyro (the others: per body axis)
GYRO_METRICS = ("gyro_settling_time_s", "gyro_settling_time_2pct_s", "classic_error_pct")


def _experiment_of(theta21_deg: Any, theta3_deg: Any, budget: ErrorBudget, seed: int, kw: dict[str, Any]
                   ) -> tuple[Any, int]:
    """The checked experiment of :func:`monte_carlo` and the samples its memory estimate counts (a block of n
    gyros: each group of three a simulation, n columns of every signal)."""
    if isinstance(theta21_deg, Block) and theta21_deg.n != 3:  # a block of n gyros (robustness.experiment_n)
        refuse_angles_beside("theta21_deg/theta3_deg", theta3_deg=theta3_deg)
        exp = step_experiment_n(theta21_deg, budget, seed=seed, **kw)
        return exp, exp.n_samples * len(gyro_groups(theta21_deg.n))
    exp3 = step_experiment(theta21_deg, theta3_deg, budget, seed=seed, **kw)
    return exp3, exp3.n_samples


def _discrete_estimate(trial: MonteCarloTrial, bm: np.ndarray, qm: np.ndarray, dbeta0: Any) -> tuple[np.ndarray, float]:
    """The discrete (2) of the trial's computer over the measured samples: (x, the largest Newton residual)."""
    exp = trial.experiment
    if isinstance(exp, StepExperimentN):  # n gyros: (2) of n gyros (redundancy.compensated_n)
        ob = exp.onboard
        return compensated_n_run(ob.theta, n_gyro_param_vector(ob.block), ob.inverse.weights(ob.n), ob.h, bm, qm,
                                 method=trial.method, combination=ob.inverse.combination, dbeta0=dbeta0)
    return sampled_onboard(exp.orientation, exp.params, exp.budget.rate_hz, bm, qm, method=trial.method, dbeta0=dbeta0)


def _nominal_eigenvalues(exp: Any) -> np.ndarray:
    """Eigenvalues of F (1/s) of the nominal block's (2): three gyros' or n gyros' (combined by its computer)."""
    if isinstance(exp, StepExperimentN):
        ob = exp.onboard
        return np.linalg.eigvals(linearized_F_t_n(ob.theta, n_gyro_param_vector(ob.block), ob.inverse.weights(ob.n),
                                                  ob.inverse.combination))
    return _nominal_F_eigenvalues(exp.orientation, exp.params)


def monte_carlo(
    theta21_deg: float | None = None,
    theta3_deg: Any = None,
    budget: ErrorBudget | None = None,
    runs: int = 1000,
    seed: int | None = None,
    executor: Any = None,
    *,
    method: str = "backward_euler",
    options: RunOptions | None = None,
    **experiment: Any,
) -> pd.DataFrame:
    """Monte Carlo of the paper's step experiment over the real-block errors of ``budget`` (module docstring).

    Parameters
    ----------
    theta21_deg, theta3_deg : float, (3,) array_like or DesignResult
        The paper's placement: theta^2_1 and gyro 3's angles, degrees, or a design (one made at
        another theta^2_1 gives a :class:`~gyroblock.errors.DesignAngleWarning`). Or
        ``theta21_deg`` a :class:`gyroblock.Block` of three gyros (``gb.design(...).block``, or
        any with every angle given) and no ``theta3_deg``: its orientation and its gyros. A block of
        n != 3 gyros (every angle given; a sampled budget) runs the experiment of
        :mod:`gyroblock.robustness.experiment_n` (errors drawn per gyro) and (2) of n gyros
        (:mod:`gyroblock.redundancy.compensated_n`); its rows have the gyros' columns for each of its
        gyros (:func:`metric_keys`), ``slowest_decay_rate_1_s`` and ``stable`` of its combined (2).
    budget : ErrorBudget, optional
        The errors the onboard computer does not know (misalignment, parameter spread) and its
        rate and sensor noise; default :meth:`ErrorBudget.exact` (the paper's exact computer).
    runs : int
        Number of runs (>= 1).
    seed, executor :
        Shorthands of ``options=RunOptions(seed=..., executor=...)`` (not both with ``options``):
        run i uses ``SeedSequence(seed, spawn_key=(i,))`` (default seed 0); None/"serial": in this
        process, "process": a pool for this call, an Executor as given (:mod:`gyroblock.execution`).
    options : RunOptions, optional
        Executor, n_workers, chunk_size, progress and seed (the rows depend on the seed only).
    method : {"backward_euler", "trapezoidal", "forward_euler"}
        Discrete scheme of sampled runs.
    **experiment :
        The nominal block and the step (:data:`gyroblock.robustness.engine.EXPERIMENT_ARGUMENTS`):
        ``orientation`` (any nominal mounting instead of the paper's placement), ``gyro1_deg`` (gyro
        1 of the placement; (180, 0, 0) for the paper-printed convention), ``params`` (the nominal
        gyros, default the paper's), ``amplitude`` (the step of w, rad/s, default the paper's),
        ``t_end`` (the span, s, default 0.1; a sampled run's: whole samples of the budget's rate),
        ``start`` ("realistic", the default: the computer runs before a step it is not told of; "oracle":
        it starts at the step with the true gyros' state; "at_rest": :data:`~gyroblock.robustness.engine.STARTS`),
        ``rtol``, ``atol`` (CVODES tolerances, as in :func:`gyroblock.simulate`).

    Returns
    -------
    pandas.DataFrame
        One row per run, sorted by ``run``: the :meth:`gyroblock.Simulation.metrics` columns,
        ``classic_body_error_pct_j``, the noise columns, ``rate_hz``, ``mode``, the drawn errors
        ``mis_<gyro>_<out|in|spin>_arcmin`` and ``d<H|A|B|c|kappa>_<gyro>`` (relative deviation
        of the true value), ``wall_time_s``; ``df.attrs`` the settings and the wall time. A run
        that could not be computed is a row with NaN metrics, ``outcome`` "failed" and a
        ``status`` saying why (:func:`run_one`); the others are unaffected.

    Raises
    ------
    InvalidParameterError
        Bad runs, budget, method, executor or span (< 10 samples); seed or executor given twice;
        an argument no longer taken (``misalignment_arcmin``, ``param_spread``, ``noise``,
        ``rate_hz``: ``budget=``; ``n_workers``, ``chunk_size``, ``progress``: ``options=``).
    SingularOrientationError
        The nominal block's M or N_in is singular (:func:`gyroblock.model.check_input_axes`).
    ResourceLimitError
        Before any work: the estimated memory (about 3.1 kB a sample per worker plus 10 kB a row,
        :mod:`gyroblock.robustness.memory`) exceeds the limit (:func:`gyroblock.validation.memory_budget`).
    OutOfMemoryError
        An allocation failed all the same while the runs ran; the message says what to lower.

    Examples
    --------
    Three runs with 1 arcmin of unknown misalignment on the J-optimal block at 40 deg; the exact
    onboard algorithm then has a static error of about 0.1 %:

    >>> import gyroblock as gb
    >>> d = gb.design(40.0)
    >>> mc = gb.monte_carlo(40.0, d.theta3_deg, gb.ErrorBudget(misalignment_arcmin=1.0), runs=3, seed=0)
    >>> len(mc), bool(mc["diverged"].any()), round(float(mc["static_error_pct_1"].abs().max()), 2)
    (3, False, 0.12)
    """
    kw = experiment_keywords("monte_carlo", experiment)
    opts = RunOptions.resolve(options, seed=seed, executor=executor)
    n_runs = integer(runs, "runs", minimum=1)
    choice(method, "method", METHODS)
    b = ErrorBudget.exact() if budget is None else as_budget(budget)
    exp, samples = _experiment_of(theta21_deg, theta3_deg, b, opts.seed, kw)
    rows, wall = run_trials(MonteCarloTrial(exp, method), n_runs, opts, call="monte_carlo", desc="monte carlo",
                            memory=lambda w, own: monte_carlo_bytes(n_runs, samples, w, own),
                            what=f"runs={n_runs}, rate_hz={b.rate_hz!r}, t_end={exp.t_end!r}")
    df = pd.DataFrame(rows)
    df.attrs.update(runs=n_runs, budget=b.as_dict(), seed=opts.seed, method=method, start=exp.start, t_end=exp.t_end,
                    angles_deg=exp.orientation.angles_deg.tolist(), wall_time_s=wall)
    return df
