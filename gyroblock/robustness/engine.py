"""The chunked-trials engine behind :func:`gyroblock.monte_carlo` and :func:`gyroblock.compare_estimators`.

Both calls are Monte Carlos of one experiment, :class:`StepExperiment`: the paper's step on
``runs`` copies of the block drawn from an :class:`~gyroblock.error_budget.ErrorBudget`. Run i
draws its errors from ``SeedSequence(seed, spawn_key=(i,))`` in a fixed order, whatever the
spreads (:func:`gyroblock.robustness.perturbations.draws`: misalignment, parameter factors, the
noise of every sample), so run i is the same block in both calls and for every executor and
chunking (common random numbers); it simulates that true block (:meth:`StepExperiment.simulate`:
the gyros alone on the samples of a sampled computer, with the nominal block's continuous (2)
otherwise) and each call reduces the run to its own result (a *trial*: an object with
``experiment`` and ``run(i) -> dict``).

:func:`step_experiment` checks what the calls share, :func:`run_trials` estimates the memory
(before any work), cuts the runs into chunks (:class:`gyroblock.execution.RunOptions`), runs
them (:func:`gyroblock.execution.run_chunks`; :func:`trial_chunk` in the workers) and returns the
results in run order; :func:`guarded_run` makes a run that cannot be computed a result of its
own, and a failed allocation a named error.

One sample period: a sampled run's samples are ``t_k = k h``, ``h = 1 / rate_hz`` (the
budget's), ``k = 0 .. round(t_end rate_hz)``; the span is ``t_end`` rounded to whole samples.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, TypeVar

import numpy as np

from ..block import Block, refuse_angles_beside, require_gyros
from ..error_budget import ErrorBudget
from ..errors import InvalidParameterError
from ..estimation import Onboard
from ..execution import RunOptions
from ..model import check_input_axes, check_output_axes, resolve_orientation
from ..orientation import BlockOrientation
from ..paper_data import STEP_RAD_S
from ..params import GyroParams, as_gyro_triple
from ..simulation import simulate, simulate_gyros, step_profile
from ..validation import choice, memory_budget, positive_scalar, vector3
from .memory import allocation_guard, failure_status, is_run_failure
from .perturbations import ARCMIN, draws, misalign, perturb_params

__all__ = ["EXPERIMENT_ARGUMENTS", "LOWER", "PRE_ROLL_S", "REMOVED_ARGUMENTS", "STARTS", "DrawnBlock",
           "SampledRecord", "StepExperiment", "Trial",
           "experiment_keywords", "guarded_run", "run_trials", "step_experiment", "trial_chunk"]

#: when the sampled onboard computer starts, and what it is given (:meth:`StepExperiment.record`):
#: "realistic" (the default) = it has run for :data:`PRE_ROLL_S` on the block at rest (measurements
#: of zero signals, with their noise) when the step comes; it is not told when (the step falls at the
#: instant of a sample, which still reads the gyros at rest; no estimator is given its index) and reads
#: nothing but the sampled measurements. "oracle" = it starts at t = 0+, exactly at the step, with x = 0 and a
#: differentiator history taken from the true gyros' state at 0+ (the true, noise-free beta' just after
#: the step: what the paper's continuous experiment and :func:`gyroblock.simulate` assume);
#: "at_rest" = it starts at the step's sample, with the history of a block at rest (beta = 0 before)
STARTS = ("realistic", "oracle", "at_rest")
#: the realistic computer's run on the block at rest before the step, s
PRE_ROLL_S = 0.02
#: what to lower when a Monte Carlo needs too much memory
LOWER = "rate_hz or t_end (the samples a run), runs, or n_workers"
#: the experiment's keywords of every trials call: the nominal block and the step (:func:`step_experiment`)
EXPERIMENT_ARGUMENTS = ("orientation", "gyro1_deg", "params", "amplitude", "t_end", "start", "rtol", "atol")
#: arguments the trials no longer take, and where their meaning went
REMOVED_ARGUMENTS = {
    **{k: "the error budget is one argument: budget=gb.ErrorBudget(misalignment_arcmin=..., param_spread=..., "
          "noise=..., rate_hz=...)" for k in ("misalignment_arcmin", "param_spread", "noise", "rate_hz")},
    **{k: "the run settings are one argument: options=gb.RunOptions(executor=..., n_workers=..., chunk_size=..., "
          "progress=..., seed=...)" for k in ("n_workers", "chunk_size", "progress")},
}

R = TypeVar("R")


def experiment_keywords(call: str, keywords: dict[str, Any]) -> dict[str, Any]:
    """The experiment's keywords of a trials call (:data:`EXPERIMENT_ARGUMENTS`), checked: the keywords it
    no longer takes are refused by name, saying where their meaning went."""
    removed = sorted(k for k in keywords if k in REMOVED_ARGUMENTS)
    if removed:
        why = "; ".join(dict.fromkeys(REMOVED_ARGUMENTS[k] for k in removed))
        raise InvalidParameterError(f"{call}() no longer takes {', '.join(removed)}: {why}")
    for k in keywords:
        if k not in EXPERIMENT_ARGUMENTS:
            raise TypeError(f"{call}() got an unexpected keyword argument {k!r}")
    return keywords


@dataclass(frozen=True)
class DrawnBlock:
    """The true block of one run: its draws and what they make of the nominal block."""

    delta: np.ndarray
    factors: np.ndarray
    nb: np.ndarray | None
    nq: np.ndarray | None
    orientation: BlockOrientation
    params: tuple[GyroParams, GyroParams, GyroParams]


@dataclass(frozen=True, eq=False)
class SampledRecord:
    """What a sampled computer reads over one run, and the truth at its samples after the step.

    Attributes
    ----------
    t : (n,) ndarray
        The times of the samples from the step's, s (``k h``).
    beta, Q : (n_pre + n, 3) ndarray
        The true signals at every sample of the computer, from its first (zero before the step).
    omega, x_classic : (n, 3) ndarray
        The true rate and the gyros' classic readings at the samples after the step.
    n_pre : int
        The computer's samples before the step (0 unless the start is realistic).
    dbeta0 : (3,) ndarray or None
        The differentiator's history given to the computer (the oracle start only).
    """

    t: np.ndarray
    beta: np.ndarray
    Q: np.ndarray
    omega: np.ndarray
    x_classic: np.ndarray
    n_pre: int
    dbeta0: np.ndarray | None

    @property
    def computer_t(self) -> np.ndarray:
        """The computer's own times of its samples, s: ``k h`` from its first."""
        h = float(self.t[1] - self.t[0])
        return np.arange(self.beta.shape[0]) * h


