"""The direct design: the block orientation as the free variable of a CasADi NLP solved by IPOPT.

Sibling of the paper's route (:mod:`gyroblock.paper_method`): both minimize criterion (8) of the
linearized inverse problem; the NLP does it over the Euler angles directly, with stability and
conditioning as constraints, so it also works where the LQR gain is not realizable.

Modules, in the order of the data flow:

* :mod:`~gyroblock.direct_design.nlp` — the NLP, its IPOPT and sqpmethod solvers, built once;
* :mod:`~gyroblock.direct_design.problem` — :class:`DesignProblem` and :class:`DesignOptions`;
* :mod:`~gyroblock.direct_design.solve` — solves, independent verification, the equal-J orientations;
* :mod:`~gyroblock.direct_design.starts` — start grids screened in batch, phase 1;
* :mod:`~gyroblock.direct_design.tiebreak` — one optimum among orientations of equal J;
* :mod:`~gyroblock.direct_design.result` — :class:`DesignResult`;
* :mod:`~gyroblock.direct_design.continuation` — optima continued from one theta^2_1 to another;
* :mod:`~gyroblock.direct_design.search` — the design at one theta^2_1: strategies in order, their record;
* :mod:`~gyroblock.direct_design.designer` — :func:`design` (gyro 3, joint, six angles);
* :mod:`~gyroblock.direct_design.sweeps` — :func:`sweep` and :func:`conditioning_tradeoff`.
"""

from .designer import design
from .nlp import FREE_SETS, SOLVER_KIND
from .problem import DEFAULT_MIN_SV_FREE, DesignOptions, DesignProblem
from .result import DesignResult, NoDesignError
from .starts import batch_cost, stable_start_grid
from .sweeps import ILL_CONDITIONED_SIGMA, SWEEP_COLUMNS, conditioning_tradeoff, sweep
from .tiebreak import EQUAL_J_RTOL

__all__ = [
    "DEFAULT_MIN_SV_FREE", "EQUAL_J_RTOL", "FREE_SETS", "ILL_CONDITIONED_SIGMA", "SOLVER_KIND",
    "SWEEP_COLUMNS", "DesignOptions", "DesignProblem", "DesignResult", "NoDesignError", "batch_cost",
    "conditioning_tradeoff", "design", "stable_start_grid", "sweep",
]
