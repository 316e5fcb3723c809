"""The onboard computer's code: an estimator as dependency-free C99, generated from its CasADi model.

* :mod:`~gyroblock.onboard.steps` — one sample of each estimator family as one CasADi Function
  (the same expressions the Python estimator evaluates; one builder per family);
* :mod:`~gyroblock.onboard.csource` — that Function as C: CasADi's code generation and the
  ``gyroblock_onboard_init`` / ``gyroblock_onboard_step`` interface, an example and a Makefile;
* :mod:`~gyroblock.onboard.reference` — the reference run: a simulated noisy step and the Python
  estimator's answer (``reference_run.csv``);
* :mod:`~gyroblock.onboard.export` — :func:`onboard_code` and :func:`write_onboard_code` (the
  ``gyroblock onboard-c`` command).
"""

from .csource import COMPILE_FLAGS, FILE_NAMES, MATCH_TOLERANCE_RAD_S, c_files, casadi_code
from .export import (
    OUTPUT_FILES,
    RECOMMENDED,
    OnboardCode,
    OnboardMismatchError,
    OnboardOptions,
    onboard_block,
    onboard_code,
    onboard_estimator,
    require_match,
    write_onboard_code,
)
from .reference import ReferenceRun, csv_columns, reference_run
from .steps import STEP_BUILDERS, OnboardStep, StatePart, onboard_step, supported_families

__all__ = [
    "COMPILE_FLAGS", "FILE_NAMES", "MATCH_TOLERANCE_RAD_S", "OUTPUT_FILES", "RECOMMENDED", "STEP_BUILDERS",
    "OnboardCode", "OnboardMismatchError", "OnboardOptions", "OnboardStep", "ReferenceRun", "StatePart", "c_files", "casadi_code",
    "csv_columns", "onboard_block", "onboard_code", "onboard_estimator", "onboard_step", "reference_run",
    "require_match", "supported_families", "write_onboard_code",
]
