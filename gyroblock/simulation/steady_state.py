"""The block at the steady state of a step of w: the gyros' steady state, the equilibria of (2), the modes.

For a step, the gyros (1) settle (Newton on (1) with the final w) and the onboard algorithm (2),
quadratic in x through its B term, has equilibria near w and near x(t_end)
(:func:`steady_state`, read by the verdict); the modes of (1) + (2) linearized there decide
whether x = w is stable (:func:`steady_state_modes`) and how long a span x needs to settle
(:func:`auto_t_end`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidParameterError
from ..model import linearized_F_t, param_vector, theta_rad, zero_order_vector
from ..orientation import BlockOrientation
from ..paper_data import STEP_RAD_S
from ..params import GyroParams, as_gyro_triple
from ..validation import choice
from .arguments import block_params, check_orientation
from .integrators import beta_index, gyro_steady_state, onboard_equilibrium, pack_parameters, rates_jacobian
from .profiles import Profile, as_profile
from .run import Run

__all__ = ["SteadyState", "auto_t_end", "steady_state", "steady_state_modes"]


@dataclass(frozen=True, eq=False)
class SteadyState:
    """The gyros' steady state for the final w, and the intended equilibrium of (2)."""

    z: np.ndarray
    Q: np.ndarray
    beta: np.ndarray
    x_target: np.ndarray | None  # the equilibrium of (2) reached from w (= w for an exact onboard model)
    x_end: np.ndarray | None  # the equilibrium of (2) nearest x(t_end)
    modes: np.ndarray  # eigenvalues of the linearization of (1) + (2) at (z, x_target), 1/s


def steady_state(run: Run, X: np.ndarray, prof: Profile, orders: tuple[int, int, int], P: np.ndarray,
                 gyros_ob: Sequence[GyroParams], n_gyro_params: int, rate: float, scale: float
                 ) -> SteadyState | None:
    """For a step: the gyros' steady state (Newton on (1)) and the equilibria of (2) near w and near x(t_end).

    ``rate``: the true gyros' largest H/A (1/s), ``scale``: the size of the states; the Newton
    tests are relative to both (:func:`~gyroblock.simulation.integrators.gyro_steady_state`).
    None for other profiles, or when the gyros' state at t_end is not finite or Newton fails.
    """
    nz = X.shape[0] - 3
    if not prof.is_step or not np.all(np.isfinite(X[:nz, -1])):
        return None
    wf = run.w[-1]
    ss = gyro_steady_state(orders, P, X[:nz, -1], wf, rate)
    if ss is None:
        return None
    zs, Qs = ss
    beta = zs[beta_index(orders)]
    rate_ob = gyros_ob[0].H / gyros_ob[0].A
    # the gyros do not depend on x: their steady state exists even when (2) failed; its equilibria need x
    x_ok = run.finite and run.failed_at is None
    x_target = onboard_equilibrium(P, n_gyro_params, beta, Qs, wf, rate_ob, scale) if x_ok else None
    x_end = onboard_equilibrium(P, n_gyro_params, beta, Qs, run.x[-1], rate_ob, scale) if x_ok else None
    Xe = np.concatenate([zs, x_target if x_target is not None else wf])
    modes = np.linalg.eigvals(rates_jacobian(orders, prof.structure, Xe, P)) if x_ok else np.zeros(0, complex)
    return SteadyState(z=zs, Q=Qs, beta=beta, x_target=x_target, x_end=x_end, modes=modes)


def steady_state_modes(orientation: BlockOrientation, params: GyroParams | Sequence[GyroParams] | None = None,
                       amplitude: Any = STEP_RAD_S, which: str = "x") -> np.ndarray:
    """Modes of gyros (1) + algorithm (2) at the steady state of a step of w (1/s).

    The eigenvalues of their linearization at beta = beta_ss, x = w (exact onboard model): unlike
    those of F (beta = 0, no B term) they include the gimbal angles and the B term, and decide
    whether x = w is stable. The gyros do not depend on x, so the linearization is block
    triangular: ``which="x"`` gives the 3 modes of x (the eigenvalues of d(x')/dx), ``"all"``
    those of the gyros too. Empty when the gyros' steady state is not found.

    Parameters
    ----------
    orientation : BlockOrientation
    params : GyroParams or sequence of 3, optional
    amplitude : float or (3,)
        The step of w, rad/s (default the paper's 0.10472 rad/s on each axis).
    which : {"x", "all"}
    """
    choice(which, "which", ("x", "all"))
    o = check_orientation(orientation, "orientation")
    gyros = as_gyro_triple(block_params(orientation, params))
    prof = as_profile(amplitude) if not isinstance(amplitude, Profile) else amplitude
    if not prof.is_step:
        raise InvalidParameterError("amplitude must be a step (scalar or (3,) rad/s)")
    p, orders = param_vector(gyros)
    P = pack_parameters(orders, prof.structure, theta_rad(o), p, theta_rad(o), zero_order_vector(gyros), 0.0, 1.0,
                        prof.coefficients())
    wf = np.asarray(prof.step_rad_s, float)
    nz = sum(2 + ell for ell in orders)
    ss = gyro_steady_state(orders, P, np.zeros(nz), wf, max(g.H / g.A for g in gyros))
    if ss is None:
        return np.zeros(0, complex)
    J = rates_jacobian(orders, prof.structure, np.concatenate([ss[0], wf]), P)
    return np.linalg.eigvals(J[nz:, nz:] if which == "x" else J)


def auto_t_end(orientation: BlockOrientation, params: Any = None, minimum: float = 0.1, time_constants: float = 12.0,
               amplitude: Any = STEP_RAD_S) -> float:
    """A span long enough for x to settle: ``max(minimum, time_constants / slowest decay rate)`` s.

    The slowest decay rate is the smaller of ``-max Re(eig F_t)`` of the linearized inverse
    problem and ``-max Re`` of the block's modes at the steady state of the step ``amplitude``
    (:func:`steady_state_modes`; the gimbal angles and the B term can make it much slower), 1/s;
    ``minimum`` covers the gyros' own transient (about 0.06 s for the paper's gyro). Returns
    ``minimum`` for an unstable F; when x = w is unstable at the steady state, F's rate is used
    (the simulation then reports that outcome).
    """
    ev = np.linalg.eigvals(linearized_F_t(orientation, params))
    rate = -float(np.max(ev.real))
    if rate <= 0:
        return float(minimum)
    modes = steady_state_modes(orientation, params, amplitude)
    if modes.size and float(np.max(modes.real)) < 0:
        rate = min(rate, -float(np.max(modes.real)))
    return float(max(minimum, time_constants / rate))
