"""Fault detection, isolation and reconfiguration of a redundant block, by seeded simulation.

Each run draws a block of the budget (each gyro's mounting rotation ``(t_out, t_in, t_spin)`` and
relative scale error s_i, kept unknown to the computer) at the steady state of the reference
rate w, and simulates the sampled readings ``m_i = -Q_i / H_i = (1 + s_i) h^true_i . w + e_i``
(:mod:`.parity`; the gimbals at rest under a constant rate, so the steady form of (1) is exact to
O(beta)). At sample k_f one gyro, drawn per run, fails:

* ``"q-bias"`` — a step f on its torque-sensor reading: ``m_i += f``;
* ``"scale-factor"`` — its H jumps by delta: the gimbal re-settles through (1) linearized,
  ``A beta'' + c beta' + kappa beta = u``, so the reading moves by ``delta m_i`` times the gyro's
  unit step response (``f = |delta m_i|`` at the end);
* ``"stuck-gimbal"`` — the gimbal jams at its null: ``beta = 0``, the reading drops to 0 (its size
  is the reading itself, set by the rate, not chosen);
* ``"noise-burst"`` — extra white noise of standard deviation f on it for ``burst_s``.

f is ``size_sigma`` units of :func:`.parity.fault_sigma`. The detector (:mod:`.parity`) runs
on every sample; the first alarm at or after k_f is the detection, its delay the time from
the fault's first sample; the gyro isolated (n >= 5) from the likelihoods of ``isolation_samples``
samples from the alarm on is checked against the failed one, and
the rate re-estimated by least squares on the n - 1 others (reconfiguration) over the samples
after it. False alarms are counted on the samples before k_f and on ``fa_seconds`` of fault-free
samples spread over the runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy.linalg import expm

from ..block import Block
from ..error_budget import ErrorBudget, as_budget
from ..errors import InvalidParameterError
from ..validation import choice, integer, memory_budget, options_of
from .floor import static_error_floor_pct_n, without_gyro
from .model import require_designed
from .parity import (
    detection_threshold,
    fault_sigma,
    isolate_window,
    parity_covariance,
    parity_matrix,
    reading_noise,
    statistic,
)

__all__ = ["FAULTS", "FDI_COLUMNS", "REFERENCE_RATE", "FDIOptions", "fdi", "step_response"]

#: the fault models
FAULTS = ("q-bias", "scale-factor", "stuck-gimbal", "noise-burst")
#: the columns of :func:`fdi`'s table
FDI_COLUMNS = ("fault", "size_sigma", "detection_prob", "isolation_prob", "false_alarm_per_sample", "delay_s",
               "reconfigured_p95_pct", "floor_n_minus_1_pct", "runs_with_false_alarm")
#: bytes of one run's result kept until its row is made (a tuple of six numbers and the list's slot)
RESULT_BYTES = 256.0
#: the reference step rates, rad/s (the paper's step on each axis)
REFERENCE_RATE = (0.10472, 0.10472, 0.10472)


@dataclass(frozen=True)
class FDIOptions:
    """Options of :func:`fdi`.

    Attributes
    ----------
    false_alarm : float
        Probability of a false alarm per sample the threshold is set for.
    sizes : tuple of float
        Fault sizes, in units of :func:`.parity.fault_sigma` (not for "stuck-gimbal").
    faults : tuple of str
        Of :data:`FAULTS`.
    window_s : float
        A detection counts when it comes within this time of the fault, s.
    pre_samples, post_samples : int
        Samples before and after the fault in each run.
    fa_seconds : float
        Fault-free operation over which false alarms are counted (split over the runs), s.
    burst_s : float
        Duration of a noise burst, s.
    isolation_samples : int
        The isolation sums the per-sample likelihoods of this many samples from the alarm on
        (:func:`.parity.isolate_window`; a scale-factor fault still grows through the gimbal's
        transient at its first alarm, a noise burst changes sign).
    w : (3,) rad/s
        The constant rate.
    """

    false_alarm: float = 1e-4
    sizes: tuple[float, ...] = (5.0, 10.0)
    faults: tuple[str, ...] = FAULTS
    window_s: float = 0.02
    pre_samples: int = 40
    post_samples: int = 80
    fa_seconds: float = 100.0
    burst_s: float = 0.02
    isolation_samples: int = 8
    w: tuple[float, float, float] = REFERENCE_RATE

    def __post_init__(self) -> None:
        detection_threshold(1, self.false_alarm)
        for f in self.faults:
            choice(f, "faults", FAULTS)
        if not self.sizes or any(not (isinstance(s, (int, float)) and s > 0) for s in self.sizes):
            raise InvalidParameterError(f"sizes must be positive numbers of sigmas, got {self.sizes!r}")
        integer(self.pre_samples, "pre_samples", minimum=1)
        integer(self.post_samples, "post_samples", minimum=2)
        integer(self.isolation_samples, "isolation_samples", minimum=1, maximum=self.post_samples)
        for name in ("window_s", "fa_seconds", "burst_s"):
            if not getattr(self, name) > 0:
                raise InvalidParameterError(f"{name} must be > 0 s, got {getattr(self, name)!r}")


def step_response(block: Block, i: int, h: float, k: int) -> np.ndarray:
    """(k,) unit step response of gyro i's gimbal under (1) linearized, at t = 0, h, ..., (k - 1) h.

    ``A beta'' + c beta' + kappa beta = kappa u`` from rest, u = 1 from t = 0 (exact discretization).
    """
    g = block.params[i]
    Ac = np.array([[0.0, 1.0], [-g.kappa / g.A, -g.c / g.A]])
    E = expm(np.block([[Ac, np.array([[0.0], [g.kappa / g.A]])], [np.zeros((1, 3))]]) * h)
    Phi, Gam = E[:2, :2], E[:2, 2]
    x, out = np.zeros(2), np.empty(k)
    for j in range(k):
        out[j] = x[0]
        x = Phi @ x + Gam
    return out


@dataclass(frozen=True)
class _Setup:
    block: Block
    budget: ErrorBudget
    opts: FDIOptions
    w: np.ndarray
    h: float
    V: np.ndarray
    S: np.ndarray
    T: float
    sigma_f: np.ndarray
    noise: np.ndarray
    runs: int
    N: np.ndarray  # (n, 3, 3) the block's DCMs (computed once: every run reads them)
    steps: np.ndarray  # (n, post_samples) each gimbal's unit step response after its first sample


def _true_readings(st: _Setup, rng: np.random.Generator) -> np.ndarray:
    """(n,) steady readings of one block of the budget."""
    b = st.block
    sm = st.budget.misalignment_arcmin * math.pi / 10800.0
    t = rng.normal(0.0, sm, (b.n, 3))
    s = rng.normal(0.0, st.budget.param_spread, b.n)
    N = st.N
    h_true = N[:, 1] - t[:, 2:3] * N[:, 0] + t[:, 0:1] * N[:, 2]
    return (1.0 + s) * (h_true @ st.w)


def _deviation(st: _Setup, fault: str, size: float, i: int, m_true: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(post_samples,) what the fault adds to gyro i's reading from sample k_f on."""
    k = st.opts.post_samples
    f = size * st.sigma_f[i]
    if fault == "q-bias":
        return np.full(k, f)
    if fault == "scale-factor":
        return f * np.sign(m_true[i]) * st.steps[i]
    if fault == "stuck-gimbal":
        return np.full(k, -m_true[i])
    burst = min(k, max(1, round(st.opts.burst_s / st.h)))
    return np.concatenate([rng.normal(0.0, f, burst), np.zeros(k - burst)])


