"""The result of a simulation, :class:`Simulation`: what was simulated, the signals, the measures, the verdict.

A :class:`Simulation` holds four frozen groups:

* :attr:`Simulation.setup` (:class:`Setup`): the true and onboard blocks, w(t), x0, tolerances;
* :attr:`Simulation.signals` (:class:`Signals`): the trajectories on the output grid;
* :attr:`Simulation.measures` (:class:`Measures`): overshoots, settling times, static errors (the
  metrics of :mod:`gyroblock.simulation.metrics`);
* :attr:`Simulation.verdict` (:class:`Verdict`): the outcome and its status, F's eigenvalues, the
  equilibrium x approaches and the block's modes there;

and every name of a group is also a read-only property of the simulation itself (``s.overshoot_pct``
is ``s.measures.overshoot_pct``, ``s.outcome`` is ``s.verdict.outcome``, ``s.x`` is
``s.signals.x``, ``s.orientation`` is ``s.setup.orientation``): the shorthands of the README,
the CLI, the tables and the Monte Carlo. :meth:`Simulation.metrics` flattens the measures and
the verdict into one table row (:data:`METRIC_KEYS`).
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..block import Block
from ..orientation import PAPER_GYRO1_DEG, PAPER_PRINTED_GYRO1_DEG, BlockOrientation
from ..params import GyroParams
from .profiles import Profile

__all__ = ["METRIC_KEYS", "Measures", "Setup", "Signals", "Simulation", "Verdict", "describe_orientation", "readonly"]

_PER_AXIS_METRICS = ("peak_deviation_pct", "settling_time_s", "settling_time_2pct_s", "gyro_settling_time_s",
                     "gyro_settling_time_2pct_s", "static_error_pct", "classic_error_pct")

#: The keys of :meth:`Simulation.metrics`, in its order (the metric columns of a Monte Carlo row).
METRIC_KEYS = (*(f"sigma_{j}_pct" for j in (1, 2, 3)), "sigma_mean_pct",
               *(f"{name}_{j}" for name in _PER_AXIS_METRICS for j in (1, 2, 3)), "settling_ratio",
               "settling_ratio_2pct", "slowest_decay_rate_1_s", "stable", "diverged", "outcome", "status")


def readonly(a: Any) -> np.ndarray:
    """A read-only copy of ``a`` as an ndarray (the arrays of result objects)."""
    arr = np.array(a, copy=True)
    arr.flags.writeable = False
    return arr


def describe_orientation(o: BlockOrientation) -> str:
    """A one-line description of a block: theta^2_1 and theta^3 for the paper's placement, with its convention.

    E.g. ``"theta21 = 40 deg, theta3 = (283.512, 23.905, 190.127) deg, physical convention"``; a
    placement other than the paper's lists the three gyros' angles.
    """
    g1 = tuple(float(v) for v in o.theta1_deg)
    g2 = tuple(float(v) for v in o.theta2_deg)
    th3 = ", ".join(f"{v:.3f}" for v in o.theta3_deg)
    conv = {PAPER_GYRO1_DEG: "physical convention", PAPER_PRINTED_GYRO1_DEG: "paper-printed convention"}.get(g1)
    if conv is not None and g2[1:] == (0.0, 90.0):
        return f"theta21 = {g2[0]:g} deg, theta3 = ({th3}) deg, {conv}"
    fmt = ", ".join
    return (f"gyro 1 at ({fmt(f'{v:g}' for v in g1)}) deg, gyro 2 at ({fmt(f'{v:g}' for v in g2)}) deg, "
            f"gyro 3 at ({th3}) deg")


@dataclass(frozen=True, eq=False)
class Setup:
    """What was simulated (:func:`~gyroblock.simulation.simulator.simulate`'s checked arguments).

    Attributes
    ----------
    orientation, params : BlockOrientation, (3,) GyroParams
        The true block and gyros.
    onboard_orientation, onboard_params : BlockOrientation, (3,) GyroParams
        What the onboard computer believes them to be; (2) is written with these.
    profile : Profile
        The angular velocity w(t).
    x0 : (3,) rad/s
        x(0) of the onboard algorithm.
    rtol, atol : float
        CVODES tolerances (atol per rad/s of the signal).
    """

    orientation: BlockOrientation
    params: tuple[GyroParams, GyroParams, GyroParams]
    onboard_orientation: BlockOrientation
    onboard_params: tuple[GyroParams, GyroParams, GyroParams]
    profile: Profile
    x0: np.ndarray
    rtol: float
    atol: float


@dataclass(frozen=True, eq=False)
class Signals:
    """The trajectories on the output grid: one row per output time (n,), read-only arrays.

    One column per body axis j (x, omega) or per gyro i (beta, Q, x_classic).

    Attributes
    ----------
    t : (n,) s
    x : (n, 3) rad/s
        Onboard estimate, solution of the inverse problem (2).
    omega, domega : (n, 3) rad/s, rad/s^2
        The true angular velocity w(t) and w'(t) (w' without the impulse at t = 0).
    beta, dbeta, ddbeta : (n, 3) rad, rad/s, rad/s^2
        Gimbal angles of the gyros and their derivatives (exact signals from (1)).
    Q : (n, 3)
        Feedback moments (units of H times rad/s).
    x_classic : (n, 3) rad/s
        Classic readings ``-Q_i / H_i``.
    omega_input : (n, 3) rad/s
        True rates about the gyros' input axes, ``n^i_2 . w``.
    x_classic_steady : (3,) rad/s
        Classic readings at the gyros' exact steady state (step profiles; NaN otherwise).
    """

    t: np.ndarray
    x: np.ndarray
    omega: np.ndarray
    domega: np.ndarray
    beta: np.ndarray
    dbeta: np.ndarray
    ddbeta: np.ndarray
    Q: np.ndarray
    x_classic: np.ndarray
    omega_input: np.ndarray
    x_classic_steady: np.ndarray

    @property
    def t_end(self) -> float:
        """The simulated span, s."""
        return float(self.t[-1])

    @property
    def error(self) -> np.ndarray:
        """x - w, (n, 3) rad/s."""
        return self.x - self.omega


@dataclass(frozen=True, eq=False)
class Measures:
    """The metrics of the response (defined in :mod:`gyroblock.simulation.metrics`); NaN where undefined.

    For a step they are located as events of the trajectory (not read off the output grid), so
    they do not depend on ``n_points`` nor, once x has settled, on ``t_end``. Metrics of x exist
    for the outcomes ``"converged"`` and ``"not_settled"`` only.

    Attributes
    ----------
    peak_deviation_pct : (3,) %
        ``max_t (x_j - w_j)/w_j * 100``, signed (negative when x_j never passes w_j).
    peak_time_s : (3,) s
        Where the peak deviation is reached.
    overshoot_pct, overshoot_mean_pct : (3,), float
        Overshoot ``OS_j = max(0, peak deviation)`` and its mean, %.
    settling_time_s, settling_time_2pct_s : (3,) s
        Of x_j, 5 % and 2 % bands.
    gyro_settling_time_s, gyro_settling_time_2pct_s : (3,) s
        Of the classic readings x*_i, 5 % and 2 % bands around their steady state.
    settling_ratio, settling_ratio_2pct : float
        ``max gyro settling / max settling of x``.
    static_error_pct, classic_error_pct : (3,) %
        Signed; of x at t_end, of the classic readings at their steady state
        (:mod:`gyroblock.simulation.simulator`'s docstring).
    metric_points : int
        Points of the grid on which the step metrics were located (the output grid, or a finer
        one where the output grid does not resolve the block's modes).
    """

    peak_deviation_pct: np.ndarray
    peak_time_s: np.ndarray
    overshoot_pct: np.ndarray
    overshoot_mean_pct: float
    settling_time_s: np.ndarray
    settling_time_2pct_s: np.ndarray
    gyro_settling_time_s: np.ndarray
    gyro_settling_time_2pct_s: np.ndarray
    settling_ratio: float
    settling_ratio_2pct: float
    static_error_pct: np.ndarray
    classic_error_pct: np.ndarray
    metric_points: int = 0


@dataclass(frozen=True, eq=False)
class Verdict:
    """How the run ended (:func:`~gyroblock.simulation.verdict.verdict`) and the stability behind it.

    Attributes
    ----------
    outcome : str
        One of :data:`~gyroblock.simulation.verdict.OUTCOMES`: ``"converged"`` (x reached w: within
        the 5 % band at t_end), ``"not_settled"`` (converging, still outside the 5 % band at t_end),
        ``"too_short"`` (t_end shorter than :data:`~gyroblock.simulation.metrics.JUDGE_TIME_CONSTANTS`
        time constants of the slowest mode and x not yet in the band: nothing to judge),
        ``"other_equilibrium"`` (x converged to an equilibrium of (2) other than w, see
        ``equilibrium``), ``"unstable_equilibrium"`` (x = w is an unstable equilibrium of the full
        model at the gyros' steady state, see ``modes``, although F is stable: x leaves it),
        ``"diverged"`` (F unstable, integration failed, non-finite values, or |x - w| grew with
        no equilibrium in reach).
    status : str
        ``"ok"``, or what happened, with the numbers (one text per outcome).
    eigenvalues : (3,) complex, 1/s
        Of the onboard model's linearized inverse problem (4) (``linearized_F_t``).
    stable : bool
        All eigenvalues in the open left half-plane.
    equilibrium : (3,) rad/s
        The equilibrium of (2) that x approaches at t_end (Newton from x(t_end), step profiles);
        NaN where none was found.
    modes : (m,) complex, 1/s
        Eigenvalues of the linearization of gyros (1) + algorithm (2) at the steady state
        (beta = beta_ss, x = w) of a step; unlike ``eigenvalues`` (F at beta = 0, without the B
        term) they include the gimbal angles and the B term at x = w. Empty for other profiles.
    """

    outcome: str
    status: str
    eigenvalues: np.ndarray
    stable: bool
    equilibrium: np.ndarray
    modes: np.ndarray

    @property
    def diverged(self) -> bool:
        """``outcome == "diverged"``."""
        return self.outcome == "diverged"


@dataclass(frozen=True, eq=False)
class Simulation:
    """Result of :func:`~gyroblock.simulation.simulator.simulate`: setup, signals, measures and verdict.

    Attributes
    ----------
    setup : Setup
        The true and onboard blocks, the profile w(t), x0 and the tolerances.
    signals : Signals
        The trajectories on the output grid (t, x, omega, beta, Q, classic readings, ...).
    measures : Measures
        Overshoots, settling times, settling ratios, static and classic errors.
    verdict : Verdict
        Outcome, status, F's eigenvalues and stability, equilibrium, modes.
    wall_time_s : float
        Wall-clock time of the integration over the output grid (not the metrics' events).

    Every attribute of the four groups is also a read-only property of the simulation, the
    shorthand used throughout (``s.overshoot_pct``, ``s.settling_time_s``, ``s.settling_ratio``,
    ``s.static_error_pct``, ``s.classic_error_pct``, ``s.outcome``, ``s.status``, ``s.x``,
    ``s.t_end``, ``s.orientation``, ...): each reads its group and is documented there.
    """

    setup: Setup
    signals: Signals
    measures: Measures
    verdict: Verdict
    wall_time_s: float = field(default=float("nan"))

    def metrics(self) -> dict[str, Any]:
        """The metrics as a flat dict (one row of a table).

        Keys ``sigma_j_pct`` / ``sigma_mean_pct`` are the overshoots OS_j and their mean (the
        paper's sigma); the other keys are named like the attributes.
        """
        m, v = self.measures, self.verdict
        out: dict[str, Any] = {}
        for j in range(3):
            out[f"sigma_{j + 1}_pct"] = m.overshoot_pct[j]
        out["sigma_mean_pct"] = m.overshoot_mean_pct
        for name in _PER_AXIS_METRICS:
            a = getattr(m, name)
            for j in range(3):
                out[f"{name}_{j + 1}"] = a[j]
        out["settling_ratio"] = m.settling_ratio
        out["settling_ratio_2pct"] = m.settling_ratio_2pct
        out["slowest_decay_rate_1_s"] = float(-np.max(v.eigenvalues.real))
        out["stable"] = v.stable
        out["diverged"] = v.diverged
        out["outcome"] = v.outcome
        out["status"] = v.status
        return out

    def summary(self) -> str:
        """A few lines: the block, the input, the outcome and the main metrics."""
        setup, sig, m, v = self.setup, self.signals, self.measures, self.verdict
        p = setup.profile
        what = (f"step of w = ({', '.join(f'{a:g}' for a in p.step_rad_s)}) rad/s" if p.is_step else "w(t) profile")
        lines = [
            f"Simulation: {describe_orientation(setup.orientation)}",
            f"  {what}, t_end = {sig.t_end:g} s, {sig.t.size} output points, rtol {setup.rtol:g}, atol {setup.atol:g}",
            f"  outcome: {v.outcome}; status: {v.status}",
        ]
        if np.any(np.isfinite(m.overshoot_pct)):
            lines.append("  overshoot OS_j (%): " + ", ".join(f"{a:.3g}" for a in m.overshoot_pct)
                         + f" (mean {m.overshoot_mean_pct:.3g})")
        if np.any(np.isfinite(m.settling_time_s)):
            lines.append("  settling x_j 5 % (ms): " + ", ".join(f"{a * 1e3:.3g}" for a in m.settling_time_s)
                         + f"; gyros / x: {m.settling_ratio:.3g}")
        if np.any(np.isfinite(m.classic_error_pct)):
            lines.append("  classic reading error (%): " + ", ".join(f"{a:.3g}" for a in m.classic_error_pct))
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<{self.summary()}>"

    def _repr_html_(self) -> str:
        esc = html.escape
        rows = self.summary().splitlines()
        body = "".join(f"<li>{esc(r.strip())}</li>" for r in rows[1:])
        return f"<div><b>{esc(rows[0])}</b><ul>{body}</ul></div>"

    # ----------------------------------------------------------------------------------------
    # the shorthands: read-only properties that read the groups (documented there)

    @property
    def orientation(self) -> BlockOrientation:
        """``setup.orientation``."""
        return self.setup.orientation

    @property
    def params(self) -> tuple[GyroParams, GyroParams, GyroParams]:
        """``setup.params``."""
        return self.setup.params

    @property
    def block(self) -> Block:
        """The simulated block (:class:`gyroblock.Block`): the true orientation and gyro parameters."""
        o = self.orientation
        return Block((o.theta1_deg, o.theta2_deg, o.theta3_deg), self.params)

    @property
    def onboard_orientation(self) -> BlockOrientation:
        """``setup.onboard_orientation``."""
        return self.setup.onboard_orientation

    @property
    def onboard_params(self) -> tuple[GyroParams, GyroParams, GyroParams]:
        """``setup.onboard_params``."""
        return self.setup.onboard_params

    @property
    def profile(self) -> Profile:
        """``setup.profile``."""
        return self.setup.profile

    @property
    def x0(self) -> np.ndarray:
        """``setup.x0``."""
        return self.setup.x0

    @property
    def rtol(self) -> float:
        """``setup.rtol``."""
        return self.setup.rtol

    @property
    def atol(self) -> float:
        """``setup.atol``."""
        return self.setup.atol

    @property
    def t(self) -> np.ndarray:
        """``signals.t``."""
        return self.signals.t

    @property
    def t_end(self) -> float:
        """``signals.t_end``."""
        return self.signals.t_end

    @property
    def x(self) -> np.ndarray:
        """``signals.x``."""
        return self.signals.x

    @property
    def omega(self) -> np.ndarray:
        """``signals.omega``."""
        return self.signals.omega

    @property
    def domega(self) -> np.ndarray:
        """``signals.domega``."""
        return self.signals.domega

    @property
    def error(self) -> np.ndarray:
        """``signals.error``: x - w, (n, 3) rad/s."""
        return self.signals.error

    @property
    def beta(self) -> np.ndarray:
        """``signals.beta``."""
        return self.signals.beta

    @property
    def dbeta(self) -> np.ndarray:
        """``signals.dbeta``."""
        return self.signals.dbeta

    @property
    def ddbeta(self) -> np.ndarray:
        """``signals.ddbeta``."""
        return self.signals.ddbeta

    @property
    def Q(self) -> np.ndarray:
        """``signals.Q``."""
        return self.signals.Q

    @property
    def x_classic(self) -> np.ndarray:
        """``signals.x_classic``."""
        return self.signals.x_classic

    @property
    def omega_input(self) -> np.ndarray:
        """``signals.omega_input``."""
        return self.signals.omega_input

    @property
    def x_classic_steady(self) -> np.ndarray:
        """``signals.x_classic_steady``."""
        return self.signals.x_classic_steady

    @property
    def peak_deviation_pct(self) -> np.ndarray:
        """``measures.peak_deviation_pct``."""
        return self.measures.peak_deviation_pct

    @property
    def peak_time_s(self) -> np.ndarray:
        """``measures.peak_time_s``."""
        return self.measures.peak_time_s

    @property
    def overshoot_pct(self) -> np.ndarray:
        """``measures.overshoot_pct``."""
        return self.measures.overshoot_pct

    @property
    def overshoot_mean_pct(self) -> float:
        """``measures.overshoot_mean_pct``."""
        return self.measures.overshoot_mean_pct

    @property
    def settling_time_s(self) -> np.ndarray:
        """``measures.settling_time_s``."""
        return self.measures.settling_time_s

    @property
    def settling_time_2pct_s(self) -> np.ndarray:
        """``measures.settling_time_2pct_s``."""
        return self.measures.settling_time_2pct_s

    @property
    def gyro_settling_time_s(self) -> np.ndarray:
        """``measures.gyro_settling_time_s``."""
        return self.measures.gyro_settling_time_s

    @property
    def gyro_settling_time_2pct_s(self) -> np.ndarray:
        """``measures.gyro_settling_time_2pct_s``."""
        return self.measures.gyro_settling_time_2pct_s

    @property
    def settling_ratio(self) -> float:
        """``measures.settling_ratio``."""
        return self.measures.settling_ratio

    @property
    def settling_ratio_2pct(self) -> float:
        """``measures.settling_ratio_2pct``."""
        return self.measures.settling_ratio_2pct

    @property
    def static_error_pct(self) -> np.ndarray:
        """``measures.static_error_pct``."""
        return self.measures.static_error_pct

    @property
    def classic_error_pct(self) -> np.ndarray:
        """``measures.classic_error_pct``."""
        return self.measures.classic_error_pct

    @property
    def metric_points(self) -> int:
        """``measures.metric_points``."""
        return self.measures.metric_points

    @property
    def outcome(self) -> str:
        """``verdict.outcome``."""
        return self.verdict.outcome

    @property
    def status(self) -> str:
        """``verdict.status``."""
        return self.verdict.status

    @property
    def diverged(self) -> bool:
        """``verdict.diverged``: ``outcome == "diverged"``."""
        return self.verdict.diverged

    @property
    def eigenvalues(self) -> np.ndarray:
        """``verdict.eigenvalues``."""
        return self.verdict.eigenvalues

    @property
    def stable(self) -> bool:
        """``verdict.stable``."""
        return self.verdict.stable

    @property
    def equilibrium(self) -> np.ndarray:
        """``verdict.equilibrium``."""
        return self.verdict.equilibrium

    @property
    def modes(self) -> np.ndarray:
        """``verdict.modes``."""
        return self.verdict.modes
