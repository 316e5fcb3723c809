"""The reference run of the onboard code: a simulated noisy step, the Python estimator's answer to it.

:func:`reference_run` simulates the paper's step on run ``run`` of the Monte Carlo of
:func:`gyroblock.compare_estimators` (the same engine and draws: the true block misaligned and its
gyros spread by the budget, the gyros (1) integrated by CVODES and sampled at the computer's rate,
the sensor noise of the budget added and quantized), with the computer running before the step
(``start="at_rest"``: the history :func:`~gyroblock.onboard.steps.onboard_step`'s initial state
holds). It returns the measured samples, the Python estimator's ``estimate`` of them, the true
rate, and the same samples through the CasADi step in Python (:meth:`OnboardStep.run`), with the
largest difference of the two (``step_deviation_rad_s``: rounding only, below
:data:`~gyroblock.onboard.csource.MATCH_TOLERANCE_RAD_S`).

:meth:`ReferenceRun.csv_text` is ``reference_run.csv``: columns ``t, beta1..N, Q1..N, omega1..3``
(the Python estimator) and ``omega_true1..3``; every number written with ``repr`` (17 significant
digits at most: it reads back bit for bit).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..error_budget import ErrorBudget
from ..redundancy.onboard_n import OnboardN
from ..robustness.engine import step_experiment
from ..robustness.estimator_comparison import ComparisonTrial, run_measurements
from ..robustness.experiment_n import step_experiment_n
from .steps import OnboardStep

__all__ = ["START", "ReferenceRun", "csv_columns", "reference_run"]

#: the onboard computer starts at the step from the state of ``gyroblock_onboard_init`` (at rest),
#: reading only its samples (no oracle information)
START = "at_rest"


@dataclass(frozen=True, eq=False)
class ReferenceRun:
    """One simulated, measured step and the estimator's answer (module docstring).

    Attributes
    ----------
    t : (n,) ndarray
        Sample times ``k h``, s.
    beta, Q : (n, N) ndarray
        Measured samples (rad; units of Q).
    omega : (n, 3) ndarray
        The Python estimator's estimate, rad/s.
    omega_true : (n, 3) ndarray
        The true rate of the simulated block, rad/s.
    omega_step : (n, 3) ndarray
        The CasADi step in Python on the same samples, rad/s.
    """

    t: np.ndarray
    beta: np.ndarray
    Q: np.ndarray
    omega: np.ndarray
    omega_true: np.ndarray
    omega_step: np.ndarray

    @property
    def step_deviation_rad_s(self) -> float:
        """max |omega_step - omega| over the samples and axes, rad/s (inf where only one is finite)."""
        both = np.isfinite(self.omega) & np.isfinite(self.omega_step)
        same = both | (np.isnan(self.omega) & np.isnan(self.omega_step)) | (self.omega == self.omega_step)
        if not same.all():
            return float("inf")
        return float(np.max(np.abs(self.omega_step - self.omega), where=both, initial=0.0))

    def csv_text(self) -> str:
        """``reference_run.csv`` (module docstring)."""
        n = self.beta.shape[1]
        data = np.column_stack([self.t, self.beta, self.Q, self.omega, self.omega_true])
        lines = [",".join(csv_columns(n))]
        lines += [",".join(repr(float(v)) for v in row) for row in data]
        return "\n".join(lines) + "\n"


def csv_columns(n_gyros: int) -> list[str]:
    """The columns of ``reference_run.csv`` for a block of ``n_gyros`` gyros."""
    return (["t"] + [f"beta{i + 1}" for i in range(n_gyros)] + [f"Q{i + 1}" for i in range(n_gyros)]
            + [f"omega{j + 1}" for j in range(3)] + [f"omega_true{j + 1}" for j in range(3)])


def reference_run(step: OnboardStep, budget: ErrorBudget, *, t_end: float = 0.1, seed: int = 0, run: int = 0
                  ) -> ReferenceRun:
    """Run ``run`` of the step experiment of ``budget`` on the step's block, its estimate and the step's.

    Parameters
    ----------
    step : OnboardStep
        The estimator and the computer (its nominal block is the simulated block's nominal one).
    budget : ErrorBudget
        The errors (misalignment, parameter spread, noise) and the rate, which must be the step's.
    t_end : float
        The span, s (whole samples; at least 10).
    seed, run : int
        The Monte Carlo's seed and the run (its draws: those of :func:`gyroblock.compare_estimators`).
    """
    ob, e = step.onboard, step.estimator
    if isinstance(ob, OnboardN):  # a block of n gyros: its experiment (per-gyro draws)
        exp: Any = step_experiment_n(ob.block, budget, seed=seed, inverse=ob.inverse,
                                     output_axes=e.integrates_inverse_problem, t_end=t_end, start=START)
    else:
        exp = step_experiment(None, None, budget, seed=seed, output_axes=e.integrates_inverse_problem,
                              orientation=ob.orientation, params=ob.params, t_end=t_end, start=START)
    sim, _, noisy, truth = run_measurements(ComparisonTrial(exp, (e,)), run)
    omega = np.asarray(exp.onboard.estimate(e, noisy), float)
    # the truth's times (the simulation's grid, as compare_estimators judges): the computer's own k h
    # differ from them by rounding, enough to move a sample across the steady window's edge
    return ReferenceRun(np.asarray(truth.t, float), np.asarray(noisy.beta, float), np.asarray(noisy.Q, float), omega,
                        np.asarray(sim.omega, float), step.run(noisy.beta, noisy.Q))
