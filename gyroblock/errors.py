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
    singular, so that the inverse problem (2) cannot be solved for x'.
    """


class UncontrollableError(GyroblockError, ValueError):
    """The reduced system (7) is not controllable: rank W = rank [b, Cb, C^2 b] < 3."""


class ConvergenceError(GyroblockError, RuntimeError):
    """A numerical procedure (Riccati integration, root polishing) did not converge."""
