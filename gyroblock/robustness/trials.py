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
``executor=None`` runs serially (in this process, no start-up cost; the same convention as
:func:`gyroblock.sweep`, :mod:`gyroblock.execution`); ``executor="process"`` makes a
:class:`~concurrent.futures.ProcessPoolExecutor` (``n_workers`` processes, default
``os.cpu_count()``) for the call and shuts it down after; any
:class:`concurrent.futures.Executor` (a Dask ``Client.get_executor()``, a pool of one's own) is
used as given. Run i draws everything from ``SeedSequence(seed, spawn_key=(i,))``, in a fixed
order, whatever the spreads (a zero spread multiplies its draws by zero), so results are
identical run for run whatever the executor and the chunking, and a run's errors scale linearly
with the spreads (common random numbers).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..estimation.discrete import METHODS, check_rate, sampled_onboard
from ..estimation.sensors import SensorNoise, as_noise, measure, rate_equivalent_noise
from ..errors import InvalidParameterError
from ..execution import check_executor, run_chunks, worker_count
from ..model import check_input_axes, check_output_axes, linearized_F_t, resolve_orientation
from ..orientation import BlockOrientation
from ..paper_data import STEP_RAD_S
from ..params import GyroParams, as_gyro_triple
from ..simulation import METRIC_KEYS, GyroResponse, Simulation, simulate, simulate_gyros, step_profile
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
from ..validation import choice, flag, integer, memory_budget, positive_scalar, vector3
from .memory import allocation_guard, failure_status, is_run_failure, monte_carlo_bytes
from .perturbations import ARCMIN, draws, drawn_columns, misalign, perturb_params

__all__ = ["LOWER", "OUTCOMES", "STARTS", "STEADY_FRACTION", "MonteCarloSpec", "classic_body_error", "failed_row",
           "monte_carlo", "run_chunk", "run_one", "sampled_metrics"]

#: when the sampled onboard computer starts: "after_step" = at t = 0+ with x = 0 and a
#: differentiator history consistent with the gyros' state at 0+ (the paper's and
#: :func:`gyroblock.simulate`'s experiment: the jump of beta' at t = 0 is not seen);
#: "at_rest" = running before the step (beta = 0 before t = 0): the differentiated beta then
#: carries the jump of beta' (the impulse in beta''), and x jumps close to w within a sample
STARTS = ("after_step", "at_rest")
#: the steady window of a sampled run: the last quarter of the span
STEADY_FRACTION = 0.25
#: the outcomes of a Monte Carlo row: a sampled run's (:func:`sampled_metrics`), a continuous run's
#: (:data:`gyroblock.simulation.OUTCOMES`), and "failed": the run could not be computed (:func:`run_one`)
OUTCOMES = (*SIMULATION_OUTCOMES, "failed")
#: what to lower when a Monte Carlo needs too much memory
LOWER = "rate_hz or t_end (the samples a run), runs, or n_workers"


@dataclass(frozen=True)
class MonteCarloSpec:
    """Everything a Monte Carlo run needs (picklable, sent to the workers).

    Attributes
    ----------
    orientation : BlockOrientation
        Nominal mounting (known on board).
    params : tuple of 3 GyroParams
        Nominal gyros (known on board).
    amplitude : tuple of 3 float
        Step of w, rad/s.
    t_end : float
        s.
    misalignment_arcmin, param_spread : float
        Standard deviations (arc-minutes; relative).
    noise : SensorNoise or None
    rate_hz : float or None
        None: continuous onboard algorithm with exact signals (:func:`gyroblock.simulate`).
    seed : int
    method : str
        Discrete scheme (sampled runs).
    rtol, atol : float
        CVODES tolerances of the gyro simulation.
    start : {"after_step", "at_rest"}
        When the sampled onboard computer starts (see :data:`STARTS`).
    """

    orientation: BlockOrientation
    params: tuple[GyroParams, GyroParams, GyroParams]
    amplitude: tuple[float, float, float] = (STEP_RAD_S, STEP_RAD_S, STEP_RAD_S)
    t_end: float = 0.1
    misalignment_arcmin: float = 0.0
    param_spread: float = 0.0
    noise: SensorNoise | None = None
    rate_hz: float | None = None
    seed: int = 0
    method: str = "backward_euler"
    rtol: float = 1e-10
    atol: float = 1e-12
    start: str = "after_step"

    @property
    def n_samples(self) -> int:
        return 0 if self.rate_hz is None else int(round(self.t_end * self.rate_hz)) + 1


def classic_body_error(sim: Any, o_nom: BlockOrientation) -> np.ndarray:
    """Static error (%) of the classic body-rate estimate ``N_in,nominal^{-1} x*_ss`` per body axis."""
    xs = np.asarray(sim.x_classic_steady, float)
    if not np.all(np.isfinite(xs)):
        return np.full(3, np.nan)
    w = np.asarray(sim.omega[-1], float)
    xb = np.linalg.solve(o_nom.input_axes, xs)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(w != 0, (xb - w) / w * 100.0, np.nan)


def run_one(spec: MonteCarloSpec, i: int) -> dict[str, Any]:
    """Monte Carlo run ``i`` of ``spec``: one row (the metrics and the drawn errors).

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
    n = spec.n_samples
    size = f"{n} samples a run at rate_hz={spec.rate_hz:g}, t_end={spec.t_end:g}" if n else "continuous"
    with allocation_guard(f"monte_carlo run {i} ({size})", LOWER):
        delta, factors, nb, nq = draws(spec.seed, i, spec.misalignment_arcmin * ARCMIN, spec.param_spread, n)
        try:
            row = _computed_row(spec, i, delta, factors, nb, nq)
        except Exception as exc:  # is_run_failure decides; the rest propagates
            if not is_run_failure(exc):
                raise
            row = failed_row(spec, i, failure_status(exc))
    row.update(drawn_columns(delta, factors))
    row["wall_time_s"] = time.perf_counter() - tic
    return row


def _computed_row(spec: MonteCarloSpec, i: int, delta: np.ndarray, factors: np.ndarray, nb: Any, nq: Any
                  ) -> dict[str, Any]:
    """The row of run i up to its mode (the drawn columns and the wall time are added by :func:`run_one`)."""
    n = spec.n_samples
    o_true = misalign(spec.orientation, delta)
    p_true = spec.params if spec.param_spread == 0.0 else perturb_params(spec.params, factors)
    kw: dict[str, Any] = {"rtol": spec.rtol, "atol": spec.atol}
    if p_true is not spec.params:
        kw["onboard_params"] = spec.params
    sim: Simulation | GyroResponse
    if n:
        sim = simulate_gyros(o_true, p_true, step_profile(spec.amplitude), spec.t_end, n_points=n, **kw)
        metrics, sampled = sampled_metrics(spec, sim, nb, nq)
    else:
        if o_true is not spec.orientation:
            kw["onboard_orientation"] = spec.orientation
        sim = simulate(o_true, p_true, step_profile(spec.amplitude), spec.t_end, **kw)
        metrics, sampled = sim.metrics(), {}
    row: dict[str, Any] = {"run": i, **metrics}
    cb = classic_body_error(sim, spec.orientation)
    for j in range(3):
        row[f"classic_body_error_pct_{j + 1}"] = cb[j]
    _own_columns(row, spec, sampled)
    return row


def _own_columns(row: dict[str, Any], spec: MonteCarloSpec, sampled: Mapping[str, Any]) -> None:
    nan = float("nan")
    row.update(noise_rms_rad_s=nan, classic_noise_rms_rad_s=nan, noise_amplification=nan,
               classic_noise_amplification=nan, max_newton_residual=nan)
    row.update(sampled)
    row["rate_hz"] = nan if spec.rate_hz is None else spec.rate_hz
    row["mode"] = "continuous" if spec.rate_hz is None else f"sampled {spec.method}"


def failed_row(spec: MonteCarloSpec, i: int, status: str) -> dict[str, Any]:
    """The row of a run that could not be computed, up to its mode: NaN metrics and ``status``.

    ``outcome`` is "failed" and ``diverged`` True (the run gives no usable estimate);
    ``stable`` and ``slowest_decay_rate_1_s`` are those of the nominal block, as in every row.
    """
    nan = float("nan")
    row: dict[str, Any] = {"run": i, **{k: nan for k in METRIC_KEYS}}
    try:
        ev = _nominal_F_eigenvalues(spec.orientation, spec.params)
        row["slowest_decay_rate_1_s"] = float(-np.max(ev.real))
        row["stable"] = bool(np.all(ev.real < 0))
    except (ArithmeticError, ValueError, RuntimeError):
        row["stable"] = False
    row.update(diverged=True, outcome="failed", status=status)
    for j in range(3):
        row[f"classic_body_error_pct_{j + 1}"] = nan
    _own_columns(row, spec, {})
    return row


def sampled_metrics(spec: MonteCarloSpec, gyros: GyroResponse, nb: np.ndarray, nq: np.ndarray
                    ) -> tuple[dict[str, Any], dict[str, Any]]:
    """The metric columns of a sampled run, and its own columns: the discrete onboard estimate fed with the samples.

    The keys of :meth:`gyroblock.Simulation.metrics` (in its order), the metrics of x those of
    the discrete estimate on the sample grid (:mod:`gyroblock.simulation.metrics`; the static
    error is the mean over the steady window), the classic readings' from ``gyros``; ``stable``
    and ``slowest_decay_rate_1_s`` are those of F of the nominal block, which the discrete
    algorithm integrates; ``outcome`` is ``converged``, ``not_settled`` (some x_j outside the 5 %
    band at t_end) or ``diverged``. The second dict: the columns that only a sampled run fills
    (Newton residual; noise RMS and amplification when there is noise).
    """
    noise = spec.noise
    beta, Q = np.asarray(gyros.beta, float), np.asarray(gyros.Q, float)
    bm, qm = measure(beta, Q, noise, nb, nq)
    d0 = np.asarray(gyros.dbeta[0], float) if spec.start == "after_step" else None
    x, res = sampled_onboard(spec.orientation, spec.params, spec.rate_hz, bm, qm, method=spec.method, dbeta0=d0)
    extra: dict[str, Any] = {"max_newton_residual": res}
    t = np.asarray(gyros.t, float)
    w = np.asarray(gyros.omega, float)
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
        status = f"diverged: the discrete onboard algorithm ({spec.method} at {spec.rate_hz:g} Hz): {why}"
        if not np.all(np.isfinite(beta)):  # nothing to estimate from: say why
            status = f"diverged: no measurements ({gyros.status})"
    ev = _nominal_F_eigenvalues(spec.orientation, spec.params)
    per_axis = {"peak_deviation_pct": peak, "settling_time_s": ts5, "settling_time_2pct_s": ts2,
                "gyro_settling_time_s": gyros.gyro_settling_time_s,
                "gyro_settling_time_2pct_s": gyros.gyro_settling_time_2pct_s, "static_error_pct": static,
                "classic_error_pct": gyros.classic_error_pct}
    out: dict[str, Any] = {f"sigma_{j + 1}_pct": float(sigma[j]) for j in range(3)}
    out["sigma_mean_pct"] = mean_or_nan(sigma)
    for name, v in per_axis.items():
        for j in range(3):
            out[f"{name}_{j + 1}"] = float(v[j])
    out["settling_ratio"] = settling_ratio(gyros.gyro_settling_time_s, ts5)
    out["settling_ratio_2pct"] = settling_ratio(gyros.gyro_settling_time_2pct_s, ts2)
    out["slowest_decay_rate_1_s"] = float(-np.max(ev.real))
    out["stable"] = bool(np.all(ev.real < 0))
    out["diverged"] = not ok
    out["outcome"] = outcome
    out["status"] = status
    if noise is not None and not noise.is_zero:
        H = np.array([g.H for g in spec.params])
        sig_in = rate_equivalent_noise(noise, spec.params)
        cn = -(qm - Q)[steady] / H[None, :]
        cl_rms = float(np.sqrt(np.mean(cn.std(axis=0) ** 2)))
        extra["noise_rms_rad_s"] = noise_rms
        extra["classic_noise_rms_rad_s"] = cl_rms
        extra["noise_amplification"] = noise_rms / sig_in if sig_in > 0 else float("nan")
        extra["classic_noise_amplification"] = cl_rms / sig_in if sig_in > 0 else float("nan")
    return {k: out[k] for k in METRIC_KEYS}, extra


def _nominal_F_eigenvalues(orientation: BlockOrientation, params: Sequence[GyroParams]) -> np.ndarray:
    """Eigenvalues of F of the onboard (nominal) block, 1/s (as :attr:`gyroblock.Simulation.eigenvalues`)."""
    return np.linalg.eigvals(linearized_F_t(orientation, params))


def run_chunk(args: tuple[MonteCarloSpec, Sequence[int]]) -> list[dict[str, Any]]:
    """The runs ``indices`` of ``spec`` (``args = (spec, indices)``; top-level, so executors can pickle it)."""
    spec, indices = args
    return [run_one(spec, int(i)) for i in indices]


def monte_carlo(
    theta21_deg: float | None = None,
    theta3_deg: Any = None,
    runs: int = 1000,
    misalignment_arcmin: float = 0.0,
    param_spread: float = 0.0,
    noise: SensorNoise | Mapping[str, float] | None = None,
    rate_hz: float | None = None,
    seed: int = 0,
    executor: Any = None,
    *,
    orientation: BlockOrientation | None = None,
    gyro1_deg: Any = (0.0, 0.0, 0.0),
    params: GyroParams | Sequence[GyroParams] | None = None,
    amplitude: Any = STEP_RAD_S,
    t_end: float = 0.1,
    method: str = "backward_euler",
    start: str = "after_step",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    n_workers: int | None = None,
    chunk_size: int | None = None,
    progress: bool = False,
):
    """Monte Carlo of the paper's step experiment over the real-block errors (module docstring).

    Parameters
    ----------
    theta21_deg : float
        theta^2_1 of the paper's placement, degrees.
    theta3_deg : (3,) array_like or DesignResult
        Gyro 3's angles, degrees, or a design (a design made at another theta^2_1 gives a
        :class:`~gyroblock.errors.DesignAngleWarning`).
    runs : int
        Number of runs (>= 1).
    misalignment_arcmin : float
        Standard deviation of each of the 9 mounting-rotation angles, arc-minutes (>= 0).
    param_spread : float
        Relative standard deviation of H, A, B, c, kappa of each gyro (>= 0).
    noise : SensorNoise or dict, optional
        Sensor noise and quantization; needs ``rate_hz``.
    rate_hz : float, optional
        Sampling rate of the discrete onboard algorithm, Hz (> 0); None: continuous, exact signals.
    seed : int
        Run i uses ``SeedSequence(seed, spawn_key=(i,))``.
    executor : None, "serial", "process" or concurrent.futures.Executor
        None/"serial": in this process; "process": a process pool for this call; an Executor
        (e.g. Dask ``Client.get_executor()``) as given (:mod:`gyroblock.execution`).
    orientation : BlockOrientation, optional
        Any nominal mounting instead of ``theta21_deg``/``theta3_deg`` (e.g. a free six-angle design).
    gyro1_deg : (3,)
        Gyro 1 of the paper's placement ((180, 0, 0) for the paper-printed convention).
    params : GyroParams or 3 of them, optional
        Nominal gyros (default the paper's).
    amplitude : float or (3,)
        Step of w, rad/s.
    t_end : float
        Span, s.
    method : {"backward_euler", "trapezoidal", "forward_euler"}
        Discrete scheme of sampled runs.
    start : {"after_step", "at_rest"}
        When the sampled computer starts (:data:`STARTS`); "after_step" is the paper's experiment.
    rtol, atol : float
        CVODES tolerances (as in :func:`gyroblock.simulate`).
    n_workers, chunk_size : int, optional
        Pool size for "process"; runs per submitted task (results do not depend on either).
    progress : bool
        tqdm progress bar.

    Returns
    -------
    pandas.DataFrame
        One row per run, sorted by ``run``: the :meth:`gyroblock.Simulation.metrics`
        columns, ``classic_body_error_pct_j``, the noise columns, ``rate_hz``, ``mode``, the drawn
        errors ``mis_<gyro>_<out|in|spin>_arcmin`` and ``d<H|A|B|c|kappa>_<gyro>`` (relative
        deviation of the true value), and ``wall_time_s``. ``df.attrs`` records the settings and
        the total wall time. A run that could not be computed is a row with NaN metrics,
        ``outcome`` "failed" and a ``status`` saying why (:func:`run_one`); the others are
        unaffected.

    Raises
    ------
    InvalidParameterError
        runs < 1 or not an integer, negative spreads, rate_hz <= 0, noise without rate_hz,
        unknown method or executor.
    SingularOrientationError
        The nominal block's output-axis matrix M or input-axis matrix N_in is singular: no run
        could estimate the body rate (:func:`gyroblock.model.check_input_axes`).
    ResourceLimitError
        Before any work: the estimated memory exceeds the limit
        (:func:`gyroblock.validation.memory_budget`; the estimate, about 3.1 kB a sample per
        worker plus 10 kB a row, is derived in :mod:`gyroblock.robustness.memory`).
    OutOfMemoryError
        An allocation failed all the same while the runs ran (numpy's MemoryError, CasADi's
        std::bad_alloc); the message says what to lower.

    Examples
    --------
    Three runs with 1 arcmin of unknown misalignment on the J-optimal block at 40 deg; the exact
    onboard algorithm then has a static error of about 0.1 %:

    >>> import gyroblock as gb
    >>> d = gb.design(40.0)
    >>> mc = gb.monte_carlo(40.0, d.theta3_deg, runs=3, misalignment_arcmin=1.0, seed=0)
    >>> len(mc), bool(mc["diverged"].any()), round(float(mc["static_error_pct_1"].abs().max()), 2)
    (3, False, 0.12)
    """
    n_runs = integer(runs, "runs", minimum=1)
    seed = integer(seed, "seed", minimum=0)
    ex, nw = check_executor(executor, n_workers)
    size = None if chunk_size is None else integer(chunk_size, "chunk_size", minimum=1)
    mis = positive_scalar(misalignment_arcmin, "misalignment_arcmin", allow_zero=True)
    ps = positive_scalar(param_spread, "param_spread", allow_zero=True)
    rate = check_rate(rate_hz)
    nz = as_noise(noise)
    if nz is not None and not nz.is_zero and rate is None:
        raise InvalidParameterError(
            "noise needs rate_hz: sensor noise is defined per sample of the discrete onboard algorithm; "
            "expected rate_hz > 0 (e.g. 2000.0) or noise=None"
        )
    choice(method, "method", METHODS)
    choice(start, "start", STARTS)
    T = positive_scalar(t_end, "t_end")
    if rate is not None and rate * T < 10:
        raise InvalidParameterError(f"rate_hz * t_end must be >= 10 samples, got rate_hz={rate!r}, t_end={T!r}")
    n_samples = 0 if rate is None else round(T * rate) + 1
    if ex is None:
        size = 1
    elif size is None:
        size = max(1, math.ceil(n_runs / (4 * worker_count(ex, nw))))
    n_chunks = math.ceil(n_runs / size)
    workers = 1 if ex is None else min(worker_count(ex, nw), n_chunks)
    total, per_worker = monte_carlo_bytes(n_runs, n_samples, workers, own_processes=ex == "process")
    memory_budget(total, f"monte_carlo(runs={n_runs}, rate_hz={rate!r}, t_end={T!r}: {n_samples} samples a run, "
                  f"{workers} worker{'s' if workers > 1 else ''})", per_process=per_worker, lower=LOWER)
    o = resolve_orientation(theta21_deg, theta3_deg, orientation, gyro1_deg)
    check_output_axes(o)
    check_input_axes(o)
    spec = MonteCarloSpec(o, as_gyro_triple(params), vector3(amplitude, "amplitude"), T, mis, ps, nz, rate, seed,
                          method, float(rtol), float(atol), start)
    tic = time.perf_counter()
    chunks = [range(k, min(k + size, n_runs)) for k in range(0, n_runs, size)]
    rows = run_chunks(run_chunk, [(spec, c) for c in chunks], executor=ex, n_workers=nw,
                      progress=flag(progress, "progress"), desc="monte carlo", sizes=[len(c) for c in chunks])
    rows.sort(key=lambda r: r["run"])
    df = pd.DataFrame(rows)
    df.attrs.update(runs=int(runs), misalignment_arcmin=mis, param_spread=ps, noise=None if nz is None else asdict(nz),
                    rate_hz=rate, seed=int(seed), method=method, start=start, angles_deg=o.angles_deg.tolist(),
                    wall_time_s=time.perf_counter() - tic)
    return df
