"""Ctrl-C (SIGINT) and SIGTERM around CasADi: interrupts that stop a run without corrupting it.

Why
---
A ``KeyboardInterrupt`` is raised in whatever Python code runs when the signal is handled.
Around CasADi that is often code that C calls back, and the C caller mishandles the error
(measured with CasADi 3.8, pinned):

* the solver plugins poll Python for signals while they run (IPOPT between iterations,
  CVODES in its right-hand side, the Newton rootfinder) and turn the interrupt into a warning
  and a failed evaluation: IPOPT printed ``WARNING("KeyboardInterruptException")`` and went on
  to another optimum, CVODES returned a failed trajectory, Newton raised a ``RuntimeError``;
* in the SWIG wrappers that convert between CasADi matrices and Python objects, numpy reading a
  ``DM`` through ``__array__`` raised ``SystemError: ... returned a result with an exception
  set``, a Function call raised ``AttributeError: __getitem__`` without the interrupt in its
  chain, and ``DM.full()`` returned ``None`` (about one signal in six, sent at random during a
  loop of Function calls and conversions).

So an interrupt could be lost, or turned into an unrelated error or a result that depends on it.

SIGTERM (``kill PID``, a batch system's time limit, a container stopping) has the same problem
once it is turned into an exception, and a worse one left to its default action: the process
dies on the spot, and what it started (the workers of a process pool, Jupyter kernels) is
orphaned, blocked for ever on a pipe that nobody writes to.

What
----
:func:`deferred_interrupt` runs a block with SIGINT and SIGTERM handlers that only record a
first signal; the signal is delivered at the next :func:`checkpoint`, at the end of a nested
:func:`deferred_interrupt` block, or when the outermost block ends, always from plain Python
code of this package, never from code that C called: SIGINT as ``KeyboardInterrupt`` (through
the handler that was installed before), SIGTERM as :class:`~gyroblock.errors.Terminated`
(through the handler installed before when there is one, else raised: a ``SystemExit`` with
status 143, so the run unwinds, its ``finally`` blocks stop its pools and remove its
temporaries, and the process exits as the default action would have, with 143). A second
signal in the same block raises at once (to stop a plugin that runs too long; the run is
abandoned, and the exception is chained to the interrupt when the block ends); a pending SIGTERM
wins over a pending SIGINT. Outside the main thread (signals are only handled there) a block
runs unchanged, and an ignored signal stays ignored.

Outside a deferral, :func:`raising_signals` (the CLI's whole call) makes SIGTERM raise
:class:`~gyroblock.errors.Terminated` where it arrives, as SIGINT raises ``KeyboardInterrupt``.
:func:`worker_signals` is the signal set-up of a pool worker (:mod:`gyroblock.execution`):
no deferral inherited from the parent, SIGINT disregarded (the parent decides), SIGTERM raising.
:func:`signals_received` counts the signals this process got through these handlers, so that
code which cannot see the exception yet (a kernel being shut down under a propagating
interrupt) can tell that the run is being abandoned.

Two uses:

* every solver-plugin call is a short block: :func:`gyroblock.solver_options.solve` for the
  NLPs, :class:`InterruptSafe` for integrators and rootfinders, so that no result of an
  interrupted call is ever used;
* a whole command is one block (the CLI's commands): no interrupt is ever raised inside CasADi,
  and the long loops reach a checkpoint often (each solver call's end, each chunk of
  :func:`gyroblock.execution.run_chunks`, before the renames of an atomic write).
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from .errors import EXIT_TERMINATED, Terminated

__all__ = [
    "HELD_SIGNALS", "InterruptSafe", "InterruptState", "checkpoint", "deferred_interrupt", "interrupt_safe",
    "raise_interrupt", "raise_terminated", "raising_signals", "signals_received", "worker_signals",
]

#: the signals :func:`deferred_interrupt` holds back
HELD_SIGNALS = (signal.SIGINT, signal.SIGTERM)

#: signal number -> how many were received through this module's handlers, in this process
_RECEIVED = {int(s): 0 for s in HELD_SIGNALS}


def signals_received(signum: int | None = None) -> int:
    """How many SIGINTs and SIGTERMs (or only ``signum`` s) this process has received through this module's handlers.

    A count that grew since a run started means that the run is being abandoned, even where the
    exception has not arrived (a ``finally`` block deeper in the stack runs first) or was lost
    (raised inside C code that swallowed it).
    """
    return sum(_RECEIVED.values()) if signum is None else _RECEIVED.get(int(signum), 0)


#: seconds after a first SIGTERM at which the process exits whatever happens (worker_signals)
_EXIT_AFTER: list[float] = []


def _count(signum: int) -> None:
    """Count a received signal; in a pool worker, a first SIGTERM also sets the deadline of its exit."""
    _RECEIVED[int(signum)] = _RECEIVED.get(int(signum), 0) + 1
    if signum == signal.SIGTERM and _EXIT_AFTER:
        timer = threading.Timer(_EXIT_AFTER.pop(), os._exit, (EXIT_TERMINATED,))
        timer.daemon = True
        timer.start()


def raise_terminated(signum: int, frame: Any) -> None:
    """A SIGTERM handler: raise :class:`~gyroblock.errors.Terminated` (counted by :func:`signals_received`)."""
    _count(signal.SIGTERM)
    raise Terminated


def raise_interrupt(signum: int, frame: Any) -> None:
    """A SIGINT handler: raise ``KeyboardInterrupt``, as Python's default one (counted by :func:`signals_received`)."""
    _count(signal.SIGINT)
    raise KeyboardInterrupt