def _run(st: _Setup, fault: str, size: float, seed: Any) -> tuple[int, int, float, int, float, float]:
    """(false alarms, fault-free samples, delay or NaN, isolated correctly (0/1, -1 unknown), error pct, fault sigmas)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    n, o = st.block.n, st.opts
    m_true = _true_readings(st, rng)
    i = int(rng.integers(n))
    fa_samples = max(1, round(o.fa_seconds / st.h / st.runs))
    K = o.pre_samples + o.post_samples
    m = m_true[None, :] + rng.normal(0.0, 1.0, (K, n)) * st.noise[None, :]
    dev = _deviation(st, fault, size, i, m_true, rng)
    m[o.pre_samples:, i] += dev
    free = m_true[None, :] + rng.normal(0.0, 1.0, (fa_samples, n)) * st.noise[None, :]
    alarms_free = statistic(free @ st.V.T, st.S) > st.T
    p = m @ st.V.T
    alarm = statistic(p, st.S) > st.T
    n_fa = int(alarm[: o.pre_samples].sum() + alarms_free.sum())
    after = np.flatnonzero(alarm[o.pre_samples:])
    actual = size if fault != "stuck-gimbal" else abs(m_true[i]) / st.sigma_f[i]
    if after.size == 0:
        return n_fa, o.pre_samples + fa_samples, math.nan, 0, math.nan, actual
    k = int(after[0])
    delay = k * st.h
    if n >= 5:
        j = isolate_window(p[o.pre_samples + k: o.pre_samples + k + o.isolation_samples], st.V, st.S)
        correct = int(j == i)
    else:
        j, correct = i, -1
    keep = [q for q in range(n) if q != j]
    Hk = st.N[keep, 1, :]  # the input axes of the gyros kept
    x = np.linalg.lstsq(Hk, m[o.pre_samples + k:, keep].mean(axis=0), rcond=None)[0]
    err = float(np.max(np.abs(x - st.w) / np.abs(st.w)) * 100.0)
    return n_fa, o.pre_samples + fa_samples, delay, correct, err, actual


def fdi(block: Any, budget: ErrorBudget | None = None, runs: int = 200, seed: int = 0,
        options: FDIOptions | None = None) -> pd.DataFrame:
    """Detection, isolation and reconfiguration of faults of a designed block of n >= 4 gyros.

    Parameters
    ----------
    block : Block
        n >= 4 designed gyros (every angle given).
    budget : ErrorBudget, optional
        Default :meth:`ErrorBudget.reference`; it must be sampled (``rate_hz``).
    runs : int
        Runs per fault and size (each a block of the budget, a failed gyro and the noise).
    seed : int
    options : FDIOptions, optional

    Returns
    -------
    pandas.DataFrame
        One row per fault and size, columns :data:`FDI_COLUMNS`: ``detection_prob`` (detected within
        ``window_s``), ``isolation_prob`` (the failed gyro named at the alarm; NaN for n = 4),
        ``false_alarm_per_sample``, ``delay_s`` (mean over the detections), ``reconfigured_p95_pct``
        (p95 over runs of the worst axis' error of the n - 1 gyros' least-squares rate) and
        ``floor_n_minus_1_pct`` (the worst over the lost gyro of the n - 1 block's first-order floor),
        ``runs_with_false_alarm`` (the fraction of runs, i.e. of the budget's blocks, with any false
        alarm: where the misalignment bias dominates S, a block's statistic is nearly constant, so
        the false alarms of the stated rate fall on few blocks rather than spread over all).
    """
    b = require_designed(block, "gb.fdi")
    if b.n < 4:
        raise InvalidParameterError(f"block: fault detection needs n >= 4 gyros (parity relations), got {b.n}")
    bud = as_budget(budget)
    if bud.rate_hz is None:
        raise InvalidParameterError("budget: fdi simulates sampled readings; expected a budget with rate_hz")
    opts = options_of(options, FDIOptions)
    nr = integer(runs, "runs", minimum=1)
    seed = integer(seed, "seed", minimum=0)
    # held at once: a result row per run of each fault and size, and one run's samples (noisy, fault-free)
    n_cases = sum(1 if f == "stuck-gimbal" else len(opts.sizes) for f in opts.faults)
    fa_per_run = max(1.0, opts.fa_seconds * bud.rate_hz / nr)
    memory_budget(RESULT_BYTES * nr * n_cases + 8.0 * 4 * b.n * (opts.pre_samples + opts.post_samples + fa_per_run),
                  f"fdi runs={nr} of {n_cases} faults and sizes, {opts.fa_seconds:g} s fault-free at {bud.rate_hz:g} Hz",
                  lower="runs or fa_seconds")
    w = np.asarray(opts.w, float)
    N = b.dcms
    V = parity_matrix(N[:, 1, :])
    S = parity_covariance(b, bud, w)
    h = 1.0 / bud.rate_hz
    steps = np.array([step_response(b, i, h, opts.post_samples + 1)[1:] for i in range(b.n)])
    st = _Setup(b, bud, opts, w, h, V, S, detection_threshold(b.n - 3, opts.false_alarm),
                fault_sigma(V, S), reading_noise(b, bud), nr, N, steps)
    floor = max(static_error_floor_pct_n(without_gyro(b, i), bud, w) for i in range(b.n))
    rows = []
    for fi, fault in enumerate(opts.faults):
        for si, size in enumerate(opts.sizes if fault != "stuck-gimbal" else opts.sizes[:1]):
            res = [_run(st, fault, float(size), [seed, fi, si, r]) for r in range(nr)]
            rows.append(_row(fault, res, opts, floor, b.n))
    return pd.DataFrame(rows, columns=list(FDI_COLUMNS))


def _row(fault: str, res: list[tuple[int, int, float, int, float, float]], opts: FDIOptions, floor: float,
         n: int) -> dict[str, Any]:
    fa = sum(r[0] for r in res) / sum(r[1] for r in res)
    delays = np.array([r[2] for r in res])
    detected = np.isfinite(delays) & (delays <= opts.window_s + 1e-12)
    errs = np.array([r[4] for r in res if np.isfinite(r[4])])
    return {
        "fault": fault, "size_sigma": float(np.mean([r[5] for r in res])),
        "detection_prob": float(detected.mean()),
        "isolation_prob": float(np.mean([r[3] == 1 for r in res])) if n >= 5 else math.nan,
        "false_alarm_per_sample": fa,
        "delay_s": float(np.nanmean(delays)) if np.any(np.isfinite(delays)) else math.nan,
        "reconfigured_p95_pct": float(np.percentile(errs, 95)) if errs.size else math.nan,
        "floor_n_minus_1_pct": floor,
        "runs_with_false_alarm": float(np.mean([r[0] > 0 for r in res])),
    }
