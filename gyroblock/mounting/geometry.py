"""Mounting errors and what they do to F: small rotations, the Hurwitz test, eigenvalue gradients.

The kernels of the mounting margin (:mod:`gyroblock.mounting`, whose docstring has the
definitions and equations), all vectorized over leading axes:

* :func:`rotated_axes` — the DCMs of the mounted gyros, ``R(delta_i) N^i``;
* :func:`hurwitz` (with :func:`pencil_stack` and :func:`hurwitz_of_stack`) — the Routh-Hurwitz
  test of the cubic ``det(s M + N_in)``, no eigenvectors needed;
* :func:`eigen_gradients` — the eigenvalues of F, the gradients of their real parts in the
  mounting error (first order) and their condition numbers; :func:`left_jacobian_t` carries a
  gradient at a mounted block back to the mounting error itself;
* :func:`abscissa_gradient` — the spectral abscissa of a mounted block and its gradient;
* :func:`as_orientation` and :func:`blocks_dcms` — the blocks as given and their DCMs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import InvalidParameterError, ShapeError
from ..orientation import BlockOrientation, dcm_rad
from ..validation import angle_array_deg, finite_array

__all__ = [
    "abscissa_gradient",
    "as_orientation",
    "blocks_dcms",
    "eigen_gradients",
    "hurwitz",
    "hurwitz_of_stack",
    "left_jacobian_t",
    "pencil_stack",
    "rotated_axes",
    "skew",
]

#: M V whose condition number exceeds this has no usable eigenvector basis
_BASIS_COND = 1e14


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def hurwitz_of_stack(X: np.ndarray) -> np.ndarray:
    """Routh-Hurwitz from ``X = (M, N_in, M + N_in, N_in - M)`` on axis -3 (shape (..., 4, 3, 3)).

    ``det(s M + N_in) = c3 s^3 + c2 s^2 + c1 s + c0`` (multilinear in the rows) has the
    eigenvalues of ``F = -M^{-1} N_in`` as roots: ``c3 = det M``, ``c0 = det N_in``, and its values
    at s = 1, -1 give ``c2 = (p(1) + p(-1))/2 - c0``, ``c1 = (p(1) - p(-1))/2 - c3``
    (``p(-1) = det(N_in - M)``). F is Hurwitz iff ``c3 c2 > 0``, ``c3 c0 > 0`` and ``c2 c1 > c3 c0``
    (``c3 c1 > 0`` follows); ``c3 = 0`` (M singular, F undefined) is not Hurwitz.
    """
    a0, a1, a2 = X[..., 0, 0], X[..., 0, 1], X[..., 0, 2]
    b0, b1, b2 = X[..., 1, 0], X[..., 1, 1], X[..., 1, 2]
    e0, e1, e2 = X[..., 2, 0], X[..., 2, 1], X[..., 2, 2]
    d = a0 * (b1 * e2 - b2 * e1) + a1 * (b2 * e0 - b0 * e2) + a2 * (b0 * e1 - b1 * e0)
    c3, c0, p1, pm1 = d[..., 0], d[..., 1], d[..., 2], d[..., 3]
    c2 = 0.5 * (p1 + pm1) - c0
    c1 = 0.5 * (p1 - pm1) - c3
    return (c3 * c2 > 0) & (c3 * c0 > 0) & (c2 * c1 > c3 * c0)


def pencil_stack(M: np.ndarray, N_in: np.ndarray) -> np.ndarray:
    """``(M, N_in, M + N_in, N_in - M)`` stacked on axis -3: the input of :func:`hurwitz_of_stack`."""
    return np.stack([M, N_in, M + N_in, N_in - M], axis=-3)


def hurwitz(M: np.ndarray, N_in: np.ndarray) -> np.ndarray:
    """True where ``F = -M^{-1} N_in`` is Hurwitz; M, N_in of shape (..., 3, 3), rows = gyros (:func:`hurwitz_of_stack`)."""
    return hurwitz_of_stack(pencil_stack(M, N_in))


def skew(k: np.ndarray) -> np.ndarray:
    """[k]x of shape (..., 3, 3) for k of shape (..., 3)."""
    z = np.zeros(k.shape[:-1])
    return np.stack([np.stack([z, -k[..., 2], k[..., 1]], -1),
                     np.stack([k[..., 2], z, -k[..., 0]], -1),
                     np.stack([-k[..., 1], k[..., 0], z], -1)], -2)


def rotated_axes(dcms: Any, delta_rad: Any) -> np.ndarray:
    """The DCMs of the mounted gyros, ``R(delta_i) N^i`` with ``R(delta) = exp(-[delta]x)``.

    Parameters
    ----------
    dcms : array_like, shape (..., 3, 3, 3)
        ``dcms[..., i, :, :]`` = N^{i+1} (:attr:`gyroblock.orientation.BlockOrientation.dcms`).
    delta_rad : array_like, shape (..., 9) or (..., 3, 3)
        Row i: the rotation vector of gyro i+1 in its case axes (output, input, spin), rad; the
        rotation angle of gyro i+1 is its norm.

    Returns
    -------
    ndarray, shape (..., 3, 3, 3)
        The rotated DCMs (rows: output, input, spin axes in the body frame).
    """
    N = np.asarray(dcms, float)
    d = np.asarray(delta_rad, float)
    if d.shape[-1] == 9:
        d = d.reshape(d.shape[:-1] + (3, 3))
    th = np.linalg.norm(d, axis=-1)[..., None, None]
    K = skew(d)
    # sin(t)/t and (1 - cos t)/t^2 = 2 sin^2(t/2)/t^2, without 0/0 at t = 0
    R = np.eye(3) - np.sinc(th / np.pi) * K + 0.5 * np.sinc(th / (2.0 * np.pi)) ** 2 * (K @ K)
    return R @ N


def eigen_gradients(N: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigenvalues (B, 3) of F, gradients of their real parts (B, 3, 9) per rad, conditions (B, 3).

    For blocks of DCMs ``N`` (B, 3, 3, 3) mounted as ``R(delta') N`` (:mod:`gyroblock.mounting`,
    first order). A singular M gives NaN eigenvalues; eigenvectors that are no basis (``M V``
    singular to working precision) NaN gradients and infinite conditions.
    """
    M, Nin, S = N[:, :, 0, :], N[:, :, 1, :], N[:, :, 2, :]
    eye = np.eye(3)
    try:
        F = -np.linalg.solve(M, Nin)
        sing = np.zeros(len(N), bool)
    except np.linalg.LinAlgError:   # an exactly singular M (rare): set those blocks aside
        sing = ~(np.linalg.cond(M) < _BASIS_COND)
        F = -np.linalg.solve(np.where(sing[:, None, None], eye, M), Nin)
    lam, V = np.linalg.eig(F)
    lam, V = lam.astype(complex), V.astype(complex)   # real dtype when every eigenvalue is real
    MV = M @ V
    try:
        Y = np.linalg.inv(MV)       # Y[k, i] = conj(w_i) of eigenvalue k
    except np.linalg.LinAlgError:
        Y = np.linalg.inv(np.where((sing | ~(np.linalg.cond(MV) < _BASIS_COND))[:, None, None], eye, MV))
    Vinv = Y @ M                    # rows u_k^H, u_k^H v_k = 1
    a, b, c = (np.swapaxes(X, 1, 2) for X in (MV, Nin @ V, S @ V))  # [k, i] = n_1^i.v_k, n_2^i.v_k, n_3^i.v_k
    L = lam[:, :, None]
    g = np.real(np.stack([-Y * c, L * Y * c, Y * (a - L * b)], axis=-1)).reshape(-1, 3, 9)
    kappa = np.linalg.norm(Vinv, axis=2) * np.linalg.norm(V, axis=1)
    nobasis = sing | ~np.all(kappa < _BASIS_COND, axis=1)
    g[nobasis] = np.nan
    kappa[nobasis] = np.inf
    lam[sing] = complex(math.nan, math.nan)
    return lam, g, kappa


