"""Robustness of a block orientation: what the paper's exact onboard computer does not have.

Modules, in the order of the data flow:

* :mod:`~gyroblock.robustness.perturbations` — mounting misalignment and parameter mismatch,
  drawn with a seeded generator;
* :mod:`~gyroblock.robustness.engine` — the chunked-trials engine: the paper's step on blocks
  drawn from a budget, run after run on any executor;
* :mod:`~gyroblock.robustness.trials` — :func:`monte_carlo` of the paper's step over those
  errors, sensor noise and a sampled onboard computer;
* :mod:`~gyroblock.robustness.sensitivity` — first-order theory: static-error sensitivity,
  noise amplification;
* :mod:`~gyroblock.robustness.comparison` — the candidate orientations compared side by side;
* :mod:`~gyroblock.robustness.scenario` — the scenario-robust design and the J-noise Pareto front;
* :mod:`~gyroblock.robustness.experiment_n` — the step experiment on a drawn block of n gyros
  (per-gyro draws, the gyros simulated three at a time, the n-gyro onboard computer);
* :mod:`~gyroblock.robustness.estimator_comparison` — the onboard estimators compared under an
  error budget (:func:`compare_estimators`, for three gyros or n), their trade-off and the designer's goals;
* :mod:`~gyroblock.robustness.noise_design` — orientations designed for noise: the J-noise front
  of the transient+noise criterion, and the orientation's weight for the Kalman filter;
* :mod:`~gyroblock.robustness.estimator_tuning` — an estimator's tuning as a continuous variable,
  on runs drawn once;
* :mod:`~gyroblock.robustness.estimator_front` — a block's front of settling time against p95
  total error over estimators and tunings (:func:`estimator_frontier`);
* :mod:`~gyroblock.robustness.recommendation` — what to build: the orientation, the estimator and
  its tuning, and their numbers (:func:`recommend_block`, ``gb.recommend``);
* :mod:`~gyroblock.robustness.front_design` — gyro 3 oriented for the regulated Kalman filter's
  front (:func:`~gyroblock.robustness.front_design.front_design`: least p95 total error at a
  settling target, F kept fast).
"""

from .estimator_comparison import compare_estimators, goals, recommend, tradeoff
from .noise_design import kalman_orientation_study, noise_pareto
from .comparison import Candidate, candidates, compare_candidates, make_candidate, recommendation_table, summarize
from .perturbations import ARCMIN, PARAM_NAMES, misalign, perturb_params
from .scenario import RobustDesign, pareto_front, robust_design
from .sensitivity import Sensitivity, noise_amplification, static_error_sensitivity, steady_static_errors
from .engine import STARTS, StepExperiment
from .estimator_front import EstimatorFrontier, FrontierPoint, estimator_frontier
from .estimator_tuning import RunSet, TuningResult, tune
from .front_design import FrontDesign, FrontDesignOptions
from .recommendation import Recommendation, recommendation_rows
from .recommendation import recommend as recommend_block
from .trials import STEADY_FRACTION, MonteCarloTrial, monte_carlo, run_one

__all__ = [
    "ARCMIN", "PARAM_NAMES", "compare_estimators", "goals", "kalman_orientation_study", "noise_pareto", "recommend",
    "tradeoff", "STARTS", "STEADY_FRACTION", "Candidate", "MonteCarloTrial", "RobustDesign", "Sensitivity", "StepExperiment",
    "candidates", "compare_candidates", "make_candidate", "misalign", "monte_carlo", "noise_amplification",
    "pareto_front", "perturb_params", "recommendation_table", "robust_design", "run_one", "static_error_sensitivity",
    "steady_static_errors", "summarize", "EstimatorFrontier", "FrontierPoint", "Recommendation", "RunSet",
    "FrontDesign", "FrontDesignOptions",
    "TuningResult", "estimator_frontier", "recommend_block", "recommendation_rows", "tune",
]
