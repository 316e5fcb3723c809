"""Running independent chunks of work: serially, on a process pool, or on any executor; progress.

One convention for every parallel entry point (:func:`gyroblock.sweep`, :func:`gyroblock.monte_carlo`,
:func:`gyroblock.pareto_front`...):

``executor=None`` (or ``"serial"``)
    In this process, chunk after chunk (no start-up cost).
``executor="process"``
    A :class:`~concurrent.futures.ProcessPoolExecutor` of ``n_workers`` processes (default
    ``os.cpu_count()``), made for the call and shut down after it. Its workers never outlive the
    call: an interrupt or an error terminates them (then kills those that do not stop within
    :data:`STOP_GRACE_S`) and waits for them, and on Linux each worker gets SIGTERM when its
    parent dies, however it dies (``prctl(PR_SET_PDEATHSIG)``). A worker disregards SIGINT (the
    parent stops the pool) and stops at SIGTERM, shutting down what its chunk started
    (:func:`gyroblock.interrupts.worker_signals`), and exits (status 143) instead of waiting
    for another chunk.
any :class:`concurrent.futures.Executor`
    Used as given (a pool of one's own, a Dask ``Client.get_executor()``...).

The caller cuts the work into chunks whose results do not depend on which worker runs them, so
the results are identical whatever the executor; they are returned in chunk order.
:class:`RunOptions` carries these settings (and the seed) as one value, and cuts a number of
independent items into chunks (:meth:`RunOptions.chunks`): one item a chunk serially (progress
and interrupts per item), ``chunk_size`` or about four chunks a worker otherwise.

Progress (:func:`progress_bar`): ``progress=None`` shows a tqdm bar only when stderr is a
terminal; ``True`` always reports, as a bar on a terminal and otherwise as one line per update
(at most one a second), so that logs stay readable; ``False`` is silent.
"""

from __future__ import annotations

import ctypes
import math
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import nullcontext
from dataclasses import dataclass
from typing import Any, TypeVar

from .errors import EXIT_TERMINATED, InvalidParameterError
from .interrupts import checkpoint, deferred_interrupt, signals_received, worker_signals
from .validation import flag, integer

__all__ = ["EXECUTOR_KINDS", "STOP_GRACE_S", "Progress", "RunOptions", "check_executor", "progress_bar", "run_chunks",
           "worker_count"]

#: the executor names accepted besides an Executor instance (None is "serial")
EXECUTOR_KINDS = ("serial", "process")

T = TypeVar("T")
R = TypeVar("R")


def check_executor(executor: Any, n_workers: Any = None) -> tuple[Any, int | None]:
    """Validate an ``executor`` / ``n_workers`` pair before any work is done.

    Returns
    -------
    executor : None, "process" or Executor
        ``"serial"`` is returned as None.
    n_workers : int or None

    Raises
    ------
    InvalidParameterError
        An unknown executor name or object, or ``n_workers`` not an integer >= 1.
    """
    nw = None if n_workers is None else integer(n_workers, "n_workers", minimum=1, maximum=4096)
    if executor is None or (isinstance(executor, str) and executor == "serial"):
        return None, nw
    if (isinstance(executor, str) and executor == "process") or isinstance(executor, Executor):
        return executor, nw
    text = repr(executor)
    raise InvalidParameterError(
        "executor must be None (serial), 'serial', 'process' or a concurrent.futures.Executor, got "
        f"{text if len(text) <= 80 else text[:77] + '...'}"
    )


def worker_count(executor: Any, n_workers: int | None) -> int:
    """How many workers to plan chunks for (only the chunking depends on it, never the results)."""
    if n_workers is not None:
        return n_workers
    return os.cpu_count() or 1


