"""The direct design: the block orientation as the free variable of a CasADi NLP solved by IPOPT.

Sibling of the paper's route (:mod:`gyroblock.paper_method`): both minimize criterion (8) of the
linearized inverse problem; the NLP does it over the Euler angles directly, with stability and
conditioning as constraints, so it also works where the LQR gain is not realizable.

Modules, in the order of the data flow:

* :mod:`~gyroblock.direct_design.nlp` — the NLP and its IPOPT solvers, built once;
* :mod:`~gyroblock.direct_design.problem` — :class:`DesignProblem` and :class:`DesignOptions`;
* :mod:`~gyroblock.direct_design.starts` — start grids screened in batch, phase 1;
* :mod:`~gyroblock.direct_design.solve` — solves from the starts, independent verification;
* :mod:`~gyroblock.direct_design.result` — :class:`DesignResult`;
* :mod:`~gyroblock.direct_design.continuation` — one theta^2_1, and warm starts along theta^2_1;
* :mod:`~gyroblock.direct_design.designer` — :func:`design` (gyro 3, joint, six angles);
* :mod:`~gyroblock.direct_design.sweeps` — :func:`sweep` and :func:`conditioning_tradeoff`.
"""

from .designer import SWEEP_BLOCK, design
from .nlp import FREE_SETS, SOLVER_KIND
from .problem import DEFAULT_MIN_SV_FREE, DesignOptions, DesignProblem
from .result import DesignResult
from .starts import batch_cost, stable_start_grid
from .sweeps import SWEEP_COLUMNS, conditioning_tradeoff, sweep

__all__ = [
    "DEFAULT_MIN_SV_FREE", "FREE_SETS", "SOLVER_KIND", "SWEEP_BLOCK", "SWEEP_COLUMNS", "DesignOptions", "DesignProblem",
    "DesignResult", "batch_cost", "conditioning_tradeoff", "design", "stable_start_grid", "sweep",
]
