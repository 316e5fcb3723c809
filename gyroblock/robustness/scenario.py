"""Designs for a real block: the scenario-robust NLP and the J-against-noise Pareto front.

:func:`robust_design` minimizes the mean of J = trace(P) over K misaligned copies of the block
(scenarios), with a conditioning penalty; :func:`pareto_front` trades the transient quality J
against the noise amplification of the sampled onboard estimate.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np
import pandas as pd

from ..direct_design import design
from ..errors import InvalidParameterError
from ..estimation.sensors import SensorNoise, as_noise
from ..execution import run_chunks
from ..matrix_equations import leading_minors_sym, lyapunov_sym
from ..model import axes_F, cost_matrix
from ..orientation import BlockOrientation, dcm_rad
from ..solver_options import ipopt_options, solve, succeeded
from ..validation import choice, finite_array, integer, positive_scalar
from .comparison import make_candidate
from .perturbations import ARCMIN
from .sensitivity import noise_amplification

__all__ = ["RobustDesign", "expected_J", "pareto_front", "pareto_point", "pareto_points", "robust_design",
           "scenario_rotations", "scenario_solver"]


@lru_cache(maxsize=8)
def scenario_solver(n_scen: int, free6: bool) -> ca.Function:
    """IPOPT over gyro 3 (or gyros 2 and 3): mean trace(P) over the scenarios + penalty.

    Parameters p: the 9 nominal angles (the free ones overwritten), the scenario rotations
    (n_scen x 3 gyros x 9 entries), the penalty weight rho, the barrier weight mu.
    """
    idx = (3, 4, 5, 6, 7, 8) if free6 else (6, 7, 8)
    xv = ca.SX.sym("x", len(idx))
    th_p = ca.SX.sym("theta_p", 9)
    th = [th_p[i] for i in range(9)]
    for k, i in enumerate(idx):
        th[i] = xv[k]
    R = ca.SX.sym("R", 27 * n_scen)
    rho = ca.SX.sym("rho")
    mu = ca.SX.sym("mu")
    Ns = [dcm_rad(th[3 * i], th[3 * i + 1], th[3 * i + 2]) for i in range(3)]
    Jsum = 0
    bar = 0
    for k in range(n_scen):
        Nk = [ca.mtimes(ca.reshape(R[27 * k + 9 * i : 27 * k + 9 * i + 9], 3, 3), Ns[i]) for i in range(3)]
        M = ca.vertcat(*[N[0, :] for N in Nk])
        Nin = ca.vertcat(*[N[1, :] for N in Nk])
        F = axes_F(M, Nin)
        P = lyapunov_sym(F, ca.SX.eye(3) + ca.mtimes(F.T, F))
        Jsum += ca.trace(P)
        bar += ca.sum1(ca.log(ca.vertcat(*leading_minors_sym(P))))
    M0 = ca.vertcat(*[N[0, :] for N in Ns])
    cond = ca.trace(ca.inv(ca.mtimes(M0, M0.T)))  # ||M^{-1}||_F^2: the noise gain of the beta' part
    Jmean = Jsum / n_scen
    f = Jmean + rho * cond - mu * bar
    g = ca.vertcat(*leading_minors_sym(ca.mtimes(M0, M0.T) - 0.3**2 * ca.SX.eye(3)),
                   *leading_minors_sym(ca.mtimes(ca.vertcat(*[N[1, :] for N in Ns]), ca.vertcat(*[N[1, :] for N in Ns]).T)
                            - 0.3**2 * ca.SX.eye(3))) if free6 else ca.SX(0, 1)
    return ca.nlpsol(f"robust_{n_scen}_{int(free6)}", "ipopt",
                     {"x": xv, "p": ca.vertcat(th_p, R, rho, mu), "f": f, "g": g},
                     ipopt_options(tol=1e-9, max_iter=500))


@dataclass(frozen=True)
class RobustDesign:
    """Result of :func:`robust_design`.

    Attributes
    ----------
    orientation : BlockOrientation
    nominal : BlockOrientation
        The nominal J-optimal start (``gb.design``).
    J_nominal_design, J_robust_design : float
        trace(P) of the two at their nominal mounting.
    EJ_nominal_design, EJ_robust_design : float
        Mean trace(P) over the scenarios (the objective without penalty), for each.
    EJ_test_nominal, EJ_test_robust : float
        The same over an independent set of test scenarios (out-of-sample check).
    M_inv_fro_nominal, M_inv_fro_robust : float
        ||M^{-1}||_F (the noise-gain proxy penalized with weight ``penalty``).
    penalty : float
    misalignment_arcmin : float
    n_scenarios : int
    status : str
        IPOPT return status.
    success : bool
    """

    orientation: BlockOrientation
    nominal: BlockOrientation
    J_nominal_design: float
    J_robust_design: float
    EJ_nominal_design: float
    EJ_robust_design: float
    EJ_test_nominal: float
    EJ_test_robust: float
    M_inv_fro_nominal: float
    M_inv_fro_robust: float
    penalty: float
    misalignment_arcmin: float
    n_scenarios: int
    status: str
    success: bool


def scenario_rotations(n: int, sigma_rad: float, seed: int) -> np.ndarray:
    """(n, 3, 3, 3): per scenario k and gyro i the rotation ``dcm_rad(delta)``, delta ~ normal(0, sigma)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(10**6,)))
    d = rng.standard_normal((n, 3, 3)) * sigma_rad
    return np.stack([np.stack([dcm_rad(*d[k, i]) for i in range(3)]) for k in range(n)])


