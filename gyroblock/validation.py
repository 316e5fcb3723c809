"""Validators shared by every public function: one place for each kind of input check.

Each validator takes the value and the argument's name and returns the value in canonical form
(a float, an ndarray, an int...) or raises an :class:`~gyroblock.errors.InvalidParameterError`
(or its subclass :class:`~gyroblock.errors.ShapeError`) whose message names the argument, the
expected value and what was given. Public functions call them first, before any work is done.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import InvalidParameterError, ShapeError

__all__ = [
    "angle_deg",
    "choice",
    "finite_array",
    "finite_scalar",
    "integer",
    "positive_scalar",
    "vector3",
]


def finite_array(value: Any, name: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """``value`` as a float ndarray, checked finite and (optionally) of shape ``shape``.

    Parameters
    ----------
    value : array_like
    name : str
        The argument's name, for the error message.
    shape : tuple of int, optional
        The required shape.

    Returns
    -------
    ndarray of float

    Raises
    ------
    InvalidParameterError
        Not numeric, or NaN / inf entries.
    ShapeError
        Wrong shape.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{name} must be numeric, got {value!r}") from exc
    if shape is not None and arr.shape != shape:
        raise ShapeError(f"{name} must have shape {shape}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{name} must be finite (no NaN or inf), got {value!r}")
    return arr


def finite_scalar(value: Any, name: str) -> float:
    """``value`` as a finite float (a 0-d or one-element array is accepted)."""
    arr = finite_array(value, name)
    if arr.ndim != 0 and arr.shape != (1,):
        raise ShapeError(f"{name} must be a scalar, got shape {arr.shape}")
    return float(arr.reshape(()))


def positive_scalar(value: Any, name: str, allow_zero: bool = False) -> float:
    """``value`` as a finite float > 0 (>= 0 with ``allow_zero``)."""
    x = finite_scalar(value, name)
    if x < 0 or (x == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise InvalidParameterError(f"{name} must be {bound}, got {x!r}")
    return x


def integer(value: Any, name: str, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as a Python int within ``[minimum, maximum]``; bools are refused.

    Parameters
    ----------
    value : int or numpy integer
    name : str
    minimum, maximum : int, optional
        Inclusive bounds.

    Raises
    ------
    InvalidParameterError
        Not an integer (``True``, ``2.0`` and ``"3"`` are refused) or out of bounds.
    """
    lo = "" if minimum is None else f" >= {minimum}"
    hi = "" if maximum is None else f" <= {maximum}"
    expected = f"an integer{lo}{' and' if lo and hi else ''}{hi}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InvalidParameterError(f"{name} must be {expected}, got {value!r}")
    v = int(value)
    if (minimum is not None and v < minimum) or (maximum is not None and v > maximum):
        raise InvalidParameterError(f"{name} must be {expected}, got {v!r}")
    return v


def choice(value: Any, name: str, options: tuple[str, ...]) -> str:
    """``value``, checked to be one of ``options``."""
    if not isinstance(value, str) or value not in options:
        raise InvalidParameterError(f"{name} must be one of {options}, got {value!r}")
    return value


def angle_deg(value: Any, name: str) -> float:
    """A finite angle in degrees."""
    return finite_scalar(value, name)


def vector3(value: Any, name: str) -> tuple[float, float, float]:
    """A scalar (the same on the three axes) or a length-3 vector, as a tuple of 3 floats."""
    arr = finite_array(value, name)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise ShapeError(f"{name} must be a scalar or have shape (3,), got shape {arr.shape}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))
