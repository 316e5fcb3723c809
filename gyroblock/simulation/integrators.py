"""The symbolic simulation model and its CVODES integrators, cached per structure.

The gyros (1) with their regulators and the onboard algorithm (2) are one ODE
(:func:`block_dae`) in the normalized time s in [0, 1], t = t0 + T s, whose parameters are the
true and onboard orientations and gyro parameters, t0, T and the profile's coefficients. One
integrator (:func:`cvodes_integrator`) is built per structure (regulator orders, profile
structure, number of output points, tolerances) and reused for every orientation of a sweep.

Scaling
-------
The states (gimbal angles and rates, regulator states, x) of a response are proportional to
the size of its signal s (:func:`state_scale`: the amplitude of w, or of x0) up to the
nonlinear terms of (1) and (2), whose relative size grows like s (the gimbal angles in
K(beta), the B terms). Every absolute tolerance is therefore relative to s: CVODES's abstol is
``atol * s`` (its error test weights ``1 / (rtol |X_k| + atol s)`` are then those of the scaled
state X / s with abstol atol: the same steps for a step of 1e-12 rad/s as for one of 0.1 rad/s),
and the Newton solvers of the steady states solve for the scaled states, with residual tests
relative to s. s is rounded to a power of two, so that the scaling is exact in binary floating
point and close amplitudes share one integrator.

Memory
------
A run holds about :data:`BYTES_PER_OUTPUT_POINT` bytes per output point at once
(:func:`simulation_memory_bytes`, checked before the work starts); CasADi's ``std::bad_alloc``
(a ``RuntimeError``) or numpy's ``MemoryError`` during the work is raised as a
:class:`~gyroblock.errors.OutOfMemoryError` (:func:`trajectory`, :func:`signals`), never taken
for a failure of the integration.
"""

from __future__ import annotations

import hashlib
from functools import cache, lru_cache
from typing import Any

import casadi as ca
import numpy as np

from ..casadi_io import evaluate, is_out_of_memory
from ..codegen import compile_function
from ..errors import GyroblockError, OutOfMemoryError
from ..model import gyro_dynamics_function, inverse_problem_function
from ..interrupts import interrupt_safe
from ..layout import Layout
from ..validation import format_bytes
from .metrics import MAX_METRIC_POINTS
from .profiles import Profile, profile_expression, profile_length

__all__ = [
    "BYTES_PER_OUTPUT_POINT",
    "FALLBACK_CHUNK",
    "FALLBACK_STEPS",
    "beta_index",
    "block_dae",
    "cvodes_integrator",
    "dae_function",
    "gyro_steady_reading",
    "gyro_steady_state",
    "integrate_until_failure",
    "pack_parameters",
    "parameter_layout",
    "onboard_equilibrium",
    "rates_jacobian",
    "signals",
    "signals_map",
    "signals_point",
    "simulation_memory_bytes",
    "state_scale",
    "steady_state_solver",
    "t0_index",
    "trajectory",
]

#: Output intervals per chunk of the fallback integration after a failure.
FALLBACK_CHUNK = 64
#: CVODES steps per output interval in the fallback integration.
FALLBACK_STEPS = 2000
#: Memory a simulation holds per output point, bytes: measured 3.1 kB (peak resident set of
#: simulate and of simulate_gyros at 1e5 and 4e5 points, the paper's zero-order gyros): the
#: CVODES output (15 states), the map of the signals (0.8 kB: CasADi's per-point sparsities and
#: work), their numpy copies and the result's read-only arrays.
BYTES_PER_OUTPUT_POINT = 3200.0


def simulation_memory_bytes(n_points: int, n_states: int = 15) -> float:
    """Estimate of the memory one simulation over ``n_points`` output points holds at once, bytes.

    ``(n_points + MAX_METRIC_POINTS) * BYTES_PER_OUTPUT_POINT * max(1, n_states / 15)``: the
    output grid and, at most, the metrics grid (:data:`~gyroblock.simulation.metrics.MAX_METRIC_POINTS`
    points), at the measured :data:`BYTES_PER_OUTPUT_POINT`, scaled with the number of states
    (15 for zero-order regulators; each regulator state adds one).
    """
    return (float(n_points) + MAX_METRIC_POINTS) * BYTES_PER_OUTPUT_POINT * max(1.0, n_states / 15.0)