def expected_J(o: BlockOrientation, Rs: np.ndarray) -> float:
    """Mean trace(P) of ``o`` over the scenario rotations ``Rs`` (inf if a scenario is unstable)."""
    Js = []
    N = o.dcms
    for Rk in Rs:
        Nk = np.stack([Rk[i] @ N[i] for i in range(3)])
        F = axes_F(Nk[:, 0, :], Nk[:, 1, :])
        if np.max(np.linalg.eigvals(F).real) >= 0:
            return float("inf")
        Js.append(np.trace(cost_matrix(F)))
    return float(np.mean(Js))


def robust_design(
    theta21_deg: float = 40.0,
    misalignment_arcmin: float = 60.0,
    n_scenarios: int = 8,
    *,
    penalty: float = 0.0,
    free: str = "theta3",
    seed: int = 0,
    n_test: int = 64,
) -> RobustDesign:
    """Scenario design: minimize the mean of J = trace(P) over K misaligned copies of the block.

    The K scenarios are fixed rotations ``R_k,i = dcm_rad(delta)``, ``delta ~ normal(0,
    misalignment_arcmin)`` per angle, applied to the DCMs symbolically (``N_i -> R_k,i N_i``);
    the objective is ``mean_k trace(P_k) + penalty * ||M^{-1}||_F^2`` (M nominal), every P_k
    kept positive definite by a log barrier (weight 1e-12) as in :mod:`gyroblock.design`, so every
    scenario's F is Hurwitz. J of a misaligned block is the transient cost of the block *as
    built* and calibrated (an uncalibrated onboard computer keeps the nominal F, so misalignment
    then changes only its static error, see :func:`static_error_sensitivity`).

    Parameters
    ----------
    theta21_deg : float
        theta^2_1, degrees (fixed for free="theta3", the start for "gyro2+gyro3").
    misalignment_arcmin : float
        Standard deviation of the scenario angles, arc-minutes (> 0; J moves by O(delta^2), so
        arc-minutes change the design by very little: the default is 1 deg).
    n_scenarios : int
        K (1..64).
    penalty : float
        Weight of the conditioning penalty ||M^{-1}||_F^2 (>= 0).
    free : {"theta3", "gyro2+gyro3"}
        Free angles ("gyro2+gyro3" keeps sigma_min(M), sigma_min(N_in) >= 0.3).
    seed : int
        Seed of the scenarios (the test scenarios use ``seed + 1``).
    n_test : int
        Independent scenarios for the out-of-sample check.
    """
    choice(free, "free", ("theta3", "gyro2+gyro3"))
    mis = positive_scalar(misalignment_arcmin, "misalignment_arcmin", allow_zero=True)
    if mis == 0:
        raise InvalidParameterError("misalignment_arcmin must be > 0 for a scenario design, got 0.0")
    rho = positive_scalar(penalty, "penalty", allow_zero=True)
    n_scenarios = integer(n_scenarios, "n_scenarios", minimum=1, maximum=64)
    n_test = integer(n_test, "n_test", minimum=1, maximum=10_000)
    seed = integer(seed, "seed", minimum=0)
    free6 = free == "gyro2+gyro3"
    d0 = design(theta21_deg, free=free, min_singular_value=0.3 if free6 else None)
    if not d0.success:
        raise InvalidParameterError(f"theta21_deg={theta21_deg!r}: no nominal design to start from ({d0.status})")
    o0 = d0.orientation
    Rs = scenario_rotations(int(n_scenarios), mis * ARCMIN, int(seed))
    Rt = scenario_rotations(int(n_test), mis * ARCMIN, int(seed) + 1)
    S = scenario_solver(int(n_scenarios), free6)
    ang0 = np.radians(o0.angles_deg.reshape(9))
    idx = [3, 4, 5, 6, 7, 8] if free6 else [6, 7, 8]
    Rflat = np.concatenate([Rs[k, i].reshape(-1, order="F") for k in range(len(Rs)) for i in range(3)])
    best = None
    for start in (ang0[idx], ang0[idx] + np.radians(2.0)):
        sol, status, _ = solve(S, x0=start, p=np.concatenate([ang0, Rflat, [rho, 1e-12]]), lbg=0.0, ubg=np.inf)
        ang = ang0.copy()
        ang[idx] = sol["x"].ravel()
        o = BlockOrientation(*(tuple(np.degrees(ang[3 * i : 3 * i + 3])) for i in range(3)))
        val = expected_J(o, Rs) + rho * float(np.linalg.norm(np.linalg.inv(o.output_axes)) ** 2)
        if np.isfinite(val) and (best is None or val < best[0]):
            best = (val, o, status)
    if best is None:
        return RobustDesign(o0, o0, d0.J, d0.J, *([float("nan")] * 4), 0.0, 0.0, rho, mis, int(n_scenarios),
                            "no stable solution", False)
    _, o, status = best
    fro = lambda oo: float(np.linalg.norm(np.linalg.inv(oo.output_axes)))  # noqa: E731
    Jn = lambda oo: make_candidate("x", "", oo).J  # noqa: E731
    return RobustDesign(
        orientation=o, nominal=o0, J_nominal_design=Jn(o0), J_robust_design=Jn(o),
        EJ_nominal_design=expected_J(o0, Rs), EJ_robust_design=expected_J(o, Rs),
        EJ_test_nominal=expected_J(o0, Rt), EJ_test_robust=expected_J(o, Rt),
        M_inv_fro_nominal=fro(o0), M_inv_fro_robust=fro(o), penalty=rho, misalignment_arcmin=mis,
        n_scenarios=int(n_scenarios), status=status, success=succeeded(status),
    )


