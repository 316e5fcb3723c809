"""Exception hierarchy of gyroblock.

Every error raised on bad input derives from :class:`GyroblockError` and from the builtin that
best describes it, so ``except ValueError`` keeps working for callers that do not know gyroblock.
"""

from __future__ import annotations

__all__ = [
    "GyroblockError",
    "InvalidParameterError",
    "ShapeError",
    "SingularOrientationError",
    "UncontrollableError",
    "ConvergenceError",
    "ResourceLimitError",
    "OutOfMemoryError",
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

    Raised before any work is done, with the estimate and the limit in the message; and, as a
    backstop, when an allocation fails during the work all the same (CasADi's ``std::bad_alloc``,
    numpy's ``MemoryError``), with the estimate and the argument to lower. Also a
    :class:`MemoryError` for callers that catch the builtin.
    """


class OutOfMemoryError(GyroblockError, MemoryError):
    """An allocation failed while the work was running (numpy's ``MemoryError``, CasADi's ``std::bad_alloc``).

    The backstop of :class:`ResourceLimitError` for what the estimate did not foresee (the
    memory taken by other processes, an address-space limit reached by fragmentation); the
    message says which call and which arguments to lower. The original error is its
    ``__cause__``.
    """


class GyroblockWarning(UserWarning):
    """Base class of gyroblock's warnings: the call did what was asked, which may not be what was meant."""


class DesignAngleWarning(GyroblockWarning):
    """A design of gyro 3 made at one theta^2_1 is evaluated on a block at another.

    Gyro 3's optimal angles depend on theta^2_1: a design made at 47 deg on a 40 deg block is a
    valid but different (non-optimal) block, with another J.
    """