def _out_of_memory(exc: BaseException, what: str, n_points: int, n_states: int) -> OutOfMemoryError:
    return OutOfMemoryError(
        f"out of memory {what} on {n_points} output points ({type(exc).__name__}: "
        f"{'std::bad_alloc' if 'bad_alloc' in str(exc) else str(exc) or 'allocation failed'}): a simulation over "
        f"{n_points} points needs about {format_bytes(simulation_memory_bytes(n_points, n_states))} (estimate); "
        "expected fewer output points (n_points, or a larger dt)")


def state_scale(profile: Profile, t_end: float, x0: np.ndarray | None = None) -> float:
    """The size s of a response's states, rad/s: the scale of the absolute tolerances (module docstring).

    ``s = max(profile.rate_bound(t_end), max |x0|)``, rounded to the nearest power of two; 1
    when both are 0 (nothing moves: the states stay 0 exactly).
    """
    s = max(profile.rate_bound(t_end), float(np.max(np.abs(x0))) if x0 is not None else 0.0)
    if not s > 0:
        return 1.0
    return float(2.0 ** round(np.log2(s)))


@cache
def parameter_layout(orders: tuple[int, int, int], structure: tuple[int, tuple[float, ...] | None]) -> Layout:
    """The layout of the block DAE's parameter vector P (:class:`~gyroblock.layout.Layout`).

    ``theta`` (9, rad): the true gyros' angles; ``p``: their parameters
    (:func:`gyroblock.model.param_vector`, its length set by the regulators' orders);
    ``theta_ob``, ``p_ob``: what the onboard computer believes (zero-order parameters); ``t0``,
    ``T``: t = t0 + T s; ``pw``: the profile's coefficients (:func:`profile_length`).
    """
    return Layout(theta=9, p=gyro_dynamics_function(orders).size1_in(1), theta_ob=9,
                  p_ob=inverse_problem_function((0, 0, 0)).size1_in(1), t0=1, T=1, pw=profile_length(structure))


def pack_parameters(orders: tuple[int, int, int], structure: Any, theta: Any, p: Any, theta_ob: Any, p_ob: Any,
                    t0: float, T: float, pw: Any) -> np.ndarray:
    """P of the block DAE for these pieces (:func:`parameter_layout`: each checked for its size)."""
    return parameter_layout(orders, structure).pack(theta=theta, p=p, theta_ob=theta_ob, p_ob=p_ob, t0=t0, T=T, pw=pw)


@cache
def block_dae(orders: tuple[int, int, int], structure: tuple[int, tuple[float, ...] | None]) -> dict[str, Any]:
    """Gyros (1) + onboard algorithm (2) in normalized time s in [0, 1], t = t0 + T s.

    Parameters P laid out by :func:`parameter_layout`.
    Returns a dict: ``dae`` (state X = [z, x], ``ode`` = T dX/dt), ``signals`` ((X, s, P) -> w, w',
    Q, beta'', dx/dt, dQ/dt, all in physical time), ``jacobian`` ((X, s, P) -> d(dX/dt)/dX, 1/s),
    ``gyro_dae`` (the gyros alone) and the sizes ``nz``, ``npar``, ``nob``, ``npw``.
    """
    gyro = gyro_dynamics_function(orders)
    inv = inverse_problem_function((0, 0, 0))
    nz = sum(2 + ell for ell in orders)
    npar = gyro.size1_in(1)
    nob = inv.size1_in(1)
    npw = profile_length(structure)
    s = ca.SX.sym("s")
    z = ca.SX.sym("z", nz)
    x = ca.SX.sym("x", 3)
    P, par = parameter_layout(orders, structure).symbols()
    theta, p, theta_ob, p_ob, t0, T, pw = (par[k] for k in ("theta", "p", "theta_ob", "p_ob", "t0", "T", "pw"))
    t = t0 + T * s
    w, dw = profile_expression(t, pw, structure)
    dz, Q, ddbeta = gyro(theta, p, z, w, dw)
    ib = beta_index(orders)
    beta = ca.vertcat(*[z[i] for i in ib])
    dbeta = ca.vertcat(*[z[i + 1] for i in ib])
    dx = inv(theta_ob, p_ob, x, beta, dbeta, ddbeta, Q)
    X = ca.vertcat(z, x)
    rates = ca.vertcat(dz, dx)  # dX/dt, physical time
    # Q is a function of the gyro states only: dQ/dt = (dQ/dz) dz/dt, exact
    dQ = ca.jtimes(Q, z, dz)
    sig = ca.Function("signals", [X, s, P], [w, dw, Q, ddbeta, dx, dQ], ["X", "s", "P"],
                      ["w", "dw", "Q", "ddbeta", "dx", "dQ"])
    jac = ca.Function("rates_jacobian", [X, s, P], [ca.jacobian(rates, X)], ["X", "s", "P"], ["J"])
    return {"dae": {"x": X, "t": s, "p": P, "ode": T * rates}, "signals": sig, "jacobian": jac, "nz": nz,
            "npar": npar, "nob": nob, "npw": npw, "gyro_dae": {"x": z, "t": s, "p": P, "ode": T * dz}}