def left_jacobian_t(delta: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``J(delta_i) g_i`` per gyro: the gradient in delta from the one in a further rotation delta'.

    delta, g of shape (..., 3, 3) (row = gyro); ``J(d) = I + (1 - cos t)/t^2 [d]x + (t - sin t)/t^3
    [d]x^2``, the transpose of the left Jacobian of ``exp(-[d]x)`` at -d.
    """
    t = np.linalg.norm(delta, axis=-1, keepdims=True)
    a = 0.5 * np.sinc(t / (2.0 * np.pi)) ** 2
    small = t < 1e-3
    ts = np.where(small, 1.0, t)
    b = np.where(small, 1.0 / 6.0 - t**2 / 120.0, (ts - np.sin(ts)) / ts**3)
    dg = _cross(delta, g)
    return g + a * dg + b * _cross(delta, dg)


def blocks_dcms(angles_deg: np.ndarray) -> np.ndarray:
    """(B, 3, 3, 3) DCMs of (B, 3, 3) Euler angles in degrees (validated by BlockOrientation)."""
    r = np.radians(angles_deg)
    return dcm_rad(r[..., 0], r[..., 1], r[..., 2])


def as_orientation(value: Any, name: str) -> BlockOrientation:
    """``value`` as a :class:`~gyroblock.orientation.BlockOrientation`: itself, or its nine Euler angles (deg).

    Raises
    ------
    InvalidParameterError
        Neither a BlockOrientation nor nine finite angles (``name`` in the message); ShapeError
        for another number of angles.
    """
    if isinstance(value, BlockOrientation):
        return value
    if value is None or isinstance(value, (str, bytes, dict)):
        raise InvalidParameterError(
            f"{name} must be a BlockOrientation or the nine Euler angles in degrees (shape (9,) or (3, 3), "
            f"row i = gyro i+1), got {type(value).__name__}")
    arr = angle_array_deg(value, name)
    if arr.shape not in ((9,), (3, 3)):
        raise ShapeError(
            f"{name} must be a BlockOrientation or the nine Euler angles in degrees, shape (9,) or (3, 3), "
            f"got shape {arr.shape}")
    a = arr.reshape(3, 3)
    return BlockOrientation(tuple(a[0]), tuple(a[1]), tuple(a[2]))


def abscissa_gradient(orientation: Any, delta_rad: Any = None) -> tuple[float, np.ndarray]:
    """The spectral abscissa of F of a mounted block and its gradient in the mounting error.

    Parameters
    ----------
    orientation : BlockOrientation or array_like, shape (9,) or (3, 3)
        The nominal block (Euler angles in degrees).
    delta_rad : array_like, shape (9,) or (3, 3), optional
        The mounting error (:mod:`gyroblock.mounting`), rad; default none.

    Returns
    -------
    alpha : float
        ``max Re lambda(F(delta))``, tau units (NaN when M is singular).
    grad : ndarray, shape (9,)
        ``d Re lambda / d delta`` of the rightmost eigenvalue, 1/rad: the gradient of alpha where
        that eigenvalue (or complex pair) is simple and alone rightmost; NaN without an
        eigenvector basis.

    Raises
    ------
    InvalidParameterError
        Bad orientation or non-finite delta; ShapeError for delta of another shape.
    """
    o = as_orientation(orientation, "orientation")
    d = np.zeros((3, 3)) if delta_rad is None else finite_array(delta_rad, "delta_rad")
    if d.shape not in ((9,), (3, 3)):
        raise ShapeError(f"delta_rad must have shape (9,) or (3, 3), got shape {d.shape}")
    d = d.reshape(3, 3)
    N = rotated_axes(blocks_dcms(o.angles_deg[None]), d[None])
    lam, g, _k = eigen_gradients(N)
    if not np.any(np.isfinite(lam[0])):
        return math.nan, np.full(9, np.nan)
    k = int(np.nanargmax(lam[0].real))
    return float(lam[0, k].real), left_jacobian_t(d, g[0, k].reshape(3, 3)).reshape(9)
