"""Ctrl-C (SIGINT) around CasADi: interrupts that stop a run without corrupting it.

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

What
----
:func:`deferred_interrupt` runs a block with a SIGINT handler that only records a first signal;
the signal is delivered (as ``KeyboardInterrupt``, through the handler that was installed
before) at the next :func:`checkpoint`, at the end of a nested :func:`deferred_interrupt`
block, or when the outermost block ends, always from plain Python code of this package, never
from code that C called. A second SIGINT in the same block raises at once (to stop a plugin
that runs too long; the run is abandoned, and the exception is chained to the interrupt when
the block ends). Outside the main thread (signals are only handled there) and when SIGINT is
ignored, a block runs unchanged.

Two uses:

* every solver-plugin call is a short block: :func:`gyroblock.solver_options.solve` for the
  NLPs, :class:`InterruptSafe` for integrators and rootfinders, so that no result of an
  interrupted call is ever used;
* a whole command is one block (the CLI's commands): no interrupt is ever raised inside CasADi,
  and the long loops reach a checkpoint often (each solver call's end, each chunk of
  :func:`gyroblock.execution.run_chunks`, before the renames of an atomic write).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["InterruptSafe", "InterruptState", "checkpoint", "deferred_interrupt", "interrupt_safe"]


class InterruptState:
    """The state of the outermost :func:`deferred_interrupt` block.

    Attributes
    ----------
    received : int
        SIGINTs received by the block so far (including those already delivered).
    pending : int
        SIGINTs recorded and not yet delivered.
    """

    def __init__(self, previous: Any) -> None:
        self.previous = previous
        self.received = 0
        self.pending = 0

    def handler(self, signum: int, frame: Any) -> None:
        self.received += 1
        self.pending += 1
        if self.pending >= 2:  # a second Ctrl-C: stop at once (the run is abandoned anyway)
            raise KeyboardInterrupt

    def deliver(self, cause: BaseException | None = None) -> None:
        """Deliver a pending SIGINT through the previous handler (usually: raise KeyboardInterrupt)."""
        if not self.pending:
            return
        self.pending = 0
        prev = self.previous
        try:
            if callable(prev):
                prev(signal.SIGINT, None)
            else:  # SIG_DFL: the default action, with the previous handler back in place
                current = signal.signal(signal.SIGINT, prev)
                try:
                    signal.raise_signal(signal.SIGINT)
                finally:
                    signal.signal(signal.SIGINT, current)
        except KeyboardInterrupt as ki:
            if cause is not None and not isinstance(cause, KeyboardInterrupt):
                raise ki from cause
            raise
        # a custom handler that did not raise: the signal was delivered, nothing more to do


_ACTIVE: list[InterruptState] = []


@contextmanager
def deferred_interrupt() -> Iterator[InterruptState | None]:
    """Hold back SIGINT in the block; deliver it at a checkpoint or when the block ends.

    Yields the :class:`InterruptState` of the outermost block (None where the block runs
    unchanged: another thread, SIGINT ignored). A nested block is part of the outermost one and
    ends with a :func:`checkpoint`. An exception of the block is chained to an interrupt
    delivered at its end.
    """
    if threading.current_thread() is not threading.main_thread():
        yield None
        return
    if _ACTIVE:
        yield _ACTIVE[0]
        checkpoint()
        return
    try:
        previous = signal.getsignal(signal.SIGINT)
    except (ValueError, OSError):  # pragma: no cover - no signal support
        previous = None
    if previous is None or previous is signal.SIG_IGN:
        yield None
        return
    state = InterruptState(previous)
    signal.signal(signal.SIGINT, state.handler)
    _ACTIVE.append(state)
    try:
        yield state
    except BaseException as exc:
        _ACTIVE.pop()
        signal.signal(signal.SIGINT, previous)
        state.deliver(exc)
        raise
    else:
        _ACTIVE.pop()
        signal.signal(signal.SIGINT, previous)
        state.deliver()


def checkpoint() -> None:
    """Deliver a SIGINT recorded by the active :func:`deferred_interrupt` block, if any.

    Call it where stopping is clean: between the units of a long loop, before committing output.
    Without an active block it does nothing (a SIGINT then raises where it is handled).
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