def beta_index(orders: tuple[int, int, int]) -> list[int]:
    idx, k = [], 0
    for ell in orders:
        idx.append(k)
        k += 2 + ell
    return idx


def _cvodes_options(rtol: float, atol: float, max_num_steps: int) -> dict[str, Any]:
    return {"reltol": rtol, "abstol": atol, "max_num_steps": max_num_steps, "print_stats": False,
            "show_eval_warnings": False, "disable_internal_warnings": True}


def _structure_tag(orders: tuple[int, int, int], structure: Any) -> str:
    """A short C-identifier-safe tag of (orders, structure), for the names of compiled functions."""
    return hashlib.sha256(repr((tuple(orders), structure)).encode()).hexdigest()[:10]


def _named_copy(f: ca.Function, name: str) -> ca.Function:
    """``f`` rebuilt from its own SX expressions under ``name`` (the name of its compiled code)."""
    args = f.sx_in()
    return ca.Function(name, args, f.call(args), f.name_in(), f.name_out())


@cache
def dae_function(orders: tuple[int, int, int], structure: Any, which: str = "dae") -> ca.Function | dict[str, Any]:
    """The ODE ``which`` of :func:`block_dae` for CVODES, compiled with its Jacobian when possible.

    A Function with the integrator's own signature ``(t, x, z, p, u) -> (ode, alg, quad, zero)``
    (taken from the oracle CasADi builds for the symbolic ODE, so the two cannot differ), compiled
    by :func:`gyroblock.codegen.compile_function` together with its Jacobian, which CVODES's
    Newton iteration evaluates; the same expressions in C, so the same steps and the same
    trajectory to rounding (measured 3e-15 on the paper's step) in about half the time. The
    symbolic ODE dict when compiling is off or impossible.
    """
    d = block_dae(orders, structure)[which]
    oracle = ca.integrator("gyroblock_oracle", "cvodes", d, 0.0, [0.0, 1.0]).oracle()
    f = _named_copy(oracle, f"gyroblock_{which}_rhs_{_structure_tag(orders, structure)}")
    return compile_function(f, with_jacobian=True) or d


@lru_cache(maxsize=64)
def cvodes_integrator(orders: tuple[int, int, int], structure: Any, n_points: int, rtol: float, atol: float,
            max_num_steps: int, which: str = "dae") -> ca.Function:
    """CVODES over n_points outputs on the normalized grid [0, 1] (t_end is a parameter).

    ``which="dae"``: gyros (1) and onboard algorithm (2) together; ``"gyro_dae"``: the gyros alone
    (they do not depend on the onboard algorithm: used when (2) blew up). The right-hand side
    and its Jacobian are compiled C when possible (:func:`dae_function`).
    """
    grid = np.linspace(0.0, 1.0, n_points)
    return interrupt_safe(ca.integrator(f"gyroblock_{which}_{n_points}", "cvodes", dae_function(orders, structure, which),
                                        0.0, grid, _cvodes_options(rtol, atol, max_num_steps)))  # Ctrl-C: solver_options


@cache
def signals_point(orders: tuple[int, int, int], structure: Any) -> ca.Function:
    """The ``signals`` Function of :func:`block_dae` at one point, compiled C when possible."""
    f = block_dae(orders, structure)["signals"]
    return compile_function(_named_copy(f, f"gyroblock_signals_{_structure_tag(orders, structure)}")) or f