def pareto_point(args: tuple) -> dict[str, Any]:
    """One point of :func:`pareto_front`: ``args = (kind, value, rate_hz, noise)``."""
    kind, value, rate, noise = args
    if kind == "min_singular_value":
        d = design(free="gyro2+gyro3", min_singular_value=float(value))
        if not d.success:
            return {"kind": kind, "value": value, "success": False, "J": float("nan"), "noise_amplification": float("nan")}
        o = d.orientation
        status = d.status
    else:
        r = robust_design(40.0, misalignment_arcmin=1.0, n_scenarios=1, penalty=float(value))
        o = r.orientation
        status = r.status
    c = make_candidate("p", "", o)
    na = noise_amplification(o, rate, noise, n_samples=8000)
    return {"kind": kind, "value": float(value), "success": True, "J": c.J, "noise_amplification": na["noise_amplification"],
            "noise_rms_rad_s": na["noise_rms_rad_s"], "M_inv_fro": na["M_inv_fro"], "sigma_min_output": c.sigma_min_output,
            "sigma_min_input": c.sigma_min_input, "angles_deg": o.angles_deg.reshape(9).round(6).tolist(), "status": status}


def pareto_points(args: Sequence[tuple]) -> list[dict[str, Any]]:
    """:func:`pareto_point` of each entry (a chunk for :func:`gyroblock.execution.run_chunks`)."""
    return [pareto_point(a) for a in args]


def pareto_front(
    min_singular_values: Sequence[float] = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7),
    penalties: Sequence[float] = (),
    rate_hz: float = 2000.0,
    noise: Any = None,
    executor: Any = None,
):
    """Trade-off between transient quality J and noise amplification.

    Points: the free six-angle design ``gb.design(free="gyro2+gyro3", min_singular_value=s)`` for
    each s (a larger s keeps the gyros' axes further from parallel: larger J, less noise), and
    optionally the penalized design of :func:`robust_design` at theta21 = 40 deg for each
    penalty weight. Noise amplification from :func:`noise_amplification` at ``rate_hz``.

    Returns
    -------
    pandas.DataFrame
        One row per point: ``kind``, ``value``, ``J``, ``noise_amplification``, ``M_inv_fro``,
        conditioning, angles, and ``pareto`` (True when no other point has both a smaller J and a
        smaller noise amplification).
    """
    nz = as_noise(noise) or SensorNoise(beta_rad=1e-6, Q=1e-6)
    args = [("min_singular_value", float(s), rate_hz, nz) for s in finite_array(min_singular_values, "min_singular_values").ravel()]
    args += [("penalty", float(p), rate_hz, nz) for p in finite_array(penalties, "penalties").ravel()]
    if not args:
        raise InvalidParameterError("pareto_front needs at least one min_singular_values or penalties entry, got none")
    for a in args:
        if a[0] == "min_singular_value" and not 0 < a[1] < 1:
            raise InvalidParameterError(f"min_singular_values must be in (0, 1), got {a[1]!r}")
        if a[0] == "penalty" and a[1] < 0:
            raise InvalidParameterError(f"penalties must be >= 0, got {a[1]!r}")
    rows = run_chunks(pareto_points, [[a] for a in args], executor=executor, desc="pareto front")
    df = pd.DataFrame(rows)
    J = df["J"].to_numpy(float)
    A = df["noise_amplification"].to_numpy(float)
    df["pareto"] = [bool(np.isfinite(J[i]) and not np.any((J < J[i]) & (A < A[i]))) for i in range(len(df))]
    return df
