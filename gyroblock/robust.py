"""Robustness of a block orientation: what the paper's exact onboard computer does not have.

The paper's onboard computer knows the gyros exactly and receives exact, continuous beta, beta',
beta'' and Q. This module takes each of those assumptions away, on top of
:func:`gyroblock.simulate.simulate`, and runs Monte Carlo over them with a seeded generator:

* **Mounting misalignment** (unknown on board). The true DCM of gyro i is
  ``N_true = R(delta_i) N_nominal`` with ``R(delta) = dcm_rad(delta_1, delta_2, delta_3)``, i.e. a
  small passive rotation by ``delta_i`` about the gyro's own case axes (output, input, spin);
  ``delta_i,k ~ normal(0, misalignment_arcmin)`` independently for the 9 angles. The onboard
  algorithm keeps the nominal orientation.
* **Parameter mismatch** (unknown on board). Each true H, A, B, c, kappa of each gyro is the
  nominal one times ``exp(param_spread * z)``, ``z ~ normal(0, 1)`` (log-normal: positive, a
  relative standard deviation of ``param_spread`` to first order). The onboard model keeps the
  nominal values (kappa does not enter (2): the computer measures Q).
* **Sensor noise and quantization** (:class:`SensorNoise`) on the sampled beta and Q: white
  Gaussian noise, then rounding to the quantization step.
* **Finite sampling rate.** With ``rate_hz`` given, the gyros (1) are simulated exactly
  (CVODES) and sampled at ``h = 1 / rate_hz``; the onboard algorithm (2) runs as a discrete-time
  integrator at that rate, fed with the measured samples; beta' and beta'' are backward
  differences of the sampled beta (:func:`finite_differences`; before t = 0 the block is at rest,
  beta = 0). The right-hand side is :func:`gyroblock.model.inverse_problem_function`; the
  discrete schemes are in :func:`sampled_onboard`.

Discrete schemes and their honest limits
----------------------------------------
The inverse problem is stiff: its eigenvalues are ``(H/A) lambda(F)``, about -500..-3000 1/s for
the designs here. Explicit (forward) Euler is stable only when ``|1 + h lambda| < 1`` for every
eigenvalue: for the J-optimal block at 40 deg (lambda = -1000, -469 +- 883j 1/s) it needs about
h < 1.2 ms for the real pole but h < 1.2 ms * 0.47 for the complex pair, i.e. a rate above
about 1.9 kHz, and it blows up below (a test shows it). Backward Euler (the default) and the
trapezoidal rule are A-stable at every rate; (2) is linear in x' and nearly linear in x (the B
term), so each implicit step is solved by three Newton iterations (quadratic convergence from
x_k; the residual is checked). Backward Euler with first-order backward differences telescopes
the beta'' term exactly (``h beta''_{k+1} = beta'_{k+1} - beta'_k``), so its discrete algorithm is
the one of the "u = M x + beta'" form of (2), first-order accurate in h. The price of measuring
the output-axis rates through differentiated beta is noise: white beta noise of standard
deviation s reaches beta' as about ``sqrt(2) s / h``, which x carries almost unfiltered (x
contains ``-M^{-1} beta'``). Faster sampling shortens the delay (h/2) and raises that noise: the
trade-off is shown by :func:`noise_amplification` against ``rate_hz``.

Metrics of a Monte Carlo run
----------------------------
The columns of :meth:`gyroblock.simulate.Simulation.metrics`, with the same definitions, plus the
drawn errors. For a sampled run the metrics of x are those of the discrete estimate on the sample
grid (overshoot: the largest sample; settling: last exit by linear interpolation between
samples), and the static error is the mean of ``(x_j - w_j) / w_j * 100`` over the *steady
window*, the last :data:`STEADY_FRACTION` of the span, so that noise averages out.

Further columns: ``classic_body_error_pct_j`` is the static error of the classic body-rate
estimate ``N_in,nominal^{-1} x*_ss`` (three classic readings at the gyros' exact steady state,
resolved with the nominal input axes: what a classic block computer outputs, misalignment
included), the reference for ``static_error_pct_j``. ``noise_rms_rad_s`` is the RMS over the
axes of the standard deviation of ``x_j - w_j`` in the steady window, ``classic_noise_rms_rad_s``
the same for the classic readings' noise ``-(Q_meas - Q)/H``, and the **noise amplification** is
each divided by the rate-equivalent injected noise

    sigma_in = sqrt(mean_i [ (kappa_i s_beta / H_i)^2 + (s_Q / H_i)^2 ]),    s^2 = sigma^2 + q^2 / 12

(the gyro's own static scale: a steady beta_i reads ``-kappa_i beta_i / H_i`` rad/s, a steady Q_i
reads ``-Q_i / H_i``), so the classic reading's amplification is at most 1 and a value of 300 for x
means the onboard estimate is 300 times noisier than the sensors' static rate-equivalent noise.

Scale-out
---------
``executor=None`` runs serially (in this process, no start-up cost; the same convention as
:func:`gyroblock.design.sweep`); ``executor="process"`` makes a
:class:`~concurrent.futures.ProcessPoolExecutor` (``n_workers`` processes, default
``os.cpu_count()``) for the call and shuts it down after; any
:class:`concurrent.futures.Executor` (a Dask ``Client.get_executor()``, a pool of one's own) is
used as given. Run i draws everything from ``SeedSequence(seed, spawn_key=(i,))``, in a fixed
order, whatever the spreads (a zero spread multiplies its draws by zero), so results are
identical run for run whatever the executor and the chunking, and a run's errors scale linearly
with the spreads (common random numbers).
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import asdict, dataclass
from functools import lru_cache
from typing import Any, Mapping, Sequence

import casadi as ca
import numpy as np

from ._validate import choice, finite_array, finite_scalar, positive_scalar
from .errors import InvalidParameterError
from .model import (
    _gyro_param_len,
    _orientation_arg,
    check_output_axes,
    gyro_dynamics_function,
    inverse_problem_function,
    linearized_F,
    lyapunov_sym,
    param_vector,
    sylvester_minors_sym,
    theta_rad,
)
from .orientation import BlockOrientation, dcm_rad, euler_from_dcm
from .params import GyroParams, as_gyro_triple

__all__ = [
    "ARCMIN",
    "METHODS",
    "PARAM_NAMES",
    "STARTS",
    "STEADY_FRACTION",
    "Candidate",
    "MonteCarloSpec",
    "SensorNoise",
    "candidates",
    "default_executor",
    "finite_differences",
    "misalign",
    "monte_carlo",
    "compare_candidates",
    "noise_amplification",
    "pareto_front",
    "perturb_params",
    "recommendation_table",
    "robust_design",
    "run_one",
    "sampled_onboard",
    "static_error_sensitivity",
    "summarize",
]

#: one arc-minute in radians
ARCMIN = math.pi / (180.0 * 60.0)
#: discrete schemes of the onboard algorithm
METHODS = ("backward_euler", "trapezoidal", "forward_euler")
#: the mismatched parameters of each gyro, in the order of the drawn factors
PARAM_NAMES = ("H", "A", "B", "c", "kappa")
#: when the sampled onboard computer starts: "after_step" = at t = 0+ with x = 0 and a
#: differentiator history consistent with the gyros' state at 0+ (the paper's and
#: :func:`gyroblock.simulate.simulate`'s experiment: the jump of beta' at t = 0 is not seen);
#: "at_rest" = running before the step (beta = 0 before t = 0): the differentiated beta then
#: carries the jump of beta' (the impulse in beta''), and x jumps close to w within a sample
STARTS = ("after_step", "at_rest")
#: the steady window of a sampled run: the last quarter of the span
STEADY_FRACTION = 0.25
#: a discrete estimate above this factor times max|w| is declared diverged (blow-up)
BLOWUP_FACTOR = 1e6
#: Newton iterations per implicit step
NEWTON_ITERS = 3
_AXES = ("out", "in", "spin")


# --------------------------------------------------------------------------------------------
# inputs


@dataclass(frozen=True)
class SensorNoise:
    """Noise and quantization of the sampled sensor signals.

    Attributes
    ----------
    beta_rad : float
        Standard deviation of white Gaussian noise on each sample of beta_i, rad (>= 0).
    Q : float
        Standard deviation of white noise on each sample of Q_i, units of Q (H rad/s) (>= 0).
    beta_quant_rad : float
        Quantization step of beta, rad (0 = none).
    Q_quant : float
        Quantization step of Q (0 = none).
    """

    beta_rad: float = 0.0
    Q: float = 0.0
    beta_quant_rad: float = 0.0
    Q_quant: float = 0.0

    def __post_init__(self) -> None:
        for name in ("beta_rad", "Q", "beta_quant_rad", "Q_quant"):
            object.__setattr__(self, name, positive_scalar(getattr(self, name), f"noise.{name}", allow_zero=True))

    @property
    def is_zero(self) -> bool:
        return not (self.beta_rad or self.Q or self.beta_quant_rad or self.Q_quant)

    @property
    def beta_total(self) -> float:
        """sqrt(sigma^2 + q^2/12) of beta, rad."""
        return math.sqrt(self.beta_rad**2 + self.beta_quant_rad**2 / 12.0)

    @property
    def Q_total(self) -> float:
        """sqrt(sigma^2 + q^2/12) of Q."""
        return math.sqrt(self.Q**2 + self.Q_quant**2 / 12.0)


def _as_noise(noise: Any) -> SensorNoise | None:
    if noise is None:
        return None
    if isinstance(noise, SensorNoise):
        return noise
    if isinstance(noise, Mapping):
        unknown = set(noise) - {"beta_rad", "Q", "beta_quant_rad", "Q_quant"}
        if unknown:
            raise InvalidParameterError(
                f"noise has unknown keys {sorted(unknown)}; expected a subset of beta_rad, Q, beta_quant_rad, Q_quant"
            )
        return SensorNoise(**noise)
    raise InvalidParameterError(f"noise must be None, a SensorNoise or a dict of its fields, got {noise!r}")


def _spread(value: Any, name: str) -> float:
    v = finite_scalar(value, name)
    if v < 0:
        raise InvalidParameterError(f"{name} must be >= 0, got {v!r}")
    return v


def _rate(value: Any) -> float | None:
    if value is None:
        return None
    v = finite_scalar(value, "rate_hz")
    if v <= 0:
        raise InvalidParameterError(f"rate_hz must be > 0 (Hz) or None for the continuous onboard algorithm, got {v!r}")
    return v


# --------------------------------------------------------------------------------------------
# the drawn errors


def misalign(orientation: BlockOrientation, delta_rad: Any) -> BlockOrientation:
    """The true mounting: ``N_true^i = dcm_rad(delta_i) N^i`` for each gyro.

    Parameters
    ----------
    orientation : BlockOrientation
        The nominal mounting.
    delta_rad : (3, 3) array_like
        Row i: small rotation of gyro i about its case axes (output, input, spin), rad.

    Returns
    -------
    BlockOrientation
        Euler angles (12) of the rotated DCMs, degrees.
    """
    d = finite_array(delta_rad, "delta_rad", shape=(3, 3))
    if not np.any(d):
        return orientation
    N = orientation.dcms
    angles = [euler_from_dcm(dcm_rad(*d[i]) @ N[i], tol=1e-8) for i in range(3)]
    return BlockOrientation(*(tuple(a) for a in angles))


def perturb_params(params: Any, factors: Any) -> tuple[GyroParams, GyroParams, GyroParams]:
    """True gyros: each of H, A, B, c, kappa of gyro i times ``factors[i, k]`` (order :data:`PARAM_NAMES`)."""
    gyros = as_gyro_triple(params)
    f = finite_array(factors, "factors", shape=(3, len(PARAM_NAMES)))
    return tuple(g.replace(**{n: getattr(g, n) * float(f[i, k]) for k, n in enumerate(PARAM_NAMES)})
                 for i, g in enumerate(gyros))  # type: ignore[return-value]


def _draws(seed: int, i: int, sigma_mis_rad: float, param_spread: float, n_samples: int):
    """All random numbers of run i, always drawn in the same order (independent of the spreads)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))
    delta = rng.standard_normal((3, 3)) * sigma_mis_rad
    z = rng.standard_normal((3, len(PARAM_NAMES)))
    factors = np.exp(param_spread * z)
    nb = rng.standard_normal((n_samples, 3)) if n_samples else None
    nq = rng.standard_normal((n_samples, 3)) if n_samples else None
    return delta, factors, nb, nq