@contextmanager
def raising_signals() -> Iterator[None]:
    """In the block, SIGTERM raises :class:`~gyroblock.errors.Terminated` and SIGINT ``KeyboardInterrupt``.

    Where they arrive (a :func:`deferred_interrupt` inside holds them back to its checkpoints
    and delivers them through these handlers). Only handlers still at Python's defaults
    (SIG_DFL for SIGTERM, ``signal.default_int_handler`` for SIGINT) are replaced, and only in
    the main thread; the previous ones are back after the block.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    wanted = {signal.SIGTERM: (signal.SIG_DFL, raise_terminated),
              signal.SIGINT: (signal.default_int_handler, raise_interrupt)}
    replaced = {}
    try:
        for signum, (default, handler) in wanted.items():
            if signal.getsignal(signum) is default:
                replaced[signum] = signal.signal(signum, handler)
        yield
    finally:
        for signum, previous in replaced.items():
            signal.signal(signum, previous)


def worker_signals(exit_after_s: float | None = None) -> None:
    """Signal handling of a pool worker process, called first in the worker.

    The deferral a forked worker inherits from its parent is dropped (its own solver calls
    defer again, from scratch); SIGINT does nothing (a Ctrl-C reaches the whole process group:
    the parent stops the pool); SIGTERM raises :class:`~gyroblock.errors.Terminated`, at the end
    of the worker's current solver call at the latest, so that what the chunk started (a
    notebook's kernel) is shut down on the way out. Both are Python handlers, which programs the
    worker starts do not inherit (an ignored SIGINT would be inherited: a Jupyter kernel started
    with it misbehaves when it is interrupted before its shutdown).

    Parameters
    ----------
    exit_after_s : float, optional
        After a SIGTERM the process exits (status 143) this many seconds later at the latest,
        whatever became of the exception: C code may swallow it, and the pool's own worker loop
        catches every exception of a chunk and then waits for the next one.
    """
    _ACTIVE.clear()
    for signum in _RECEIVED:  # this process's own counts from here on (not the parent's)
        _RECEIVED[signum] = 0
    _EXIT_AFTER[:] = [] if exit_after_s is None else [float(exit_after_s)]
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, _disregard)
        signal.signal(signal.SIGTERM, raise_terminated)


def _disregard(signum: int, frame: Any) -> None:
    """A signal handler that does nothing."""


class InterruptState:
    """The state of the outermost :func:`deferred_interrupt` block.

    Attributes
    ----------
    received : int
        Signals (SIGINT, SIGTERM) received by the block so far (including those already delivered).
    pending : int
        Signals recorded and not yet delivered.
    terminate : bool
        A SIGTERM is among the pending signals (it is delivered instead of a SIGINT).
    previous : dict
        Signal number -> the handler installed before the block (for the signals it holds back).
    """

    def __init__(self, previous: dict[int, Any]) -> None:
        self.previous = previous
        self.received = 0
        self.pending = 0
        self.terminate = False

    def handler(self, signum: int, frame: Any) -> None:
        _count(signum)
        self.received += 1
        self.pending += 1
        if signum == signal.SIGTERM:
            self.terminate = True
        if self.pending >= 2:  # a second signal: stop at once (the run is abandoned anyway); it
            # stays pending, so that the block's end delivers it again should C code have mangled it
            raise Terminated if self.terminate else KeyboardInterrupt

    def deliver(self, cause: BaseException | None = None) -> None:
        """Deliver the pending signal through the previous handler.

        SIGINT: usually ``KeyboardInterrupt``; SIG_DFL: the default action, with the previous
        handler back in place. SIGTERM: the previous handler when it is a function, else
        :class:`~gyroblock.errors.Terminated` (instead of the default action, which would kill
        the process before it stops what it started). A pending SIGTERM wins over a SIGINT.
        """
        if not self.pending:
            return
        signum = signal.SIGTERM if self.terminate else signal.SIGINT
        self.pending = 0
        self.terminate = False
        prev = self.previous.get(signum, signal.SIG_DFL)
        try:
            if prev is raise_terminated or prev is raise_interrupt:  # this module's: counted on receipt
                raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt
            if callable(prev):
                prev(signum, None)
            elif signum == signal.SIGTERM:
                raise Terminated
            else:  # SIG_DFL: the default action, with the previous handler back in place
                current = signal.signal(signum, prev)
                try:
                    signal.raise_signal(signum)
                finally:
                    signal.signal(signum, current)
        except (KeyboardInterrupt, Terminated) as stop:
            if cause is not None and not isinstance(cause, type(stop)):
                raise stop from cause
            raise
        # a custom handler that did not raise: the signal was delivered, nothing more to do


_ACTIVE: list[InterruptState] = []


@contextmanager
def deferred_interrupt() -> Iterator[InterruptState | None]:
    """Hold back SIGINT and SIGTERM in the block; deliver them at a checkpoint or when the block ends.

    Yields the :class:`InterruptState` of the outermost block (None where the block runs
    unchanged: another thread, both signals ignored). A nested block is part of the outermost
    one and ends with a :func:`checkpoint`. An exception of the block is chained to an interrupt
    delivered at its end.
    """
    if threading.current_thread() is not threading.main_thread():
        yield None
        return
    if _ACTIVE:
        yield _ACTIVE[0]
        checkpoint()
        return
    previous = {}
    for signum in HELD_SIGNALS:
        try:
            handler = signal.getsignal(signum)
        except (ValueError, OSError):  # pragma: no cover - no signal support
            continue
        # None: set outside Python; ignored or disregarded (a pool worker's SIGINT): stays so
        if handler is not None and handler is not signal.SIG_IGN and handler is not _disregard:
            previous[signum] = handler
    if not previous:
        yield None
        return
    state = InterruptState(previous)
    for signum in previous:
        signal.signal(signum, state.handler)
    _ACTIVE.append(state)

    def restore() -> None:
        _ACTIVE.pop()
        for signum, handler in previous.items():
            signal.signal(signum, handler)

    try:
        yield state
    except BaseException as exc:
        restore()
        state.deliver(exc)
        raise
    else:
        restore()
        state.deliver()


def checkpoint() -> None:
    """Deliver a signal recorded by the active :func:`deferred_interrupt` block, if any.

    Call it where stopping is clean: between the units of a long loop, before committing output.
    Without an active block it does nothing (a signal then acts where it is handled).
    """
    if _ACTIVE and threading.current_thread() is threading.main_thread():
        _ACTIVE[0].deliver()


class InterruptSafe:
    """A CasADi Function whose numerical calls run under :func:`deferred_interrupt`.

    Calling it calls the Function; every other attribute is the Function's (``.map``,
    ``.size1_in``, ``.stats``...). Use it for Functions that run a solver plugin (integrators,
    rootfinders, or Functions containing them).
    """

    __slots__ = ("function",)

    def __init__(self, function: Any) -> None:
        self.function = function

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        with deferred_interrupt():
            return self.function(*args, **kwargs)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.function, name)

    def __repr__(self) -> str:
        return f"InterruptSafe({self.function!r})"


def interrupt_safe(function: Any) -> InterruptSafe:
    """``function`` (a CasADi Function running a solver plugin) wrapped in :class:`InterruptSafe`."""
    return function if isinstance(function, InterruptSafe) else InterruptSafe(function)
