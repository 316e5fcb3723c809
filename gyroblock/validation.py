"""Validators shared by every public function: one place for each kind of input check.

Each validator takes the value and the argument's name and returns the value in canonical form
(a float, an ndarray, an int...) or raises an :class:`~gyroblock.errors.InvalidParameterError`
(or its subclass :class:`~gyroblock.errors.ShapeError`) whose message names the argument, the
expected value and what was given. Public functions call them first, before any work is done.
"""

from __future__ import annotations

import math
import os
from typing import Any

try:
    import resource
except ImportError:  # pragma: no cover - Windows has no resource module (and no address-space limit to read)
    resource = None  # type: ignore[assignment]

import numpy as np

try:
    import resource
except ImportError:  # pragma: no cover - Windows: no address-space limit to read
    resource = None  # type: ignore[assignment]

from .errors import InvalidParameterError, ResourceLimitError, ShapeError

__all__ = [
    "ANGLE_LIMIT_DEG",
    "MEMORY_ENV",
    "address_space_headroom",
    "angle_array_deg",
    "angle_deg",
    "choice",
    "finite_array",
    "finite_scalar",
    "flag",
    "format_bytes",
    "integer",
    "memory_budget",
    "memory_limit_bytes",
    "positive_scalar",
    "tolerance",
    "vector3",
]

#: Largest angle magnitude accepted, degrees. Doubles near 1e6 are 1.2e-10 deg apart; beyond a
#: few 1e6 deg the float a user typed no longer determines the angle modulo one turn to 1e-9 deg
#: (at 1e300 deg, consecutive doubles are 1e284 deg apart), so larger angles are refused rather
#: than reduced to an angle nobody meant.
ANGLE_LIMIT_DEG = 1.0e6

#: Environment variable overriding the memory limit of :func:`memory_budget` (bytes; a suffix
#: K, M, G or T, powers of 1024, is allowed: ``GYROBLOCK_MAX_MEMORY=2G``).
MEMORY_ENV = "GYROBLOCK_MAX_MEMORY"

#: dtype kinds refused where a number is expected: bool, str, bytes, void, complex, datetime
_NOT_REAL = {"b": "a bool", "U": "a string", "S": "bytes", "V": "raw data", "c": "complex", "M": "a datetime",
             "m": "a timedelta"}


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
        Not real numbers (bools, strings, complex and None are refused, also inside a sequence), or
        NaN / inf entries.
    ShapeError
        Wrong shape.
    """
    try:
        raw = np.asarray(value)
        kind = raw.dtype.kind
        if kind in _NOT_REAL:
            raise TypeError(_NOT_REAL[kind])
        if kind == "O" or (isinstance(value, (list, tuple)) and kind in "iuf"):
            # a sequence mixing bools with numbers becomes a float array silently: look inside
            objs = np.asarray(value, dtype=object) if kind != "O" else raw
            if any(isinstance(v, (bool, np.bool_, str, bytes, complex, np.complexfloating)) or v is None
                   for v in objs.flat):
                raise TypeError("a sequence holding non-numbers")
        arr = np.asarray(raw, dtype=float)
    except Exception as exc:  # noqa: BLE001 - whatever fails to convert (a broken __float__ too) is not a number
        raise InvalidParameterError(f"{name} must be real numbers, got {_short(value)}") from exc
    if shape is not None and arr.shape != shape:
        raise ShapeError(f"{name} must have shape {shape}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{name} must be finite (no NaN or inf), got {_short(value)}")
    return arr


def _short(value: Any, limit: int = 200) -> str:
    """``repr(value)``, cut to ``limit`` characters (error messages stay one readable line)."""
    try:
        text = repr(value)
    except Exception:  # noqa: BLE001 - a broken __repr__ must not hide the real error
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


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
        raise InvalidParameterError(f"{name} must be {expected}, got {_short(value)}")
    v = int(value)
    if (minimum is not None and v < minimum) or (maximum is not None and v > maximum):
        raise InvalidParameterError(f"{name} must be {expected}, got {v!r}")
    return v


def flag(value: Any, name: str) -> bool:
    """``value`` as a bool; only ``True``/``False`` (and numpy bools) are accepted.

    Raises
    ------
    InvalidParameterError
        Anything else (``1``, ``"yes"``, None, an array): a flag given a number or a string is
        more likely a misplaced positional argument than a choice.
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise InvalidParameterError(f"{name} must be True or False, got {_short(value)}")


