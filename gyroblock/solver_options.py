"""IPOPT options and return statuses shared by every NLP of the package; interrupts in solvers.

The design NLP (:mod:`gyroblock.direct_design`), its phase 1 and the scenario-robust NLP
(:mod:`gyroblock.robustness.scenario`) differ only in tolerances and iteration limits; the quiet
output, the no-exception-on-failure policy and the meaning of "success" are one definition here.

Every NLP solve goes through :func:`solve`, which runs it under
:func:`gyroblock.interrupts.deferred_interrupt`: IPOPT never sees a Ctrl-C (it would turn it into
a warning and another optimum); the interrupt is delivered when the solve returns.
"""

from __future__ import annotations

from typing import Any

from .interrupts import deferred_interrupt

__all__ = [
    "SUCCESS_STATUSES",
    "ipopt_options",
    "solve",
    "succeeded",
]

#: IPOPT return statuses that count as a converged solve
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

_BASE = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "error_on_fail": False,  # a failed solve is reported in the result, not raised
    "show_eval_warnings": False,  # NaN outside the stable set is a barrier, not an error
    "calc_lam_p": False,  # parameter multipliers are never used (and fail at NaN-cut iterates)
}


def ipopt_options(*, tol: float, max_iter: int, **ipopt: Any) -> dict[str, Any]:
    """The options dict of ``casadi.nlpsol(..., "ipopt", ..., opts)``.

    Parameters
    ----------
    tol : float
        ``ipopt.tol``.
    max_iter : int
        ``ipopt.max_iter``.
    **ipopt
        Further IPOPT options, without the ``ipopt.`` prefix (e.g. ``acceptable_tol=1e-7``).

    Returns
    -------
    dict
        A fresh dict (CasADi may keep a reference).
    """
    opts = dict(_BASE)
    opts["ipopt.tol"] = tol
    opts["ipopt.max_iter"] = max_iter
    opts.update({f"ipopt.{k}": v for k, v in ipopt.items()})
    return opts


def succeeded(status: str) -> bool:
    """True when an IPOPT return status is one of :data:`SUCCESS_STATUSES`."""
    return status in SUCCESS_STATUSES


def solve(solver: Any, **arguments: Any) -> tuple[dict[str, Any], str, int]:
    """Call an NLP solver: ``(solution, status, iterations)``.

    Every NLP solve of the package goes through this one function, so that what a solve
    returns, and what an interrupt during a solve does, is defined in one place.

    Parameters
    ----------
    solver : casadi.Function
        A ``casadi.nlpsol`` solver.
    **arguments
        Its inputs (``x0``, ``p``, ``lbx``, ``ubx``, ``lbg``, ``ubg``).

    Returns
    -------
    solution : dict
        The solver's outputs (``x``, ``f``, ``g``...) as 2-D numpy arrays, converted inside
        the deferral (a CasADi-to-numpy conversion is where an interrupt gets mangled).
    status : str
        IPOPT's return status.
    iterations : int

    Raises
    ------
    KeyboardInterrupt
        A SIGINT arrived during the solve (the solve's result is discarded;
        see :func:`gyroblock.interrupts.deferred_interrupt`).
    gyroblock.errors.Terminated
        A SIGTERM arrived during the solve (likewise).
    """
    with deferred_interrupt():
        sol = {k: v.full() for k, v in solver(**arguments).items()}
        stats = solver.stats()
    return sol, str(stats.get("return_status", "unknown")), int(stats.get("iter_count", 0))
