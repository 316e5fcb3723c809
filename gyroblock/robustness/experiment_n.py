"""The paper's step on a drawn block of n gyros: the experiment of :func:`gyroblock.compare_estimators` for n != 3.

:class:`StepExperimentN` is :class:`gyroblock.robustness.engine.StepExperiment` for a
:class:`~gyroblock.block.Block` of n gyros on a sampled computer (the
:class:`~gyroblock.redundancy.onboard_n.OnboardN` of the budget's rate and noise), with the same
interface (``draw``, ``simulate``, ``record``, ``n_samples``, ``n_pre``, ``onboard``), so the engine's
trials run it unchanged (:func:`gyroblock.robustness.engine.run_trials`: seeded per run,
executor-invariant):

* **Draws of run i** (:func:`draws_n`), from ``SeedSequence(seed, spawn_key=(i,))`` in a fixed
  order: the misalignment delta (n, 3) rad (each gyro's small rotation about its case axes,
  ``N_true^i = dcm_rad(delta_i) N^i``), the parameter factors exp(param_spread z) (n, 5) of H, A, B,
  c, kappa, then the standard normal noise of beta and Q (samples, n) each. For n = 3 these are
  the numbers of :func:`gyroblock.robustness.perturbations.draws`: run i is the same block.
* **The true gyros' response.** In (1) a gyro is coupled to the others only through w: each
  gyro's beta_i, Q_i depend on its own mounting, parameters and w(t) alone. So the n gyros are
  simulated three at a time by :func:`gyroblock.simulation.simulate_gyros` (the same CVODES
  integration, start at 0+ and classic-reading metrics as the three-gyro experiment; the last
  group filled with the first gyros, whose second copy is dropped) and their columns joined
  (:class:`ResponseN`); for n = 3 it is that simulation itself.
* **The record** of the computer's samples (the realistic start: its pre-roll at rest) is the
  engine's :class:`~gyroblock.robustness.engine.SampledRecord` with n columns.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..block import Block, refuse_angles_beside
from ..error_budget import ErrorBudget
from ..errors import InvalidParameterError, SingularOrientationError
from ..estimation import Estimator
from ..model import param_vector, theta_rad
from ..orientation import BlockOrientation, dcm_rad, euler_from_dcm
from ..paper_data import STEP_RAD_S
from ..params import GyroParams
from ..redundancy.model import InverseOptions, as_inverse_options, linearized_F_n, require_designed
from ..redundancy.onboard_n import MountingN, OnboardN
from ..simulation import simulate_gyros, step_profile
from ..simulation.integrators import steady_state_solver
from ..validation import choice, positive_scalar, vector3
from .engine import PRE_ROLL_S, STARTS, SampledRecord
from .perturbations import ARCMIN, AXES, PARAM_NAMES

__all__ = ["DrawnBlockN", "ResponseN", "StepExperimentN", "drawn_columns_n", "draws_n", "gyro_groups", "step_experiment_n", "true_block"]


def identical_gyros(block: Block) -> bool:
    """Every gyro has the same parameters (J and F of (4) are defined in tau = (H/A) t)."""
    return all(g == block.params[0] for g in block.params)


def draws_n(seed: int, i: int, n_gyros: int, sigma_mis_rad: float, param_spread: float, n_samples: int
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """All random numbers of run i of an n-gyro block, in a fixed order (module docstring).

    Returns delta (n, 3) rad, the factors (n, 5), and the noise draws of beta and Q (n_samples, n)
    (None without samples); a zero spread multiplies its draws by zero (common random numbers).
    """
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))
    delta = rng.standard_normal((n_gyros, 3)) * sigma_mis_rad
    factors = np.exp(param_spread * rng.standard_normal((n_gyros, len(PARAM_NAMES))))
    nb = rng.standard_normal((n_samples, n_gyros)) if n_samples else None
    nq = rng.standard_normal((n_samples, n_gyros)) if n_samples else None
    return delta, factors, nb, nq


def true_block(block: Block, delta: np.ndarray, factors: np.ndarray) -> Block:
    """The drawn block: gyro i turned by delta_i about its case axes (``dcm_rad(delta_i) N^i``, Euler
    angles (12) as :func:`gyroblock.robustness.perturbations.misalign`), each of its H, A, B, c, kappa
    times its factor (as :func:`~gyroblock.robustness.perturbations.perturb_params`)."""
    N = block.dcms
    angles = block.angles_deg if not np.any(delta) else tuple(
        tuple(float(a) for a in euler_from_dcm(dcm_rad(*delta[i]) @ N[i], tol=1e-8)) for i in range(block.n))
    params = tuple(g.replace(**{nm: getattr(g, nm) * float(factors[i, k]) for k, nm in enumerate(PARAM_NAMES)})
                   for i, g in enumerate(block.params))
    return Block(angles, params, block.convention)


def drawn_columns_n(delta: np.ndarray, factors: np.ndarray) -> dict[str, float]:
    """The drawn errors of a run of n gyros as table columns (the names of
    :func:`gyroblock.robustness.perturbations.drawn_columns`): ``mis_<gyro>_<out|in|spin>_arcmin``, ``d<param>_<gyro>``."""
    out: dict[str, float] = {}
    for i in range(delta.shape[0]):
        for k, ax in enumerate(AXES):
            out[f"mis_{i + 1}_{ax}_arcmin"] = float(delta[i, k] / ARCMIN)
    for i in range(factors.shape[0]):
        for k, nm in enumerate(PARAM_NAMES):
            out[f"d{nm}_{i + 1}"] = float(factors[i, k] - 1.0)
    return out


def gyro_groups(n: int) -> list[tuple[int, int, int]]:
    """The gyros simulated together, three at a time: (0, 1, 2), (3, 4, 5), ...; the last group filled
    with gyros 0, 1 (their copies are dropped)."""
    return [tuple((k + j) % n for j in range(3)) for k in range(0, n, 3)]  # type: ignore[misc]


@dataclass(frozen=True)
class DrawnBlockN:
    """The true block of one run: its draws (delta (n, 3), factors (n, 5), noise draws) and the block."""

    delta: np.ndarray
    factors: np.ndarray
    nb: np.ndarray | None
    nq: np.ndarray | None
    block: Block


@dataclass(frozen=True, eq=False)
class ResponseN:
    """The n true gyros' response on the sample grid (the columns of :class:`gyroblock.simulation.GyroResponse`
    joined): ``t`` (k,), ``omega`` (k, 3), ``beta``, ``dbeta``, ``Q``, ``x_classic`` (k, n) and
    ``gyro_settling_time_s`` (n,), ``status`` (the first group's that is not "ok", else "ok"), and the
    other classic-reading metrics (n,) of each gyro: ``gyro_settling_time_2pct_s``, ``classic_error_pct``,
    ``x_classic_steady``."""

    t: np.ndarray
    omega: np.ndarray
    beta: np.ndarray
    dbeta: np.ndarray
    Q: np.ndarray
    x_classic: np.ndarray
    gyro_settling_time_s: np.ndarray
    status: str
    gyro_settling_time_2pct_s: np.ndarray | None = None
    classic_error_pct: np.ndarray | None = None
    x_classic_steady: np.ndarray | None = None


@dataclass(frozen=True)
class StepExperimentN:
    """The paper's step on a block of n gyros drawn from a budget (module docstring; picklable).

    Attributes
    ----------
    block : Block
        The nominal block (every angle given), known on board.
    budget : ErrorBudget
        Sampled (rate_hz > 0): misalignment, spread, rate and noise.
    amplitude, t_end, start, rtol, atol, seed :
        As :class:`gyroblock.robustness.engine.StepExperiment`.
    inverse : InverseOptions
        How the computer combines the n gyros.
    """

    block: Block
    budget: ErrorBudget
    amplitude: tuple[float, float, float] = (STEP_RAD_S, STEP_RAD_S, STEP_RAD_S)
    t_end: float = 0.1
    start: str = "realistic"
    rtol: float = 1e-10
    atol: float = 1e-12
    seed: int = 0
    inverse: InverseOptions = field(default_factory=InverseOptions)

    def __post_init__(self) -> None:
        if self.budget.rate_hz is None:
            raise InvalidParameterError("budget.rate_hz is None: a block of n gyros is compared on a sampled computer; "
                                        "expected a budget with rate_hz > 0 (e.g. ErrorBudget.reference())")
        if self.start not in STARTS:
            raise InvalidParameterError(f"start must be one of {STARTS}, got {self.start!r}")

    @property
    def sampled(self) -> bool:
        return True

    @property
    def params(self) -> tuple[GyroParams, ...]:
        """The nominal gyros."""
        return self.block.params

    @property
    def orientation(self) -> MountingN:
        """The nominal mounting (its angles, DCMs and axes)."""
        return self.onboard.orientation

    @property
    def n_samples(self) -> int:
        """Samples of a run after the step."""
        return round(self.t_end * self.budget.rate_hz) + 1

    @property
    def n_pre(self) -> int:
        """The computer's samples before the step (realistic start)."""
        return round(PRE_ROLL_S * self.budget.rate_hz) if self.start == "realistic" else 0

    @property
    def onboard(self) -> OnboardN:
        """The onboard computer: the nominal block with the budget's rate and noise."""
        return OnboardN(self.block, self.budget.rate_hz, self.budget.noise, self.inverse)

    def size_text(self) -> str:
        """The size of a run in words, for the messages."""
        return f"{self.n_samples} samples of {self.block.n} gyros a run at rate_hz={self.budget.rate_hz:g}, " \
               f"t_end={self.t_end:g}"

    def draw(self, i: int) -> DrawnBlockN:
        """Run i's draws and its true block."""
        b = self.budget
        delta, factors, nb, nq = draws_n(self.seed, i, self.block.n, b.misalignment_arcmin * ARCMIN, b.param_spread,
                                         self.n_samples + self.n_pre)
        return DrawnBlockN(delta, factors, nb, nq, true_block(self.block, delta, factors))

    def simulate(self, drawn: DrawnBlockN) -> ResponseN:
        """The true gyros' samples, simulated three at a time (module docstring)."""
        tb, n = drawn.block, drawn.block.n
        per_gyro = {"ts": "gyro_settling_time_s", "ts2": "gyro_settling_time_2pct_s", "ce": "classic_error_pct",
                    "xs": "x_classic_steady"}
        cols: dict[str, list[Any]] = {k: [None] * n for k in ("beta", "dbeta", "Q", "x_classic", *per_gyro)}
        first, status = None, "ok"
        for grp in gyro_groups(n):
            o = BlockOrientation(*(tb.angles_deg[j] for j in grp))
            r = simulate_gyros(o, [tb.params[j] for j in grp], step_profile(self.amplitude), self.t_end,
                               n_points=self.n_samples, rtol=self.rtol, atol=self.atol,
                               onboard_params=[self.block.params[j] for j in grp])
            first = first or r
            if status == "ok" and r.status != "ok":
                status = r.status
            for c, j in enumerate(grp):
                if cols["beta"][j] is None:
                    for key, arr in (("beta", r.beta), ("dbeta", r.dbeta), ("Q", r.Q), ("x_classic", r.x_classic)):
                        cols[key][j] = np.asarray(arr[:, c], float)
                    for key, attr in per_gyro.items():
                        cols[key][j] = float(getattr(r, attr)[c])
        stack = {k: np.column_stack(cols[k]) for k in ("beta", "dbeta", "Q", "x_classic")}
        return ResponseN(np.asarray(first.t, float), np.asarray(first.omega, float), stack["beta"], stack["dbeta"],
                         stack["Q"], stack["x_classic"], np.array(cols["ts"]), status, np.array(cols["ts2"]),
                         np.array(cols["ce"]), np.array(cols["xs"]))

    def record(self, drawn: DrawnBlockN, response: ResponseN) -> SampledRecord:
        """What the computer reads of ``response`` (its start: :data:`gyroblock.robustness.engine.STARTS`)."""
        n = self.block.n
        pre = np.zeros((self.n_pre, n))
        d0 = np.asarray(response.dbeta[0], float) if self.start == "oracle" else None
        return SampledRecord(response.t, np.vstack([pre, response.beta]), np.vstack([pre, response.Q]),
                             response.omega, response.x_classic, self.n_pre, d0)

    def steady_beta(self) -> np.ndarray:
        """beta (n,) of the nominal gyros (1) at their steady state for the step's final rate (Newton from
        rest, as :func:`gyroblock.robustness.estimator_comparison.steady_beta`), rad."""
        out = np.empty(self.block.n)
        for grp in gyro_groups(self.block.n):
            o = BlockOrientation(*(self.block.angles_deg[j] for j in grp))
            p, orders = param_vector([self.block.params[j] for j in grp])
            zs, _ = steady_state_solver(orders)(np.zeros(sum(2 + ell for ell in orders)),
                                                np.concatenate([theta_rad(o), p, np.asarray(self.amplitude, float)]))
            zs = np.asarray(zs.full()).ravel()
            idx = np.cumsum([0] + [2 + ell for ell in orders])[:-1]
            out[list(grp)] = zs[idx]
        return out

    def theories(self, estimators: Sequence[Estimator]) -> list[tuple[float, float]]:
        """(the Lyapunov noise RMS at the step's steady state, the bandwidth) of each estimator on the
        computer, NaN where they do not exist (an unstable scheme, a Riccati equation without solution)."""
        ob, beta0, w0 = self.onboard, self.steady_beta(), np.asarray(self.amplitude, float)
        out = []
        for e in estimators:
            lyap, bw = float("nan"), float("nan")
            try:
                lyap = ob.noise_rms_rad_s(e, beta0, w0)
            except (ValueError, ArithmeticError):
                pass
            try:
                bw = ob.bandwidth_hz(e)
            except (ValueError, ArithmeticError):
                pass
            out.append((lyap, bw))
        return out


def step_experiment_n(block: Block, budget: ErrorBudget, *, seed: int, inverse: InverseOptions | None = None,
                      params: Any = None, amplitude: Any = STEP_RAD_S, t_end: Any = 0.1, start: str = "realistic",
                      rtol: float = 1e-10, atol: float = 1e-12, output_axes: bool = True, **placement: Any
                      ) -> StepExperimentN:
    """The checked experiment on a block of n gyros (the arguments of :func:`gyroblock.robustness.engine.step_experiment`;
    ``output_axes``: the call integrates (2), so L M must be regular).

    Raises
    ------
    InvalidParameterError
        A continuous budget, a placement given beside the block (``orientation``, ``gyro1_deg``), a bad
        start, span or amplitude, fewer than 10 samples.
    UnsupportedBlockError
        Free angles.
    SingularOrientationError
        (2) of the nominal block cannot be solved for x' (L M singular) or its input axes do not span
        the body frame (the least-squares reading has no solution).
    """
    refuse_angles_beside("theta21_deg", **placement)
    b = require_designed(block, "the Monte Carlo's block")
    if params is not None:
        b = Block(b.angles_deg, params, b.convention)
    if budget.rate_hz is None:
        raise InvalidParameterError("budget.rate_hz is None: a block of n gyros is compared on a sampled computer; "
                                    "expected a budget with rate_hz > 0 (e.g. ErrorBudget.reference())")
    T = positive_scalar(t_end, "t_end")
    if budget.rate_hz * T < 10:
        raise InvalidParameterError(f"budget.rate_hz * t_end must be >= 10 samples, got rate_hz={budget.rate_hz!r}, "
                                    f"t_end={T!r}")
    choice(start, "start", STARTS)
    opts = as_inverse_options(inverse)
    if output_axes and identical_gyros(b):
        linearized_F_n(b, opts)  # (2) is solved for x' with L M: regular, or a named error
    if np.linalg.matrix_rank(b.input_axes) < 3:
        raise SingularOrientationError(f"block: the {b.n} gyros' input axes do not span the body frame (rank "
                                       f"{np.linalg.matrix_rank(b.input_axes)} < 3); expected three independent axes")
    return StepExperimentN(b, budget, vector3(amplitude, "amplitude"), round(T * budget.rate_hz) / budget.rate_hz,
                           start, float(rtol), float(atol), seed, opts)