@dataclass(frozen=True)
class StepExperiment:
    """The paper's step on a block drawn from a budget (picklable, sent to the workers).

    Attributes
    ----------
    orientation, params :
        The nominal block (known on board).
    budget : ErrorBudget
        What the onboard computer does not know (misalignment, spread) and its rate and noise.
    amplitude : tuple of 3 float
        The step of w, rad/s.
    t_end : float
        The span, s (whole samples when sampled: module docstring).
    start : {"realistic", "oracle", "at_rest"}
        When the sampled computer starts (:data:`STARTS`).
    rtol, atol : float
        CVODES tolerances of the simulation.
    seed : int
    """

    orientation: BlockOrientation
    params: tuple[GyroParams, GyroParams, GyroParams]
    budget: ErrorBudget
    amplitude: tuple[float, float, float] = (STEP_RAD_S, STEP_RAD_S, STEP_RAD_S)
    t_end: float = 0.1
    start: str = "realistic"
    rtol: float = 1e-10
    atol: float = 1e-12
    seed: int = 0

    @property
    def sampled(self) -> bool:
        return self.budget.rate_hz is not None

    @property
    def n_samples(self) -> int:
        """Samples of a run (0: continuous, the simulation's default output grid)."""
        r = self.budget.rate_hz
        return 0 if r is None else round(self.t_end * r) + 1

    @property
    def n_pre(self) -> int:
        """The computer's samples before the step (:data:`PRE_ROLL_S` at the budget's rate when realistic)."""
        r = self.budget.rate_hz
        return round(PRE_ROLL_S * r) if (r is not None and self.start == "realistic") else 0

    @property
    def onboard(self) -> Onboard:
        """The onboard computer: the nominal block with the budget's rate and noise."""
        return Onboard(self.orientation, self.params, self.budget.rate_hz, self.budget.noise)

    def size_text(self) -> str:
        """The size of a run in words, for the messages."""
        n = self.n_samples
        return f"{n} samples a run at rate_hz={self.budget.rate_hz:g}, t_end={self.t_end:g}" if n else "continuous"

    def draw(self, i: int) -> DrawnBlock:
        """Run i's draws and its true block (misaligned, its gyros perturbed)."""
        b = self.budget
        n = self.n_samples + self.n_pre if self.n_samples else 0
        delta, factors, nb, nq = draws(self.seed, i, b.misalignment_arcmin * ARCMIN, b.param_spread, n)
        o_true = misalign(self.orientation, delta)
        p_true = self.params if b.param_spread == 0.0 else perturb_params(self.params, factors)
        return DrawnBlock(delta, factors, nb, nq, o_true, p_true)

    def simulate(self, block: DrawnBlock) -> Any:
        """The true block's response: a sampled computer's samples of the gyros alone
        (:class:`gyroblock.simulation.GyroResponse`), or the gyros with the nominal block's continuous
        algorithm (2) (:class:`gyroblock.Simulation`)."""
        kw: dict[str, Any] = {"rtol": self.rtol, "atol": self.atol, "onboard_params": self.params}
        prof = step_profile(self.amplitude)
        if self.sampled:  # the estimators run on samples of beta and Q: the gyros alone
            return simulate_gyros(block.orientation, block.params, prof, self.t_end, n_points=self.n_samples, **kw)
        return simulate(block.orientation, block.params, prof, self.t_end, onboard_orientation=self.orientation, **kw)

    def record(self, block: DrawnBlock, response: Any) -> SampledRecord:
        """What the sampled computer reads of ``response`` (:data:`STARTS`), and the truth at its samples."""
        pre = np.zeros((self.n_pre, 3))  # the gyros at rest before the step: zero signals
        d0 = np.asarray(response.dbeta[0], float) if self.start == "oracle" else None
        return SampledRecord(np.asarray(response.t, float), np.vstack([pre, np.asarray(response.beta, float)]),
                             np.vstack([pre, np.asarray(response.Q, float)]), np.asarray(response.omega, float),
                             np.asarray(response.x_classic, float), self.n_pre, d0)


