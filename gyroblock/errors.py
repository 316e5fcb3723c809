"""Exception hierarchy of gyroblock.

Every error raised on bad input derives from :class:`GyroblockError` and from the builtin that
best describes it, so ``except ValueError`` keeps working for callers that do not know gyroblock.

:class:`Terminated` is no error but a request to stop (SIGTERM), delivered as an exception so
that a run unwinds (pools stopped, temporaries removed); like ``KeyboardInterrupt`` it is not an
``Exception``, so that no ``except Exception`` swallows it.
"""

from __future__ import annotations

__all__ = [
    "GyroblockError",
    "allocation_cause",
    "InvalidParameterError",
    "ShapeError",
    "SingularOrientationError",
    "UncontrollableError",
    "ConvergenceError",
    "ResourceLimitError",
    "OutOfMemoryError",
    "Terminated",
    "EXIT_TERMINATED",
    "one_line",
    "GyroblockWarning",
    "DesignAngleWarning",
]


class GyroblockError(Exception):
    """Base class of all gyroblock errors."""


class InvalidParameterError(GyroblockError, ValueError):
    """An argument has a value outside its domain (non-finite, non-positive, unknown option)."""


class ShapeError(InvalidParameterError):
    """An array argument has the wrong shape or length."""


class SingularOrientationError(GyroblockError, ValueError):
    """The block orientation makes a matrix singular that must be inverted.

    Raised when the output-axis matrix M (rows: the gyros' output axes in the body frame U) is
    singular, so that the inverse problem (2) cannot be solved for x', and when the input-axis
    matrix N_in of the nominal block of a Monte Carlo is singular, so that no onboard estimator
    can resolve the body rate (:func:`gyroblock.model.check_input_axes`).
    """


class UncontrollableError(GyroblockError, ValueError):
    """The reduced system (7) is not controllable: rank W = rank [b, Cb, C^2 b] < 3."""


class ConvergenceError(GyroblockError, RuntimeError):
    """A numerical procedure (Riccati integration, root polishing) did not converge."""


class ResourceLimitError(InvalidParameterError, MemoryError):
    """A request needs more memory than the limit (:func:`gyroblock.validation.memory_budget`).

    Raised before any work is done, with the estimate, the limit and what to lower in the
    message (an allocation that fails during the work all the same is :class:`OutOfMemoryError`).
    Also a :class:`MemoryError` for callers that catch the builtin.
    """


class OutOfMemoryError(GyroblockError, MemoryError):
    """An allocation failed while the work was running (numpy's ``MemoryError``, CasADi's ``std::bad_alloc``).

    The backstop of :class:`ResourceLimitError` for what the estimate did not foresee (the
    memory taken by other processes, an address-space limit reached by fragmentation); the
    message says which call and which arguments to lower. The original error is its
    ``__cause__``.
    """


def allocation_cause(exc: BaseException) -> BaseException:
    """The failed allocation under ``exc``: its chain of :class:`OutOfMemoryError` followed to the
    numpy ``MemoryError`` or CasADi ``RuntimeError`` (std::bad_alloc) that started it."""
    while isinstance(exc, OutOfMemoryError) and exc.__cause__ is not None:
        exc = exc.__cause__
    return exc


#: exit status of a process stopped by SIGTERM (128 + 15, the shell's convention)
EXIT_TERMINATED = 143


class Terminated(SystemExit):
    """The process received SIGTERM: the run stops, as after Ctrl-C, and the process exits.

    Raised at a checkpoint of :mod:`gyroblock.interrupts` (never inside CasADi), or where the
    signal arrives outside a deferral. A ``SystemExit`` with code :data:`EXIT_TERMINATED`: left
    uncaught, the interpreter exits with status 143 and prints no traceback; ``finally`` blocks
    and context managers run on the way out.
    """

    def __init__(self, code: int = EXIT_TERMINATED) -> None:
        super().__init__(code)

    def __str__(self) -> str:
        return "terminated (SIGTERM)"


class GyroblockWarning(UserWarning):
    """Base class of gyroblock's warnings: the call did what was asked, which may not be what was meant."""


class DesignAngleWarning(GyroblockWarning):
    """A design of gyro 3 made at one theta^2_1 is evaluated on a block at another.

    Gyro 3's optimal angles depend on theta^2_1: a design made at 47 deg on a 40 deg block is a
    valid but different (non-optimal) block, with another J.
    """


def one_line(exc: BaseException) -> str:
    """``exc``'s message on one line (an OSError with the file it names), for messages that embed it."""
    text = str(exc) or type(exc).__name__
    if isinstance(exc, OSError) and exc.filename and str(exc.filename) not in text:
        text = f"{text}: {exc.filename}"
    return " ".join(text.split())
