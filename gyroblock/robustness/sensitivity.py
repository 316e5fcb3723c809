"""First-order theory of a block's errors: the static-error sensitivity and the noise amplification.

:func:`static_error_sensitivity` differentiates the steady-state static error of the onboard
estimate in the misalignment and parameter errors through both root-finders (gyros and
onboard algorithm) with CasADi; :func:`noise_amplification` measures the steady-state noise of the
sampled onboard estimate against the sensors' rate-equivalent noise
(:func:`gyroblock.estimation.sensors.rate_equivalent_noise`): the classic reading's amplification
is at most 1, and a value of 300 for x means the onboard estimate is 300 times noisier than the
sensors' static rate-equivalent noise.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import pandas as pd

from ..casadi_io import evaluate
from ..errors import InvalidParameterError
from ..estimation.discrete import METHODS, check_rate, sampled_onboard
from ..estimation.sensors import SensorNoise, as_noise, measure, rate_equivalent_noise
from ..model import (
    check_output_axes,
    gyro_dynamics_function,
    inverse_problem_function,
    param_vector,
    theta_rad,
    zero_order_vector,
)
from ..orientation import BlockOrientation, dcm_rad
from ..paper_data import STEP_RAD_S
from ..params import as_gyro_triple
from ..simulation.integrators import steady_state_solver
from ..interrupts import interrupt_safe
from ..validation import choice, integer, memory_budget, positive_scalar, vector3
from .memory import noise_amplification_bytes
from .perturbations import ARCMIN, draws

__all__ = ["STEADY_RESIDUAL_TOL", "Sensitivity", "euler_sym", "noise_amplification", "static_error_function",
           "static_error_sensitivity", "steady_gyros", "steady_static_errors"]


def euler_sym(N: ca.SX) -> list[ca.SX]:
    """Euler angles (12) of a symbolic DCM, radians (valid away from gimbal lock |n13| = 1)."""
    return [ca.atan2(N[1, 2], N[2, 2]), -ca.asin(N[0, 2]), ca.atan2(N[0, 1], N[0, 0])]


def steady_gyros(theta: np.ndarray, p: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Steady state z = (beta, beta') per gyro of (1) for constant w (Newton from rest)."""
    zs, _ = steady_state_solver((0, 0, 0))(np.zeros(6), np.concatenate([theta, p, w]))
    return zs.full().ravel()


@dataclass(frozen=True)
class Sensitivity:
    """Linearized static error of the onboard estimate (exact signals, steady state of a step).

    Attributes
    ----------
    misalignment : (3, 9) ndarray
        d(static_error_pct_j) / d(delta), % per rad; columns gyro-major (gyro 1 out, in, spin,
        gyro 2 ...), the angles of :func:`misalign`.
    params : (3, 15) ndarray
        d(static_error_pct_j) / d(relative deviation), % per unit; columns gyro-major in the
        order :data:`PARAM_NAMES`.
    """

    misalignment: np.ndarray
    params: np.ndarray

    def std_pct(self, misalignment_arcmin: float = 0.0, param_spread: float = 0.0) -> np.ndarray:
        """First-order standard deviation of static_error_pct_j for the given spreads, (3,) %."""
        a = self.misalignment * (misalignment_arcmin * ARCMIN)
        b = self.params * param_spread
        return np.sqrt(np.sum(a**2, axis=1) + np.sum(b**2, axis=1))