# --------------------------------------------------------------------------------------------
# the sampled onboard algorithm


def finite_differences(beta: Any, h: float, dbeta0: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """beta' and beta'' of sampled beta by first-order backward differences.

    ``beta'_k = (beta_k - beta_{k-1}) / h``, ``beta''_k = (beta'_k - beta'_{k-1}) / h``. The
    history before the first sample is the block at rest (beta = 0) when ``dbeta0`` is None, else
    the straight line through beta_0 with slope ``dbeta0`` (a differentiator already running when
    the computer starts at t = 0+: beta'_0 = dbeta0, beta''_0 = 0). Delay h/2 per difference; white noise of
    std s becomes ``sqrt(2) s / h`` on beta' and ``sqrt(6) s / h^2`` on beta'' (whose effect on x
    backward Euler cancels back to the order of beta', see the module docstring).

    Parameters
    ----------
    beta : (n, 3) array_like
        Samples, rad, from t = 0.
    h : float
        Sampling period, s.
    """
    b = np.asarray(beta, float)
    if dbeta0 is None:
        b_m1 = np.zeros((1, b.shape[1]))
        d_m1 = np.zeros((1, b.shape[1]))
    else:
        d0 = np.asarray(dbeta0, float).reshape(1, -1)
        b_m1 = b[:1] - h * d0
        d_m1 = d0
    prev = np.vstack([b_m1, b[:-1]])
    db = (b - prev) / h
    prev_d = np.vstack([d_m1, db[:-1]])
    ddb = (db - prev_d) / h
    return db, ddb


@lru_cache(maxsize=None)
def _step_function(method: str) -> ca.Function:
    """One step x_k -> x_{k+1} of the discrete onboard algorithm (2), CasADi.

    Inputs: ``x`` (3,), ``s`` (24,) = signals at k and k+1 (beta, beta', beta'', Q each (3,)),
    ``theta`` (9,) rad, ``p`` onboard parameters, ``h`` s. Output ``x_next`` and the residual
    of the implicit equation (0 for forward Euler).
    """
    f = inverse_problem_function((0, 0, 0))
    x = ca.SX.sym("x", 3)
    s = ca.SX.sym("s", 24)
    theta = ca.SX.sym("theta", 9)
    p = ca.SX.sym("p", 3 * _gyro_param_len(0))
    h = ca.SX.sym("h")

    def rhs(xx: ca.SX, k: int) -> ca.SX:
        o = 12 * k
        return f(theta, p, xx, s[o : o + 3], s[o + 3 : o + 6], s[o + 6 : o + 9], s[o + 9 : o + 12])

    if method == "forward_euler":
        xn = x + h * rhs(x, 0)
        res = ca.SX.zeros(1)
    else:
        z = ca.SX.sym("z", 3)
        if method == "backward_euler":
            g = z - x - h * rhs(z, 1)
        else:  # trapezoidal
            g = z - x - 0.5 * h * (rhs(x, 0) + rhs(z, 1))
        G = ca.Function("g", [z, x, s, theta, p, h], [g, ca.jacobian(g, z)])
        xn = x
        for _ in range(NEWTON_ITERS):
            gv, Jv = G(xn, x, s, theta, p, h)
            xn = xn - ca.solve(Jv, gv)
        res = ca.norm_inf(G(xn, x, s, theta, p, h)[0])
    return ca.Function(f"onboard_{method}", [x, s, theta, p, h], [xn, res], ["x", "s", "theta", "p", "h"],
                       ["x_next", "residual"])


@lru_cache(maxsize=32)
def _discrete_integrator(method: str, n_steps: int) -> ca.Function:
    return _step_function(method).mapaccum(f"onboard_{method}_{n_steps}", n_steps)


def _onboard_p(params: Sequence[GyroParams]) -> np.ndarray:
    return np.concatenate([[g.H, g.A, g.B, g.c, g.kappa, 0.0, 0.0] for g in params])


def sampled_onboard(
    orientation: BlockOrientation,
    params: Any,
    rate_hz: float,
    beta: Any,
    Q: Any,
    *,
    method: str = "backward_euler",
    x0: Any = None,
    dbeta0: Any = None,
) -> tuple[np.ndarray, float]:
    """The onboard algorithm (2) as a discrete-time integrator fed with sampled signals.

    Parameters
    ----------
    orientation, params :
        What the onboard computer believes (nominal mounting and gyros).
    rate_hz : float
        Sampling and computing rate, Hz.
    beta, Q : (n, 3) array_like
        Measured samples at ``t_k = k / rate_hz``, k = 0..n-1 (rad; units of Q).
    method : {"backward_euler", "trapezoidal", "forward_euler"}
        Discrete scheme (module docstring); the inputs of a step are the samples at its ends.
    x0 : (3,), optional
        x at t = 0, rad/s (default 0).
    dbeta0 : (3,), optional
        History of the differentiator (:func:`finite_differences`): None = at rest before the
        first sample.

    Returns
    -------
    x : (n, 3) ndarray
        Estimates at the sample times, rad/s (inf/NaN after a blow-up of an unstable scheme).
    residual : float
        Largest residual of the implicit equations (0 for forward Euler).
    """
    choice(method, "method", METHODS)
    h = 1.0 / positive_scalar(rate_hz, "rate_hz")
    b = np.asarray(beta, float)
    q = np.asarray(Q, float)
    n = b.shape[0]
    db, ddb = finite_differences(b, h, dbeta0)
    S = np.hstack([b, db, ddb, q])  # (n, 12)
    pairs = np.hstack([S[:-1], S[1:]]).T  # (24, n-1)
    xx0 = np.zeros(3) if x0 is None else finite_array(x0, "x0", shape=(3,))
    out = _discrete_integrator(method, n - 1)(xx0, pairs, theta_rad(orientation), _onboard_p(as_gyro_triple(params)), h)
    x = np.vstack([xx0[None, :], np.asarray(out[0].full()).T])
    r = np.asarray(out[1].full()).ravel()
    return x, float(np.max(r)) if r.size else 0.0


# --------------------------------------------------------------------------------------------
# one run


@dataclass(frozen=True)
class MonteCarloSpec:
    """Everything a Monte Carlo run needs (picklable, sent to the workers).

    Attributes
    ----------
    orientation : BlockOrientation
        Nominal mounting (known on board).
    params : tuple of 3 GyroParams
        Nominal gyros (known on board).
    amplitude : tuple of 3 float
        Step of w, rad/s.
    t_end : float
        s.
    misalignment_arcmin, param_spread : float
        Standard deviations (arc-minutes; relative).
    noise : SensorNoise or None
    rate_hz : float or None
        None: continuous onboard algorithm with exact signals (:func:`gyroblock.simulate.simulate`).
    seed : int
    method : str
        Discrete scheme (sampled runs).
    rtol, atol : float
        CVODES tolerances of the gyro simulation.
    start : {"after_step", "at_rest"}
        When the sampled onboard computer starts (see :data:`STARTS`).
    """

    orientation: BlockOrientation
    params: tuple[GyroParams, GyroParams, GyroParams]
    amplitude: tuple[float, float, float] = (0.10472, 0.10472, 0.10472)
    t_end: float = 0.1
    misalignment_arcmin: float = 0.0
    param_spread: float = 0.0
    noise: SensorNoise | None = None
    rate_hz: float | None = None
    seed: int = 0
    method: str = "backward_euler"
    rtol: float = 1e-10
    atol: float = 1e-12
    start: str = "after_step"

    @property
    def n_samples(self) -> int:
        return 0 if self.rate_hz is None else int(round(self.t_end * self.rate_hz)) + 1


def _drawn_columns(delta: np.ndarray, factors: np.ndarray) -> dict[str, float]:
    out: dict[str, float] = {}
    for i in range(3):
        for k, ax in enumerate(_AXES):
            out[f"mis_{i + 1}_{ax}_arcmin"] = float(delta[i, k] / ARCMIN)
    for i in range(3):
        for k, n in enumerate(PARAM_NAMES):
            out[f"d{n}_{i + 1}"] = float(factors[i, k] - 1.0)
    return out


def _classic_body_error(sim: Any, o_nom: BlockOrientation) -> np.ndarray:
    xs = np.asarray(sim.x_classic_steady, float)
    if not np.all(np.isfinite(xs)):
        return np.full(3, np.nan)
    w = np.asarray(sim.omega[-1], float)
    xb = np.linalg.solve(o_nom.input_axes, xs)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(w != 0, (xb - w) / w * 100.0, np.nan)


def run_one(spec: MonteCarloSpec, i: int) -> dict[str, Any]:
    """Monte Carlo run ``i`` of ``spec``: one row (the metrics and the drawn errors)."""
    from .simulate import BAND_2PCT, BAND_5PCT, last_exit_time, simulate, step_profile

    tic = time.perf_counter()
    n = spec.n_samples
    delta, factors, nb, nq = _draws(spec.seed, i, spec.misalignment_arcmin * ARCMIN, spec.param_spread, n)
    o_true = misalign(spec.orientation, delta)
    p_true = spec.params if spec.param_spread == 0.0 else perturb_params(spec.params, factors)
    kw: dict[str, Any] = {"rtol": spec.rtol, "atol": spec.atol}
    if o_true is not spec.orientation:
        kw["onboard_orientation"] = spec.orientation
    if p_true is not spec.params:
        kw["onboard_params"] = spec.params
    if n:
        kw["n_points"] = n
    sim = simulate(o_true, p_true, step_profile(spec.amplitude), spec.t_end, **kw)
    row: dict[str, Any] = {"run": i}
    m = sim.metrics()
    row.update(m)
    cb = _classic_body_error(sim, spec.orientation)
    for j in range(3):
        row[f"classic_body_error_pct_{j + 1}"] = cb[j]
    nan = float("nan")
    row.update(noise_rms_rad_s=nan, classic_noise_rms_rad_s=nan, noise_amplification=nan,
               classic_noise_amplification=nan, max_newton_residual=nan)
    if n:
        _sampled_metrics(spec, sim, row, nb, nq, last_exit_time, BAND_5PCT, BAND_2PCT)
    row["rate_hz"] = nan if spec.rate_hz is None else spec.rate_hz
    row["mode"] = "continuous" if spec.rate_hz is None else f"sampled {spec.method}"
    row.update(_drawn_columns(delta, factors))
    row["wall_time_s"] = time.perf_counter() - tic
    return row


def _sampled_metrics(spec, sim, row, nb, nq, last_exit_time, band5, band2) -> None:
    noise = spec.noise
    beta, Q = np.asarray(sim.beta, float), np.asarray(sim.Q, float)
    bm, qm = beta.copy(), Q.copy()
    if noise is not None:
        bm = bm + noise.beta_rad * nb
        qm = qm + noise.Q * nq
        if noise.beta_quant_rad:
            bm = np.round(bm / noise.beta_quant_rad) * noise.beta_quant_rad
        if noise.Q_quant:
            qm = np.round(qm / noise.Q_quant) * noise.Q_quant
    d0 = np.asarray(sim.dbeta[0], float) if spec.start == "after_step" else None
    x, res = sampled_onboard(spec.orientation, spec.params, spec.rate_hz, bm, qm, method=spec.method, dbeta0=d0)
    row["max_newton_residual"] = res
    t = np.asarray(sim.t, float)
    w = np.asarray(sim.omega, float)
    wf = w[-1]
    err = np.abs(x - w)
    bound = BLOWUP_FACTOR * max(float(np.max(np.abs(w))), 1e-12)
    ok = bool(np.all(np.isfinite(x))) and float(np.max(np.abs(x))) <= bound
    grew = ok and float(np.max(err[-1])) > max(float(np.max(np.abs(wf))), float(np.max(err[0])))
    ok = ok and not grew
    steady = t >= (1.0 - STEADY_FRACTION) * t[-1]
    nan3 = np.full(3, np.nan)
    if ok:
        sigma = np.array([np.max((x[:, j] - wf[j]) / wf[j]) * 100.0 if wf[j] != 0 else np.nan for j in range(3)])
        ts5 = np.array([last_exit_time(t, err[:, j], band5 * abs(wf[j])) for j in range(3)])
        ts2 = np.array([last_exit_time(t, err[:, j], band2 * abs(wf[j])) for j in range(3)])
        e = x[steady] - w[steady]
        with np.errstate(divide="ignore", invalid="ignore"):
            static = np.where(wf != 0, e.mean(axis=0) / wf * 100.0, np.nan)
        noise_rms = float(np.sqrt(np.mean(e.std(axis=0) ** 2)))
        status = "ok" if np.all(np.isfinite(ts2)) else "ok (some x_j not settled within the 2 % band at t_end)"
    else:
        sigma = ts5 = ts2 = static = nan3
        noise_rms = float("nan")
        why = "blow-up or non-finite values" if not grew else "|x - w| grew"
        status = f"diverged: the discrete onboard algorithm ({spec.method} at {spec.rate_hz:g} Hz): {why}"
    for j in range(3):
        row[f"sigma_{j + 1}_pct"] = sigma[j]
        row[f"settling_time_s_{j + 1}"] = ts5[j]
        row[f"settling_time_2pct_s_{j + 1}"] = ts2[j]
        row[f"static_error_pct_{j + 1}"] = static[j]
    row["sigma_mean_pct"] = float(np.mean(sigma)) if np.all(np.isfinite(sigma)) else float("nan")
    g5 = np.array([row[f"gyro_settling_time_s_{j + 1}"] for j in range(3)], float)
    g2 = np.array([row[f"gyro_settling_time_2pct_s_{j + 1}"] for j in range(3)], float)

    def ratio(g: np.ndarray, s: np.ndarray) -> float:
        a = float(np.nanmax(g)) if np.any(np.isfinite(g)) else float("nan")
        b = float(np.max(s)) if np.all(np.isfinite(s)) else float("nan")
        return a / b if np.isfinite(a) and np.isfinite(b) and b > 0 else float("nan")

    row["settling_ratio"] = ratio(g5, ts5)
    row["settling_ratio_2pct"] = ratio(g2, ts2)
    # the discrete algorithm's own verdict (the continuous x integrated alongside is not used here)
    row["diverged"] = not ok
    row["status"] = status
    if noise is not None and not noise.is_zero:
        H = np.array([g.H for g in spec.params])
        kap = np.array([g.kappa for g in spec.params])
        sig_in = float(np.sqrt(np.mean((kap * noise.beta_total / H) ** 2 + (noise.Q_total / H) ** 2)))
        cn = -(qm - Q)[steady] / H[None, :]
        cl_rms = float(np.sqrt(np.mean(cn.std(axis=0) ** 2)))
        row["noise_rms_rad_s"] = noise_rms
        row["classic_noise_rms_rad_s"] = cl_rms
        row["noise_amplification"] = noise_rms / sig_in if sig_in > 0 else float("nan")
        row["classic_noise_amplification"] = cl_rms / sig_in if sig_in > 0 else float("nan")


def _run_chunk(spec: MonteCarloSpec, indices: Sequence[int]) -> list[dict[str, Any]]:
    """Runs ``indices`` of ``spec`` (top-level so that executors can pickle it)."""
    return [run_one(spec, int(i)) for i in indices]


# --------------------------------------------------------------------------------------------
# Monte Carlo


def default_executor(n_workers: int | None = None) -> ProcessPoolExecutor:
    """The process pool that ``executor="process"`` stands for (``n_workers`` default os.cpu_count())."""
    return ProcessPoolExecutor(max_workers=n_workers or os.cpu_count() or 1)


def _execute(spec: MonteCarloSpec, runs: int, executor: Any, n_workers: int | None, chunk_size: int | None,
             progress: bool) -> list[dict[str, Any]]:
    idx = list(range(runs))
    if executor is None or executor == "serial":
        it: Any = idx
        if progress:
            from tqdm.auto import tqdm

            it = tqdm(idx, desc="monte carlo")
        return [run_one(spec, i) for i in it]
    own = False
    if executor == "process":
        executor = default_executor(n_workers)
        own = True
    elif not isinstance(executor, Executor):
        raise InvalidParameterError(
            f"executor must be None (serial), 'serial', 'process' or a concurrent.futures.Executor, got {executor!r}"
        )
    workers = n_workers or getattr(executor, "_max_workers", None) or os.cpu_count() or 1
    size = chunk_size or max(1, math.ceil(runs / (4 * workers)))
    chunks = [idx[k : k + size] for k in range(0, runs, size)]
    try:
        futures = [executor.submit(_run_chunk, spec, c) for c in chunks]
        rows: list[dict[str, Any]] = []
        bar = None
        if progress:
            from tqdm.auto import tqdm

            bar = tqdm(total=runs, desc="monte carlo")
        for f, c in zip(futures, chunks):
            rows.extend(f.result())
            if bar is not None:
                bar.update(len(c))
        if bar is not None:
            bar.close()
        return rows
    finally:
        if own:
            executor.shutdown()


def monte_carlo(
    theta21_deg: float | None = None,
    theta3_deg: Any = None,
    runs: int = 1000,
    misalignment_arcmin: float = 0.0,
    param_spread: float = 0.0,
    noise: SensorNoise | Mapping[str, float] | None = None,
    rate_hz: float | None = None,
    seed: int = 0,
    executor: Executor | str | None = None,
    *,
    orientation: BlockOrientation | None = None,
    gyro1_deg: Any = (0.0, 0.0, 0.0),
    params: GyroParams | Sequence[GyroParams] | None = None,
    amplitude: Any = 0.10472,
    t_end: float = 0.1,
    method: str = "backward_euler",
    start: str = "after_step",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    n_workers: int | None = None,
    chunk_size: int | None = None,
    progress: bool = False,
):
    """Monte Carlo of the paper's step experiment over the real-block errors (module docstring).

    Parameters
    ----------
    theta21_deg : float
        theta^2_1 of the paper's placement, degrees.
    theta3_deg : (3,) array_like
        Gyro 3's angles, degrees.
    runs : int
        Number of runs (>= 1).
    misalignment_arcmin : float
        Standard deviation of each of the 9 mounting-rotation angles, arc-minutes (>= 0).
    param_spread : float
        Relative standard deviation of H, A, B, c, kappa of each gyro (>= 0).
    noise : SensorNoise or dict, optional
        Sensor noise and quantization; needs ``rate_hz``.
    rate_hz : float, optional
        Sampling rate of the discrete onboard algorithm, Hz (> 0); None: continuous, exact signals.
    seed : int
        Run i uses ``SeedSequence(seed, spawn_key=(i,))``.
    executor : None, "serial", "process" or concurrent.futures.Executor
        None/"serial": in this process; "process": a process pool for this call
        (:func:`default_executor`); an Executor (e.g. Dask ``Client.get_executor()``) as given.
    orientation : BlockOrientation, optional
        Any nominal mounting instead of ``theta21_deg``/``theta3_deg`` (e.g. a free six-angle design).
    gyro1_deg : (3,)
        Gyro 1 of the paper's placement ((180, 0, 0) for the paper-printed convention).
    params : GyroParams or 3 of them, optional
        Nominal gyros (default the paper's).
    amplitude : float or (3,)
        Step of w, rad/s.
    t_end : float
        Span, s.
    method : {"backward_euler", "trapezoidal", "forward_euler"}
        Discrete scheme of sampled runs.
    start : {"after_step", "at_rest"}
        When the sampled computer starts (:data:`STARTS`); "after_step" is the paper's experiment.
    rtol, atol : float
        CVODES tolerances (as in :func:`gyroblock.simulate.simulate`).
    n_workers, chunk_size : int, optional
        Pool size for "process"; runs per submitted task (results do not depend on either).
    progress : bool
        tqdm progress bar.

    Returns
    -------
    pandas.DataFrame
        One row per run, sorted by ``run``: the :meth:`~gyroblock.simulate.Simulation.metrics`
        columns, ``classic_body_error_pct_j``, the noise columns, ``rate_hz``, ``mode``, the drawn
        errors ``mis_<gyro>_<out|in|spin>_arcmin`` and ``d<H|A|B|c|kappa>_<gyro>`` (relative
        deviation of the true value), and ``wall_time_s``. ``df.attrs`` records the settings and
        the total wall time.

    Raises
    ------
    InvalidParameterError
        runs < 1 or not an integer, negative spreads, rate_hz <= 0, noise without rate_hz,
        unknown method or executor.
    """
    import pandas as pd

    from .simulate import _vec3

    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or runs < 1:
        raise InvalidParameterError(f"runs must be an integer >= 1, got {runs!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidParameterError(f"seed must be an integer >= 0, got {seed!r}")
    mis = _spread(misalignment_arcmin, "misalignment_arcmin")
    ps = _spread(param_spread, "param_spread")
    rate = _rate(rate_hz)
    nz = _as_noise(noise)
    if nz is not None and not nz.is_zero and rate is None:
        raise InvalidParameterError(
            "noise needs rate_hz: sensor noise is defined per sample of the discrete onboard algorithm; "
            "expected rate_hz > 0 (e.g. 2000.0) or noise=None"
        )
    choice(method, "method", METHODS)
    choice(start, "start", STARTS)
    T = positive_scalar(t_end, "t_end")
    if rate is not None and rate * T < 10:
        raise InvalidParameterError(f"rate_hz * t_end must be >= 10 samples, got rate_hz={rate!r}, t_end={T!r}")
    o = _orientation_arg(theta21_deg, theta3_deg, orientation, gyro1_deg)
    check_output_axes(o)
    spec = MonteCarloSpec(o, as_gyro_triple(params), _vec3(amplitude, "amplitude"), T, mis, ps, nz, rate, int(seed),
                          method, float(rtol), float(atol), start)
    tic = time.perf_counter()
    rows = _execute(spec, int(runs), executor, n_workers, chunk_size, progress)
    rows.sort(key=lambda r: r["run"])
    df = pd.DataFrame(rows)
    df.attrs.update(runs=int(runs), misalignment_arcmin=mis, param_spread=ps, noise=None if nz is None else asdict(nz),
                    rate_hz=rate, seed=int(seed), method=method, start=start, angles_deg=o.angles_deg.tolist(),
                    wall_time_s=time.perf_counter() - tic)
    return df


# --------------------------------------------------------------------------------------------
# first-order theory of the static error


def _sym_euler(N: ca.SX) -> list[ca.SX]:
    """Euler angles (12) of a symbolic DCM, radians (valid away from gimbal lock |n13| = 1)."""
    return [ca.atan2(N[1, 2], N[2, 2]), -ca.asin(N[0, 2]), ca.atan2(N[0, 1], N[0, 0])]


def _steady_gyros(theta: np.ndarray, p: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Steady state z = (beta, beta') per gyro of (1) for constant w (Newton from rest)."""
    from .simulate import _steady_state_solver

    zs, _ = _steady_state_solver((0, 0, 0))(np.zeros(6), np.concatenate([theta, p, w]))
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


def static_error_sensitivity(orientation: BlockOrientation, params: Any = None, amplitude: Any = 0.10472) -> Sensitivity:
    """Jacobian of the steady-state static error of x in the misalignment and parameter errors.

    At the steady state of a step w the true gyros (mounting ``R(delta) N``, parameters
    ``p (1 + r)``) settle to beta_ss, Q_ss (root of (1) with w' = 0); the onboard algorithm, with
    the nominal mounting and parameters, settles to the root x_ss of (2) fed with them (beta' =
    beta'' = 0). The static error ``(x_ss - w)/w * 100`` is differentiated at delta = 0, r = 0 by
    CasADi through both root-finders (implicit function theorem). Zero-order regulators only.

    Returns
    -------
    Sensitivity
    """
    from .simulate import _vec3

    gyros = as_gyro_triple(params)
    p_nom, orders = param_vector(gyros)
    if orders != (0, 0, 0):
        raise InvalidParameterError(f"params must have zero-order regulators (Q = kappa (q0 beta + q1 beta')), got orders {orders}")
    w = np.asarray(_vec3(amplitude, "amplitude"))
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
        th += _sym_euler(Nt)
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
    z0 = _steady_gyros(th_nom, p_nom, w)
    zs = rf1(ca.DM(z0), par)
    Qs = gyro(theta_true, p_true, zs, ca.DM(w), ca.DM.zeros(3))[1]
    beta = ca.vertcat(zs[0], zs[2], zs[4])
    inv = inverse_problem_function((0, 0, 0))
    x = ca.SX.sym("x", 3)
    bsym, qsym = ca.SX.sym("b", 3), ca.SX.sym("q", 3)
    g2 = ca.Function("g2", [x, ca.vertcat(bsym, qsym)],
                     [inv(ca.DM(th_nom), ca.DM(_onboard_p(gyros)), x, bsym, ca.DM.zeros(3), ca.DM.zeros(3), qsym)])
    rf2 = ca.rootfinder("rf_onboard", "newton", g2, {"abstol": 1e-15, "error_on_fail": False})
    xs = rf2(ca.DM(w), ca.vertcat(beta, Qs))
    e = (xs - ca.DM(w)) / ca.DM(w) * 100.0
    Jf = ca.Function("S", [par], [ca.jacobian(e, par), e])
    Jv, e0 = Jf(np.zeros(24))
    Jv = np.asarray(Jv.full())
    if np.max(np.abs(np.asarray(e0.full()))) > 1e-8:  # pragma: no cover - the nominal block has no static error
        raise InvalidParameterError("the nominal onboard steady state does not reproduce w; is the orientation stable?")
    return Sensitivity(misalignment=Jv[:, :9], params=Jv[:, 9:])


# --------------------------------------------------------------------------------------------
# noise amplification at steady state


def noise_amplification(
    orientation: BlockOrientation,
    rate_hz: float = 2000.0,
    noise: SensorNoise | Mapping[str, float] | None = None,
    *,
    params: Any = None,
    amplitude: Any = 0.10472,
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
    from .simulate import _vec3

    nz = _as_noise(noise) or SensorNoise(beta_rad=1e-6, Q=1e-6)
    rate = _rate(rate_hz)
    if rate is None:
        raise InvalidParameterError("rate_hz must be > 0 (Hz), got None")
    choice(method, "method", METHODS)
    if isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) or n_samples < 100:
        raise InvalidParameterError(f"n_samples must be an integer >= 100, got {n_samples!r}")
    gyros = as_gyro_triple(params)
    p, _ = param_vector(gyros)
    w = np.asarray(_vec3(amplitude, "amplitude"))
    zs = _steady_gyros(theta_rad(orientation), p, w)
    beta = zs[[0, 2, 4]]
    kap = np.array([g.kappa for g in gyros])
    H = np.array([g.H for g in gyros])
    Q = kap * beta  # paper regulator Q = kappa beta (q1 beta' = 0 at steady state)
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    b = beta[None, :] + nz.beta_rad * rng.standard_normal((n_samples, 3))
    q = Q[None, :] + nz.Q * rng.standard_normal((n_samples, 3))
    if nz.beta_quant_rad:
        b = np.round(b / nz.beta_quant_rad) * nz.beta_quant_rad
    if nz.Q_quant:
        q = np.round(q / nz.Q_quant) * nz.Q_quant
    x, _ = sampled_onboard(orientation, gyros, rate, b, q, method=method, x0=w, dbeta0=np.zeros(3))
    k0 = n_samples // 10
    e = x[k0:] - w[None, :]
    rms = float(np.sqrt(np.mean(e.std(axis=0) ** 2)))
    cl = float(np.sqrt(np.mean((-(q - Q)[k0:] / H).std(axis=0) ** 2)))
    sig_in = float(np.sqrt(np.mean((kap * nz.beta_total / H) ** 2 + (nz.Q_total / H) ** 2)))
    Minv = np.linalg.inv(orientation.output_axes)
    return {"rate_hz": rate, "noise_rms_rad_s": rms, "sigma_in_rad_s": sig_in,
            "noise_amplification": rms / sig_in if sig_in > 0 else float("nan"),
            "classic_noise_amplification": cl / sig_in if sig_in > 0 else float("nan"),
            "M_inv_fro": float(np.linalg.norm(Minv))}


# --------------------------------------------------------------------------------------------
# the candidates


@dataclass(frozen=True)
class Candidate:
    """A candidate orientation for the side-by-side comparison.

    Attributes
    ----------
    name : str
        Short key.
    label : str
        What it is.
    orientation : BlockOrientation
    J : float
        trace(P), weights (1, 1, 1), of the linearized inverse problem (tau units).
    sigma_min_output, sigma_min_input : float
        Smallest singular values of M and N_in.
    """

    name: str
    label: str
    orientation: BlockOrientation
    J: float
    sigma_min_output: float
    sigma_min_input: float


def _candidate(name: str, label: str, o: BlockOrientation) -> Candidate:
    from .model import cost_matrix

    F = linearized_F(orientation=o)
    return Candidate(name, label, o, float(np.trace(cost_matrix(F))),
                     float(np.linalg.svd(o.output_axes, compute_uv=False)[-1]),
                     float(np.linalg.svd(o.input_axes, compute_uv=False)[-1]))


@lru_cache(maxsize=None)
def _candidates_cached(theta21_deg: float, include_joint: bool) -> tuple[Candidate, ...]:
    from .design import design
    from .orientation import PAPER_PRINTED_GYRO1_DEG
    from .paper_route import paper_route

    out = []
    r = paper_route(220.0, "paper-printed")
    br = r.admissible_branches[0]  # the best-conditioned branch (sigma_min(M) 0.26 against 0.09)
    o = BlockOrientation(PAPER_PRINTED_GYRO1_DEG, (220.0, 0.0, 90.0), tuple(br.theta3_deg))
    out.append(_candidate("paper", "paper's best theta21 = 220 deg, paper-printed convention "
                          "(gyro 1 turned to (180, 0, 0) deg), closed-form branch", o))
    d = design(theta21_deg)
    out.append(_candidate("J-optimal", f"J-optimal gyro 3 at theta21 = {theta21_deg:g} deg (gb.design)", d.orientation))
    if include_joint:
        d = design(free="theta21+theta3")
        out.append(_candidate("joint", f"joint optimum over theta21 and gyro 3 (theta21 = {d.theta21_deg:.2f} deg)",
                              d.orientation))
    d = design(free="gyro2+gyro3", min_singular_value=0.3)
    out.append(_candidate("free6", "free six-angle design, sigma_min(M), sigma_min(N_in) >= 0.3", d.orientation))
    return tuple(out)


def candidates(theta21_deg: float = 40.0, include_joint: bool = True) -> list[Candidate]:
    """The four candidate orientations compared side by side (computed once per process).

    * ``paper``: the paper's best theta^2_1 = 220 deg. Its printed theta^3 is unstable as
      printed (reproduction notes item 4), and in the physical convention no orientation exists
      at 220 deg; the paper's own (printed) convention is a physical block with gyro 1 turned
      180 deg about its output axis (notes item 2b), so the candidate is that block with gyro 3
      from the admissible closed-form branch of the paper-printed route (weights (0, 1, 1) as
      the paper's Riccati equations; its J below is with weights (1, 1, 1)). Mapped to the
      physical convention the paper's 220 deg is 40 deg, i.e. the ``J-optimal`` candidate.
    * ``J-optimal``: ``gb.design(theta21_deg)``.
    * ``joint``: ``gb.design(free="theta21+theta3")`` (about 10 s; ``include_joint=False`` skips it).
    * ``free6``: ``gb.design(free="gyro2+gyro3", min_singular_value=0.3)``.
    """
    return list(_candidates_cached(finite_scalar(theta21_deg, "theta21_deg"), bool(include_joint)))


def compare_candidates(
    cands: Sequence[Candidate] | None = None,
    runs: int = 200,
    misalignment_arcmin: float = 2.0,
    param_spread: float = 0.01,
    noise: Any = None,
    rate_hz: float | None = 2000.0,
    seed: int = 0,
    executor: Any = None,
    **kwargs: Any,
):
    """:func:`monte_carlo` for each candidate with the same seed (common random numbers).

    Returns one DataFrame: the runs of every candidate with a ``candidate`` column.
    """
    import pandas as pd

    cands = candidates() if cands is None else list(cands)
    parts = []
    for c in cands:
        df = monte_carlo(runs=runs, misalignment_arcmin=misalignment_arcmin, param_spread=param_spread, noise=noise,
                         rate_hz=rate_hz, seed=seed, executor=executor, orientation=c.orientation, **kwargs)
        df.insert(0, "candidate", c.name)
        df.insert(1, "J", c.J)
        parts.append(df)
    return pd.concat(parts, ignore_index=True)


def _worst(df, prefix: str) -> np.ndarray:
    return np.abs(df[[f"{prefix}_{j}" for j in (1, 2, 3)]].to_numpy(float)).max(axis=1)


def summarize(mc, amplitude: float = 0.10472):
    """Per-candidate statistics of a :func:`compare_candidates` table (or one Monte Carlo).

    Columns: ``runs``, ``diverged_frac``, ``J``, median and 95th percentile of the worst-axis
    |static error| (%) of x and of the classic body-rate estimate, mean overshoot (median, %),
    worst-axis 5 % settling time (median, s), noise amplification (median) of x and of the classic
    readings, and ``error_budget_p95_pct``: the 95th percentile over runs of
    ``max_j |static error_j| + 3 noise_rms / |w| * 100`` (%; noise ignored when not simulated).
    """
    import pandas as pd

    df = mc if "candidate" in mc else mc.assign(candidate="block", J=np.nan)
    rows = []
    for name, g in df.groupby("candidate", sort=False):
        st = _worst(g, "static_error_pct")
        cb = _worst(g, "classic_body_error_pct")
        ts = g[[f"settling_time_s_{j}" for j in (1, 2, 3)]].to_numpy(float).max(axis=1)
        nr = g["noise_rms_rad_s"].to_numpy(float)
        budget = st + np.where(np.isfinite(nr), 3.0 * nr / abs(amplitude) * 100.0, 0.0)
        rows.append({
            "candidate": name, "runs": len(g), "diverged_frac": float(g["diverged"].mean()), "J": float(g["J"].iloc[0]),
            "static_err_median_pct": float(np.nanmedian(st)), "static_err_p95_pct": float(np.nanpercentile(st, 95)),
            "classic_err_median_pct": float(np.nanmedian(cb)), "classic_err_p95_pct": float(np.nanpercentile(cb, 95)),
            "overshoot_median_pct": float(np.nanmedian(g["sigma_mean_pct"].to_numpy(float))),
            "settling_median_s": float(np.nanmedian(ts)),
            "noise_amp_median": float(np.nanmedian(g["noise_amplification"].to_numpy(float)))
            if np.any(np.isfinite(g["noise_amplification"].to_numpy(float))) else float("nan"),
            "classic_noise_amp_median": float(np.nanmedian(g["classic_noise_amplification"].to_numpy(float)))
            if np.any(np.isfinite(g["classic_noise_amplification"].to_numpy(float))) else float("nan"),
            "error_budget_p95_pct": float(np.nanpercentile(budget, 95)),
        })
    return pd.DataFrame(rows)


def recommendation_table(summary):
    """Rank the candidates of :func:`summarize` by ``error_budget_p95_pct`` (smaller is better).

    Adds ``rank`` and a ``verdict`` that names the dominating error and compares it with the
    classic reading.
    """
    t = summary.sort_values(["error_budget_p95_pct", "J"]).reset_index(drop=True)
    t.insert(0, "rank", np.arange(1, len(t) + 1))
    verdicts = []
    for _, r in t.iterrows():
        if r["diverged_frac"] > 0:
            verdicts.append(f"diverges in {100 * r['diverged_frac']:.0f} % of runs: not usable at this rate")
            continue
        noise_part = r["error_budget_p95_pct"] - r["static_err_p95_pct"]
        dom = "noise (differentiated beta)" if noise_part > r["static_err_p95_pct"] else "static error (mismatch)"
        better = "better" if r["error_budget_p95_pct"] < r["classic_err_p95_pct"] else "worse"
        verdicts.append(f"{dom} dominates; p95 budget {r['error_budget_p95_pct']:.3g} % is {better} than the classic "
                        f"reading's p95 static error {r['classic_err_p95_pct']:.3g} %")
    t["verdict"] = verdicts
    if len(t):
        t.loc[0, "verdict"] = "RECOMMENDED: " + t.loc[0, "verdict"]
    return t


# --------------------------------------------------------------------------------------------
# robust design (scenario approach) and the Pareto front


@lru_cache(maxsize=8)
def _robust_solver(n_scen: int, free6: bool) -> ca.Function:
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
        F = -ca.solve(M, Nin)
        P = lyapunov_sym(F, ca.SX.eye(3) + ca.mtimes(F.T, F))
        Jsum += ca.trace(P)
        bar += ca.sum1(ca.log(ca.vertcat(*sylvester_minors_sym(P))))
    M0 = ca.vertcat(*[N[0, :] for N in Ns])
    cond = ca.trace(ca.inv(ca.mtimes(M0, M0.T)))  # ||M^{-1}||_F^2: the noise gain of the beta' part
    Jmean = Jsum / n_scen
    f = Jmean + rho * cond - mu * bar
    g = ca.vertcat(*sylvester_minors_sym(ca.mtimes(M0, M0.T) - 0.3**2 * ca.SX.eye(3)),
                   *sylvester_minors_sym(ca.mtimes(ca.vertcat(*[N[1, :] for N in Ns]), ca.vertcat(*[N[1, :] for N in Ns]).T)
                            - 0.3**2 * ca.SX.eye(3))) if free6 else ca.SX(0, 1)
    opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-9,
            "ipopt.max_iter": 500, "error_on_fail": False, "show_eval_warnings": False}
    S = ca.nlpsol(f"robust_{n_scen}_{int(free6)}", "ipopt",
                  {"x": xv, "p": ca.vertcat(th_p, R, rho, mu), "f": f, "g": g}, opts)
    return S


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


def _scenario_rotations(n: int, sigma_rad: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(10**6,)))
    d = rng.standard_normal((n, 3, 3)) * sigma_rad
    return np.stack([np.stack([dcm_rad(*d[k, i]) for i in range(3)]) for k in range(n)])


def _expected_J(o: BlockOrientation, Rs: np.ndarray) -> float:
    from .model import cost_matrix

    Js = []
    N = o.dcms
    for Rk in Rs:
        Nk = np.stack([Rk[i] @ N[i] for i in range(3)])
        F = -np.linalg.solve(Nk[:, 0, :], Nk[:, 1, :])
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
    from .design import design

    choice(free, "free", ("theta3", "gyro2+gyro3"))
    mis = _spread(misalignment_arcmin, "misalignment_arcmin")
    if mis == 0:
        raise InvalidParameterError("misalignment_arcmin must be > 0 for a scenario design, got 0.0")
    rho = _spread(penalty, "penalty")
    if isinstance(n_scenarios, bool) or not isinstance(n_scenarios, (int, np.integer)) or not 1 <= n_scenarios <= 64:
        raise InvalidParameterError(f"n_scenarios must be an integer in [1, 64], got {n_scenarios!r}")
    free6 = free == "gyro2+gyro3"
    d0 = design(theta21_deg, free=free, min_singular_value=0.3 if free6 else None)
    if not d0.success:
        raise InvalidParameterError(f"theta21_deg={theta21_deg!r}: no nominal design to start from ({d0.status})")
    o0 = d0.orientation
    Rs = _scenario_rotations(int(n_scenarios), mis * ARCMIN, int(seed))
    Rt = _scenario_rotations(int(n_test), mis * ARCMIN, int(seed) + 1)
    S = _robust_solver(int(n_scenarios), free6)
    ang0 = np.radians(o0.angles_deg.reshape(9))
    idx = [3, 4, 5, 6, 7, 8] if free6 else [6, 7, 8]
    Rflat = np.concatenate([Rs[k, i].reshape(-1, order="F") for k in range(len(Rs)) for i in range(3)])
    best = None
    for start in (ang0[idx], ang0[idx] + np.radians(2.0)):
        sol = S(x0=start, p=np.concatenate([ang0, Rflat, [rho, 1e-12]]), lbg=0.0, ubg=np.inf)
        status = str(S.stats().get("return_status"))
        ang = ang0.copy()
        ang[idx] = sol["x"].full().ravel()
        o = BlockOrientation(*(tuple(np.degrees(ang[3 * i : 3 * i + 3])) for i in range(3)))
        val = _expected_J(o, Rs) + rho * float(np.linalg.norm(np.linalg.inv(o.output_axes)) ** 2)
        if np.isfinite(val) and (best is None or val < best[0]):
            best = (val, o, status)
    if best is None:
        return RobustDesign(o0, o0, d0.J, d0.J, *([float("nan")] * 4), 0.0, 0.0, rho, mis, int(n_scenarios),
                            "no stable solution", False)
    _, o, status = best
    fro = lambda oo: float(np.linalg.norm(np.linalg.inv(oo.output_axes)))  # noqa: E731
    Jn = lambda oo: _candidate("x", "", oo).J  # noqa: E731
    return RobustDesign(
        orientation=o, nominal=o0, J_nominal_design=Jn(o0), J_robust_design=Jn(o),
        EJ_nominal_design=_expected_J(o0, Rs), EJ_robust_design=_expected_J(o, Rs),
        EJ_test_nominal=_expected_J(o0, Rt), EJ_test_robust=_expected_J(o, Rt),
        M_inv_fro_nominal=fro(o0), M_inv_fro_robust=fro(o), penalty=rho, misalignment_arcmin=mis,
        n_scenarios=int(n_scenarios), status=status, success=status in ("Solve_Succeeded", "Solved_To_Acceptable_Level"),
    )


def _pareto_point(args: tuple) -> dict[str, Any]:
    """One point of :func:`pareto_front` (top-level, picklable)."""
    kind, value, rate, noise = args
    from .design import design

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
    c = _candidate("p", "", o)
    na = noise_amplification(o, rate, noise, n_samples=8000)
    return {"kind": kind, "value": float(value), "success": True, "J": c.J, "noise_amplification": na["noise_amplification"],
            "noise_rms_rad_s": na["noise_rms_rad_s"], "M_inv_fro": na["M_inv_fro"], "sigma_min_output": c.sigma_min_output,
            "sigma_min_input": c.sigma_min_input, "angles_deg": o.angles_deg.reshape(9).round(6).tolist(), "status": status}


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
    import pandas as pd

    nz = _as_noise(noise) or SensorNoise(beta_rad=1e-6, Q=1e-6)
    args = [("min_singular_value", float(s), rate_hz, nz) for s in min_singular_values]
    args += [("penalty", float(p), rate_hz, nz) for p in penalties]
    for a in args:
        if a[0] == "min_singular_value" and not 0 < a[1] < 1:
            raise InvalidParameterError(f"min_singular_values must be in (0, 1), got {a[1]!r}")
        if a[0] == "penalty" and a[1] < 0:
            raise InvalidParameterError(f"penalties must be >= 0, got {a[1]!r}")
    if executor is None or executor == "serial":
        rows = [_pareto_point(a) for a in args]
    else:
        own = executor == "process"
        ex = default_executor() if own else executor
        try:
            rows = [f.result() for f in [ex.submit(_pareto_point, a) for a in args]]
        finally:
            if own:
                ex.shutdown()
    df = pd.DataFrame(rows)
    J = df["J"].to_numpy(float)
    A = df["noise_amplification"].to_numpy(float)
    df["pareto"] = [bool(np.isfinite(J[i]) and not np.any((J < J[i]) & (A < A[i]))) for i in range(len(df))]
    return df
