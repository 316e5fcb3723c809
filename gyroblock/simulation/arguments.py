"""The checked arguments of a run (time grid, tolerances, profile) and the memory it may take.

Shared by :func:`~gyroblock.simulation.simulator.simulate` (the block) and
:func:`~gyroblock.simulation.gyros.simulate_gyros` (the gyros alone): both accept the same
profile, span, grid and tolerances, and both refuse, before any work, a grid that needs more
memory than the limit (:func:`check_memory`), and name an allocation that fails during the work
all the same (:func:`memory_backstop`).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

from ..casadi_io import is_out_of_memory
from ..block import Block, require_gyros
from ..errors import InvalidParameterError, OutOfMemoryError, ResourceLimitError, allocation_cause
from ..orientation import BlockOrientation
from ..validation import format_bytes, integer, memory_budget, positive_scalar, tolerance
from .integrators import BYTES_PER_OUTPUT_POINT, simulation_memory_bytes
from .profiles import Profile, as_profile

__all__ = ["ATOL_RANGE", "DEFAULT_N_POINTS", "MAX_POINTS", "RTOL_RANGE", "check_memory", "check_orientation",
           "memory_backstop", "run_arguments", "time_points"]

#: Allowed ranges of the integrator tolerances.
RTOL_RANGE = (1e-14, 1e-2)
ATOL_RANGE = (1e-16, 1e-2)

#: Default and largest number of output points of the time grid.
DEFAULT_N_POINTS = 4001
MAX_POINTS = 2_000_001


def check_orientation(o: Any, name: str) -> BlockOrientation:
    """``o``, checked to be a :class:`~gyroblock.orientation.BlockOrientation` or a
    :class:`~gyroblock.block.Block` of three gyros with every angle given (its orientation)."""
    if isinstance(o, Block):
        return require_gyros(o, 3, f"the simulation's {name}", allow_free=False).orientation
    if not isinstance(o, BlockOrientation):
        raise InvalidParameterError(f"{name} must be a gb.Block or a BlockOrientation, got {type(o).__name__}")
    return o


def block_params(o: Any, params: Any) -> Any:
    """``params``, or a :class:`~gyroblock.block.Block`'s own gyro parameters when ``params`` is None."""
    return o.params if params is None and isinstance(o, Block) else params


def time_points(t_end: float, dt: Any, n_points: Any) -> int:
    """The number of output points of the uniform grid on [0, t_end]: from ``dt`` or ``n_points`` (not both)."""
    if dt is not None and n_points is not None:
        raise InvalidParameterError("give dt or n_points, not both")
    if dt is not None:
        d = positive_scalar(dt, "dt")
        if d > t_end:
            raise InvalidParameterError(f"dt must be <= t_end={t_end!r}, got {d!r}")
        n = round(t_end / d) + 1
    else:
        n = integer(DEFAULT_N_POINTS if n_points is None else n_points, "n_points", minimum=3)
    if n < 3 or n > MAX_POINTS:
        raise InvalidParameterError(
            f"the number of output points must be in [3, {MAX_POINTS}], got {n} (dt={dt!r}, n_points={n_points!r})")
    return n


def run_arguments(omega: Any, t_end: Any, dt: Any, n_points: Any, rtol: Any, atol: Any, max_num_steps: Any
                  ) -> tuple[Profile, float, float, float, int, int]:
    """The checked ``(profile, t_end, rtol, atol, max_num_steps, n_points)`` of a simulation."""
    prof = as_profile(omega)
    T = positive_scalar(t_end, "t_end")
    rtol = tolerance(rtol, "rtol", RTOL_RANGE)
    atol = tolerance(atol, "atol", ATOL_RANGE)
    steps = integer(max_num_steps, "max_num_steps", minimum=10)
    n = time_points(T, dt, n_points)
    if prof.samples_t_s is not None and prof.samples_t_s[-1] < T * (1 - 1e-12):
        raise InvalidParameterError(
            f"the samples of omega must cover [0, t_end]: last sample at {prof.samples_t_s[-1]!r} s < t_end={T!r} s"
        )
    return prof, T, rtol, atol, steps, n


def check_memory(n: int, n_states: int, func: str) -> None:
    """Refuse, before any work, a run whose output grid needs more memory than the limit (:func:`memory_budget`)."""
    memory_budget(simulation_memory_bytes(n, n_states),
                  f"{func} over n_points={n} output points ({BYTES_PER_OUTPUT_POINT:g} B a point)",
                  "expected fewer output points: lower n_points (or raise dt)")


@contextlib.contextmanager
def memory_backstop(n: int, n_states: int, func: str) -> Iterator[None]:
    """Raise an allocation that fails during a run all the same (the estimate is an estimate) as a named error.

    CasADi's ``std::bad_alloc`` (a ``RuntimeError``) and numpy's ``MemoryError``, whether raw or
    already translated by :func:`~gyroblock.simulation.integrators.trajectory`, become one
    :class:`~gyroblock.errors.OutOfMemoryError` saying how much the output grid needs and
    which argument to lower (a refusal by the estimate, :class:`~gyroblock.errors.ResourceLimitError`,
    passes as it is).
    """
    try:
        yield
    except ResourceLimitError:
        raise
    except (MemoryError, RuntimeError) as exc:
        if not is_out_of_memory(exc):
            raise
        root = allocation_cause(exc)
        cause = "std::bad_alloc" if "bad_alloc" in str(root) else type(root).__name__
        raise OutOfMemoryError(
            f"{func} ran out of memory ({cause}) over n_points={n} output points: their trajectories, signals "
            f"and metrics need about {format_bytes(simulation_memory_bytes(n, n_states))} (estimate, "
            f"{BYTES_PER_OUTPUT_POINT:g} B a point), more than this process could allocate; expected fewer "
            "output points: lower n_points (or raise dt)") from root
