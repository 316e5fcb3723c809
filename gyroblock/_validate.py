"""Private validators shared by the public functions (one place for every input check)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import InvalidParameterError, ShapeError


def finite_array(value: Any, name: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Return ``value`` as a float ndarray, checking it is finite and (optionally) its shape."""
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
    """Return ``value`` as a finite float."""
    arr = finite_array(value, name)
    if arr.ndim != 0 and arr.shape != (1,):
        raise ShapeError(f"{name} must be a scalar, got shape {arr.shape}")
    return float(arr.reshape(()))


def positive_scalar(value: Any, name: str, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite float > 0 (or >= 0 with ``allow_zero``)."""
    x = finite_scalar(value, name)
    if x < 0 or (x == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise InvalidParameterError(f"{name} must be {bound}, got {x!r}")
    return x


def choice(value: Any, name: str, options: tuple[str, ...]) -> str:
    """Check that ``value`` is one of ``options``."""
    if value not in options:
        raise InvalidParameterError(f"{name} must be one of {options}, got {value!r}")
    return value


def angle_deg(value: Any, name: str) -> float:
    """A finite angle in degrees."""
    return finite_scalar(value, name)

