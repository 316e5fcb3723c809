"""Symbolic CasADi models of the gyro block, derived from the DCMs and equations (1)-(2).

Everything here is built once from :func:`gyroblock.orientation.dcm_rad` and the equations of the
paper, as CasADi ``Function`` objects with named inputs and outputs, and cached. The numpy
wrappers at the bottom evaluate them and return ndarrays (``.full()`` at the boundary).

Symbols
-------
theta : (9,) rad
    The Euler angles of gyros 1, 2, 3 stacked: (theta^1_1..3, theta^2_1..3, theta^3_1..3).
p : (sum of per-gyro lengths,)
    Gyro parameters stacked per gyro, see :func:`param_vector`.
z : gyro states, per gyro (beta, beta', xi_1..xi_l), stacked.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import cache
from typing import Any
from collections.abc import Sequence

import casadi as ca
import numpy as np

from .matrix_equations import lyapunov
from .errors import DesignAngleWarning, InvalidParameterError, SingularOrientationError, UncontrollableError
from .validation import angle_array_deg, angle_deg, finite_array
from .orientation import BlockOrientation, as_orientation, dcm_rad, gimbal_matrix
from .params import GyroParams, as_gyro_triple, as_weights

__all__ = [
    "param_vector",
    "regulator_realization",
    "linearized_F_function",
    "gyro_dynamics_function",
    "inverse_problem_function",
    "perturbed_motion_function",
    "proper_motion_function",
    "linearized_F",
    "linearized_F_t",
    "check_output_axes",
    "check_input_axes",
    "criterion_matrix",
    "cost_matrix",
    "ReducedSystem",
    "reduced_system",
    "controllability_rank",
    "paper_orientation",
    "gyro_param_len",
    "zero_order_vector",
    "axes_F",
    "resolve_orientation",
    "theta_rad",
    "require_controllable",
    "SINGULAR_M_TOL",
    "cross3",
    "gyro3_angles",
]

#: smallest singular value of the output-axis matrix M below which (2) is declared unsolvable
SINGULAR_M_TOL = 1e-9


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross product of two 3-vectors (numpy's ``cross`` without its general-axis overhead)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


# --------------------------------------------------------------------------------------------
# parameters


def regulator_realization(g: GyroParams) -> tuple[float, float, np.ndarray, np.ndarray]:
    """State-space realization of the regulator under (1).

    ``Q = kappa * (q0 beta + q1 beta' + r^T xi)``, ``xi' = A_c xi + e_l beta``, with
    ``kappa N(s)/D(s) = kappa (q0 + q1 s + r(s)/D(s))``, D made monic and A_c its companion
    matrix (controllable canonical form).

    Returns
    -------
    q0, q1 : float
    d : (l,) ndarray
        Monic denominator coefficients d_0..d_{l-1} (the companion matrix's last row is -d).
    r : (l,) ndarray
        Numerator coefficients of the strictly proper remainder.
    """
    den = np.asarray(g.reg_den, dtype=float)
    num = np.asarray(g.reg_num, dtype=float)
    lead = den[-1]
    den = den / lead
    num = num / lead
    # polynomial division in increasing-power coefficients
    q, r = np.polynomial.polynomial.polydiv(num, den) if len(den) > 1 else (num, np.zeros(0))
    if len(den) == 1:
        q = num  # D = 1 after normalization
    q = np.concatenate([np.atleast_1d(q), np.zeros(2)])[:2]
    ell = len(den) - 1
    r = np.concatenate([np.atleast_1d(r), np.zeros(ell)])[:ell] if ell else np.zeros(0)
    return float(q[0]), float(q[1]), den[:-1].copy(), r


def gyro_param_len(ell: int) -> int:
    """Length of one gyro's slice of the parameter vector (:func:`param_vector`) for regulator order l."""
    return 7 + 2 * ell


def param_vector(params: GyroParams | Sequence[GyroParams] | None = None) -> tuple[np.ndarray, tuple[int, int, int]]:
    """Stack three gyros' parameters for the symbolic functions.

    Per gyro: ``[H, A, B, c, kappa, q0, q1, d_0..d_{l-1}, r_0..r_{l-1}]``.

    Returns
    -------
    p : ndarray
    orders : tuple of int
        Regulator order l of each gyro (the structure key of the symbolic functions).
    """
    gyros = as_gyro_triple(params)
    parts, orders = [], []
    for g in gyros:
        q0, q1, d, r = regulator_realization(g)
        parts.append(np.concatenate([[g.H, g.A, g.B, g.c, g.kappa, q0, q1], d, r]))
        orders.append(len(d))
    return np.concatenate(parts), tuple(orders)  # type: ignore[return-value]


def _split_params(p: ca.SX, orders: tuple[int, ...]) -> list[dict[str, Any]]:
    out, k = [], 0
    for ell in orders:
        n = gyro_param_len(ell)
        v = p[k : k + n]
        out.append(
            dict(H=v[0], A=v[1], B=v[2], c=v[3], kappa=v[4], q0=v[5], q1=v[6], d=v[7 : 7 + ell], r=v[7 + ell : 7 + 2 * ell], ell=ell)
        )
        k += n
    return out


def _dcms(theta: ca.SX) -> list[ca.SX]:
    return [dcm_rad(theta[3 * i], theta[3 * i + 1], theta[3 * i + 2]) for i in range(3)]


# --------------------------------------------------------------------------------------------
# symbolic functions


@cache
def linearized_F_function() -> ca.Function:
    """Linearized proper motion (4) of identical gyros: ``y' = F y`` in tau = (H/A) t.

    ``A n^i_1 . y' + H n^i_2 . y = 0`` for i = 1, 2, 3, so ``M y' = -N_in y`` in tau and
    ``F = -M^{-1} N_in`` (rows of M: output axes, rows of N_in: input axes).

    Inputs ``theta`` (9,) rad; outputs ``F``, ``M``, ``N_in`` (3, 3).
    """
    theta = ca.SX.sym("theta", 9)
    Ns = _dcms(theta)
    M = ca.vertcat(*[N[0, :] for N in Ns])
    Nin = ca.vertcat(*[N[1, :] for N in Ns])
    F = axes_F(M, Nin)
    return ca.Function("linearized_F", [theta], [F, M, Nin], ["theta"], ["F", "M", "N_in"])


def axes_F(M: Any, N_in: Any) -> Any:
    """``F = -M^{-1} N_in``, the linearized proper motion (4) of identical gyros in tau units.

    M: output axes as rows, N_in: input axes as rows; CasADi SX/MX (``ca.solve``) or numpy
    arrays of shape (..., 3, 3) (``np.linalg.solve``).
    """
    if isinstance(M, (ca.SX, ca.MX)) or isinstance(N_in, (ca.SX, ca.MX)):
        return -ca.solve(M, N_in)
    return -np.linalg.solve(M, N_in)


def _rows_D(N: ca.SX, beta: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    D = ca.mtimes(gimbal_matrix(beta), N)  # D^i = K^i N^i
    return D[0, :].T, D[1, :].T, D[2, :].T


@cache
def gyro_dynamics_function(orders: tuple[int, int, int] = (0, 0, 0)) -> ca.Function:
    """Nonlinear gimbal dynamics (1) of the three gyros with their regulators.

    ``A_i (d^i_1 . w' + beta_i'') + c_i beta_i' + Q_i = -H_i d^i_2 . w - B_i (d^i_2 . w)(d^i_3 . w)``,
    D^i = K(beta_i) N^i, regulator as in :func:`regulator_realization`.

    Inputs: ``theta`` (9,), ``p``, ``z`` (states, per gyro beta, beta', xi), ``w`` (3,) rad/s,
    ``dw`` (3,) rad/s^2. Outputs: ``dz``, ``Q`` (3,), ``ddbeta`` (3,).
    """
    theta = ca.SX.sym("theta", 9)
    p = ca.SX.sym("p", sum(gyro_param_len(l) for l in orders))
    nz = sum(2 + l for l in orders)
    z = ca.SX.sym("z", nz)
    w = ca.SX.sym("w", 3)
    dw = ca.SX.sym("dw", 3)
    Ns = _dcms(theta)
    gp = _split_params(p, orders)
    dz, Qs, dds = [], [], []
    k = 0
    for i in range(3):
        g = gp[i]
        ell = g["ell"]
        beta, dbeta, xi = z[k], z[k + 1], z[k + 2 : k + 2 + ell]
        k += 2 + ell
        d1, d2, d3 = _rows_D(Ns[i], beta)
        Q = g["kappa"] * (g["q0"] * beta + g["q1"] * dbeta)
        if ell:
            Q = Q + g["kappa"] * ca.dot(g["r"], xi)
        w2, w3 = ca.dot(d2, w), ca.dot(d3, w)
        ddbeta = (-g["H"] * w2 - g["B"] * w2 * w3 - g["c"] * dbeta - Q) / g["A"] - ca.dot(d1, dw)
        dz += [dbeta, ddbeta]
        if ell:
            # companion form: xi_j' = xi_{j+1}, xi_l' = -d . xi + beta
            dxi = [xi[j + 1] for j in range(ell - 1)] + [-ca.dot(g["d"], xi) + beta]
            dz += dxi
        Qs.append(Q)
        dds.append(ddbeta)
    return ca.Function(
        "gyro_dynamics",
        [theta, p, z, w, dw],
        [ca.vertcat(*dz), ca.vertcat(*Qs), ca.vertcat(*dds)],
        ["theta", "p", "z", "w", "dw"],
        ["dz", "Q", "ddbeta"],
    )


@cache
def inverse_problem_function(orders: tuple[int, int, int] = (0, 0, 0)) -> ca.Function:
    """Inverse problem (2): the ODE of the onboard estimate x of the angular velocity.

    ``A_i d^i_1 . x' + H_i d^i_2 . x + B_i (d^i_2 . x)(d^i_3 . x) = -A_i beta_i'' - c_i beta_i' - Q_i``,
    solved for x' (the rows d^i_1 = n^i_1 do not depend on beta, so, with row i divided by A_i,
    the matrix is the constant output-axis matrix M).

    Inputs: ``theta`` (9,), ``p``, ``x`` (3,), ``beta``, ``dbeta``, ``ddbeta``, ``Q`` (each (3,)).
    Output: ``dx`` (3,).
    """
    theta = ca.SX.sym("theta", 9)
    p = ca.SX.sym("p", sum(gyro_param_len(l) for l in orders))
    x = ca.SX.sym("x", 3)
    beta, dbeta, ddbeta, Q = (ca.SX.sym(n, 3) for n in ("beta", "dbeta", "ddbeta", "Q"))
    Ns = _dcms(theta)
    gp = _split_params(p, orders)
    rows, rhs = [], []
    for i in range(3):
        g = gp[i]
        d1, d2, d3 = _rows_D(Ns[i], beta[i])
        x2, x3 = ca.dot(d2, x), ca.dot(d3, x)
        # row i divided by A_i: the matrix is M itself (the orientation's, well conditioned), and
        # A enters only through the rates H/A, B/A, c/A, 1/A: a 3x3 solve with rows A_i n^i_1
        # forms products of three A's, which under- or overflow for A < 1e-103 or A > 1e102
        rows.append(d1.T)
        rhs.append(-ddbeta[i] - (g["c"] * dbeta[i] + Q[i] + g["H"] * x2 + g["B"] * x2 * x3) / g["A"])
    dx = ca.solve(ca.vertcat(*rows), ca.vertcat(*rhs))
    return ca.Function(
        "inverse_problem",
        [theta, p, x, beta, dbeta, ddbeta, Q],
        [dx],
        ["theta", "p", "x", "beta", "dbeta", "ddbeta", "Q"],
        ["dx"],
    )


@cache
def perturbed_motion_function() -> ca.Function:
    """Perturbed motion (3): x = x0 + y in (2) with exact signals, and its linearization.

    ``A_i d_1 . y' + H_i d_2 . y + B_i [(d_2.y)(d_3.x0) + (d_2.x0)(d_3.y) + (d_2.y)(d_3.y)] = 0``

    Derived by subtracting (2) at x0 from (2) at x0 + y (no hand expansion). Inputs: ``theta``,
    ``p`` (zero-order regulators; only H, A, B enter), ``x0``, ``y``, ``beta`` (3,).
    Outputs: ``dy`` (3,) in s^-1 units and ``J_y`` = d(dy)/dy at y = 0 (3, 3).
    """
    f = inverse_problem_function((0, 0, 0))
    theta = ca.SX.sym("theta", 9)
    p = ca.SX.sym("p", 3 * gyro_param_len(0))
    x0, y, beta = ca.SX.sym("x0", 3), ca.SX.sym("y", 3), ca.SX.sym("beta", 3)
    z3 = ca.SX.zeros(3)
    # signals are those of the true motion; they cancel in the difference
    s = ca.SX.sym("s", 3)
    dy = f(theta, p, x0 + y, beta, z3, z3, s) - f(theta, p, x0, beta, z3, z3, s)
    Jy = ca.substitute(ca.jacobian(dy, y), y, z3)
    # dy does not depend on s (the signals cancel); substitute to drop the symbol
    dy = ca.substitute(dy, s, z3)
    Jy = ca.substitute(Jy, s, z3)
    return ca.Function("perturbed_motion", [theta, p, x0, y, beta], [dy, Jy], ["theta", "p", "x0", "y", "beta"], ["dy", "J_y"])


@cache
def proper_motion_function() -> ca.Function:
    """Proper motion (4): (3) at beta = 0 and x0 = 0, nonlinear, s^-1 units.

    ``A_i n_1 . y' + H_i n_2 . y + B_i (n_2 . y)(n_3 . y) = 0``. Outputs ``dy`` and its Jacobian
    ``F_t`` at y = 0, which for identical gyros equals (H/A) times :func:`linearized_F_function`.
    """
    pm = perturbed_motion_function()
    theta = ca.SX.sym("theta", 9)
    p = ca.SX.sym("p", 3 * gyro_param_len(0))
    y = ca.SX.sym("y", 3)
    z3 = ca.SX.zeros(3)
    dy, Jy = pm(theta, p, z3, y, z3)
    return ca.Function("proper_motion", [theta, p, y], [dy, Jy], ["theta", "p", "y"], ["dy", "F_t"])


# --------------------------------------------------------------------------------------------
# numpy wrappers


def paper_orientation(theta21_deg: float, theta3_deg: Any, gyro1_deg: Any = (0.0, 0.0, 0.0)) -> BlockOrientation:
    """BlockOrientation of the paper's placement with gyro 3 at ``theta3_deg``."""
    th3 = angle_array_deg(theta3_deg, "theta3_deg", shape=(3,))
    return BlockOrientation.paper(theta21_deg, th3, gyro1_deg)


def gyro3_angles(theta3: Any, theta21_deg: float, name: str = "theta3_deg") -> np.ndarray:
    """Gyro 3's Euler angles (3,) deg from an array, or from a design (anything with ``theta3_deg``
    and ``theta21_deg``, e.g. a :class:`gyroblock.DesignResult`).

    A design made at another theta^2_1 than the block it is evaluated on is still evaluated (it is
    a valid block), with a :class:`~gyroblock.errors.DesignAngleWarning`: its J is not the optimum
    there. Plain arrays carry no design angle and are taken as given.
    """
    if hasattr(theta3, "theta3_deg") and hasattr(theta3, "theta21_deg"):
        made_at = float(theta3.theta21_deg)
        if abs((made_at - float(theta21_deg) + 180.0) % 360.0 - 180.0) > 1e-9:
            warnings.warn(
                f"{name}: gyro 3 was designed at theta21 = {made_at:g} deg and is evaluated on a block at "
                f"theta21 = {float(theta21_deg):g} deg, where it is not the optimum; design it there "
                f"(gb.design({float(theta21_deg):g})) or evaluate it at {made_at:g} deg",
                DesignAngleWarning, stacklevel=3)
        theta3 = theta3.theta3_deg
    return angle_array_deg(theta3, name, shape=(3,))


def resolve_orientation(theta21_deg: Any, theta3_deg: Any, orientation: BlockOrientation | None,
                     gyro1_deg: Any = (0.0, 0.0, 0.0)) -> BlockOrientation:
    """``orientation``, or the paper's placement built from theta21_deg and theta3_deg (not both)."""
    if orientation is not None:
        if theta21_deg is not None or theta3_deg is not None:
            raise InvalidParameterError("give either orientation or theta21_deg/theta3_deg, not both")
        if not isinstance(orientation, BlockOrientation):
            raise InvalidParameterError(f"orientation must be a BlockOrientation, got {type(orientation).__name__}")
        return orientation
    if theta21_deg is None or theta3_deg is None:
        raise InvalidParameterError("theta21_deg and theta3_deg are required when orientation is not given")
    t21 = angle_deg(theta21_deg, "theta21_deg")
    return paper_orientation(t21, gyro3_angles(theta3_deg, t21),
                             tuple(angle_array_deg(gyro1_deg, "gyro1_deg", shape=(3,))))


def theta_rad(orientation: BlockOrientation) -> np.ndarray:
    """(9,) radians, the ``theta`` input of the symbolic functions."""
    return np.radians(as_orientation(orientation).angles_deg.reshape(9))


def check_output_axes(orientation: BlockOrientation, name: str = "orientation") -> np.ndarray:
    """Return M (output-axis matrix), raising :class:`SingularOrientationError` if it is singular."""
    M = as_orientation(orientation, name).output_axes
    smin = np.linalg.svd(M, compute_uv=False)[-1]
    if smin < SINGULAR_M_TOL:
        raise SingularOrientationError(
            f"{name}: the output-axis matrix M is singular (smallest singular value {smin:.3g} < "
            f"{SINGULAR_M_TOL:g}); the inverse problem (2) cannot be solved for x'. Expected output "
            "axes that span the body frame (for the paper's placement: n^3_13 != 0)"
        )
    return M


def check_input_axes(orientation: BlockOrientation, name: str = "orientation") -> np.ndarray:
    """Return N_in (input-axis matrix), raising :class:`SingularOrientationError` if it is singular.

    With a singular N_in the gyros' input axes miss a direction of the body frame: the classic
    reading ``N_in^{-1} x*`` does not exist and ``F = -M^{-1} N_in`` has a zero eigenvalue (the
    onboard algorithm (2) never converges along that direction), so no onboard estimator
    resolves the body rate. :func:`gyroblock.simulate` reports such a block as diverged; a Monte
    Carlo of it (:func:`gyroblock.monte_carlo`, :func:`gyroblock.compare_estimators`) refuses it.
    """
    N_in = as_orientation(orientation, name).input_axes
    smin = np.linalg.svd(N_in, compute_uv=False)[-1]
    if smin < SINGULAR_M_TOL:
        raise SingularOrientationError(
            f"{name}: the input-axis matrix N_in is singular (smallest singular value {smin:.3g} < {SINGULAR_M_TOL:g}): "
            "the gyros' input axes do not span the body frame, so no onboard estimator can resolve the body rate "
            "(the classic reading N_in^-1 x* does not exist, F = -M^-1 N_in has a zero eigenvalue: every run would "
            "diverge). Expected three input axes that span the body frame (no two of them parallel, not all three "
            "in one plane)"
        )
    return N_in


def linearized_F(theta21_deg: Any = None, theta3_deg: Any = None, *, orientation: BlockOrientation | None = None) -> np.ndarray:
    """F of the linearized proper motion (4), identical gyros, tau = (H/A) t.

    Parameters
    ----------
    theta21_deg : float
        theta^2_1 of the paper's placement, degrees.
    theta3_deg : array_like, shape (3,)
        Euler angles of gyro 3, degrees.
    orientation : BlockOrientation, optional
        Any placement instead of the two angles above.

    Returns
    -------
    F : ndarray, shape (3, 3)
        ``y' = F y`` with ``F = -M^{-1} N_in``.

    Raises
    ------
    SingularOrientationError
        If the output-axis matrix is singular.
    """
    o = resolve_orientation(theta21_deg, theta3_deg, orientation)
    check_output_axes(o)
    return linearized_F_function()(theta_rad(o))[0].full()


def linearized_F_t(orientation: BlockOrientation, params: GyroParams | Sequence[GyroParams] | None = None) -> np.ndarray:
    """Jacobian of the proper motion (4) at y = 0 in seconds (general, non-identical gyros).

    ``y' = -(diag(A) M)^{-1} diag(H) N_in y`` (1/s); derived from :func:`proper_motion_function`.
    """
    check_output_axes(orientation)
    p = zero_order_vector(params)  # only H, A, B enter (4)
    out = proper_motion_function().call({"theta": theta_rad(orientation), "p": p, "y": np.zeros(3)})
    return out["F_t"].full()


def zero_order_vector(params: GyroParams | Sequence[GyroParams] | None) -> np.ndarray:
    """Parameter vector of three gyros with zero-order regulators, ``[H, A, B, c, kappa, 0, 0]`` each.

    What (2), (3) and (4) read: the onboard algorithm uses H, A, B, c of its model and never the
    regulator (the computer measures Q), so its parameters are this vector of the onboard gyros.
    """
    gyros = as_gyro_triple(params)
    return np.concatenate([[g.H, g.A, g.B, g.c, g.kappa, 0.0, 0.0] for g in gyros])


def criterion_matrix(F: np.ndarray, weights: Any = (1.0, 1.0, 1.0)) -> np.ndarray:
    """Integrand matrix of (8) along y' = F y: ``I + F^T diag(a) F``."""
    W = as_weights(weights).diag
    F = finite_array(F, "F", shape=(3, 3))
    return np.eye(3) + F.T @ W @ F


def cost_matrix(F: np.ndarray, weights: Any = (1.0, 1.0, 1.0)) -> np.ndarray:
    """P with ``F^T P + P F + (I + F^T diag(a) F) = 0``, so that J(y0) = y0^T P y0 for y' = F y.

    Criterion (8) along the linearized closed loop; J = trace(P) is 3 times the mean of J over
    unit initial conditions. Finite but meaningless for a non-Hurwitz F: callers check
    stability (eigenvalues of F in the open left half-plane, equivalently P > 0).
    """
    return lyapunov(finite_array(F, "F", shape=(3, 3)), criterion_matrix(F, weights))


@dataclass(frozen=True)
class ReducedSystem:
    """The reduced form (5)/(7): ``y' = C y + b U`` with ``U = k . y`` set by gyro 3.

    Gyros 1 and 2 fix two rows of ``M F = -N_in``; every F they allow is ``C + b k^T`` with b the
    unit vector orthogonal to their output axes and C the minimum-norm particular solution.
    For the paper's placement C is the matrix of (7) and b = e3.

    Criterion (8) along it: ``y^T Q y + 2 y^T N U + R U^2`` with ``Q = I + C^T W C``,
    ``N = C^T W b``, ``R = b^T W b``, ``W = diag(a)``.
    """

    C: np.ndarray
    b: np.ndarray
    Q: np.ndarray
    N: np.ndarray
    R: float

    @property
    def W(self) -> np.ndarray:
        """Controllability matrix W = [b, C b, C^2 b]."""
        return np.column_stack([self.b, self.C @ self.b, self.C @ self.C @ self.b])

    def gain(self, F: np.ndarray) -> np.ndarray:
        """k with ``F = C + b k^T`` (F from the full model for some gyro 3)."""
        return self.b @ (F - self.C)


def reduced_system(orientation: BlockOrientation, weights: Any = (1.0, 1.0, 1.0)) -> ReducedSystem:
    """The reduced system (7) of ``orientation`` with gyro 3 as the "control" (Sec. 2)."""
    w = as_weights(weights)
    orientation = as_orientation(orientation)
    # rows 1, 2 of M F = -N_in depend on gyros 1 and 2 only
    Ns = np.asarray(orientation.dcms)
    M12 = np.vstack([Ns[0][0], Ns[1][0]])
    Nin12 = np.vstack([Ns[0][1], Ns[1][1]])
    b = cross3(M12[0], M12[1])
    nb = np.linalg.norm(b)
    if nb < SINGULAR_M_TOL:
        raise SingularOrientationError(
            "orientation: the output axes of gyros 1 and 2 are parallel; expected independent output axes"
        )
    b = b / nb
    C = -np.linalg.pinv(M12) @ Nin12
    Wd = w.diag
    return ReducedSystem(C=C, b=b, Q=np.eye(3) + C.T @ Wd @ C, N=C.T @ Wd @ b, R=float(b @ Wd @ b))


def controllability_rank(system: ReducedSystem, tol: float = 1e-9) -> int:
    """rank W, W = [b, Cb, C^2 b] (Sec. 2), by singular values relative to ``tol``."""
    s = np.linalg.svd(system.W, compute_uv=False)
    return int(np.sum(s > tol * max(1.0, s[0])))


def require_controllable(system: ReducedSystem, name: str = "theta21_deg", value: Any = None) -> None:
    """Raise :class:`UncontrollableError` when rank W < 3."""
    r = controllability_rank(system)
    if r < 3:
        raise UncontrollableError(
            f"{name}={value!r}: the reduced system (7) is not controllable (rank W = {r} < 3; "
            "for the paper's placement this happens at theta^2_1 = 0 or 180 deg); expected rank W = 3"
        )
