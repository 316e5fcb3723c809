"""IPOPT options and return statuses shared by every NLP of the package; interrupts in solvers.

The design NLP (:mod:`gyroblock.direct_design`), its phase 1 and the scenario-robust NLP
(:mod:`gyroblock.robustness.scenario`) differ only in tolerances and iteration limits; the quiet
output, the no-exception-on-failure policy and the meaning of "success" are one definition here.

Interrupts (Ctrl-C)
-------------------
CasADi's solver plugins poll Python for signals while they run (IPOPT between iterations and in
its callbacks, CVODES in its right-hand side, the Newton rootfinder): a ``KeyboardInterrupt``
raised there is caught by the plugin and turned into a warning and a failed evaluation
(measured with CasADi 3.8: IPOPT printed ``WARNING("KeyboardInterruptException")`` and went on
to another optimum, CVODES printed ``rhs failed: KeyboardInterrupt`` and the simulation returned
a failed trajectory, Newton raised a ``RuntimeError``; sometimes the Python error indicator was
left set, so that the next numpy call raised ``SystemError``). The run then went on with a
result that depended on whether it was interrupted.

:func:`deferred_interrupt` prevents that: while a plugin runs, a first SIGINT is only recorded
(the plugin sees no signal and completes its call normally) and delivered as soon as the call
returns, so ``KeyboardInterrupt`` stops the run and no result of an interrupted call is ever
used. A second SIGINT during the same call goes to the plugin at once (it stops early; its
result is discarded, the interrupt raised all the same). :func:`solve` runs every NLP solve
that way; :func:`interrupt_safe` wraps integrators and rootfinders.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = [
    "SUCCESS_STATUSES",
    "InterruptSafe",
    "deferred_interrupt",
    "interrupt_safe",
    "ipopt_options",
    "solve",
    "succeeded",
]

#: IPOPT return statuses that count as a converged solve
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

_BASE = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "error_on_fail": False,  # a failed solve is reported in the result, not raised
    "show_eval_warnings": False,  # NaN outside the stable set is a barrier, not an error
    "calc_lam_p": False,  # parameter multipliers are never used (and fail at NaN-cut iterates)
}


def ipopt_options(*, tol: float, max_iter: int, **ipopt: Any) -> dict[str, Any]:
    """The options dict of ``casadi.nlpsol(..., "ipopt", ..., opts)``.

    Parameters
    ----------
    tol : float
        ``ipopt.tol``.
    max_iter : int
        ``ipopt.max_iter``.
    **ipopt
        Further IPOPT options, without the ``ipopt.`` prefix (e.g. ``acceptable_tol=1e-7``).

    Returns
    -------
    dict
        A fresh dict (CasADi may keep a reference).
    """
    opts = dict(_BASE)
    opts["ipopt.tol"] = tol
    opts["ipopt.max_iter"] = max_iter
    opts.update({f"ipopt.{k}": v for k, v in ipopt.items()})
    return opts


def succeeded(status: str) -> bool:
    """True when an IPOPT return status is one of :data:`SUCCESS_STATUSES`."""
    return status in SUCCESS_STATUSES


def solve(solver: Any, **arguments: Any) -> tuple[dict[str, Any], str, int]:
    """Call an NLP solver: ``(solution, status, iterations)``.

    Every NLP solve of the package goes through this one function, so that what a solve
    returns, and what an interrupt during a solve does, is defined in one place.

    Parameters
    ----------
    solver : casadi.Function
        A ``casadi.nlpsol`` solver.
    **arguments
        Its inputs (``x0``, ``p``, ``lbx``, ``ubx``, ``lbg``, ``ubg``).

    Returns
    -------
    solution : dict
        The solver's outputs (``x``, ``f``, ``g``...), CasADi DM.
    status : str
        IPOPT's return status.
    iterations : int

    Raises
    ------
    KeyboardInterrupt
        A SIGINT arrived during the solve (the solve's result is discarded;
        see :func:`deferred_interrupt`).
    """
    with deferred_interrupt():
        sol = solver(**arguments)
        stats = solver.stats()
    return sol, str(stats.get("return_status", "unknown")), int(stats.get("iter_count", 0))


class _Deferral:
    """The state of one :func:`deferred_interrupt` block: SIGINTs received, the handler replaced."""

    def __init__(self, previous: Any) -> None:
        self.previous = previous
        self.count = 0

    def handler(self, signum: int, frame: Any) -> None:
        self.count += 1
        if self.count >= 2:  # a second Ctrl-C: stop the plugin now (its result is discarded anyway)
            raise KeyboardInterrupt


_ACTIVE: list[_Deferral] = []


@contextmanager
def deferred_interrupt() -> Iterator[None]:
    """Hold back SIGINT while a CasADi solver plugin runs; deliver it when the block ends.

    In the main thread, the block runs with a handler that records a first SIGINT instead of
    raising (a second one raises ``KeyboardInterrupt`` at once). When the block ends, the previous
    handler is restored and a recorded SIGINT is re-raised with :func:`signal.raise_signal`, so that
    the previous handler (Python's ``KeyboardInterrupt``, a Jupyter kernel's, a custom one) acts on
    it, after the plugin's call has returned and before its result can be used; an exception from
    the block is then chained to that interrupt. Outside the main thread (signals are only
    handled there) and when SIGINT is ignored, the block runs unchanged. Nested blocks are one.
    """
    if _ACTIVE or threading.current_thread() is not threading.main_thread():
        yield
        return
    try:
        previous = signal.getsignal(signal.SIGINT)
    except (ValueError, OSError):  # pragma: no cover - no signal support
        previous = None
    if previous is None or previous is signal.SIG_IGN:
        yield
        return
    state = _Deferral(previous)
    signal.signal(signal.SIGINT, state.handler)
    _ACTIVE.append(state)
    try:
        yield
    except BaseException as exc:
        _ACTIVE.pop()
        signal.signal(signal.SIGINT, previous)
        if state.count:
            _deliver(exc)
        raise
    else:
        _ACTIVE.pop()
        signal.signal(signal.SIGINT, previous)
        if state.count:
            _deliver(None)


def _deliver(cause: BaseException | None) -> None:
    """Re-raise a held-back SIGINT through the handler now installed."""
    try:
        signal.raise_signal(signal.SIGINT)
    except KeyboardInterrupt as ki:
        if cause is not None and not isinstance(cause, KeyboardInterrupt):
            raise ki from cause
        raise
    # a custom handler that did not raise: the signal was delivered, nothing more to do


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

