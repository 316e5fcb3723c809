"""The paper's method: Riccati equations (9), Sylvester's criterion and the closed form (10)-(12).

Kept as an independent cross-check of the direct NLP (:mod:`gyroblock.direct_design`), its
sibling: both start from the reduced system (7) of :mod:`gyroblock.model` and share the matrix
equations of :mod:`gyroblock.matrix_equations`. The two sign conventions ("physical", the
default, and "paper-printed", which reproduces the printed numbers) are placements plus weights,
see :mod:`gyroblock.conventions`.

:func:`paper_route` runs the method at one theta^2_1; :func:`band_scan` runs it over a grid and
:func:`realizable_intervals` reads off where the LQR gain is exactly realizable by an orthonormal
N^3 (the paper's band 140..220 deg in the paper-printed convention).

The package, by concept:

* :mod:`~gyroblock.paper_method.riccati` — the Riccati equations (9): right-hand side, ODE and
  ARE solutions, the LQR gain;
* :mod:`~gyroblock.paper_method.closed_form` — the closed form (10)-(12): every branch
  (:class:`Branch`), its order and table;
* :mod:`~gyroblock.paper_method.route` — :func:`paper_route` (:class:`PaperRouteResult`) and
  :func:`lqr_point` (:class:`LqrPoint`);
* :mod:`~gyroblock.paper_method.orientations` — :func:`evaluate_orientation` and
  :func:`closed_form_design`;
* :mod:`~gyroblock.paper_method.scans` — :func:`band_scan`, :func:`realizable_intervals`,
  :func:`realizable_bands`.
"""

# BRANCH_TOL is public here as before, though not in __all__
from .closed_form import BRANCH_TOL, Branch, branch_table, closed_form_branches  # noqa: F401
from .orientations import ClosedFormDesign, OrientationCheck, closed_form_design, evaluate_orientation
from .riccati import lqr_gain, riccati_are_solution, riccati_ode_solution, riccati_rhs
from .route import LqrPoint, PaperRouteResult, lqr_point, paper_route
from .scans import band_scan, realizable_bands, realizable_intervals

__all__ = [
    "riccati_rhs",
    "riccati_ode_solution",
    "riccati_are_solution",
    "lqr_gain",
    "Branch",
    "closed_form_branches",
    "PaperRouteResult",
    "paper_route",
    "LqrPoint",
    "lqr_point",
    "OrientationCheck",
    "evaluate_orientation",
    "ClosedFormDesign",
    "closed_form_design",
    "band_scan",
    "realizable_intervals",
    "realizable_bands",
    "branch_table",
]

# The public functions keep the package as their home (``__module__``), as when it was a single
# module: whatever names a function by its module (the "design" parameter of a step-response
# table, the title of Fig. 2) reads the same as before. The classes keep their defining modules.
for _name in __all__:
    if callable(globals()[_name]) and not isinstance(globals()[_name], type):
        globals()[_name].__module__ = __name__
del _name