@lru_cache(maxsize=64)
def signals_map(orders: tuple[int, int, int], structure: Any, n_points: int) -> ca.Function:
    """w, w', Q, beta'', dx/dt and dQ/dt on n_points of a grid: (X, s, P) with X and s one column a point.

    The parameters P are one column for all points (not repeated per point); the map calls the
    compiled point function (:func:`signals_point`), so no size needs its own compile.
    """
    return signals_point(orders, structure).map(f"signals_map{n_points}", "serial", n_points, [2], [])


def signals(orders: tuple[int, int, int], structure: Any, n_points: int, X: np.ndarray, s_grid: np.ndarray,
            P: np.ndarray) -> tuple[np.ndarray, ...]:
    """w, w', Q, beta'', dx/dt, dQ/dt (each (3, n_points)) of the states X (columns) at the points ``s_grid``.

    :func:`signals_map` evaluated; running out of memory (building the map or evaluating it)
    raises :class:`~gyroblock.errors.OutOfMemoryError`.
    """
    try:
        return evaluate(signals_map(orders, structure, n_points), [X, s_grid, P])
    except (RuntimeError, MemoryError) as exc:
        if isinstance(exc, GyroblockError) or not is_out_of_memory(exc):
            raise
        raise _out_of_memory(exc, "evaluating the signals", n_points, X.shape[0]) from exc


def trajectory(orders: tuple[int, int, int], structure: Any, n_points: int, rtol: float, atol: float,
               max_num_steps: int, x0: np.ndarray, P: np.ndarray, which: str = "dae") -> np.ndarray:
    """The states (rows) at the n_points outputs (columns) of :func:`cvodes_integrator` from ``x0``.

    ``atol`` is CVODES's abstol itself (the caller scales it: module docstring).

    Raises
    ------
    RuntimeError
        CVODES failed (as the integrator's call does).
    OutOfMemoryError
        Out of memory building or running the integrator (CasADi's ``std::bad_alloc``): not a
        failure of the integration.
    """
    try:
        return evaluate(cvodes_integrator(orders, structure, n_points, rtol, atol, max_num_steps, which),
                        {"x0": x0, "p": P}, n_out=1)[0]
    except (RuntimeError, MemoryError) as exc:
        if isinstance(exc, GyroblockError) or not is_out_of_memory(exc):
            raise
        raise _out_of_memory(exc, "in the CVODES integration", n_points, np.size(x0)) from exc


@cache
def steady_state_solver(orders: tuple[int, int, int]) -> ca.Function:
    """Newton solver of dz = 0 in (1) for a constant w: the gyros' steady state.

    ``(z0, [theta, p, w]) -> (z_ss, Q_ss)``. Newton works on the scaled state ``z / s``,
    ``s = max_j |w_j|`` (1 for w = 0), with the residual ``dz / s``: its stopping tests (residual
    below 1e-14, step below 1e-12) are then relative to the size of the signal, and a step of
    1e-12 rad/s gets the steady state to the same relative accuracy as one of 0.1 rad/s.
    """
    gyro = gyro_dynamics_function(orders)
    nz = sum(2 + ell for ell in orders)
    npar = gyro.size1_in(1)
    zsc = ca.SX.sym("z_scaled", nz)
    theta = ca.SX.sym("theta", 9)
    p = ca.SX.sym("p", npar)
    w = ca.SX.sym("w", 3)
    sc = ca.SX.sym("scale")
    dz = gyro(theta, p, sc * zsc, w, ca.SX.zeros(3))[0] / sc
    g = ca.Function("g", [zsc, ca.vertcat(theta, p, w, sc)], [dz])
    rf = ca.rootfinder("gyro_steady_state", "newton", g, {"abstol": 1e-14, "max_iter": 50, "error_on_fail": False})
    zq = ca.SX.sym("z0", nz)
    par = ca.SX.sym("par", 9 + npar + 3)
    wmax = ca.mmax(ca.fabs(par[-3:]))
    scale = ca.if_else(wmax > 0, wmax, 1.0)
    zs = scale * rf(zq / scale, ca.vertcat(par, scale))
    Qs = gyro(par[0:9], par[9 : 9 + npar], zs, par[-3:], ca.SX.zeros(3))[1]
    return interrupt_safe(ca.Function("gyro_ss", [zq, par], [zs, Qs]))  # Newton inside: Ctrl-C deferred