def static_error_function(orientation: BlockOrientation, params: Any = None, amplitude: Any = STEP_RAD_S) -> ca.Function:
    """The exact steady-state static error of x as a CasADi function of the block's errors.

    At the steady state of a step w the true gyros (mounting ``R(delta) N``, parameters
    ``p (1 + r)``) settle to beta_ss, Q_ss (root of (1) with w' = 0, Newton from the nominal
    steady state); the onboard algorithm, with the nominal mounting and parameters, settles to the
    root x_ss of (2) fed with them (beta' = beta'' = 0, Newton from w). Zero-order regulators only.

    Returns
    -------
    casadi.Function
        ``f(par) -> (e, residual)`` with ``par = [delta (9, rad, gyro-major: out, in, spin), r (15,
        gyro-major in the order PARAM_NAMES)]``, ``e = (x_ss - w) / w * 100`` (3,) and the larger
        Newton residual of the two root-finders.
    """
    gyros = as_gyro_triple(params)
    p_nom, orders = param_vector(gyros)
    if orders != (0, 0, 0):
        raise InvalidParameterError(f"params must have zero-order regulators (Q = kappa (q0 beta + q1 beta')), got orders {orders}")
    w = np.asarray(vector3(amplitude, "amplitude"))
    if np.any(w == 0):
        raise InvalidParameterError(f"amplitude must be non-zero on every axis (relative static error), got {tuple(w)}")
    check_output_axes(orientation)
    th_nom = theta_rad(orientation)
    N = orientation.dcms
    d = ca.SX.sym("delta", 9)
    r = ca.SX.sym("r", 15)
    th = []
    for i in range(3):
        Nt = ca.mtimes(dcm_rad(d[3 * i], d[3 * i + 1], d[3 * i + 2]), ca.DM(N[i]))
        th += euler_sym(Nt)
    theta_true = ca.vertcat(*th)

    scale = []
    for i in range(3):
        scale += [1 + r[5 * i + k] for k in range(5)] + [1, 1]  # H, A, B, c, kappa; q0, q1 unchanged
    p_true = ca.DM(p_nom) * ca.vertcat(*scale)
    gyro = gyro_dynamics_function((0, 0, 0))
    z = ca.SX.sym("z", 6)
    par = ca.vertcat(d, r)
    g1 = ca.Function("g1", [z, par], [gyro(theta_true, p_true, z, ca.DM(w), ca.DM.zeros(3))[0]])
    rf1 = ca.rootfinder("rf_gyros", "newton", g1, {"abstol": 1e-15, "error_on_fail": False})
    z0 = steady_gyros(th_nom, p_nom, w)
    zs = rf1(ca.DM(z0), par)
    Qs = gyro(theta_true, p_true, zs, ca.DM(w), ca.DM.zeros(3))[1]
    beta = ca.vertcat(zs[0], zs[2], zs[4])
    inv = inverse_problem_function((0, 0, 0))
    x = ca.SX.sym("x", 3)
    bsym, qsym = ca.SX.sym("b", 3), ca.SX.sym("q", 3)
    g2 = ca.Function("g2", [x, ca.vertcat(bsym, qsym)],
                     [inv(ca.DM(th_nom), ca.DM(zero_order_vector(gyros)), x, bsym, ca.DM.zeros(3), ca.DM.zeros(3), qsym)])
    rf2 = ca.rootfinder("rf_onboard", "newton", g2, {"abstol": 1e-15, "error_on_fail": False})
    bq = ca.vertcat(beta, Qs)
    xs = rf2(ca.DM(w), bq)
    e = (xs - ca.DM(w)) / ca.DM(w) * 100.0
    res = ca.fmax(ca.norm_inf(g1(zs, par)), ca.norm_inf(g2(xs, bq)))
    return ca.Function("static_error", [par], [e, res], ["par"], ["e", "residual"])


def static_error_sensitivity(orientation: BlockOrientation, params: Any = None, amplitude: Any = STEP_RAD_S) -> Sensitivity:
    """Jacobian of the steady-state static error of x in the misalignment and parameter errors.

    The static error ``(x_ss - w)/w * 100`` of :func:`static_error_function` is differentiated at
    delta = 0, r = 0 by CasADi through both root-finders (implicit function theorem). Zero-order
    regulators only.

    Returns
    -------
    Sensitivity
    """
    f = static_error_function(orientation, params, amplitude)
    par = ca.SX.sym("par", 24)
    e = f(par)[0]
    Jf = ca.Function("S", [par], [ca.jacobian(e, par), e])
    Jv, e0 = interrupt_safe(Jf)(np.zeros(24))  # two Newton rootfinders inside: Ctrl-C deferred
    Jv = np.asarray(Jv.full())
    if np.max(np.abs(np.asarray(e0.full()))) > 1e-8:  # pragma: no cover - the nominal block has no static error
        raise InvalidParameterError("the nominal onboard steady state does not reproduce w; is the orientation stable?")
    return Sensitivity(misalignment=Jv[:, :9], params=Jv[:, 9:])


#: largest Newton residual (of dz/dt and of (2)) accepted by :func:`steady_static_errors`. The
#: equations' terms are of the size (H/A)|w| ~ 1e2; Newton's floor is 3e-11 at the nominal block
#: and up to 1e-8 with arc-minute misalignments (measured): 1e-6 accepts rounding (1e-8 relative)
#: and rejects a root-finder that stopped away from a root
STEADY_RESIDUAL_TOL = 1e-6