def choice(value: Any, name: str, options: tuple[str, ...]) -> str:
    """``value``, checked to be one of ``options``."""
    if not isinstance(value, str) or value not in options:
        raise InvalidParameterError(f"{name} must be one of {options}, got {_short(value)}")
    return value


def options_of(value: Any, cls: type, name: str = "options") -> Any:
    """``value`` if it is a ``cls`` (an options dataclass), ``cls()`` for None; anything else is
    refused by name, with the class expected."""
    if value is None:
        return cls()
    if not isinstance(value, cls):
        raise InvalidParameterError(f"{name} must be a {cls.__module__.split('.')[0]} {cls.__name__} or None, "
                                    f"got {_short(value)}")
    return value


def _reduce_turns(arr: np.ndarray, name: str) -> np.ndarray:
    big = np.abs(arr) > ANGLE_LIMIT_DEG
    if np.any(big):
        bad = float(np.ravel(arr)[np.flatnonzero(big)[0]])
        raise InvalidParameterError(
            f"{name} must be an angle within +-{ANGLE_LIMIT_DEG:g} deg, got {bad!r}: floats that large no longer "
            "determine the angle modulo 360 deg (reduce it to one turn first)"
        )
    # fmod is exact (IEEE 754 remainder of the double, no rounding) and the identity on
    # (-360, 360): every angle a user already gives within one turn reaches the model unchanged;
    # "+ 0.0" turns the -0.0 of fmod(-360, 360) into 0.0
    return np.fmod(arr, 360.0) + 0.0


def angle_deg(value: Any, name: str) -> float:
    """A finite angle in degrees, reduced exactly to one turn.

    ``math.fmod(value, 360)``: the identity on (-360, 360) (signs kept, so -47 stays -47), and for
    larger magnitudes the exact remainder, the same angle within one turn, so that sin and cos
    of the model never see an unreduced argument.

    Raises
    ------
    InvalidParameterError
        Not a finite real scalar, or ``|value|`` > :data:`ANGLE_LIMIT_DEG` (refused: see there).
    ShapeError
        Not a scalar.
    """
    return float(_reduce_turns(np.asarray(finite_scalar(value, name)), name))


