"""The paper's experiments (Section 3), design and simulation together: its step on Fig. 1, the Fig. 2 sweep.

:func:`simulate_step` is the paper's step of 0.10472 rad/s on each body axis
(:data:`gyroblock.paper_data.STEP_RAD_S`) applied to the block of Fig. 1, gyro 3 J-optimal by
default (:func:`gyroblock.direct_design.design`); :func:`overshoot_sweep` repeats it over
theta^2_1 (Fig. 2: overshoots against theta^2_1), with the linearized overshoot over step
directions (:func:`direction_columns`). They stand above both the design
(:mod:`gyroblock.direct_design`) and the simulation (:mod:`gyroblock.simulation`, whose
:func:`~gyroblock.simulation.steady_state.auto_t_end` picks a span long enough for x to settle).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pandas as pd

from .block import Block, refuse_angles_beside
from .direct_design import design as direct_design
from .errors import GyroblockError, InvalidParameterError, ShapeError
from .execution import progress_bar
from .model import gyro3_angles, linearized_F
from .orientation import BlockOrientation
from .paper_data import STEP_RAD_S
from .params import GyroParams
from .simulation import DEFAULT_N_POINTS, Simulation, auto_t_end, simulate, step_profile
from .step_response import STEP_DIRECTIONS, direction_overshoot_summary
from .validation import angle_array_deg, angle_deg, choice, flag, integer, positive_scalar

__all__ = ["PAPER_STEP_RAD_S", "direction_columns", "overshoot_sweep", "simulate_step", "sweep_columns"]

#: The paper's step of the angular velocity on each axis (Sec. 3), rad/s: :data:`gyroblock.paper_data.STEP_RAD_S`.
PAPER_STEP_RAD_S = STEP_RAD_S


def _call_design(design: Callable[..., Any], theta21_deg: float) -> tuple[Any, str]:
    try:
        return design(theta21_deg), ""
    except TypeError:
        raise
    except Exception as exc:  # noqa: BLE001 - a design that cannot be made at this theta21 is a row without design
        return None, f"{type(exc).__name__}: {exc}"


def _design_orientation(d: Any, theta21_deg: float) -> BlockOrientation:
    o = getattr(d, "orientation", None)
    if isinstance(o, BlockOrientation):
        return o
    return BlockOrientation.paper(theta21_deg, np.asarray(d.theta3_deg, float))


def direction_columns(orientation: BlockOrientation) -> dict[str, float]:
    """Worst-case, RMS and best linearized overshoot over the 26 step directions (%), as table columns.

    ``overshoot_worst_pct``, ``overshoot_rms_pct``, ``overshoot_best_pct`` from
    :func:`gyroblock.step_response.direction_overshoot_summary` of F = -M^-1 N_in of the block
    (over :data:`gyroblock.step_response.STEP_DIRECTIONS`: cube faces, edges and corners); NaN
    when F is not Hurwitz.
    """
    try:
        d = direction_overshoot_summary(linearized_F(orientation=orientation))
    except GyroblockError:
        return {"overshoot_worst_pct": np.nan, "overshoot_rms_pct": np.nan, "overshoot_best_pct": np.nan}
    return {"overshoot_worst_pct": d["worst_pct"], "overshoot_rms_pct": d["rms_pct"], "overshoot_best_pct": d["best_pct"]}


def sweep_columns(s: Simulation) -> dict[str, Any]:
    """The columns of one :func:`overshoot_sweep` row from a step response (named like the export tables)."""
    m = s.metrics()
    out: dict[str, Any] = {f"overshoot_{j}_pct": m.pop(f"sigma_{j}_pct") for j in (1, 2, 3)}
    out["overshoot_mean_pct"] = m.pop("sigma_mean_pct")
    out.update(m)
    return out


def simulate_step(
    theta21_deg: float = 40.0,
    theta3_deg: Any = None,
    *,
    amplitude: Any = STEP_RAD_S,
    params: GyroParams | Sequence[GyroParams] | None = None,
    gyro1_deg: Any = (0.0, 0.0, 0.0),
    t_end: float = 0.1,
    design: Callable[..., Any] | None = None,
    **kwargs: Any,
) -> Simulation:
    """The paper's experiment: a step of w (0.10472 rad/s on each axis) on the placement of Fig. 1.

    Parameters
    ----------
    theta21_deg : float or Block
        theta^2_1, degrees; or a :class:`gyroblock.Block` of three gyros with every angle given
        (its orientation; its gyros' parameters unless ``params`` is given; no ``theta3_deg``).
    theta3_deg : (3,) array_like or DesignResult, optional
        Gyro 3's angles, degrees, or a design (its ``theta3_deg``; a design made at another
        theta^2_1 gives a :class:`~gyroblock.errors.DesignAngleWarning`); default the J-optimal
        design at ``theta21_deg`` (``design``).
    amplitude : float or (3,)
        Step of w, rad/s.
    params : GyroParams, optional
        Default: the paper's gyro.
    gyro1_deg : (3,)
        Gyro 1's angles (default N^1 = I, the physical convention).
    t_end : float
        s (default 0.1 s: x and the gyros settled).
    design : callable, optional
        ``theta21_deg -> object with .theta3_deg, .success`` (see :func:`overshoot_sweep`).
    **kwargs
        Passed to :func:`~gyroblock.simulation.simulator.simulate` (dt, n_points, rtol, atol, x0, onboard_*).

    Returns
    -------
    Simulation
        Trajectories and metrics (overshoots, settling times, static errors, outcome).

    Examples
    --------
    >>> import numpy as np, gyroblock as gb
    >>> d = gb.design(40.0)
    >>> s = gb.simulate_step(40.0, d.theta3_deg)
    >>> s.outcome, np.round(s.overshoot_pct, 1).tolist(), round(s.settling_ratio, 1)
    ('converged', [36.0, 20.1, 23.6], 5.1)
    """
    if isinstance(theta21_deg, Block):
        refuse_angles_beside("theta21_deg and theta3_deg", theta3_deg=theta3_deg, gyro1_deg=gyro1_deg)
        return simulate(theta21_deg, params, step_profile(amplitude), t_end, **kwargs)
    t21 = angle_deg(theta21_deg, "theta21_deg")
    if theta3_deg is None:
        d, why = _call_design(design or direct_design, t21)
        if d is None or not getattr(d, "success", False):
            raise InvalidParameterError(
                f"theta21_deg={t21!r}: no design of gyro 3 exists here ({why or 'design.success is False'}); "
                "expected a theta21_deg with a design, or give theta3_deg"
            )
        theta3_deg = d.theta3_deg
    o = BlockOrientation.paper(t21, gyro3_angles(theta3_deg, t21), gyro1_deg)
    return simulate(o, params, step_profile(amplitude), t_end, **kwargs)


def overshoot_sweep(
    theta21_deg: Any,
    *,
    design: Callable[..., Any] | None = None,
    params: GyroParams | Sequence[GyroParams] | None = None,
    amplitude: Any = STEP_RAD_S,
    t_end: float | str = "auto",
    n_points: int = DEFAULT_N_POINTS,
    rtol: float = 1e-8,
    atol: float = 1e-11,
    progress: bool = False,
) -> Any:
    """Fig. 2: overshoots sigma_j and their mean against theta^2_1, gyro 3 J-optimal at each point.

    Parameters
    ----------
    theta21_deg : array_like
        theta^2_1 values, degrees.
    design : callable, optional
        ``design(theta21_deg)`` returning an object with ``.theta3_deg`` (degrees) and
        ``.success`` (and optionally ``.J``, ``.orientation``). Default: :func:`gyroblock.design`
        (the direct NLP); :func:`gyroblock.paper_method.closed_form_design` gives the closed
        form's exact J optimum where it exists. Points where it raises or ``success`` is False
        get NaN metrics.
    params, amplitude :
        As in :func:`simulate_step`.
    t_end : float or "auto"
        s; ``"auto"`` uses :func:`~gyroblock.simulation.steady_state.auto_t_end` per point (x settles
        slowly near theta^2_1 = 0).
    n_points, rtol, atol :
        As in :func:`~gyroblock.simulation.simulator.simulate` (tolerances looser than a single
        run's default; the overshoot is insensitive to them).
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    pandas.DataFrame
        One row per theta^2_1: ``theta21_deg, success, J, theta3_1_deg..theta3_3_deg``, the
        overshoots ``overshoot_1_pct..overshoot_3_pct, overshoot_mean_pct`` of the paper's step
        (along (1, 1, 1)), the linearized ``overshoot_worst_pct, overshoot_rms_pct,
        overshoot_best_pct`` over the :data:`~gyroblock.step_response.STEP_DIRECTIONS`
        (:func:`direction_columns`), the other metrics of :meth:`Simulation.metrics`, ``outcome``,
        ``status``, ``t_end_s`` and ``wall_time_s``. ``df.attrs["parameters"]`` records how it
        was computed (design, step, span, tolerances), ``df.attrs["wall_time_s"]`` the total time.
    """
    grid = angle_array_deg(theta21_deg, "theta21_deg")
    t_end = choice(t_end, "t_end", ("auto",)) if isinstance(t_end, str) else positive_scalar(t_end, "t_end")
    n_points = integer(n_points, "n_points", minimum=3)
    grid = np.atleast_1d(grid)
    if grid.ndim != 1 or grid.size == 0:
        raise ShapeError(f"theta21_deg must be a non-empty 1-D array, got shape {grid.shape}")
    if not (isinstance(t_end, str) and t_end == "auto"):
        positive_scalar(t_end, "t_end")
    dfn = design or direct_design
    it: Any = grid
    rows = []
    tic = time.perf_counter()
    bar = progress_bar(grid.size, "overshoot sweep", flag(progress, "progress"))
    for t21 in it:
        t21 = float(t21)
        d, why = _call_design(dfn, t21)
        row: dict[str, Any] = {"theta21_deg": t21}
        ok = d is not None and bool(getattr(d, "success", False))
        th3 = np.asarray(getattr(d, "theta3_deg", np.full(3, np.nan)), float) if d is not None else np.full(3, np.nan)
        row["success"] = ok
        row["J"] = float(getattr(d, "J", np.nan)) if d is not None else np.nan
        for k in range(3):
            row[f"theta3_{k + 1}_deg"] = th3[k] if th3.shape == (3,) else np.nan
        if ok:
            o = _design_orientation(d, t21)
            T = auto_t_end(o, params, amplitude=amplitude) if isinstance(t_end, str) else float(t_end)
            s = simulate(o, params, step_profile(amplitude), T, n_points=n_points, rtol=rtol, atol=atol)
            row.update(sweep_columns(s))
            row.update(direction_columns(o))
            row["t_end_s"] = T
            row["wall_time_s"] = s.wall_time_s
        else:
            row["outcome"] = "no design"
            row["status"] = "no design" + (f" ({why})" if why else "")
        rows.append(row)
        bar.update()
    bar.close()
    df = pd.DataFrame(rows)
    df.attrs["wall_time_s"] = time.perf_counter() - tic
    name = getattr(dfn, "__qualname__", type(dfn).__name__)
    df.attrs["parameters"] = {
        "design": f"{getattr(dfn, '__module__', '')}.{name}", "convention": "physical",
        "amplitude_rad_s": np.broadcast_to(np.asarray(amplitude, float), (3,)).tolist(),
        "t_end": t_end if isinstance(t_end, str) else float(t_end), "n_points": int(n_points), "rtol": float(rtol),
        "atol": float(atol), "directions": len(STEP_DIRECTIONS),
    }
    return df