class Trial(Protocol):
    """One call's work (picklable): its experiment and what it makes of run i."""

    experiment: StepExperiment

    def run(self, i: int) -> dict[str, Any]: ...


def trial_chunk(args: tuple[Trial, Sequence[int]]) -> list[dict[str, Any]]:
    """The runs ``indices`` of a trial (``args = (trial, indices)``; top-level, so executors can pickle it)."""
    trial, indices = args
    return [trial.run(int(i)) for i in indices]


def guarded_run(what: str, compute: Callable[[], R], failed: Callable[[str], R]) -> R:
    """``compute()``; a run that cannot be computed gives ``failed(status)``
    (:func:`gyroblock.robustness.memory.is_run_failure`), a failed allocation an
    :class:`~gyroblock.errors.OutOfMemoryError` saying ``what`` ran out and what to lower."""
    with allocation_guard(what, LOWER):
        try:
            return compute()
        except Exception as exc:  # is_run_failure decides; the rest propagates
            if not is_run_failure(exc):
                raise
            return failed(failure_status(exc))


def step_experiment(theta21_deg: Any, theta3_deg: Any, budget: ErrorBudget, *, seed: int, output_axes: bool = True,
                    orientation: BlockOrientation | None = None, gyro1_deg: Any = (0.0, 0.0, 0.0), params: Any = None,
                    amplitude: Any = STEP_RAD_S,
                    t_end: Any = 0.1, start: str = "realistic", rtol: float = 1e-10, atol: float = 1e-12
                    ) -> StepExperiment:
    """The checked experiment of a trials call (the arguments' meanings: :func:`gyroblock.monte_carlo`).

    ``theta21_deg`` may be a :class:`gyroblock.Block` of three gyros with every angle given: its
    orientation and (unless ``params`` is given) its gyros' parameters are the nominal block.

    ``budget`` the call's budget (built once, by the call); ``output_axes``: the call needs M invertible.

    Raises
    ------
    InvalidParameterError
        A bad start, span or amplitude, fewer than 10 samples.
    SingularOrientationError
        The nominal block's N_in (or, with ``output_axes``, M) is singular.
    """
    b = budget
    if start == "after_step":
        raise InvalidParameterError("start='after_step' is now named 'oracle' (it hands the computer the true gyros' "
                                    "state just after the step); expected one of " + ", ".join(map(repr, STARTS)))
    choice(start, "start", STARTS)
    T = positive_scalar(t_end, "t_end")
    if b.rate_hz is not None:
        if b.rate_hz * T < 10:
            raise InvalidParameterError(f"budget.rate_hz * t_end must be >= 10 samples, got rate_hz={b.rate_hz!r}, "
                                        f"t_end={T!r}")
        T = round(T * b.rate_hz) / b.rate_hz  # whole samples: one sample period
    amp = vector3(amplitude, "amplitude")
    if isinstance(theta21_deg, Block):
        refuse_angles_beside("theta21_deg/theta3_deg/orientation", theta3_deg=theta3_deg, orientation=orientation,
                             gyro1_deg=gyro1_deg)
        blk = require_gyros(theta21_deg, 3, "the Monte Carlo's block", allow_free=False)
        o, params = blk.orientation, blk.params if params is None else params
    else:
        o = resolve_orientation(theta21_deg, theta3_deg, orientation, gyro1_deg)
    if output_axes:
        check_output_axes(o)  # (2) is solved for x' with M
    check_input_axes(o)  # no estimator resolves the body rate without it
    return StepExperiment(o, as_gyro_triple(params), b, amp, T, start, float(rtol), float(atol), seed)


