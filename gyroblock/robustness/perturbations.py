"""The errors of a real block that the onboard computer does not know: misalignment, parameters.

* **Mounting misalignment** (unknown on board). The true DCM of gyro i is
  ``N_true = R(delta_i) N_nominal`` with ``R(delta) = dcm_rad(delta_1, delta_2, delta_3)``, i.e. a
  small passive rotation by ``delta_i`` about the gyro's own case axes (output, input, spin);
  ``delta_i,k ~ normal(0, misalignment_arcmin)`` independently for the 9 angles. The onboard
  algorithm keeps the nominal orientation.
* **Parameter mismatch** (unknown on board). Each true H, A, B, c, kappa of each gyro is the
  nominal one times ``exp(param_spread * z)``, ``z ~ normal(0, 1)`` (log-normal: positive, a
  relative standard deviation of ``param_spread`` to first order). The onboard model keeps the
  nominal values (kappa does not enter (2): the computer measures Q).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..orientation import BlockOrientation, dcm_rad, euler_from_dcm
from ..params import GyroParams, as_gyro_triple
from ..validation import finite_array

__all__ = ["ARCMIN", "AXES", "PARAM_NAMES", "draws", "drawn_columns", "misalign", "perturb_params"]

#: one arc-minute in radians
ARCMIN = math.pi / (180.0 * 60.0)
#: the mismatched parameters of each gyro, in the order of the drawn factors
PARAM_NAMES = ("H", "A", "B", "c", "kappa")
#: names of a gyro's case axes, the axes of the misalignment rotation
AXES = ("out", "in", "spin")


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


def draws(seed: int, i: int, sigma_mis_rad: float, param_spread: float, n_samples: int):
    """All random numbers of run i, always drawn in the same order (independent of the spreads).

    From ``SeedSequence(seed, spawn_key=(i,))``: the misalignment angles delta (3, 3) rad, the
    parameter factors exp(param_spread z) (3, 5), and the standard normal noise draws of beta and
    Q, (n_samples, 3) each (None without samples). A zero spread multiplies its draws by zero, so
    a run's errors scale linearly with the spreads (common random numbers).
    """
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))
    delta = rng.standard_normal((3, 3)) * sigma_mis_rad
    z = rng.standard_normal((3, len(PARAM_NAMES)))
    factors = np.exp(param_spread * z)
    nb = rng.standard_normal((n_samples, 3)) if n_samples else None
    nq = rng.standard_normal((n_samples, 3)) if n_samples else None
    return delta, factors, nb, nq


def drawn_columns(delta: np.ndarray, factors: np.ndarray) -> dict[str, float]:
    """The drawn errors of a run as table columns: ``mis_<gyro>_<out|in|spin>_arcmin``, ``d<param>_<gyro>``."""
    out: dict[str, float] = {}
    for i in range(3):
        for k, ax in enumerate(AXES):
            out[f"mis_{i + 1}_{ax}_arcmin"] = float(delta[i, k] / ARCMIN)
    for i in range(3):
        for k, n in enumerate(PARAM_NAMES):
            out[f"d{n}_{i + 1}"] = float(factors[i, k] - 1.0)
    return out
