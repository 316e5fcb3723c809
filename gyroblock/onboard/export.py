"""The onboard code of a block: :func:`onboard_code` (the files as text) and :func:`write_onboard_code` (into a folder).

What is exported: the estimator (a name of :data:`gyroblock.estimation.ESTIMATORS` with its tuning,
an Estimator object, the dict of :func:`gyroblock.robustness.estimator_comparison.recommend`, or
``"recommended"``: that dict computed here from a :func:`gyroblock.compare_estimators` run of the
block under the budget), on the computer of the budget (default :meth:`gyroblock.ErrorBudget.reference`,
its rate replaced by ``options.rate_hz``) that believes in the block: theta^2_1 (the J-optimal
gyro 3 there, :func:`gyroblock.design`), a :class:`gyroblock.Block` (designed first if it has free
angles) or a design result. The files (:data:`OUTPUT_FILES`): the C of
:mod:`gyroblock.onboard.csource` and ``reference_run.csv`` (:mod:`gyroblock.onboard.reference`),
written as one atomic commit into the folder (:func:`gyroblock.reports.commit.atomic_write_texts`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..block import Block, require_gyros
from ..direct_design import design
from ..direct_design.result import DesignResult
from ..error_budget import ErrorBudget, as_budget, check_rate
from ..errors import GyroblockError, InvalidParameterError
from ..estimation import Estimator, Onboard, as_estimator, make_estimator
from ..redundancy.design import RedundantDesign
from ..redundancy.onboard_n import OnboardN
from ..reports.commit import atomic_write_texts, check_writable
from ..robustness.estimator_comparison import compare_estimators, recommend
from ..robustness.recommendation import Recommendation
from ..validation import integer, options_of, positive_scalar
from .csource import FILE_NAMES, MATCH_TOLERANCE_RAD_S, c_files
from .reference import ReferenceRun, reference_run
from .steps import OnboardStep, onboard_step

__all__ = ["MAX_SAMPLES", "OUTPUT_FILES", "RECOMMENDED", "OnboardCode", "OnboardMismatchError", "OnboardOptions", "onboard_block",
           "onboard_code", "onboard_estimator", "require_match", "write_onboard_code"]

#: every file written, in order
OUTPUT_FILES = (*FILE_NAMES, "reference_run.csv")
#: the estimator argument that picks :func:`recommend`'s choice of a comparison run
RECOMMENDED = "recommended"
#: what the onboard code supports
WHAT = "the onboard code"
#: the most samples of a reference run (the example reads at most as many)
MAX_SAMPLES = 1_000_000


class OnboardMismatchError(GyroblockError, RuntimeError):
    """The CasADi step of an estimator differs from its Python ``estimate`` on the reference run: no code is
    given for it (it would compute something else than the estimator it is named after)."""


@dataclass(frozen=True)
class OnboardOptions:
    """How the onboard code is made.

    Attributes
    ----------
    rate_hz : float
        The computer's rate, Hz (> 0, finite): the step's period h = 1 / rate_hz.
    budget : ErrorBudget or None
        The errors of the reference run and the noise the filters are designed for (default
        :meth:`ErrorBudget.reference`); its rate is replaced by ``rate_hz``.
    t_end : float
        The reference run's span, s (at least 10 and at most :data:`MAX_SAMPLES` samples).
    seed, run : int
        The reference run is run ``run`` of the Monte Carlo of this seed.
    recommend_runs : int
        Runs of the comparison behind ``estimator="recommended"``.
    """

    rate_hz: float = 2000.0
    budget: ErrorBudget | None = None
    t_end: float = 0.1
    seed: int = 0
    run: int = 0
    recommend_runs: int = 20

    def __post_init__(self) -> None:
        object.__setattr__(self, "rate_hz", check_rate(self.rate_hz, allow_none=False, name="rate_hz"))
        object.__setattr__(self, "t_end", positive_scalar(self.t_end, "t_end"))
        for name in ("seed", "run"):
            object.__setattr__(self, name, integer(getattr(self, name), name, minimum=0))
        object.__setattr__(self, "recommend_runs", integer(self.recommend_runs, "recommend_runs", minimum=1))
        n = self.t_end * self.rate_hz
        if not n <= MAX_SAMPLES - 1:
            raise InvalidParameterError(f"t_end * rate_hz must be at most {MAX_SAMPLES - 1} (the reference run's samples), "
                                        f"got t_end={self.t_end!r} s, rate_hz={self.rate_hz!r} Hz")

    @property
    def resolved_budget(self) -> ErrorBudget:
        """The budget at ``rate_hz``."""
        b = ErrorBudget.reference() if self.budget is None else as_budget(self.budget)
        return b.replace(rate_hz=self.rate_hz)


@dataclass(frozen=True, eq=False)
class OnboardCode:
    """The onboard code of one block and estimator.

    Attributes
    ----------
    block : Block
    step : OnboardStep
        The CasADi step the C is generated from.
    reference : ReferenceRun
    files : mapping
        File name -> text (:data:`OUTPUT_FILES`).
    """

    block: Block
    step: OnboardStep
    reference: ReferenceRun
    files: Mapping[str, str] = field(repr=False)

    @property
    def state_bytes(self) -> int:
        """The memory of the estimator: ``sizeof(gyroblock_onboard_state)``, bytes (doubles of 8)."""
        return 8 * self.step.state_size

    @property
    def verdict(self) -> str:
        """What is true of the code, in words (an OnboardCode exists only when its step matches:
        :func:`require_match`)."""
        d = self.reference.step_deviation_rad_s
        return (f"ok: the step equals the Python estimator to {d:.1e} rad/s (at most {MATCH_TOLERANCE_RAD_S:g}) on all "
                f"{self.reference.t.size} samples")


def require_match(step: OnboardStep, ref: ReferenceRun) -> None:
    """Refuse a step that differs from its estimator on the reference run by more than
    :data:`~gyroblock.onboard.csource.MATCH_TOLERANCE_RAD_S` (:class:`OnboardMismatchError`)."""
    d = ref.step_deviation_rad_s
    if not d <= MATCH_TOLERANCE_RAD_S:
        k = int(np.argmax(np.nan_to_num(np.max(np.abs(ref.omega_step - ref.omega), axis=1), nan=np.inf)))
        raise OnboardMismatchError(
            f"the onboard step of {step.estimator.label!r} differs from its Python estimate by {d:.3g} rad/s on the "
            f"reference run (first worst at t = {ref.t[k]:g} s), more than {MATCH_TOLERANCE_RAD_S:g}: no code written")


def onboard_block(what: Any) -> Block:
    """The block the onboard computer believes in: theta^2_1 (deg; gyro 3 designed), a Block (of three
    gyros: designed if it has free angles; of 4..12: every angle given) or a design result (of
    :func:`gyroblock.design`, either kind).

    Raises
    ------
    UnsupportedBlockError
        A block of n != 3 gyros with free angles (design it first: ``gb.design(block, criterion=...)``).
    InvalidParameterError
        A bad angle, a failed design, another type.
    """
    if isinstance(what, (DesignResult, RedundantDesign)):
        if isinstance(what, DesignResult) and not what.success:
            raise InvalidParameterError(f"the design has no verified orientation ({what.status}); expected a "
                                        "successful gb.design result")
        return require_gyros(what.block, range(3, 13), WHAT, allow_free=False)
    if isinstance(what, Block):
        require_gyros(what, range(3, 13), WHAT, allow_free=what.n == 3)
        if not what.is_free:
            return what
    elif isinstance(what, bool) or not isinstance(what, (int, float)):
        raise InvalidParameterError(f"block must be theta21 in degrees, a gb.Block or a gb.design result, got {what!r}")
    d = design(what)
    return onboard_block(d)


def recommended_block(rec: Recommendation, estimator: Any, tuning: Any) -> tuple[Block, Estimator]:
    """The block to mount and the estimator of a :func:`gyroblock.recommend` result (its nine Euler
    angles, the paper's gyros; its estimator and tuning): a recommendation names both, so another
    estimator or tuning beside it is refused, as is a recommendation with nothing to mount."""
    if estimator is not None or tuning is not None:
        raise InvalidParameterError(f"a Recommendation carries its estimator and tuning: expected no estimator or "
                                    f"tuning beside it, got estimator={estimator!r}, tuning={tuning!r}")
    if rec.estimator is None or not rec.mountable:
        raise InvalidParameterError(f"the recommendation at theta21 = {rec.theta21_deg:g} deg has nothing to mount "
                                    f"({rec.mounting_verdict}); expected a mountable recommendation")
    return Block.from_euler(np.reshape(np.asarray(rec.angles_deg, float), (3, 3))), rec.estimator


def onboard_estimator(estimator: Any, tuning: Any, block: Block, options: OnboardOptions) -> Estimator:
    """The estimator exported (module docstring)."""
    if isinstance(estimator, str) and estimator == RECOMMENDED:
        if tuning is not None:
            raise InvalidParameterError(f"estimator={RECOMMENDED!r} picks its tuning: expected no tuning, got {tuning!r}")
        df = compare_estimators(block, budget=options.resolved_budget, runs=options.recommend_runs, seed=options.seed)
        estimator = recommend(df)
    if isinstance(estimator, Mapping):
        if tuning is not None or "estimator" not in estimator:
            raise InvalidParameterError("a recommendation must be recommend()'s dict (with 'estimator' and 'tuning') "
                                        f"and carries its tuning, got {dict(estimator)!r} with tuning={tuning!r}")
        t = estimator.get("tuning")
        return make_estimator(estimator["estimator"], None if t is None or math.isnan(float(t)) else float(t))
    return as_estimator(estimator, tuning)


def onboard_code(what: Any = 40.0, estimator: Any = None, tuning: Any = None,
                 options: OnboardOptions | None = None) -> OnboardCode:
    """The onboard code (C files and reference run) of ``estimator`` on the block ``what``.

    Parameters
    ----------
    what : float, Block, DesignResult or Recommendation
        The block (:func:`onboard_block`); a :func:`gyroblock.recommend` result gives the block and the
        estimator (:func:`recommended_block`).
    estimator : str, Estimator, mapping or None
        A family name (with ``tuning``), an Estimator, :func:`recommend`'s dict, ``"recommended"``, or
        None (the paper's algorithm (2)).
    tuning : float, optional
        The tuning of a named family (cutoff in Hz, q in rad^2/s^3).
    options : OnboardOptions, optional

    Raises
    ------
    InvalidParameterError
        An unknown estimator or bad tuning, a bad rate or span, a family without a step.
    UnsupportedBlockError
        A block of n != 3 gyros with free angles.
    OnboardMismatchError
        The step differs from the estimator on the reference run (:func:`require_match`).
    """
    opts = options_of(options, OnboardOptions)
    if isinstance(what, Recommendation):
        what, estimator = recommended_block(what, estimator, tuning)
    block = onboard_block(what)
    e = onboard_estimator(estimator, tuning, block, opts)
    budget = opts.resolved_budget
    computer = (Onboard(block.orientation, block.params, budget.rate_hz, budget.noise) if block.n == 3 else
                OnboardN(block, budget.rate_hz, budget.noise))
    step = onboard_step(e, computer)
    ref = reference_run(step, budget, t_end=opts.t_end, seed=opts.seed, run=opts.run)
    require_match(step, ref)
    return OnboardCode(block, step, ref, {**c_files(step), OUTPUT_FILES[-1]: ref.csv_text()})


def write_onboard_code(what: Any, out_dir: str | Path, estimator: Any = None, tuning: Any = None,
                       options: OnboardOptions | None = None) -> OnboardCode:
    """:func:`onboard_code`, its files written into ``out_dir`` as one atomic commit.

    The folder is checked (created, writable) before any work; the files are written only when
    everything is computed.
    """
    folder = check_writable(out_dir, argument="out_dir")
    code = onboard_code(what, estimator, tuning, options)
    atomic_write_texts({folder / name: text for name, text in code.files.items()})
    return code