def angle_array_deg(value: Any, name: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Angles in degrees (any shape, or ``shape``), each reduced exactly as :func:`angle_deg` does."""
    return _reduce_turns(finite_array(value, name, shape), name)


def format_bytes(n: float) -> str:
    """``n`` bytes for a message: "1.5 GiB"."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024.0 or unit == "PiB":
            return f"{n:.3g} {unit}" if unit != "B" else f"{n:.0f} B"
        n /= 1024.0
    return f"{n:.3g} PiB"  # pragma: no cover - the loop returns


def address_space_headroom() -> float:
    """Bytes this process may still map under its address-space limit (``ulimit -v``); inf if unlimited.

    The soft ``RLIMIT_AS`` minus the address space already mapped (``/proc/self/statm``; where
    that cannot be read, the whole limit). inf without a limit or without the ``resource``
    module (Windows).
    """
    if resource is None:  # pragma: no cover - Windows
        return math.inf
    try:
        soft, _hard = resource.getrlimit(resource.RLIMIT_AS)
    except (ValueError, OSError, AttributeError):  # pragma: no cover - a platform without RLIMIT_AS
        return math.inf
    if soft == resource.RLIM_INFINITY or soft < 0:
        return math.inf
    try:
        with open("/proc/self/statm") as fh:
            mapped = float(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError, AttributeError):  # no procfs (macOS): the whole limit
        mapped = 0.0
    return max(float(soft) - mapped, 0.0)


def memory_limit_bytes() -> float:
    """The most memory one call may plan to use: :data:`MEMORY_ENV`, else half the machine's RAM.

    An address-space limit (``ulimit -v``) bounds each process apart: :func:`memory_budget`
    checks the part one process holds against :func:`address_space_headroom` (unless
    :data:`MEMORY_ENV` is set: the user's word is taken as given).

    Raises
    ------
    InvalidParameterError
        :data:`MEMORY_ENV` set to something that is not a positive size.
    """
    return _memory_limit()[0]


def _memory_limit() -> tuple[float, str]:
    """(the limit of :func:`memory_limit_bytes`, where it comes from, for a message)."""
    text = os.environ.get(MEMORY_ENV, "").strip()
    if text:
        scale = {"K": 1024.0, "M": 1024.0**2, "G": 1024.0**3, "T": 1024.0**4}.get(text[-1:].upper(), 1.0)
        try:
            v = float(text[:-1] if scale != 1.0 else text) * scale
        except ValueError:
            v = float("nan")
        if not (math.isfinite(v) and v > 0):
            raise InvalidParameterError(f"{MEMORY_ENV} must be a positive size in bytes (e.g. 4e9 or 4G), got {text!r}")
        return v, MEMORY_ENV
    try:
        ram = 0.5 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # no sysconf (Windows): a conservative 4 GiB
        ram = 4.0 * 1024.0**3
    return ram, f"half the RAM; set {MEMORY_ENV} to change it"


def memory_budget(n_bytes: float, what: str, advice: str = "", *, per_process: float | None = None,
                  lower: str = "") -> None:
    """Refuse a request whose estimated memory ``n_bytes`` exceeds :func:`memory_limit_bytes`.

    Called before any work (or allocation) is done, with an estimate of the arrays and rows the
    call will hold at once. The part one process holds (``per_process``: all of it for a serial
    call) must also fit in the address space left to this process (:func:`address_space_headroom`:
    the workers of a pool inherit its limit), unless :data:`MEMORY_ENV` sets the limit.

    Parameters
    ----------
    n_bytes : float
        The estimate, bytes: every process of the call together.
    what : str
        What needs it, with the arguments that make it large ("runs=1e12 rows of 60 columns").
    advice : str, optional
        What to change, appended to the message ("expected fewer output points: lower n_points").
    per_process : float, optional
        The largest part one process holds, bytes (default ``n_bytes``).
    lower : str
        What to lower to need less ("rate_hz, t_end or runs"), for the message.

    Raises
    ------
    ResourceLimitError
        ``n_bytes`` > the limit, or ``per_process`` > the address space left; the message gives
        the estimate, the limit, how to change it and what to lower.
    """
    hint = ("; " + advice if advice else "") + (f"; lower {lower}" if lower else "")
    limit, source = _memory_limit()
    if not n_bytes <= limit:  # also refuses an overflowing (inf) or NaN estimate
        raise ResourceLimitError(
            f"{what} needs about {format_bytes(n_bytes)} of memory (estimate), more than the limit of "
            f"{format_bytes(limit)} ({source}){hint}"
        )
    if source == MEMORY_ENV:
        return
    one = n_bytes if per_process is None else per_process
    room = address_space_headroom()
    if not one <= room:
        raise ResourceLimitError(
            f"{what} needs about {format_bytes(one)} of memory in one process (estimate), more than the "
            f"{format_bytes(room)} of address space left to it under its limit (RLIMIT_AS, ulimit -v){hint}"
        )


def tolerance(value: Any, name: str, bounds: tuple[float, float]) -> float:
    """A relative or absolute tolerance: a real number in the closed interval ``bounds``.

    Raises
    ------
    InvalidParameterError
        Not a finite real scalar (a string, None, NaN...) or outside ``bounds``; the message
        names the argument and the interval.
    """
    expected = f"a real number in [{bounds[0]:g}, {bounds[1]:g}]"
    try:
        v = finite_scalar(value, name)
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"{name} must be {expected}, got {_short(value)}") from exc
    if not (bounds[0] <= v <= bounds[1]):
        raise InvalidParameterError(f"{name} must be {expected}, got {v!r}")
    return v


def vector3(value: Any, name: str) -> tuple[float, float, float]:
    """A scalar (the same on the three axes) or a length-3 vector, as a tuple of 3 floats."""
    arr = finite_array(value, name)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise ShapeError(f"{name} must be a scalar or have shape (3,), got shape {arr.shape}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))