def run_trials(trial: Trial, runs: int, options: RunOptions, *, call: str, desc: str,
               memory: Callable[[int, bool], tuple[float, float]], what: str, lower: str = LOWER
               ) -> tuple[list[dict[str, Any]], float]:
    """The results of runs ``0 .. runs - 1`` of ``trial``, in run order, and the wall time, s.

    Parameters
    ----------
    memory : callable
        ``(workers, own_processes) -> (total, per worker)`` bytes of the call
        (:mod:`gyroblock.robustness.memory`), checked before any work
        (:func:`gyroblock.validation.memory_budget`).
    what : str
        The request in words, for the refusal ("runs=100, rate_hz=2000.0, ...").
    """
    workers = options.workers(runs)
    total, per_worker = memory(workers, options.own_processes)
    n = trial.experiment.n_samples
    memory_budget(total, f"{call}({what}: {n} samples a run, {workers} worker{'s' if workers > 1 else ''})",
                  per_process=per_worker, lower=lower)
    chunks = options.chunks(runs)  # after the check: a refused request builds nothing
    tic = time.perf_counter()
    res = options.run(trial_chunk, [(trial, c) for c in chunks], desc=desc, sizes=[len(c) for c in chunks])
    res.sort(key=lambda r: r["run"])
    return res, time.perf_counter() - tic