class Progress:
    """A progress report: a tqdm bar on a terminal, lines on a pipe, or nothing.

    Use :func:`progress_bar` to make one; ``update(n)`` after each finished unit of work,
    ``close()`` (or a ``with`` block) at the end.
    """

    def __init__(self, total: int, desc: str, mode: str) -> None:
        self.total = int(total)
        self.desc = desc
        self.mode = mode
        self.done = 0
        self._bar = None
        self._last = 0.0
        self._t0 = time.perf_counter()
        if mode == "bar":
            from tqdm.auto import tqdm  # lazy: tqdm.auto probes for Jupyter on import

            self._bar = tqdm(total=self.total, desc=desc)

    def update(self, n: int = 1) -> None:
        self.done += int(n)
        if self._bar is not None:
            self._bar.update(n)
        elif self.mode == "lines":
            now = time.perf_counter()
            if now - self._last >= 1.0 or self.done >= self.total:
                self._last = now
                print(f"{self.desc}: {self.done}/{self.total} ({now - self._t0:.1f} s)", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def _stderr_is_terminal() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def progress_bar(total: int, desc: str, enabled: bool | None = None) -> Progress:
    """A :class:`Progress` for ``total`` units (see the module docstring for ``enabled``).

    Every progress report of the package is made here, so that none writes a tqdm bar (one
    endless line of carriage returns) to a pipe or a log file.

    Raises
    ------
    InvalidParameterError
        ``enabled`` not None, True or False.
    """
    if enabled is not None:
        enabled = flag(enabled, "progress")
    tty = _stderr_is_terminal()
    if enabled is None:
        mode = "bar" if tty else "off"
    elif enabled:
        mode = "bar" if tty else "lines"
    else:
        mode = "off"
    return Progress(total, desc, mode)


#: seconds a terminated worker gets to stop (its chunk's solver call to end, a notebook's kernel
#: to be shut down) before it is killed
STOP_GRACE_S = 10.0

#: prctl(2) option: the signal a process gets when its parent dies (Linux)
PR_SET_PDEATHSIG = 1


def _init_worker(parent_pid: int) -> None:
    """Initializer of the workers of a pool made for the call: signals, and death with the parent."""
    worker_signals(exit_after_s=STOP_GRACE_S)
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no libc prctl
            pass
    if os.getppid() != parent_pid:  # the parent died before prctl: nobody will stop this worker
        os._exit(EXIT_TERMINATED)


def _in_worker(func: Callable[[T], Sequence[R]], chunk: T) -> Sequence[R]:
    """``func(chunk)`` in a worker of a pool made for the call; the worker exits after a SIGTERM.

    :class:`~gyroblock.errors.Terminated` has unwound the chunk (its ``finally`` blocks have
    run); the worker then exits instead of waiting for another chunk from a parent that may be
    gone. So it does when the exception was lost or replaced by another (raised inside CasADi
    code outside a deferral, which swallowed it): the count of SIGTERMs says the chunk got one.
    """
    received = signals_received(signal.SIGTERM)
    try:
        out = func(chunk)
    except BaseException:
        if signals_received(signal.SIGTERM) > received:
            _exit_worker()
        raise
    if signals_received(signal.SIGTERM) > received:
        _exit_worker()
    return out


def _exit_worker() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError, AttributeError):
            pass
    os._exit(EXIT_TERMINATED)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Shut a pool made for the call down at once: pending chunks cancelled, running ones stopped.

    An interrupt (or an error) ends the call; chunks still running in the workers would otherwise
    keep the interpreter's exit waiting for them (concurrent.futures joins its workers at exit),
    or, if this process exits anyway, be orphaned. Every worker gets SIGTERM; one still alive
    after :data:`STOP_GRACE_S` is killed; all are waited for. Signals that arrive meanwhile are
    held back until the workers are gone.
    """
    with deferred_interrupt():
        procs = list((getattr(pool, "_processes", None) or {}).values())  # the stdlib's own record of its workers
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            try:
                proc.terminate()
            except (OSError, AttributeError, ValueError):  # already gone
                pass
        deadline = time.monotonic() + STOP_GRACE_S
        for proc in procs:
            try:
                proc.join(timeout=max(0.0, deadline - time.monotonic()))
                if proc.exitcode is None:
                    proc.kill()
                    proc.join(timeout=STOP_GRACE_S)
            except (OSError, AttributeError, ValueError, AssertionError):
                pass


#: seconds between the checks for a deferred interrupt while a pool's result is awaited
POLL_S = 0.05


def _result(future: Future) -> Any:
    """``future.result()``, reaching a :func:`~gyroblock.interrupts.checkpoint` every :data:`POLL_S`."""
    while True:
        try:
            return future.result(timeout=POLL_S)
        except TimeoutError:  # concurrent.futures' and Dask's timeouts (both the builtin, Python >= 3.11)
            checkpoint()


def run_chunks(
    func: Callable[[T], Sequence[R]],
    chunks: Sequence[T],
    *,
    executor: Any = None,
    n_workers: int | None = None,
    progress: bool | None = None,
    desc: str = "",
    sizes: Sequence[int] | None = None,
    defer_interrupts: bool = True,
) -> list[R]:
    """``func(chunk)`` for every chunk, results concatenated in chunk order.

    Parameters
    ----------
    func : callable
        A top-level (picklable) function returning a sequence of results for one chunk.
    chunks : sequence
        The chunks, each picklable.
    executor, n_workers :
        See the module docstring (validated by :func:`check_executor`).
    progress : bool, optional
        See :func:`progress_bar`.
    desc : str
        Label of the progress report.
    sizes : sequence of int, optional
        Units of work per chunk for the progress report (default 1 per chunk).
    defer_interrupts : bool
        Run the call under :func:`~gyroblock.interrupts.deferred_interrupt` (see Notes). False for
        chunks that reach no checkpoint for long (a notebook executed by papermill in this
        process): a Ctrl-C then raises where it arrives.

    Returns
    -------
    list
        The concatenated results.

    Notes
    -----
    An interrupt (``KeyboardInterrupt``, or :class:`~gyroblock.errors.Terminated` for SIGTERM, in
    this process or raised by a worker's chunk) cancels the chunks not yet started, stops the
    workers of a pool made for the call (chunks running there are abandoned: each worker gets
    SIGTERM, is killed after :data:`STOP_GRACE_S` if still alive, and is waited for) and
    propagates; nothing is returned. Inside a chunk, every solver call
    defers a SIGINT to its end (:func:`gyroblock.interrupts.deferred_interrupt`), so no chunk
    result ever depends on an interrupt. Unless ``defer_interrupts`` is False, the call runs under
    one deferral (a caller's, such as a CLI command's, or its own): the interrupt is delivered at
    the end of the next solver call or chunk at the latest, and within :data:`POLL_S` while the
    results of a pool are awaited.
    """
    ex, nw = check_executor(executor, n_workers)
    units = [1] * len(chunks) if sizes is None else [int(s) for s in sizes]
    out: list[R] = []
    # the whole call under one deferral: a Ctrl-C (or a notebook's interrupt) is raised at a
    # checkpoint of this package, never inside CasADi's conversions, where it gets lost
    with deferred_interrupt() if defer_interrupts else nullcontext(), progress_bar(sum(units), desc, progress) as bar:
        if ex is None:
            for c, u in zip(chunks, units):
                out.extend(func(c))
                checkpoint()
                bar.update(u)
            return out
        own = ex == "process"
        pool: Executor = (ProcessPoolExecutor(max_workers=worker_count(ex, nw), initializer=_init_worker,
                                              initargs=(os.getpid(),)) if own else ex)
        futures: list[Future] = []
        try:
            futures = [pool.submit(_in_worker, func, c) if own else pool.submit(func, c) for c in chunks]
            for f, u in zip(futures, units):
                out.extend(_result(f))
                bar.update(u)
        except BaseException:
            for f in futures:
                f.cancel()
            if own:
                _stop_pool(pool)
                own = False
            raise
        finally:
            if own:
                pool.shutdown()
    return out


@dataclass(frozen=True)
class RunOptions:
    """How a call of independent runs is executed, and its seed (one value for every such call).

    Attributes
    ----------
    executor : None, "serial", "process" or concurrent.futures.Executor
        Where the chunks run (module docstring; "serial" is stored as None).
    n_workers : int, optional
        Pool size for "process" (default ``os.cpu_count()``); with another executor, how many
        workers the chunking plans for.
    chunk_size : int, optional
        Items per submitted chunk with an executor (default about four chunks a worker); serially
        every item is its own chunk.
    progress : bool or None
        The progress report (:func:`progress_bar`): False silent (the default), True always, None
        a bar on a terminal only.
    seed : int
        The seed of the call's random draws (>= 0); item i draws from its own stream of it, so the
        results do not depend on the other settings.

    Raises
    ------
    InvalidParameterError
        An unknown executor, or a setting of the wrong type or range.
    """

    executor: Any = None
    n_workers: int | None = None
    chunk_size: int | None = None
    progress: bool | None = False
    seed: int = 0

    def __post_init__(self) -> None:
        ex, nw = check_executor(self.executor, self.n_workers)
        object.__setattr__(self, "executor", ex)
        object.__setattr__(self, "n_workers", nw)
        if self.chunk_size is not None:
            object.__setattr__(self, "chunk_size", integer(self.chunk_size, "chunk_size", minimum=1))
        if self.progress is not None:
            object.__setattr__(self, "progress", flag(self.progress, "progress"))
        object.__setattr__(self, "seed", integer(self.seed, "seed", minimum=0))

    @classmethod
    def resolve(cls, options: RunOptions | None = None, **shorthand: Any) -> RunOptions:
        """``options``, or the options made of the keywords given instead (``seed=``, ``executor=``...).

        A keyword left at None is not given. Both at once are refused: a setting has one source.
        """
        given = {k: v for k, v in shorthand.items() if v is not None}
        if options is None:
            return cls(**given)
        if not isinstance(options, RunOptions):
            raise InvalidParameterError(f"options must be a gyroblock.RunOptions, got {options!r}")
        if given:
            raise InvalidParameterError(
                f"give {', '.join(sorted(given))} in options=RunOptions(...) or as keywords, not both (got options="
                f"{options!r} and {', '.join(f'{k}={v!r}' for k, v in sorted(given.items()))})"
            )
        return options

    @property
    def serial(self) -> bool:
        """True when the chunks run in this process."""
        return self.executor is None

    @property
    def own_processes(self) -> bool:
        """True for a process pool made for the call (its workers' interpreters count in memory)."""
        return isinstance(self.executor, str)

    def chunk_length(self, n_items: int) -> int:
        """Items a chunk for ``n_items`` items (class docstring)."""
        if self.serial:
            return 1
        if self.chunk_size is not None:
            return self.chunk_size
        return max(1, math.ceil(n_items / (4 * worker_count(self.executor, self.n_workers))))

    def chunks(self, n_items: int) -> list[range]:
        """``range(n_items)`` cut into chunks (class docstring)."""
        size = self.chunk_length(n_items)
        return [range(k, min(k + size, n_items)) for k in range(0, n_items, size)]

    def workers(self, n_items: int) -> int:
        """How many chunks of ``n_items`` items run at once: 1 serially, else the workers planned for (at
        most the chunks). Counted, not built: a request's memory is checked before its chunks exist."""
        if self.serial:
            return 1
        return min(worker_count(self.executor, self.n_workers), math.ceil(n_items / self.chunk_length(n_items)))

    def run(self, func: Callable[[T], Sequence[R]], chunks: Sequence[T], desc: str = "",
            sizes: Sequence[int] | None = None, defer_interrupts: bool = True) -> list[R]:
        """:func:`run_chunks` with these options."""
        return run_chunks(func, chunks, executor=self.executor, n_workers=self.n_workers, progress=self.progress,
                          desc=desc, sizes=sizes, defer_interrupts=defer_interrupts)