def steady_static_errors(orientation: BlockOrientation, runs: int, misalignment_arcmin: float = 0.0,
                         param_spread: float = 0.0, seed: int = 0, *, params: Any = None,
                         amplitude: Any = STEP_RAD_S) -> pd.DataFrame:
    """The exact (nonlinear) steady-state static errors of x of ``runs`` drawn blocks, without simulating.

    Run i draws the same misalignment and parameter errors as run i of
    :func:`gyroblock.monte_carlo` with the same seed and spreads
    (:func:`gyroblock.robustness.perturbations.draws`), and its static error is the root of the
    steady-state equations of :func:`static_error_function`: what the continuous simulation's
    ``static_error_pct_j`` tends to as t_end grows (a test checks the two agree run by run; with a
    parameter spread the block has a slow mode, and at the default t_end = 0.1 s the simulated
    value is still 1e-3 percentage points away for 1 % spread). About 0.2 ms a run against 25 ms
    for a simulated one, so that the distribution of the static error (and the first-order theory
    of :func:`static_error_sensitivity`) can be checked on many draws.

    Parameters
    ----------
    orientation : BlockOrientation
        The nominal mounting (the onboard computer's).
    runs : int
        >= 1.
    misalignment_arcmin, param_spread : float
        Standard deviations, as in :func:`gyroblock.monte_carlo`.
    seed : int
    params : GyroParams or 3, optional
        The nominal gyros (zero-order regulators).
    amplitude : float or (3,)
        The step, rad/s.

    Returns
    -------
    DataFrame
        ``run``, ``static_error_pct_1..3`` (%), ``newton_residual``; rows whose Newton residual
        exceeds :data:`STEADY_RESIDUAL_TOL` (no steady state found) have NaN errors.
    """
    n = integer(runs, "runs", minimum=1)
    mis = positive_scalar(misalignment_arcmin, "misalignment_arcmin", allow_zero=True)
    spread = positive_scalar(param_spread, "param_spread", allow_zero=True)
    sd = integer(seed, "seed", minimum=0)
    memory_budget(n * 30 * 8.0, f"runs={n} draws and static errors (30 floats a run)")
    f = static_error_function(orientation, params, amplitude)
    P = np.empty((24, n))
    for i in range(n):
        delta, factors, _, _ = draws(sd, i, mis * ARCMIN, spread, 0)
        P[:9, i] = delta.reshape(-1)
        P[9:, i] = (factors - 1.0).reshape(-1)
    e, res = evaluate(interrupt_safe(f.map(n)), [P])
    res = res.ravel()
    e = np.where(res[None, :] <= STEADY_RESIDUAL_TOL, e, np.nan)
    return pd.DataFrame({"run": np.arange(n), **{f"static_error_pct_{j + 1}": e[j] for j in range(3)},
                         "newton_residual": res})


# --------------------------------------------------------------------------------------------
# noise amplification at steady state


def noise_amplification(
    orientation: BlockOrientation,
    rate_hz: float = 2000.0,
    noise: SensorNoise | Mapping[str, float] | None = None,
    *,
    params: Any = None,
    amplitude: Any = STEP_RAD_S,
    method: str = "backward_euler",
    n_samples: int = 20000,
    seed: int = 0,
) -> dict[str, float]:
    """Steady-state noise of the sampled onboard estimate for a constant w (no transient).

    The gyros sit at their steady state for the step ``amplitude`` (their dynamics do not see
    sensor noise); the measured samples are that state plus noise (and quantization), and the
    discrete algorithm runs from x = w for ``n_samples`` samples (the first 10 % discarded).

    Returns
    -------
    dict
        ``noise_rms_rad_s`` (RMS over the axes of the std of x_j - w_j), ``sigma_in_rad_s`` (the
        rate-equivalent injected noise, module docstring), ``noise_amplification`` (their
        ratio), ``classic_noise_amplification`` (the classic readings' ratio, at most 1),
        ``rate_hz``, ``M_inv_fro`` (||M^{-1}||_F, the first-order predictor of the beta' part).
    """
    nz = as_noise(noise) or SensorNoise(beta_rad=1e-6, Q=1e-6)
    rate = check_rate(rate_hz, allow_none=False)
    choice(method, "method", METHODS)
    n_samples = integer(n_samples, "n_samples", minimum=100)
    memory_budget(noise_amplification_bytes(n_samples), f"noise_amplification(n_samples={n_samples})",
                  lower="n_samples")  # derived in gyroblock.robustness.memory
    gyros = as_gyro_triple(params)
    p, _ = param_vector(gyros)
    w = np.asarray(vector3(amplitude, "amplitude"))
    zs = steady_gyros(theta_rad(orientation), p, w)
    beta = zs[[0, 2, 4]]
    kap = np.array([g.kappa for g in gyros])
    H = np.array([g.H for g in gyros])
    Q = kap * beta  # paper regulator Q = kappa beta (q1 beta' = 0 at steady state)
    rng = np.random.default_rng(np.random.SeedSequence(integer(seed, "seed", minimum=0)))
    nb = rng.standard_normal((n_samples, 3))
    nq = rng.standard_normal((n_samples, 3))
    b, q = measure(np.broadcast_to(beta, (n_samples, 3)), np.broadcast_to(Q, (n_samples, 3)), nz, nb, nq)
    x, _ = sampled_onboard(orientation, gyros, rate, b, q, method=method, x0=w, dbeta0=np.zeros(3))
    k0 = n_samples // 10
    e = x[k0:] - w[None, :]
    rms = float(np.sqrt(np.mean(e.std(axis=0) ** 2)))
    cl = float(np.sqrt(np.mean((-(q - Q)[k0:] / H).std(axis=0) ** 2)))
    sig_in = rate_equivalent_noise(nz, gyros)
    Minv = np.linalg.inv(orientation.output_axes)
    return {"rate_hz": rate, "noise_rms_rad_s": rms, "sigma_in_rad_s": sig_in,
            "noise_amplification": rms / sig_in if sig_in > 0 else float("nan"),
            "classic_noise_amplification": cl / sig_in if sig_in > 0 else float("nan"),
            "M_inv_fro": float(np.linalg.norm(Minv))}
