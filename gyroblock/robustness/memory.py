"""Memory estimates of the Monte Carlo calls, derived from what a run allocates.

:func:`gyroblock.monte_carlo`, :func:`gyroblock.compare_estimators` and
:func:`gyroblock.noise_amplification` refuse a request whose estimate exceeds the memory limit
(:func:`gyroblock.validation.memory_budget`) before any work starts. The estimates below are
counts of what a run allocates, checked against the measured peak (the rise of the resident
set size of a fresh process during the call, after a warm-up call and ``malloc_trim``;
``tracemalloc`` for the numpy buffers; CasADi 3.8, numpy 2, Linux; ``tests/test_memory.py``
checks the factor 2 for a moderate case).

Where the memory of a sampled run of n samples goes
---------------------------------------------------
A sampled run simulates the gyros on a grid of n points (:func:`gyroblock.simulation.simulate_gyros`)
and runs the onboard estimators on the n samples. Two phases, which do not overlap in time:

1. **CasADi builds the simulation's functions of n points** (once per new n in a process: they
   are cached by size in :mod:`gyroblock.simulation.integrators`): the CVODES integrator with n
   outputs (0.14 kB a point at its peak, 0.10 kB kept) and the map of the signals function over
   n points (2.9 kB a point while CasADi builds it, 0.78 kB kept), with the gyros' trajectory
   (6 states x 8 B) alive: :data:`BUILD_BYTES_PER_POINT` = 3.1 kB a point.
2. **The run's numpy arrays**, next to what phase 1 keeps (:data:`KEPT_BYTES_PER_POINT` =
   0.9 kB a point). Counted in doubles a sample for a Monte Carlo run (:data:`MC_WORK_DOUBLES`,
   at the peak, inside the discrete onboard algorithm):

   ===============================================================  =======
   the gyros' response: t, w, beta, beta', Q, x*, N_in w              1 + 6 x 3 = 19
   the run's noise draws of beta and Q                                 6
   the measured beta and Q                                             6
   beta', beta'' by differences                                        6
   the signals S = [beta, beta', beta'', Q] and the step pairs         12 + 24
   the chained steps' outputs (x, residual), chunks then joined        4 + 4
   total                                                               81 (tracemalloc: 81.4)
   ===============================================================  =======

   For :func:`gyroblock.compare_estimators` the shared part (response, draws, measured samples:
   31) plus each estimator's own arrays and the errors of its clean and noisy estimates, the
   largest over the families used (:data:`COMPARISON_WORK_DOUBLES`, tracemalloc peak).

The run's peak is the larger phase (:func:`run_bytes`): ``max(3.1 kB, 0.9 kB + 8 B x 81) =
3.1 kB`` a sample for a Monte Carlo run, measured 3.0-3.2 kB a sample (serial, and per worker of a process pool) for 1e4
to 1e5 samples; 13 kB a sample was measured before the discrete algorithm and the Kalman filter
ran their ``mapaccum`` chains in chunks (:func:`gyroblock.casadi_io.evaluate_in_chunks`: about
10 kB of CasADi graph a chained step), which now cost a fixed :data:`ONBOARD_CHAIN_BYTES` /
:data:`KALMAN_CHAIN_BYTES` a process, built in phase 2. A continuous run has its :data:`CONTINUOUS_POINTS` output
points (the same per-point costs of the block's integrator: 12 MB measured).

What a call holds at once
-------------------------
Every worker (1 for a serial call) holds one run at a time: ``workers x (run peak + chains)``;
a process pool adds its workers' interpreters (:data:`PROCESS_BYTES` each: measured 100 MB a
forked worker). The caller holds the results: a Monte Carlo row is a dict of about 70 entries
(key strings built per row, float objects, the dict's table: 8.7 kB measured) and its part of the
DataFrame (:data:`ROW_BYTES` = 10 kB at the peak); :func:`gyroblock.compare_estimators` keeps per
run and estimator the worst-axis relative error of every sample of the steady window
(``STEADY_FRACTION x n`` doubles) until the end. These are counts; the machine's allocator, the
Python version and CasADi's version move them by tens of per cent, inside the factor 2 the
estimates are meant to hold.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from contextlib import contextmanager

from ..errors import GyroblockError, OutOfMemoryError, allocation_cause
from ..estimation import Classic, ClassicStatic, Compensated, CompensatedFilter, Kalman, RegulatedKalman
from ..simulation.arguments import DEFAULT_N_POINTS

__all__ = [
    "BUILD_BYTES_PER_POINT",
    "COMPARISON_WORK_DOUBLES",
    "CONTINUOUS_POINTS",
    "KALMAN_CHAIN_BYTES",
    "KALMAN_CHAIN_FAMILIES",
    "KEPT_BYTES_PER_POINT",
    "MC_WORK_DOUBLES",
    "NOISE_AMPLIFICATION_WORK_DOUBLES",
    "ONBOARD_CHAIN_BYTES",
    "ONBOARD_CHAIN_FAMILIES",
    "PROCESS_BYTES",
    "ROW_BYTES",
    "RUN_ERRORS",
    "allocation_guard",
    "comparison_bytes",
    "failure_status",
    "is_run_failure",
    "monte_carlo_bytes",
    "noise_amplification_bytes",
    "run_bytes",
]

#: bytes a point while CasADi builds the simulation's integrator and signals map of n points (phase 1)
BUILD_BYTES_PER_POINT = 3.1e3
#: bytes a point that those functions keep (cached by size) while the run's arrays live (phase 2)
KEPT_BYTES_PER_POINT = 0.9e3
#: numpy doubles a sample alive at once in a sampled Monte Carlo run (the module's table)
MC_WORK_DOUBLES = 81
#: numpy doubles a sample of a compare_estimators run, by estimator family (tracemalloc peak)
COMPARISON_WORK_DOUBLES = {Classic: 60, ClassicStatic: 60, Compensated: 80, CompensatedFilter: 86, Kalman: 66,
                           RegulatedKalman: 66}  # the regulated filter's: not measured, as the Kalman filter's
#: the families that run the chunked chains of the discrete onboard algorithm, and of the Kalman filter
ONBOARD_CHAIN_FAMILIES = frozenset({Compensated, CompensatedFilter})
KALMAN_CHAIN_FAMILIES = frozenset({Kalman, RegulatedKalman})
#: numpy doubles a sample of noise_amplification: draws 6, measured 6, differences 6 + 6,
#: S and the pairs 36, outputs 8, errors 6 (no simulation)
NOISE_AMPLIFICATION_WORK_DOUBLES = 74
#: the chunked chains of the discrete onboard algorithm (every length of one scheme), bytes a process
ONBOARD_CHAIN_BYTES = 15e6
#: the chunked chains of the Kalman filter (47 MB while CasADi builds them), bytes a process
KALMAN_CHAIN_BYTES = 50e6
#: output points of a continuous run (:data:`gyroblock.simulation.DEFAULT_N_POINTS`)
CONTINUOUS_POINTS = DEFAULT_N_POINTS
#: a worker process of a pool made for the call: its interpreter and gyroblock's compiled code
PROCESS_BYTES = 100e6
#: a Monte Carlo row held by the caller, with its part of the DataFrame
ROW_BYTES = 10e3


def run_bytes(n_points: int, work_doubles: float, chains: float = 0.0) -> float:
    """The peak of one run on ``n_points`` points, bytes: the larger of its two phases.

    ``max(BUILD_BYTES_PER_POINT n, (KEPT_BYTES_PER_POINT + 8 B x work_doubles) n + chains)``:
    the estimators' chains (``chains`` bytes) are built in phase 2, next to the run's arrays.
    """
    return max(BUILD_BYTES_PER_POINT * n_points, (KEPT_BYTES_PER_POINT + 8.0 * work_doubles) * n_points + chains)


def _pool(workers: int, own_processes: bool) -> float:
    return workers * PROCESS_BYTES if own_processes else 0.0


def monte_carlo_bytes(n_runs: int, n_samples: int, workers: int = 1, own_processes: bool = False
                      ) -> tuple[float, float]:
    """The estimate of :func:`gyroblock.monte_carlo`: ``(total, per worker)`` bytes.

    Parameters
    ----------
    n_runs : int
        Runs (rows).
    n_samples : int
        Samples a run (0: continuous, :data:`CONTINUOUS_POINTS` output points).
    workers : int
        Runs in progress at once (1 serially; the pool's workers, at most the chunks).
    own_processes : bool
        A process pool made for the call (its interpreters count).
    """
    per_worker = run_bytes(n_samples or CONTINUOUS_POINTS, MC_WORK_DOUBLES, ONBOARD_CHAIN_BYTES if n_samples else 0.0)
    return workers * per_worker + _pool(workers, own_processes) + n_runs * ROW_BYTES, per_worker


def comparison_bytes(n_runs: int, n_samples: int, families: Iterable[type], n_estimators: int, steady_fraction: float,
                     workers: int = 1, own_processes: bool = False) -> tuple[float, float]:
    """The estimate of :func:`gyroblock.compare_estimators`: ``(total, per worker)`` bytes.

    ``families``: the estimator families (classes) used (:data:`COMPARISON_WORK_DOUBLES`; another
    family counts as the largest);
    ``n_estimators``: estimators and tunings (each keeps its steady-window errors per run).
    """
    fam = set(families)
    work = max((COMPARISON_WORK_DOUBLES.get(f, max(COMPARISON_WORK_DOUBLES.values())) for f in fam), default=60)
    n = n_samples or CONTINUOUS_POINTS
    chains = (ONBOARD_CHAIN_BYTES if fam & ONBOARD_CHAIN_FAMILIES else 0.0) + \
        (KALMAN_CHAIN_BYTES if fam & KALMAN_CHAIN_FAMILIES else 0.0)
    per_worker = run_bytes(n, work, chains if n_samples else 0.0)
    kept_per_run = n_estimators * (8.0 * steady_fraction * n + 500.0)  # its errors, and a small dict
    # the caller concatenates one estimator's errors over the runs (and np.percentile sorts a copy)
    results = n_runs * kept_per_run + 2.0 * n_runs * 8.0 * steady_fraction * n
    return workers * per_worker + _pool(workers, own_processes) + results, per_worker


def noise_amplification_bytes(n_samples: int) -> float:
    """The estimate of :func:`gyroblock.noise_amplification`, bytes: its numpy arrays and the chains (no simulation)."""
    return n_samples * 8.0 * NOISE_AMPLIFICATION_WORK_DOUBLES + ONBOARD_CHAIN_BYTES


@contextmanager
def allocation_guard(what: str, lower: str) -> Iterator[None]:
    """Turn a failed allocation inside the block into an :class:`~gyroblock.errors.OutOfMemoryError`.

    numpy's ``MemoryError`` and CasADi's ``std::bad_alloc`` (a ``RuntimeError`` whose message
    contains "bad_alloc") become one named error saying which call ran out and what to lower;
    gyroblock's own refusals (a :class:`~gyroblock.errors.ResourceLimitError` up front) pass
    unchanged; an :class:`~gyroblock.errors.OutOfMemoryError` of a lower layer (a simulation) is
    said again for this call, with its original cause.

    Parameters
    ----------
    what : str
        The call and its arguments ("monte_carlo run 3 (rate_hz=1e7, t_end=0.1: 1000001 samples)").
    lower : str
        What to lower ("rate_hz or t_end (samples a run), or n_workers").
    """
    try:
        yield
    except OutOfMemoryError as exc:  # from a lower layer (a simulation): said again for this call, same cause
        cause = allocation_cause(exc)
        how = ("CasADi could not allocate (std::bad_alloc)" if "bad_alloc" in str(cause)
               else "numpy could not allocate an array")
        raise OutOfMemoryError(_message(what, how, lower)) from cause
    except MemoryError as exc:
        if isinstance(exc, GyroblockError):
            raise
        raise OutOfMemoryError(_message(what, "numpy could not allocate an array", lower)) from exc
    except RuntimeError as exc:
        if "bad_alloc" not in str(exc):
            raise
        raise OutOfMemoryError(_message(what, "CasADi could not allocate (std::bad_alloc)", lower)) from exc


def _message(what: str, how: str, lower: str) -> str:
    return (f"{what} ran out of memory: {how}. Lower {lower}, or make more memory available (other processes, "
            "ulimit -v / RLIMIT_AS)")


def failure_status(exc: BaseException) -> str:
    """The status of a run that could not be computed: ``failed: <error type>: <message>`` (one line)."""
    text = " ".join(str(exc).split())
    if len(text) > 300:
        text = text[:297] + "..."
    return f"failed: {type(exc).__name__}: {text}" if text else f"failed: {type(exc).__name__}"


#: errors of a run's computation that make it a failed row, not a failed call (programming errors
#: such as TypeError and the memory errors propagate)
RUN_ERRORS: tuple[type[BaseException], ...] = (ArithmeticError, ValueError, RuntimeError)


def is_run_failure(exc: BaseException) -> bool:
    """True when ``exc`` is a failure of one run's numbers (:data:`RUN_ERRORS`), not a memory error.

    numpy's ``LinAlgError`` is a ``ValueError``; CVODES and the other CasADi plugins raise
    ``RuntimeError``; a memory error (``MemoryError``, CasADi's ``std::bad_alloc``) is left to
    :func:`allocation_guard`.
    """
    if isinstance(exc, MemoryError) or (isinstance(exc, RuntimeError) and "bad_alloc" in str(exc)):
        return False
    return isinstance(exc, RUN_ERRORS)