def t0_index(structure: Any, n_params: int) -> int:
    """Index of t0 in the parameter vector P (T follows it; :func:`parameter_layout`)."""
    return n_params - profile_length(structure) - 2  # P ends with t0, T, pw (parameter_layout)


def rates_jacobian(orders: tuple[int, int, int], structure: Any, X: np.ndarray, P: np.ndarray) -> np.ndarray:
    """d(dX/dt)/dX of gyros (1) + onboard algorithm (2) at the state X (1/s), at s = 1 (t = t0 + T)."""
    return np.asarray(block_dae(orders, structure)["jacobian"](X, 1.0, P).full())


def integrate_until_failure(orders, structure, n, rtol, atol, max_num_steps, X0, P, T, bound):
    """Chunk by chunk, keeping the trajectory up to a failure or a blow-up (NaN after it).

    Chunks of :data:`FALLBACK_CHUNK` output intervals; a failed chunk is redone interval by
    interval to locate the failure. Integration stops once max|x| exceeds ``bound``. At most
    :data:`FALLBACK_STEPS` steps per output interval (fewer than a whole run's budget: near a
    blow-up CVODES would spend them all before failing).
    """
    max_num_steps = min(int(max_num_steps), FALLBACK_STEPS)
    X = np.full((X0.size, n), np.nan)
    X[:, 0] = X0
    dt = T / (n - 1)
    Pk = P.copy()
    k_t0 = t0_index(structure, P.size)
    nz = X0.size - 3
    k, xk = 0, X0
    while k < n - 1:
        m = min(FALLBACK_CHUNK, n - 1 - k)
        Pk[k_t0], Pk[k_t0 + 1] = k * dt, m * dt
        try:
            Xc = trajectory(orders, structure, m + 1, rtol, atol, max_num_steps, xk, Pk)  # m intervals
        except RuntimeError:
            Xc = None
        if Xc is not None and np.all(np.isfinite(Xc)) and np.max(np.abs(Xc[nz:])) <= bound:
            X[:, k + 1 : k + m + 1] = Xc[:, 1:]
            k, xk = k + m, Xc[:, -1]
            continue
        for kk in range(k, k + m):
            Pk[k_t0], Pk[k_t0 + 1] = kk * dt, dt
            try:
                x1 = trajectory(orders, structure, 2, rtol, atol, max_num_steps, xk, Pk)[:, -1]
            except RuntimeError:
                return X, f"integration failed at t = {kk * dt:.6g} s"
            if not np.all(np.isfinite(x1)):
                return X, f"non-finite state at t = {(kk + 1) * dt:.6g} s"
            X[:, kk + 1] = x1
            xk = x1
            if np.max(np.abs(x1[nz:])) > bound:
                return X, f"|x| exceeded {bound:.3g} rad/s at t = {(kk + 1) * dt:.6g} s (integration stopped)"
        k += m
    return X, None


def gyro_steady_state(orders: tuple[int, int, int], P: np.ndarray, z_guess: np.ndarray, w_final: np.ndarray,
                      rate_scale: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The gyros' steady state (z_ss, Q_ss) of (1) for the constant w = ``w_final`` (Newton from ``z_guess``).

    None when Newton does not converge: the residual of dz/dt above ``1e-8 s max(1, rate_scale)``,
    ``s = max_j |w_j|`` (the size of the states, 1 for w = 0) and ``rate_scale`` the gyros'
    largest rate H/A (1/s): the residual's components are beta' (of size s) and beta'' (of size
    (H/A) s), so the test is relative, the same for any amplitude of w.
    """
    theta, p = P[:9], P[9 : 9 + gyro_dynamics_function(orders).size1_in(1)]  # the leading pieces of parameter_layout
    zs, Qs = steady_state_solver(orders)(z_guess, np.concatenate([theta, p, w_final]))
    zs = zs.full().ravel()
    Qs = Qs.full().ravel()
    dz = gyro_dynamics_function(orders)(theta, p, zs, w_final, np.zeros(3))[0].full().ravel()
    s = float(np.max(np.abs(w_final))) or 1.0
    if not np.all(np.isfinite(zs)) or not np.max(np.abs(dz)) <= 1e-8 * s * max(1.0, rate_scale):
        return None
    return zs, Qs


def gyro_steady_reading(orders, P, X, w_final, gyros_ob) -> np.ndarray:
    """Classic readings -Q_i/H_i at the steady state of (1) for the constant final w (NaN if not found)."""
    nz = sum(2 + ell for ell in orders)
    ss = gyro_steady_state(orders, P, X[:nz, -1], w_final, max(g.H / g.A for g in gyros_ob))
    if ss is None:
        return np.full(3, np.nan)
    H = np.array([g.H for g in gyros_ob])
    return -ss[1] / H


@cache
def _equilibrium_solver() -> Any:
    """Newton solver of x' = 0 in (2) (zero-order onboard model) for given steady gyro signals.

    ``(x0, [theta_ob, p_ob, beta, Q, s]) -> x``; Newton works on ``x / s`` with the residual
    ``x' / s`` (s: the size of the signal), so that its absolute stopping tests are relative to s.
    """
    inv = inverse_problem_function((0, 0, 0))
    xsc = ca.SX.sym("x_scaled", 3)
    theta_ob = ca.SX.sym("theta_ob", 9)
    p_ob = ca.SX.sym("p_ob", inv.size1_in(1))
    beta = ca.SX.sym("beta", 3)
    Q = ca.SX.sym("Q", 3)
    sc = ca.SX.sym("scale")
    par = ca.vertcat(theta_ob, p_ob, beta, Q, sc)
    g = ca.Function("g", [xsc, par], [inv(theta_ob, p_ob, sc * xsc, beta, ca.SX.zeros(3), ca.SX.zeros(3), Q) / sc])
    rf = ca.rootfinder("onboard_equilibrium", "newton", g, {"abstol": 1e-13, "max_iter": 60, "error_on_fail": False})
    xq = ca.SX.sym("x0", 3)
    pq = ca.SX.sym("par", par.numel())
    xe = pq[-1] * rf(xq / pq[-1], pq)
    return interrupt_safe(ca.Function("onboard_eq", [xq, pq], [xe]))  # Newton inside: Ctrl-C deferred


def onboard_equilibrium(P: np.ndarray, n_gyro_params: int, beta_ss: np.ndarray, Q_ss: np.ndarray,
                        x_guess: np.ndarray, rate_scale: float, signal_scale: float = 1.0) -> np.ndarray | None:
    """The equilibrium of the onboard algorithm (2) nearest ``x_guess`` (Newton), rad/s; None if not found.

    At the gyros' steady state (beta' = beta'' = 0) an equilibrium solves
    ``H_i d^i_2 . x + B_i (d^i_2 . x)(d^i_3 . x) = -Q_i`` (i = 1, 2, 3), D^i = K(beta_i) N^i of the
    onboard model: three quadratic equations, so besides the intended x = w (for an exact onboard
    model) there can be others, at |x| of order H/B. Newton works on ``x / signal_scale``; the
    equilibrium is accepted when its residual (x', 1/s times rad/s) is below
    ``1e-8 rate_scale max(|x_e|, signal_scale)``: relative, for any amplitude.
    """
    nob = inverse_problem_function((0, 0, 0)).size1_in(1)
    k = 9 + n_gyro_params
    s = float(signal_scale) if signal_scale > 0 else 1.0
    par = np.concatenate([P[k : k + 9], P[k + 9 : k + 9 + nob], beta_ss, Q_ss, [s]])
    xe = np.asarray(_equilibrium_solver()(x_guess, par).full()).ravel()
    if not np.all(np.isfinite(xe)):
        return None
    res = np.asarray(inverse_problem_function((0, 0, 0))(P[k : k + 9], P[k + 9 : k + 9 + nob], xe, beta_ss, np.zeros(3),
                                                         np.zeros(3), Q_ss).full()).ravel()
    if not np.max(np.abs(res)) <= 1e-8 * rate_scale * max(float(np.max(np.abs(xe))), s):
        return None
    return xe
